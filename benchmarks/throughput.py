"""Solver throughput: particle-steps per second (fluid + wall particles) by scheme, resolution,
layout and thread count, the speed-up of two threads, how the time per step grows with N (as
measured, and divided by the pairs per particle of the state) and the solver's memory per
particle; and, at 80^2 on one thread, each scheme's throughput as a fraction of this
machine's tuned single-pass WCSPH kernel (benchmarks/ceiling.py), beside the fraction the
speed targets ask (6 M/s for `paper`, 4 and 3.5 M/s for `tvf` regular and random, set on a
core where that kernel runs at about 9 M/s).

    python benchmarks/throughput.py [--schemes paper tvf delta] [--steps 300] [--repeats 3]
        [--sizes 20 40 60 80 160] [--no-ceiling]

Each measurement is the best of ``repeats`` runs of ``steps`` steps (the best is the least
disturbed by other load on a shared machine), after a warm-up run that loads the compiled code.
A machine-readable copy is written to benchmarks/throughput.json.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from pathlib import Path

import numba
import numpy as np

from sphcore.cavity.case import cavity_particles
from sphcore.cavity.layouts import fluid_layout
from sphcore.params import CaseSpec
from sphcore.records import HISTORY_FIELDS
from sphcore.schemes import REGISTRY, get_scheme
from sphcore.schemes.paper.params import PaperParams
from sphcore.solver.loop import simulate as run_scheme
from sphcore.sources import source_hash

# The speed targets as fractions of the tuned ceiling kernel [M/s over M/s]: set in absolute
# figures on a core where the kernel runs at about 9 M/s, they carry over to another machine
# as these fractions.
CEILING_AT_TARGETS = 9.0
TARGETS = {("paper", "regular"): 6.0, ("paper", "random"): 6.0, ("tvf", "regular"): 4.0,
           ("tvf", "random"): 3.5}


def simulate(state, params, **kwargs):
    return run_scheme(state, get_scheme(params.scheme), params, **kwargs)


def case_params(scheme: str, n: int, steps: int):
    """A benchmark case's run parameters: for `paper` the paper's dt, or a stable one where it
    exceeds the viscous limit (160^2 and finer); for the others their automatic c0 and dt."""
    if scheme == "paper":
        h = 1e-3 / n
        return PaperParams(steps=steps, dt=min(2e-5, 0.1 * h * h / 1e-6))
    return REGISTRY[scheme].params(steps=steps)


def measure(scheme: str, n: int, distribution: str, threads: int, steps: int,
            repeats: int) -> dict:
    params = case_params(scheme, n, steps)
    start = cavity_particles(fluid_layout(CaseSpec(distribution, n), params.length), n, params)
    # spin the flow up first: the steady state, not the first steps, is what a study pays for
    warm = simulate(start, params, steps=min(1000, 10 * steps), threads=threads, progress=False)
    state = warm.particles
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate(state, params, steps=steps, threads=threads, progress=False)
        best = min(best, time.perf_counter() - t0)
    total = state.n_total
    stepper = get_scheme(scheme).Stepper(state, params)
    pairs = pairs_per_particle(stepper)
    memory = solver_bytes(stepper)  # after that evaluation, at the sizes the rows had then
    return {"scheme": scheme, "n": n, "distribution": distribution, "threads": threads,
            "particles": total, "seconds_per_step": best / steps,
            "particle_steps_per_second": total * steps / best,
            "pairs_per_particle": pairs, "bytes_per_particle": memory / total}


def pairs_per_particle(stepper) -> float:
    """Mean pairs per particle (r < support) of the state, from one evaluation: a spun-up
    random layout is at another stage of its flow at each resolution (the same steps are a
    shorter physical time where dt shrinks with h^2), with more pairs where it is still
    clumped, so the time per pair is the measure of how the code scales."""
    stepper.advance(False, 1, np.full((1, len(HISTORY_FIELDS)), np.nan))  # the state is measured
    return float(stepper.pairs.cnt.mean())


def solver_bytes(stepper) -> int:
    """Bytes of every array the solver holds during a run: the particles, the Verlet and pair
    rows (as they are sized now), the per-particle work arrays."""
    seen: dict[int, int] = {}

    def add(obj) -> None:
        if isinstance(obj, np.ndarray):
            # a view counts as its whole base array (arrays made in compiled code have a
            # Numba MemInfo, not an array, as their base)
            base = obj.base if isinstance(obj.base, np.ndarray) else obj
            seen[id(base)] = base.nbytes
        elif isinstance(obj, tuple):
            for item in obj:
                add(item)

    for value in vars(stepper).values():
        add(value)
    for name in ("x", "v", "rho", "p", "e", "mass"):
        add(getattr(stepper.state, name, None))
    return sum(seen.values())


def tuned_ceiling() -> float:
    """This machine's tuned ceiling kernel (benchmarks/ceiling.py, IEEE, one thread, 84^2)
    [particle-steps/s]; the solver's thread count is set per measurement afterwards."""
    from benchmarks import ceiling

    numba.set_num_threads(1)
    return ceiling.timed(ceiling.compiled_rows(False), 84, 300, 5)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 40, 60, 80, 160])
    ap.add_argument("--distributions", nargs="+", default=["regular", "random"])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--schemes", nargs="+", default=list(REGISTRY))
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("throughput.json"))
    ap.add_argument("--no-ceiling", action="store_true",
                    help="skip timing the tuned ceiling kernel (and the fractions of it)")
    args = ap.parse_args()
    ceiling_rate = None if args.no_ceiling else tuned_ceiling()
    rows = []
    print(f"{'scheme':>6} {'n':>4} {'layout':>8} {'thr':>3} {'N':>6} {'us/step':>9} "
          f"{'Mpart-steps/s':>14} {'pairs/part':>10} {'B/particle':>10}")
    combos = [(s, t, d) for s in args.schemes for t in args.threads for d in args.distributions]
    for scheme, threads, dist in combos:
        for n in args.sizes:
            r = measure(scheme, n, dist, threads, args.steps, args.repeats)
            rows.append(r)
            print(f"{scheme:>6} {n:4d} {dist:>8} {threads:3d} {r['particles']:6d} "
                  f"{1e6 * r['seconds_per_step']:9.1f} "
                  f"{r['particle_steps_per_second'] / 1e6:14.2f} "
                  f"{r['pairs_per_particle']:10.1f} {r['bytes_per_particle']:10.0f}", flush=True)
    for scheme, dist, n in sorted({(r["scheme"], r["distribution"], r["n"]) for r in rows}):
        t = {r["threads"]: r["seconds_per_step"] for r in rows
             if (r["scheme"], r["distribution"], r["n"]) == (scheme, dist, n)}
        if 1 in t and 2 in t:
            # minutes apart: on a shared machine the drift between them is in this ratio
            print(f"2 threads / 1 thread: {t[1] / t[2]:.2f}x ({scheme}, {dist}, {n}^2; "
                  "unpaired, see paired_speed.py)")
    for scheme, threads, dist in combos:
        sel = [r for r in rows if (r["scheme"], r["threads"], r["distribution"])
               == (scheme, threads, dist)]
        if len(sel) >= 2:
            n_log = np.log([r["particles"] for r in sel])
            slope = np.polyfit(n_log, np.log([r["seconds_per_step"] for r in sel]), 1)[0]
            per_pair = np.polyfit(n_log, np.log([r["seconds_per_step"] / r["pairs_per_particle"]
                                                 for r in sel]), 1)[0]
            print(f"time per step ~ N^{slope:.2f}, per step and pair ~ N^{per_pair:.2f} "
                  f"({scheme}, {dist}, {threads} thread(s))")
    if ceiling_rate is not None:
        print(f"tuned ceiling kernel, one thread: {ceiling_rate / 1e6:.2f} M particle-steps/s")
        for r in rows:
            target = TARGETS.get((r["scheme"], r["distribution"]))
            if r["n"] == 80 and r["threads"] == 1 and target is not None:
                print(f"{r['scheme']} {r['distribution']} 80^2: "
                      f"{r['particle_steps_per_second'] / ceiling_rate:.2f} of the ceiling "
                      f"(target {target / CEILING_AT_TARGETS:.2f})")
    meta = {"machine": platform.processor() or platform.machine(),
            "cpus": numba.config.NUMBA_NUM_THREADS, "source_hash": source_hash(),
            "tuned_ceiling_particle_steps_per_second": ceiling_rate, "rows": rows}
    args.out.write_text(json.dumps(meta, indent=1))


if __name__ == "__main__":
    from sphcore.runtime import configure

    configure()
    main()
