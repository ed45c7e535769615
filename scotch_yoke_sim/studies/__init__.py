"""Design studies: off-design speed, manufacturing tolerances, controller settings."""
