"""SPH schemes, one module per formulation, and the registry the run loop looks them up in.

A scheme module provides: NAME, PARAMS (its frozen parameter dataclass), HISTORY (the history
columns it fills, names from sphcore.records), SNAPSHOT_FIELDS, WALLS (the wall geometry the
cavity builds for it), KERNEL_SUPPORT (in h), timestep_limits(params, n),
resolved_dt(params, n), resolved_steps(params, n), and Stepper(state, params) with
advance(first, nsteps, hist) -> (done, fail code, particle) and snapshot_extra(). A third
scheme is one new module and one line in SCHEMES.
"""

from __future__ import annotations

import importlib
from types import ModuleType

# name -> module (imported on first use: building the DAG must not import Numba)
SCHEMES = {
    "paper": "sphcore.schemes.paper",
    "tvf": "sphcore.schemes.tvf",
}


def get_scheme(name: str) -> ModuleType:
    """The scheme module registered as ``name``; an unknown name is an error listing the known."""
    if name not in SCHEMES:
        raise ValueError(f"unknown scheme {name!r}; known schemes: {sorted(SCHEMES)}")
    return importlib.import_module(SCHEMES[name])


def timestep_warnings(scheme: ModuleType, params, n: int) -> list[str]:
    """One sentence per stability limit of ``scheme`` that the run's dt exceeds at n."""
    dt = scheme.resolved_dt(params, n)
    out = []
    for name, limit in scheme.timestep_limits(params, n).items():
        if dt > limit:
            out.append(f"dt = {dt:.3g} s exceeds the {name} limit {limit:.3g} s "
                       f"(ratio {dt / limit:.2f}) at n = {n}; the run may diverge")
    return out
