"""The CFD reference of the cavity: a scikit-fem Stokes (or Navier-Stokes) solve on a graded
mesh, its sampling and its files, all non-dimensional (method and accuracy: docs/reference.md)."""

from __future__ import annotations

import importlib
from typing import Any

# Each module loads on first use of one of its names: loading a stored reference to evaluate
# its velocity (the fields step) then imports neither the solver (scipy.sparse) nor scikit-fem.
_PUBLIC = {
    "mesh": ("graded_nodes",),
    "sample": ("CavityField", "Reference", "centrelines", "summary"),
    "solve": ("DEFAULT_GRADING", "DEFAULT_N_CELLS", "solve_reference"),
    "store": ("FORMAT_VERSION", "load_reference", "write_reference"),
}
_MODULE_OF = {name: module for module, names in _PUBLIC.items() for name in names}

__all__ = sorted(_MODULE_OF)


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
