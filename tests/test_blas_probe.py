"""Numba's registries load in a job process without SciPy's linear algebra
(sphcore.runtime.blas_probe), and nothing sphcore compiles depends on what that skipped
probe would have answered."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "sphcore"

# A process that compiles a function (which loads Numba's registries), then reports whether
# scipy.linalg was imported on the way and what Numba concluded about BLAS, then uses SciPy's
# BLAS and LAPACK itself, from Python and from compiled code.
JOB = """
import sys
if sys.argv[1] == "skip":
    from sphcore.runtime.blas_probe import skip_numba_blas_probe
    skip_numba_blas_probe()
import numpy as np
from numba import njit

@njit
def twice(x):
    return 2.0 * x

assert twice(1.5) == 3.0
import numba.np.arraymath
print("scipy.linalg imported by the registries:", "scipy.linalg" in sys.modules)
print("Numba's BLAS probe found BLAS:", numba.np.arraymath._HAVE_BLAS)
import scipy.linalg

@njit
def solve_and_dot(a, b):
    x = np.linalg.solve(a, b)
    return x, np.dot(a[0], x)

a = np.array([[4.0, 1.0], [1.0, 3.0]])
b = np.array([1.0, 2.0])
x, d = solve_and_dot(a, b)
print("solved:", np.allclose(a @ x, b), np.allclose(scipy.linalg.solve(a, b), x), d == b[0])
"""


def _job(mode: str) -> str:
    done = subprocess.run([sys.executable, "-c", JOB, mode], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_the_registries_load_without_scipy_linalg_which_stays_usable() -> None:
    """With the skip, loading the registries imports no scipy.linalg and Numba records no
    BLAS; then SciPy's solve, Numba's compiled np.linalg.solve and np.dot all work."""
    out = _job("skip")
    assert "scipy.linalg imported by the registries: False" in out
    assert "Numba's BLAS probe found BLAS: False" in out
    assert "solved: True True True" in out


def test_without_the_skip_the_registries_import_scipy_linalg() -> None:
    """The cost the skip removes is real: an ordinary process imports scipy.linalg when the
    registries load (if a Numba release stops probing, this says the skip is obsolete)."""
    out = _job("plain")
    assert "scipy.linalg imported by the registries: True" in out
    assert "Numba's BLAS probe found BLAS: True" in out
    assert "solved: True True True" in out


# The compiled NumPy functions whose code depends on the probe's answer (Numba's
# _get_inner_prod: BLAS's dot or a loop of its own)
DEPENDS_ON_THE_PROBE = {"correlate", "convolve"}


def _compiled_functions(tree: ast.Module) -> list[ast.FunctionDef]:
    def compiled(fn: ast.FunctionDef) -> bool:
        for dec in fn.decorator_list:
            target = dec.func if isinstance(dec, ast.Call) else dec
            name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
            if name in ("njit", "jit", "overload", "register_jitable"):
                return True
        return False
    return [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and compiled(n)]


def test_no_compiled_function_calls_what_the_probe_decides() -> None:
    """Every @njit function of the package (read from its source) calls neither
    np.correlate nor np.convolve, so skipping the probe changes no compiled code."""
    n_compiled = 0
    for path in PACKAGE.rglob("*.py"):
        for fn in _compiled_functions(ast.parse(path.read_text())):
            n_compiled += 1
            for node in ast.walk(fn):
                if isinstance(node, ast.Attribute) and node.attr in DEPENDS_ON_THE_PROBE:
                    raise AssertionError(f"{path.name}:{node.lineno}: {fn.name} calls "
                                         f"{node.attr}, whose compiled code the probe decides")
    assert n_compiled > 40  # the scan saw the solver's compiled functions
