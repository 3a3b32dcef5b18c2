"""The CFD reference of the cavity: a scikit-fem Stokes (or Navier-Stokes) solve on a graded
mesh, its sampling and its files, all non-dimensional (method and accuracy: docs/reference.md)."""

from __future__ import annotations

from sphcore.lazy_names import lazy_namespace

# Each module loads on first use of one of its names: loading a stored reference to evaluate
# its velocity (the fields step) then imports neither the solver (scipy.sparse) nor scikit-fem.
_PUBLIC = {
    "mesh": ("graded_nodes",),
    "sample": ("CavityField", "Reference", "centrelines", "summary"),
    "solve": ("DEFAULT_GRADING", "DEFAULT_N_CELLS", "solve_reference"),
    "store": ("FORMAT_VERSION", "load_reference", "write_reference"),
}
__all__, __getattr__, __dir__ = lazy_namespace(__name__, _PUBLIC, globals())
