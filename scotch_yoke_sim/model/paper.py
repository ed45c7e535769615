"""The paper's published figures, as the reference reports and tests compare with.

Arakelian, Le Baron, Mkrtchyan (2016), example section and Figures 6-9. Nothing in the
simulation reads these: they appear only next to simulated and analytic values.
"""

CONSTANT_SPEED: dict[str, float] = {
    "torque_amplitude_unbalanced": 24.7,  # N m, "from 24.7 Nm ..."
    "spring_stiffness": 4934.8,  # N/m, "The stiffness coefficient k of each pair of springs is 4934.8N/m"
    "torque_balanced_friction": 0.48,  # N m, "... to 0.48 Nm"
    "F01_balanced": 197.39,  # N, joint O after balancing
    "F21_balanced": 49.35,  # N, joint A after balancing
    "reduction_joint_A": 91.0,  # %, "about 91 % in joint A"
    "reduction_joint_O": 72.0,  # %, "about 72 % in joint O"
    "reduction_input_torque": 98.0,  # %
}

CLOSED_LOOP: dict[str, float] = {
    "disturbance": -0.48,  # d(t) from t = 4 s
    "t_disturbance": 4.0,  # s
    "speed_recovered_at": 12.0,  # s, "approaches at t = 12 s the constant reference"
    "u_final": 0.48,  # control settles at -d
    "g1": 1.732, "g2": 1.861,  # T_P = 1 s
    "c1": 7.198, "c2": 21.408, "c3": 26.83,  # T_R = 1 s
}
