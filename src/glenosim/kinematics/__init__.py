"""glenosim.kinematics."""
