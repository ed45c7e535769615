"""Choosing the parts a drive is bought as: a motor (motor: its limits, losses and verdict on a
run's torque and speed) and the bearings of joints O and A (bearings: ISO 281 rating life from
the simulated reactions' equivalent loads), read from a catalogue file (catalogue)."""
