"""Design studies on the batched sweep path: off-design speed, manufacturing tolerances, controller settings."""
