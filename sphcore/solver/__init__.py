"""Numerics every scheme shares: kernels, neighbour search and Verlet rows, the particle
container and the scheme-agnostic run loop. Imports no scheme and no case."""
