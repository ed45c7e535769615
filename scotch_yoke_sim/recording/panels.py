"""The panels' titles, one definition for the Rerun blueprint (rerun_layout) and the Foxglove
layout (foxglove_layout): the paper's figures and the tabs, each naming its unit."""

TORQUE = "Input torque τ [N m] (Fig. 2, 7)"
REACTIONS = "Reactions, in-plane |F| [N] (Fig. 6)"
SPEED = "Crank speed φ' [rad/s] (Fig. 8)"
CONTROL = "Control torque τ and disturbance estimate D̂ [N m] (Fig. 9)"  # the paper's u and d, on its unit inertia
FRICTION = "Friction torques [N m]"
FRICTION_ESTIMATE = "Friction and its estimate [N m]"
SPRING_FORCES = "Spring forces [N]"
SPRING_LENGTHS = "Spring lengths [m]"
STROKE = "Stroke [m]"
RAIL_MOMENT = "Rail moment [N m]"
PRISMATIC_FRICTION = "Slot and rail friction [N]"
CONTROLLER_INTERNALS = "Controller's u and d̂ [rad/s²] (on the unit inertia)"
TRACKING = "Tracking and observer errors [rad]"
