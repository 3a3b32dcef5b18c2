"""Package namespaces whose modules load on first use of one of their names, so that importing
a light part of a package (the DAG's config helpers, a stored reference) does not import the
heavy ones (Numba, scipy.sparse, scikit-fem)."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_namespace(package: str, public: Mapping[str, tuple[str, ...]],
                   namespace: dict[str, Any]
                   ) -> tuple[list[str], Callable[[str], Any], Callable[[], list[str]]]:
    """``__all__``, ``__getattr__`` and ``__dir__`` for ``package`` (its ``__name__``) whose
    modules export the names in ``public`` (module -> names); ``namespace`` is the package's
    ``globals()``, where a loaded name is kept."""
    module_of = {name: module for module, names in public.items() for name in names}

    def getattr_(name: str) -> Any:
        module = module_of.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        namespace[name] = value
        return value

    def dir_() -> list[str]:
        return sorted({*namespace, *module_of})

    return sorted(module_of), getattr_, dir_
