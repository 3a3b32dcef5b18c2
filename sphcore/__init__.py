"""sphcore: the lid-driven cavity SPH solver of the initial-distribution study.

SI units inside the solver; non-dimensional (x/L, u/U) in analysis outputs.
"""

__version__ = "0.1.0"
