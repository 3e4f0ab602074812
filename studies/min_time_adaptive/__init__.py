"""time_optimal_adaptive on the goal bank: the friction measured in mid-motion, the rest of the motion
replanned."""
