"""The CFD reference of the cavity: a scikit-fem Stokes (or Navier-Stokes) solve on a graded
mesh, its sampling and its files, all non-dimensional (method and accuracy: docs/reference.md)."""

from .mesh import graded_nodes
from .sample import CavityField, Reference, centrelines, summary
from .solve import DEFAULT_GRADING, DEFAULT_N_CELLS, solve_reference
from .store import FORMAT_VERSION, load_reference, write_reference

__all__ = [
    "DEFAULT_GRADING",
    "DEFAULT_N_CELLS",
    "FORMAT_VERSION",
    "CavityField",
    "Reference",
    "centrelines",
    "graded_nodes",
    "load_reference",
    "solve_reference",
    "summary",
    "write_reference",
]
