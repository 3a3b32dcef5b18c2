"""Per-job overhead of the workflow's Python steps, each in a fresh process as Snakemake runs it.

    python benchmarks/job_overhead.py [--study results] [--repeats 3]

Measures (best of ``repeats``, seconds of wall time):
- ``python``: the interpreter starting and exiting;
- ``snakemake script preamble``: importing snakemake.script, which every ``script:`` job does;
- ``sphcore run``, one step at 80^2 per scheme: start, imports, Numba cache load, the layout,
  one step and writing the run file, i.e. what a simulate job costs beyond its time stepping;
- ``fields``, an 80^2 case of a finished study (``--study``): the whole fields step (imports,
  reading the run and the reference, interpolation of every stored state, writing).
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
import sys, tempfile
from pathlib import Path
from sphcore.io import read_run_or_quarantine
from sphcore.post.config import PostConfig
from sphcore.post.fields import process_case
from sphcore.reference import load_reference
run = read_run_or_quarantine(sys.argv[1])
ref = load_reference(sys.argv[2])
out = Path(tempfile.mkdtemp())
process_case(run, ref.velocity, PostConfig(), out / "fields.h5", out / "profiles.csv",
             out / "metrics.json", out / "metrics_over_time.csv")
"""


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
    run = args.study / "runs" / "paper" / "regular_80" / "run.h5"
    reference = args.study / "reference" / "stokes.h5"
    if run.is_file() and reference.is_file():
        rows["fields, paper regular 80^2"] = best_wall(
            [py, "-c", FIELDS, str(run), str(reference)], args.repeats)
    else:
        print(f"(no {run} or {reference}: run the study first to time the fields step)")
    for name, seconds in rows.items():
        print(f"{name:<36} {seconds:6.2f} s")
    args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
