"""SPH schemes, one folder per formulation, and the registry everything else reads.

Each scheme folder holds ``params.py`` (its frozen parameter dataclass), ``equations.py`` (one
inline Numba function per equation), ``stepping.py`` (the compiled time stepping) and
``scheme.py`` (the facts the run loop and the report read: HISTORY, SNAPSHOT_FIELDS, WALLS,
KERNEL_SUPPORT, timestep_limits, resolved_dt, resolved_steps, sound_speed, describe, and the
Stepper). Its ``__init__.py`` declares its ``SCHEME`` record (sphcore.schemes.record). Adding
a scheme is one folder and one entry in ``_SCHEMES`` below; no module outside this package
names a scheme.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

from sphcore.schemes import delta, paper, tvf
from sphcore.schemes.record import SchemeRecord, Variant

_SCHEMES = (paper.SCHEME, tvf.SCHEME, delta.SCHEME)

# name -> record, in the registered order (tables list the schemes in this order)
REGISTRY: dict[str, SchemeRecord] = {s.name: s for s in _SCHEMES}
SCHEME_NAMES = tuple(REGISTRY)
PARAMS_BY_SCHEME: dict[str, type] = {s.name: s.params for s in _SCHEMES}
# sensitivity variant name -> {scheme name: variant} (one name may serve several schemes)
VARIANTS: dict[str, dict[str, Variant]] = {
    name: {s.name: s.variants[name] for s in _SCHEMES if name in s.variants}
    for name in dict.fromkeys(v for s in _SCHEMES for v in s.variants)}

__all__ = ["PARAMS_BY_SCHEME", "REGISTRY", "SCHEME_NAMES", "VARIANTS", "SchemeRecord",
           "Variant", "get_record", "get_scheme", "params_from_dict", "timestep_warnings"]


def get_record(name: str) -> SchemeRecord:
    """The record registered as ``name``; an unknown name is an error listing the known."""
    if name not in REGISTRY:
        raise ValueError(f"unknown scheme {name!r}; known schemes: {list(REGISTRY)}")
    return REGISTRY[name]


def get_scheme(name: str) -> ModuleType:
    """The run-time module of the scheme ``name`` (imported on first use: building the DAG
    must not import Numba)."""
    return importlib.import_module(get_record(name).module)


def params_from_dict(values: dict[str, Any]) -> Any:
    """The parameter set of the scheme named by values['scheme'] (required)."""
    name = values.get("scheme")
    if name not in REGISTRY:
        raise ValueError(f"parameter 'scheme' must be one of {list(REGISTRY)}, got {name!r}")
    return REGISTRY[name].params.from_dict(values)


def timestep_warnings(scheme: ModuleType, params: Any, n: int) -> list[str]:
    """One sentence per stability limit of ``scheme`` that the run's dt exceeds at n."""
    dt = scheme.resolved_dt(params, n)
    out = []
    for name, limit in scheme.timestep_limits(params, n).items():
        if dt > limit:
            out.append(f"dt = {dt:.3g} s exceeds the {name} limit {limit:.3g} s "
                       f"(ratio {dt / limit:.2f}) at n = {n}; the run may diverge")
    return out
