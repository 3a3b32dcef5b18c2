"""The blocked row loops (solver.row_blocks): the padded kernel loop gives each candidate the
kernel values of the scalar formula, bit for bit, whatever the row length and whatever the
scratch held; and the vectors LLVM compiles it with are LANES doubles wide, the width the
padding assumes."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from numba import njit

from sphcore.solver.kernels import cubic_pair, cubic_sigma, quintic_pair, quintic_sigma
from sphcore.solver.row_blocks import LANES, kernel_row, padded


@njit
def rows_through_kernel_row(x, cand, start, h, quintic, dirt):
    """Every row through kernel_row with scratch that starts as ``dirt`` (lanes past a row
    then hold garbage or an earlier row's values); returns r, W, F of each row's entries."""
    n = start.shape[0] - 1
    width = np.max(start[1:] - start[:-1])
    radius = (3.0 if quintic else 2.0) * h
    sigma = quintic_sigma(h) if quintic else cubic_sigma(h)
    dxs = np.full(width + LANES, dirt)
    dys = np.full(width + LANES, dirt)
    rs = np.full(width + LANES, dirt)
    ws = np.full(width + LANES, dirt)
    fs = np.full(width + LANES, dirt)
    out = np.empty((start[n], 3))
    for i in range(n):
        o = start[i]
        m = start[i + 1] - o
        if quintic:
            kernel_row(x, cand, o, i, m, quintic_pair, radius, 1.0 / h, sigma, dxs, dys, rs, ws,
                       fs)
        else:
            kernel_row(x, cand, o, i, m, cubic_pair, radius, 1.0 / h, sigma, dxs, dys, rs, ws,
                       fs)
        for c in range(m):
            out[o + c, 0] = rs[c]
            out[o + c, 1] = ws[c]
            out[o + c, 2] = fs[c]
    return out


@njit
def scalar_pairs(x, cand, start, h, quintic):
    """The same values one candidate at a time, as the formulas are written."""
    n = start.shape[0] - 1
    radius = (3.0 if quintic else 2.0) * h
    sigma = quintic_sigma(h) if quintic else cubic_sigma(h)
    out = np.empty((start[n], 3))
    for i in range(n):
        for e in range(start[i], start[i + 1]):
            j = cand[e]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            r = math.sqrt(dx * dx + dy * dy)
            w, f = quintic_pair(r, radius, 1.0 / h, sigma) if quintic else \
                cubic_pair(r, radius, 1.0 / h, sigma)
            out[e] = (r, w, f)
    return out


@pytest.mark.parametrize("quintic", [False, True])
@pytest.mark.parametrize("dirt", [0.0, np.nan, 1e300])
def test_padded_kernel_loop_gives_each_candidate_its_scalar_values(quintic, dirt) -> None:
    rng = np.random.default_rng(3)
    n, h = 200, 0.15
    x = rng.uniform(0.0, 1.0, (n, 2))
    lengths = rng.integers(0, 3 * LANES + 2, n)  # every remainder, empty rows included
    start = np.concatenate(([0], np.cumsum(lengths)))
    # candidates near and far (beyond the support too), in no particular order
    cand = rng.integers(0, n, start[-1]).astype(np.uint32)
    got = rows_through_kernel_row(x, cand, start, h, quintic, dirt)
    want = scalar_pairs(x, cand, start, h, quintic)
    assert np.array_equal(got, want)
    assert np.count_nonzero(want[:, 1]) > 100  # real pairs among the candidates
    assert {padded(m) % LANES for m in range(20)} == {0}
    assert all(0 <= padded(m) - m < LANES for m in range(20))


VECTOR_PROBE = """
import re, numba, numpy as np
from numba import typeof
from sphcore.schemes.paper import equations as pe
n = 64
x, v1 = np.zeros((n, 2)), np.zeros(n)
args = (x, np.zeros(n * 8, np.uint32), np.zeros(n, np.int64), np.arange(n + 1) * 8, 8, 0.01,
        32, v1, v1, 10.0, v1, v1, v1, v1, np.zeros(n * 8, np.uint32), np.zeros(n, np.int64),
        np.zeros(n * 8), np.zeros(n * 8))
fn = numba.njit(parallel=True)(pe.summation_density.py_func)
fn.compile(tuple(typeof(a) for a in args))
asm = "\\n".join(fn.inspect_asm().values())
print(len(re.findall(r"vsqrtpd\\s+%ymm", asm)), len(re.findall(r"vsqrtpd\\s+%zmm", asm)),
      len(re.findall(r"vsqrtpd\\s+%xmm", asm)))
"""


@pytest.mark.parametrize("cpu", ["znver2", "skylake-avx512"])
def test_kernel_loop_vectors_are_lanes_wide(tmp_path, cpu) -> None:
    """Compiled (not run) for an AVX2 and an AVX-512 CPU, the density pass's kernel loop takes
    its square roots four doubles at a time (256-bit vectors, none of 512 or 128 bits): the
    LANES the padding rounds to, so that no row leaves a scalar remainder."""
    env = {**os.environ, "NUMBA_CPU_NAME": cpu, "NUMBA_CACHE_DIR": str(tmp_path),
           # the named CPU's own features: the host's (AVX-512 on some) would leak in
           "NUMBA_CPU_FEATURES": ""}
    out = subprocess.run([sys.executable, "-c", VECTOR_PROBE], env=env, capture_output=True,
                         text=True, check=True)
    ymm, zmm, xmm = (int(t) for t in out.stdout.split()[-3:])
    assert LANES == 4 and ymm >= 1 and zmm == 0 and xmm == 0
