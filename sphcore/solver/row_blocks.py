"""Blocked row loops: the density passes of both schemes split each particle's candidate row
into a gather loop (separations x_i - x_j into contiguous scratch), a loop of pure arithmetic
that the compiler vectorises (sqrt, the kernel with its division: 8 doubles at a time with
AVX-512) and the compaction to the exact pairs. Fused in one loop the kernel ran one pair at a
time: the split pass is markedly faster (docs/performance.md) and gives the same bits (IEEE
sqrt, +, x, / are exact per element whatever the vector width, and no sum changes order).

Particles are taken in blocks of ROW_BLOCK so that each block allocates its scratch once; a
particle's result does not depend on its block or thread. Each scratch array is allocated in a
statement of its own in the pass (``row_scratch``, one array per call): arrays unpacked from a
tuple (a helper returning five arrays) kept the compiler from vectorising the loops that write
them (the paper density pass and the split tvf acceleration pass ran clearly faster without the
tuple, docs/performance.md).

LLVM compiles such a loop four doubles wide (LANES) with a scalar remainder of m mod 4 entries,
and where the row lengths vary (random layouts: 8 to 19 candidates) the remainder's length
mispredicts: the paper density pass took markedly longer on random rows than on the
lattice's, whose 12 candidates leave none. The loops of pure arithmetic therefore run to
``padded(m)``, whole vectors, over scratch lanes no later loop reads: the same bits, and the
random pass costs per candidate what the lattice's does (docs/performance.md).

The tvf acceleration pass, whose pair terms gather a dozen values per neighbour, takes one of
two forms with the same bits (tests/test_loop_forms.py). Where LLVM vectorises loops that
gather (AVX-512; it emits gather instructions only where they are fast), the terms go into
contiguous scratch and are summed in a second loop: on an AVX-512 core faster than summing
them as they are made (docs/performance.md). Elsewhere LLVM builds a gathering loop's vectors
one element at a time, if at all, and the scratch of all eight terms is only extra stores and
loads (one loop ran faster on Zen 1).
There the pass gathers only the inputs of each pair's three divisions (x_ij, V_j, rho_j,
p_j), runs the divisions in a loop of their own, which vectorises, and then makes and sums the
other terms: on Zen 2, faster than one loop (docs/performance.md). Numba keys its cache on the
CPU, so each machine compiles the form chosen for it. (The paper strain pass, three terms per pair,
runs as fast in either form there and keeps the two loops.)

The density passes also keep each fluid particle's nearest fluid neighbour. Written as
``min(near, r if counts else inf)``, that minimum compiled to two branches per candidate, and
wherever a row's pairs and non-pairs alternate they mispredicted, at a large cost to the tvf
density pass. ``counted_distance`` adds a penalty instead, so the minimum takes no branch, and
gives the same minimum bit for bit (r + 0.0 = r for every distance that counts).
"""

from __future__ import annotations

import math

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import njit

ROW_BLOCK = 64  # particles per block of a blocked pass

# Doubles per vector in the loops LLVM vectorises here: it compiles them 256 bits wide on every
# x86 CPU, AVX-512 ones included (tests/test_loop_forms.py). A scratch array of a blocked pass
# holds a row's width + LANES entries.
LANES = 4

# Added to a distance that must not count toward a row's nearest neighbour [m]: larger than
# any distance that counts, and finite, so that 0 * UNCOUNTED is 0.0.
UNCOUNTED = 1e300


# LLVM's CPU names with AVX-512 (for NUMBA_CPU_NAME set without NUMBA_CPU_FEATURES)
AVX512_CPUS = ("skylake-avx512", "cascadelake", "cooperlake", "cannonlake", "icelake-client",
               "icelake-server", "tigerlake", "rocketlake", "sapphirerapids", "emeraldrapids",
               "graniterapids", "graniterapids-d", "knl", "knm", "znver4", "znver5",
               "x86-64-v4")


def gathers_vectorise() -> bool:
    """True where LLVM vectorises loops that gather: the CPU Numba compiles for has AVX-512
    (NUMBA_CPU_FEATURES when set, else the CPU NUMBA_CPU_NAME names, else the host)."""
    features = numba.config.CPU_FEATURES
    if features:
        return "+avx512f" in features.split(",")
    if numba.config.CPU_NAME not in (None, "host"):
        return numba.config.CPU_NAME in AVX512_CPUS
    return bool(llvm.get_host_cpu_features().get("avx512f", False))


# a compile-time constant of the passes: Numba freezes a global's value into the code
TWO_LOOP_SUMS = gathers_vectorise()


@njit(cache=True, inline="always")
def n_blocks(n: int) -> int:
    """Blocks of ROW_BLOCK particles covering n particles."""
    return (n + ROW_BLOCK - 1) // ROW_BLOCK


@njit(cache=True, inline="always")
def block_end(b: int, n: int) -> int:
    """One past the last particle of block b (the first is b * ROW_BLOCK)."""
    return min(n, (b + 1) * ROW_BLOCK)


@njit(cache=True, inline="always")
def padded(m: int) -> int:
    """m entries rounded up to whole vectors: a loop of pure arithmetic over contiguous
    scratch run to this length has no scalar remainder, whose length varies from row to row
    (see above). The extra lanes compute on values no later loop reads."""
    return (m + LANES - 1) // LANES * LANES


@njit(cache=True, inline="always")
def row_scratch(width: int) -> np.ndarray:
    """One scratch array of a blocked pass over rows of at most ``width`` entries: width +
    LANES zeros, so that the lanes a padded loop runs past a row are in the array and hold
    finite values (zeros, or an earlier row's)."""
    return np.zeros(width + LANES)


@njit(cache=True, inline="always")
def entry(o: int, k: int) -> int:
    """Entry k of the row that starts at entry o of the back-to-back rows (solver.neighbours),
    as an unsigned index: Numba indexes with it directly, where the signed o + k, an offset
    read from memory, costs a negative-index fix-up on every access (the paper strain pass
    ran markedly slower with it, and as slowly with views of the row; docs/performance.md)."""
    return np.uint64(o) + np.uint64(k)


@njit(cache=True, inline="always")
def gather_separations(x, cand, o, i, m, dxs, dys) -> None:
    """dxs[c], dys[c] = x_i - x_j for particle i's m candidates j, its row starting at entry
    o of cand [m]."""
    xi = x[i, 0]
    yi = x[i, 1]
    for c in range(m):
        j = cand[entry(o, c)]
        dxs[c] = xi - x[j, 0]
        dys[c] = yi - x[j, 1]


@njit(cache=True, inline="always")
def kernel_row(x, cand, o, i, m, pair, radius, inv_h, sigma, dxs, dys, rs, ws, fs) -> None:
    """Particle i's m candidates (its row from entry o of cand): separations dxs, dys [m],
    distances rs [m] and the kernel pair values ws = W, fs = F (grad_i W = F x_ij) from
    ``pair(r, radius, inv_h, sigma)``, the scheme's kernel; the loop after the gather is the
    vectorised one, run to padded(m) entries over the lanes past m as they are (an earlier
    row's separations, or the zeros the scratch was allocated with: finite, never read)."""
    gather_separations(x, cand, o, i, m, dxs, dys)
    for c in range(padded(m)):
        r = math.sqrt(dxs[c] * dxs[c] + dys[c] * dys[c])
        rs[c] = r
        ws[c], fs[c] = pair(r, radius, inv_h, sigma)


@njit(cache=True, inline="always")
def counted_distance(r: float, counts: bool) -> float:
    """r when it counts toward a nearest-neighbour minimum, r + 1e300 (or nan, which a minimum
    ignores) when it does not: a minimum over these takes no branch [m]."""
    return r + (1 - counts) * UNCOUNTED


@njit(cache=True, inline="always")
def nearest_or_inf(near: float, radius: float) -> float:
    """A row's minimum of counted distances, inf when none counted (every distance that
    counts is below ``radius`` [m])."""
    return near if near < radius else math.inf
