"""The tvf acceleration pass has two loop forms, chosen by the CPU Numba compiles for
(solver.row_blocks: the pair terms then their sums where gathers vectorise, the divisions
then the other terms elsewhere): both must give the same bits, whichever this machine
compiles."""

from __future__ import annotations

import os
import subprocess
import sys
import types

import numba
import numpy as np
import pytest
from test_tvf import disordered, numba_evaluate

from sphcore.schemes.tvf import equations as tvf_equations
from sphcore.solver import row_blocks


def with_form(two_loops: bool):
    """The acceleration pass compiled afresh (no cache) with TWO_LOOP_SUMS set as given."""
    f = tvf_equations.acceleration_pass.py_func
    scope = {**f.__globals__, "TWO_LOOP_SUMS": two_loops}
    return numba.njit(parallel=True)(types.FunctionType(f.__code__, scope, f.__name__))


def test_both_forms_of_the_acceleration_pass_give_the_same_bits() -> None:
    params, parts, u, ut = disordered(10, seed=11)
    nf = parts.n_fluid
    got = numba_evaluate(parts.x[:nf], u, ut, parts.x[nf:], parts.v[nf:], params, 10)
    e = got["all"]
    nbr, cnt, _, f = e["pairs"]
    results = {}
    for two in (False, True):
        a = np.full_like(e["x"], np.nan)
        ab = np.full_like(e["x"], np.nan)
        with_form(two)(e["k"], e["x"], e["u"], e["ghost"], e["vol"], e["rho"], e["p"],
                       e["stress"], nbr, cnt, e["start"], e["width"], f, a, ab)
        results[two] = (a[:nf], ab[:nf])
    for one, two in zip(results[False], results[True], strict=True):
        assert np.array_equal(one, two)
    # and the form this machine's compiled pass uses is one of them, bit for bit
    chosen = results[row_blocks.TWO_LOOP_SUMS]
    assert np.array_equal(got["a"], chosen[0]) and np.array_equal(got["ab"], chosen[1])
    assert np.abs(chosen[0]).max() > 0  # a disordered state: the sums are not trivially zero


@pytest.mark.parametrize(("name", "features", "expected"), [
    (None, "+avx2,+fma,+avx512f,+avx512dq", True),
    (None, "+avx2,+fma,-avx512f", False),
    ("generic", None, False),
    ("znver1", None, False),
    ("znver2", None, False),
    ("skylake-avx512", None, True),
])
def test_two_loops_only_where_numba_compiles_for_avx512(monkeypatch, name, features,
                                                        expected) -> None:
    monkeypatch.setattr(numba.config, "CPU_NAME", name)
    monkeypatch.setattr(numba.config, "CPU_FEATURES", features)
    assert row_blocks.gathers_vectorise() is expected


GATHER_PROBE = """
import re, numba, numpy as np
from numba import typeof
from sphcore.schemes.tvf import equations as E
from sphcore.solver import row_blocks
assert row_blocks.TWO_LOOP_SUMS
n = 64
k = E.TVFConstants(32, 0.01, 1e-4, 1.0, 0.01, 10.0, 100.0, 100.0, 0.01, 1.0, 1e-4, 0.04)
v2, v1, v4 = np.zeros((n, 2)), np.zeros(n), np.zeros((n, 4))
args = (k, v2, v2, v2, v1, v1, v1, v4, np.zeros(n * 8, np.uint32), np.zeros(n, np.int64),
        np.arange(n + 1) * 8, 8, np.zeros(n * 8), v2, v2)
fn = numba.njit(parallel=True)(E.acceleration_pass.py_func)
fn.compile(tuple(typeof(a) for a in args))
print(len(re.findall("vgather", "\\n".join(fn.inspect_asm().values()))))
"""


def test_the_two_loop_form_vectorises_with_gathers_for_avx512(tmp_path) -> None:
    """Compiled (not run) for an AVX-512 CPU, the two-loop pass has its term loop vectorised
    with gathers: the reason it is chosen there. (A refactor that carried the four sums as
    one tuple compiled with no gather at all, and this machine cannot time AVX-512 code.)"""
    env = {**os.environ, "NUMBA_CPU_NAME": "skylake-avx512",
           "NUMBA_CACHE_DIR": str(tmp_path),
           # the named CPU's own features: the host's (AVX-512 on some) would leak in
           "NUMBA_CPU_FEATURES": ""}
    out = subprocess.run([sys.executable, "-c", GATHER_PROBE], env=env, capture_output=True,
                         text=True, check=True)
    assert int(out.stdout.split()[-1]) >= 4


DIVISION_PROBE = GATHER_PROBE.replace("assert row_blocks.TWO_LOOP_SUMS",
                                      "assert not row_blocks.TWO_LOOP_SUMS").replace(
    '"vgather"', r'"vdivpd\s+%ymm"')


def test_the_division_form_vectorises_its_divisions_for_avx2(tmp_path) -> None:
    """Compiled (not run) for an AVX2 CPU without fast gathers (Zen 2), the pass runs each
    pair's three divisions in a loop of their own that LLVM vectorises: packed divisions,
    four pairs at a time, the reason for that form (the one-loop form had none)."""
    env = {**os.environ, "NUMBA_CPU_NAME": "znver2", "NUMBA_CACHE_DIR": str(tmp_path),
           # the named CPU's own features: the host's (AVX-512 on some) would leak in
           "NUMBA_CPU_FEATURES": ""}
    out = subprocess.run([sys.executable, "-c", DIVISION_PROBE], env=env, capture_output=True,
                         text=True, check=True)
    assert int(out.stdout.split()[-1]) >= 3
