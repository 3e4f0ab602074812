"""osc_adaptive's online friction estimate on PumaCircle-v0: how fast it converges, and what it buys
across the friction axis."""
