"""Numba's threading layer: the same bits on the slow workqueue layer as on the machine's
default, and a warning that names it (sphcore.runtime.threading_layer) where a run used it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

from sphcore.runtime.logs import step_logging

# which layer ran, after a short two-thread run from the command line
PROBE = "import numba, sys; print(numba.threading_layer(), file=sys.stderr)"


def _run(tmp_path: Path, name: str, layer: str | None) -> tuple[Path, str]:
    """A 20^2 random paper run of 40 steps on two threads, in a fresh process with
    NUMBA_THREADING_LAYER = layer (None: Numba's own choice); (run file, stderr)."""
    out = tmp_path / f"{name}.h5"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    if layer is not None:
        env["NUMBA_THREADING_LAYER"] = layer
    code = ("import sys; from sphcore.cli import main; code = main(sys.argv[1:]); "
            f"{PROBE}; sys.exit(code)")
    res = subprocess.run([sys.executable, "-c", code, "run", "--distribution", "random",
                          "--n", "20", "--steps", "40", "--threads", "2", "--quiet", "-o",
                          str(out)], capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stderr
    return out, res.stderr


def test_the_workqueue_layer_gives_the_same_bits_and_says_it_is_slow(tmp_path: Path) -> None:
    slow, slow_err = _run(tmp_path, "workqueue", "workqueue")
    default, default_err = _run(tmp_path, "default", None)
    assert slow_err.strip().endswith("workqueue")
    assert "warning: Numba runs the parallel passes on its workqueue threading layer" in slow_err
    assert "libgomp1" in slow_err and "pip install tbb" in slow_err
    default_layer = default_err.strip().split()[-1]
    assert ("workqueue threading layer" in default_err) == (default_layer == "workqueue")
    with h5py.File(slow) as a, h5py.File(default) as b:
        for name in ("final/x", "final/v", "final/rho"):
            assert np.array_equal(a[name][...], b[name][...]), name


def test_a_step_without_numba_says_nothing_of_threads(tmp_path: Path) -> None:
    """In a process that never imported Numba there is no layer to warn of, and the check
    does not import Numba itself."""
    code = ("import sys; from sphcore.runtime.threading_layer import slow_layer_warning; "
            "w = slow_layer_warning(); print(w, 'numba' in sys.modules)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert res.stdout.split() == ["None", "False"], res.stderr


def test_step_logging_writes_the_warning_to_the_step_log(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr("sphcore.runtime.logs.slow_layer_warning", lambda: "the slow layer ran")
    log_path = tmp_path / "step.log"
    with step_logging(log_path, "simulate paper/random_20"):
        pass
    text = log_path.read_text()
    assert "WARNING simulate paper/random_20: the slow layer ran" in text
