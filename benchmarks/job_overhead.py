"""Per-job overhead of the workflow's Python steps, each in a fresh process as Snakemake runs it.

    python benchmarks/job_overhead.py [--study results] [--repeats 3]

Measures (best of ``repeats``, seconds of wall time):
- ``python``: the interpreter starting and exiting;
- ``snakemake script preamble``: importing snakemake.script, which every ``script:`` job does;
- ``sphcore run``, one step at 80^2 per scheme: start, imports, Numba cache load, the layout,
  one step and writing the run file, from the command line (which also reads the config
  schema for its help texts);
- ``simulate job body``, one step at 80^2 per scheme: the calls of the workflow's simulate
  script (run_case, then the ParaView view) without Snakemake's preamble, i.e. what a
  simulate job costs beyond its time stepping; and the same process in phases (best of
  ``repeats`` each, so they need not add up to the total): importing NumPy and h5py,
  importing Numba, sphcore's modules, Numba's type registries at the first dispatch, the
  rest (the cache load, the layout, one step, writing) and the exit;
- ``fields``, an 80^2 case of a finished study (``--study``): the whole fields step (imports,
  reading the run and the reference, interpolation of every stored state, writing), ended
  as its job ends.
A machine-readable copy is written to benchmarks/job_overhead.json.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FIELDS = """
from sphcore.runtime import configure
configure()
import sys, tempfile
from pathlib import Path
from sphcore.files.runs import read_run_or_quarantine
from sphcore.post.config import PostConfig
from sphcore.post.fields import process_case
from sphcore.reference import load_reference
run = read_run_or_quarantine(sys.argv[1])
ref = load_reference(sys.argv[2])
out = Path(tempfile.mkdtemp())
process_case(run, ref.velocity, PostConfig(), out / "fields.h5", out / "profiles.csv",
             out / "metrics.json", out / "metrics_over_time.csv")
"""


JOB_BODY = """
import time
t0 = time.perf_counter()
import numpy, h5py
t1 = time.perf_counter()
from sphcore.runtime.numba_cache import use_keyed_cache
use_keyed_cache()  # the job scripts' compiled-code cache (sphcore.runtime.configure)
import numba
t2 = time.perf_counter()
import sys
from sphcore.cavity.case import run_case
from sphcore.schemes import params_from_dict
from sphcore.study.config import CaseSpec
from sphcore.files.xdmf import write_xdmf
from sphcore.schemes import get_scheme
get_scheme(sys.argv[1])
t3 = time.perf_counter()
from numba.core.registry import cpu_target
cpu_target.target_context.refresh()
t4 = time.perf_counter()
run_case(CaseSpec("regular", 80), params_from_dict({"scheme": sys.argv[1], "steps": 1}),
         sys.argv[2], progress=False)
write_xdmf(sys.argv[2], sys.argv[2] + ".xdmf")
t5 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, time.time())
"""
PHASES = ("import numpy, h5py", "import numba", "sphcore modules", "Numba registries",
          "cache load, layout, step, write", "exit")


def job_body(py: str, scheme: str, out: str, repeats: int) -> dict[str, float]:
    """Best wall time [s] of the simulate job's body in a fresh process, and of each phase."""
    cmd = [py, "-c", JOB_BODY, scheme, out]
    subprocess.run(cmd, check=True, capture_output=True)  # may compile (a new source hash)
    best = {"total": float("inf"), **{p: float("inf") for p in PHASES}}
    for _ in range(repeats):
        t0 = time.perf_counter()
        done = subprocess.run(cmd, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        *phases, ended = (float(v) for v in done.stdout.split())
        best["total"] = min(best["total"], wall)
        for name, value in zip(PHASES, (*phases, time.time() - ended), strict=True):
            best[name] = min(best[name], value)
    return best


def best_wall(cmd: list[str], repeats: int) -> float:
    """The shortest wall time [s] of ``repeats`` runs of ``cmd`` (which must succeed)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=Path("results"),
                    help="results directory of a finished study (for the fields step)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("job_overhead.json"))
    args = ap.parse_args()
    py = sys.executable
    rows: dict[str, float] = {
        "python": best_wall([py, "-c", "pass"], args.repeats),
        "snakemake script preamble": best_wall([py, "-c", "from snakemake import script"],
                                               args.repeats),
    }
    with tempfile.TemporaryDirectory() as tmp:
        for scheme in ("paper", "tvf"):
            cmd = [py, "-m", "sphcore.cli", "run", "--scheme", scheme, "--distribution",
                   "regular", "--n", "80", "--steps", "1", "-o", f"{tmp}/{scheme}.h5"]
            best_wall(cmd, 1)  # the first call may compile (a new source hash)
            rows[f"sphcore run, 1 step, {scheme} 80^2"] = best_wall(cmd, args.repeats)
            body = job_body(py, scheme, f"{tmp}/{scheme}_job.h5", args.repeats)
            rows[f"simulate job body, {scheme} 80^2"] = body.pop("total")
            rows.update({f"  {scheme} phase: {name}": value for name, value in body.items()})
    run = args.study / "runs" / "paper" / "regular_80" / "run.h5"
    reference = args.study / "reference" / "stokes.h5"
    if run.is_file() and reference.is_file():
        rows["fields, paper regular 80^2"] = best_wall(
            [py, "-c", FIELDS, str(run), str(reference)], args.repeats)
    else:
        print(f"(no {run} or {reference}: run the study first to time the fields step)")
    for name, seconds in rows.items():
        print(f"{name:<44} {seconds:6.2f} s")
    args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    from sphcore.runtime import configure

    configure()
    main()
