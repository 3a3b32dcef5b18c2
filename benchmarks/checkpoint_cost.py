"""What checkpoints cost a run: per scheme and resolution, the time of one save (the carried
state of a real run, its history and snapshots), the time per step, and their ratio as the
percentage of run time that saving every ``--every`` steps adds; and the same percentage from
whole runs, with and without checkpoints, paired (the ratio is noisier, but is the cost a user
sees).

    python -m benchmarks.checkpoint_cost [--schemes paper tvf delta] [--sizes 40 80]
        [--every 1000] [--steps 2000] [--repeats 3]

A machine-readable copy is written to benchmarks/checkpoint_cost.json.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

from sphcore.cavity.case import initial_particles
from sphcore.files.checkpoints import CheckpointFile
from sphcore.params import CaseSpec
from sphcore.runtime import configure
from sphcore.schemes import SCHEME_NAMES, get_scheme, params_from_dict
from sphcore.solver.loop import simulate
from sphcore.solver.resume import Saved

HERE = Path(__file__).resolve().parent


class _Capture:
    """A checkpoint that keeps the last Saved in memory (and never loads)."""

    def __init__(self, every: int) -> None:
        self.every = every
        self.saved: Saved | None = None

    def load(self) -> None:
        return None

    def save(self, saved: Saved) -> None:
        self.saved = Saved(saved.done, {k: v.copy() for k, v in saved.arrays.items()},
                           saved.history.copy(), list(saved.snapshots), saved.wall_seconds)


def measure(scheme_name: str, n: int, every: int, steps: int, repeats: int,
            folder: Path) -> dict[str, float]:
    params = params_from_dict({"scheme": scheme_name, "steps": steps})
    scheme = get_scheme(scheme_name)
    particles = initial_particles(CaseSpec("random", n, seed=1), params)
    snap = max(1, steps // 10)
    simulate(particles, scheme, params, steps=20, progress=False)  # load the compiled code
    plain, saving = [], []
    capture = _Capture(every)
    for _ in range(repeats):  # whole runs, paired: without, then with checkpoints
        t0 = time.perf_counter()
        simulate(particles, scheme, params, snapshot_every=snap, progress=False)
        plain.append(time.perf_counter() - t0)
        path = folder / f"{scheme_name}_{n}.checkpoint.h5"
        disk = CheckpointFile(path, every, {"benchmark": True}, resume=False)
        t0 = time.perf_counter()
        simulate(particles, scheme, params, snapshot_every=snap, progress=False,
                 checkpoint=disk)
        saving.append(time.perf_counter() - t0)
    simulate(particles, scheme, params, snapshot_every=snap, progress=False,
             checkpoint=capture)
    saved = capture.saved
    disk = CheckpointFile(folder / "one.checkpoint.h5", every, {"benchmark": True})
    save_times = []
    for _ in range(max(5, repeats)):
        t0 = time.perf_counter()
        disk.save(saved)
        save_times.append(time.perf_counter() - t0)
    step = min(plain) / steps
    save = statistics.median(save_times)
    return {"scheme": scheme_name, "n": n, "every": every, "steps": steps,
            "saves_per_run": (steps - 1) // every,
            "checkpoint_mb": disk.path.stat().st_size / 1e6,
            "save_seconds": save, "step_seconds": step,
            "cost_percent_from_save": 100.0 * save / (every * step),
            "run_seconds_without": min(plain), "run_seconds_with": min(saving),
            "cost_percent_whole_runs": 100.0 * (min(saving) / min(plain) - 1.0),
            "work_lost_at_most_seconds": every * step}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--schemes", nargs="+", default=list(SCHEME_NAMES))
    ap.add_argument("--sizes", nargs="+", type=int, default=[40, 80])
    ap.add_argument("--every", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    configure()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            for name in args.schemes:
                row = measure(name, n, args.every, args.steps, args.repeats, Path(tmp))
                rows.append(row)
                print(f"{name:6s} {n:3d}^2: checkpoint {row['checkpoint_mb']:6.2f} MB, save "
                      f"{1e3 * row['save_seconds']:6.1f} ms, step {1e3 * row['step_seconds']:6.3f}"
                      f" ms -> {row['cost_percent_from_save']:5.2f} % every {args.every} steps;"
                      f" whole runs {row['run_seconds_without']:6.2f} s / "
                      f"{row['run_seconds_with']:6.2f} s ({row['cost_percent_whole_runs']:+5.2f}"
                      f" %); at most {row['work_lost_at_most_seconds']:.1f} s of work lost",
                      flush=True)
    out = {"date": time.strftime("%Y-%m-%d"), "machine": platform.processor() or
           platform.machine(), "rows": rows}
    (HERE / "checkpoint_cost.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
