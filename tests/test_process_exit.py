"""A job process that skips the shutdown's garbage collections (sphcore.runtime.process_exit) still
ends as a job must: its files complete, its log written, its exit status kept."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

JOB = """
import atexit, gc, logging, sys
import h5py, numpy as np
atexit.register(lambda: print("frozen at exit:", gc.get_freeze_count() > 0, flush=True))
from sphcore.runtime.process_exit import skip_final_collections
skip_final_collections()
out = sys.argv[1]
logging.basicConfig(filename=out + ".log", level=logging.INFO)
logging.getLogger("job").info("wrote the field")
f = h5py.File(out, "w")  # left open, and held by a reference cycle
f.create_dataset("field", data=np.arange(1000.0))
cycle = {"file": f}
cycle["self"] = cycle
del f, cycle
sys.exit(int(sys.argv[2]))
"""


def _job(tmp_path: Path, status: int) -> tuple[subprocess.CompletedProcess, Path]:
    out = tmp_path / f"job{status}.h5"
    done = subprocess.run([sys.executable, "-c", JOB, str(out), str(status)],
                          capture_output=True, text=True, timeout=120)
    return done, out


def test_a_job_that_skips_the_final_collections_leaves_complete_files(tmp_path: Path) -> None:
    """The exit handler froze the objects (the handler registered before it runs after it),
    yet the HDF5 file left open in a cycle holds all its data and the log its line."""
    done, out = _job(tmp_path, 0)
    assert done.returncode == 0, done.stderr
    assert "frozen at exit: True" in done.stdout
    with h5py.File(out, "r") as f:
        np.testing.assert_array_equal(f["field"][()], np.arange(1000.0))
    assert "wrote the field" in Path(str(out) + ".log").read_text()


def test_a_failing_job_keeps_its_exit_status(tmp_path: Path) -> None:
    done, _ = _job(tmp_path, 3)
    assert done.returncode == 3, done.stderr
    assert "frozen at exit: True" in done.stdout
