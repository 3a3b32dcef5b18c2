"""Per-particle loops of a step that run in parallel, each thread on the particles it also
takes in the passes, and the serial scans that read their per-particle results back.

Why parallel: a loop run on the main thread alone (the kick, the drift, the copies, the
history) reads every particle the other thread wrote in the passes and writes every particle
it reads next. Where a VM's two cores share no cache, that traffic cost a two-thread step a
noticeable part of its time: two threads gained far less over one than a compute-only probe did
in the same windows, and with these loops parallel they gain clearly more
(benchmarks/paired_speed.py, docs/performance.md). Nothing here changes a result:
each particle's values are computed as before, the minima and maxima are exact in any order,
and the one sum whose bits depend on its order, the kinetic energy, is still summed serially
in particle order from per-particle terms the parallel loop stores.

On one thread a parallel loop still pays its launch (brief with OpenMP, far longer on Numba's
workqueue layer): a one-thread step took slightly longer with OpenMP and more on the workqueue
layer (docs/performance.md). Each such loop therefore has a ``serial_twin``, the same Python
function compiled without threads (prange runs as range), which the step calls when Numba has
one thread.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit, prange

from sphcore.records import (
    FAIL_LEFT,
    FAIL_NONE,
    FAIL_NONFINITE,
    H_DMIN,
    H_KE,
    H_RHO_MAX,
    H_RHO_MIN,
    H_VMAX,
)


def serial_twin(parallel_loop):
    """The function of a ``parallel=True`` dispatcher compiled again without threads. A copy
    under a name of its own (``<name>_serial``), since Numba's cache names a function's
    compiled code after its qualified name and would mix the two versions up."""
    fn = parallel_loop.py_func
    twin = types.FunctionType(fn.__code__, fn.__globals__, f"{fn.__name__}_serial",
                              fn.__defaults__, fn.__closure__)
    twin.__qualname__ = f"{fn.__qualname__}_serial"
    twin.__doc__ = fn.__doc__
    return njit(cache=True)(twin)


@njit(cache=True, inline="always")
def position_failure(px: float, py: float, lo: float, hi: float) -> int:
    """FAIL_NONFINITE if the position is not finite, FAIL_LEFT if it is outside [lo, hi]^2
    [m], else FAIL_NONE."""
    if not (math.isfinite(px) and math.isfinite(py)):
        return FAIL_NONFINITE
    if px < lo or px > hi or py < lo or py > hi:
        return FAIL_LEFT
    return FAIL_NONE


@njit(cache=True, inline="always")
def step_failure(px: float, py: float, vx: float, vy: float, lo: float, hi: float) -> int:
    """FAIL_NONFINITE if a position or velocity is not finite, FAIL_LEFT if the position is
    outside [lo, hi]^2 [m], else FAIL_NONE (a fluid particle's check after its step)."""
    if not (math.isfinite(vx) and math.isfinite(vy)):
        return FAIL_NONFINITE
    return position_failure(px, py, lo, hi)


@njit(cache=True)
def first_failure(codes: np.ndarray) -> tuple[int, int]:
    """(code, particle) of the first particle whose code is not FAIL_NONE, (FAIL_NONE, -1)
    when there is none: the particle a serial check would have stopped at."""
    for i in range(codes.shape[0]):
        if codes[i] != FAIL_NONE:
            return codes[i], i
    return FAIL_NONE, -1


@njit(cache=True, inline="always")
def copy_pair(src: np.ndarray, dst: np.ndarray, i: int) -> None:
    """dst[i] = src[i] for an (N, 2) array (a position or velocity)."""
    dst[i, 0] = src[i, 0]
    dst[i, 1] = src[i, 1]


@njit(cache=True)
def record_history(hist: np.ndarray, s: int, ke_terms: np.ndarray, vmax: float, rmin: float,
                   rmax: float, dmin: float) -> None:
    """Row s of a run's history: the kinetic energy [J/m] summed in particle order from its
    per-particle terms, the largest speed [m/s], the density range [kg/m^3] and the least
    fluid-fluid distance [m]."""
    hist[s, H_KE] = ordered_sum(ke_terms)
    hist[s, H_VMAX] = vmax
    hist[s, H_RHO_MIN] = rmin
    hist[s, H_RHO_MAX] = rmax
    hist[s, H_DMIN] = dmin


@njit(cache=True)
def ordered_sum(values: np.ndarray) -> float:
    """values[0] + values[1] + ... in that order (the bits of a serial sum)."""
    total = 0.0
    for i in range(values.shape[0]):
        total += values[i]
    return total


@njit(cache=True, parallel=True)
def minimum_of(values: np.ndarray, n: int) -> float:
    """The least of values[:n] (inf when n = 0); exact in any order [as values]."""
    least = math.inf
    for i in prange(n):
        least = min(least, values[i])
    return least


minimum_of_serial = serial_twin(minimum_of)
