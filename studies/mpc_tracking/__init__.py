"""The tracking MPC's weights chosen on validation references, and its figures on the test references."""
