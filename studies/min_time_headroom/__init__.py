"""What a correction added to time_optimal's torque can gain with friction: hand-built residuals."""
