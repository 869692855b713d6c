"""Simulation: the compiled integrator and loops, and the runners around them."""
