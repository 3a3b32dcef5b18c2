"""Paired speed measurements: two threads against one, and each scheme against this machine's
tuned ceiling kernel, the two sides timed back to back in every window so that the drift of a
shared machine cancels.

    python benchmarks/paired_speed.py [--windows 12] [--repeats 2] [--sizes 80 160]
        [--schemes paper tvf delta] [--distributions regular random] [--no-ceiling] [--no-threads]

Why: on a shared VM the speed drifts by 15 % and more within minutes, and throughput.py times
every one-thread case before any two-thread one, minutes apart, so its speed-ups of the same
code ranged from 1.0x to 2.2x. Here each window times both sides one after the other (which
goes first alternates from window to window), each side the best of ``repeats`` runs of the
same steps from the same spun-up state, timed around one call of the compiled loop (no
set-up). Two figures come out of the windows:

* ``best``: each side's best time over all windows, one over the other. Disturbance only slows
  a run, so a side's best time is its time on an idle machine, and with the sides interleaved
  both bests come from the same stretch of minutes: the estimate of what the targets ask
  ("two threads on an idle machine").
* ``paired``: the ratio of the windows' mean times with a paired percentile-bootstrap 95 %
  interval (sphcore.post.statistics.ratio_interval: a window's drift is common to both sides
  and drops out): what the machine gave while it was measured. Disturbance slows a
  two-thread run more than a one-thread one (it waits for the slower core), so this leans low.

and how many windows reached the target.

Each window also times a compute-only probe (independent multiply-adds, no memory traffic) at
one and two threads: what the machine's two cores give at that moment. On this VM the solver's
speed-up fell to 1.3-1.4x for minutes at a time while the probe stayed at 1.9-2.0x: the
cores then share no cache, and what one thread writes and the other reads costs more.

The ceiling part pairs the tuned kernel (benchmarks/ceiling.py, one thread, 84^2) with each
scheme at 80^2 on one thread: fraction = the scheme's particle-steps/s over the kernel's,
beside the fraction the speed targets ask (throughput.TARGETS over 9 M/s). A machine-readable
copy goes to benchmarks/paired_speed.json.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
from numba import njit, prange  # noqa: E402

from benchmarks import throughput  # noqa: E402
from sphcore.cavity.case import cavity_particles  # noqa: E402
from sphcore.cavity.layouts import fluid_layout  # noqa: E402
from sphcore.params import CaseSpec  # noqa: E402
from sphcore.post.statistics import Interval, ratio_interval  # noqa: E402
from sphcore.records import HISTORY_FIELDS  # noqa: E402
from sphcore.schemes import REGISTRY, get_scheme  # noqa: E402
from sphcore.solver.loop import simulate, spatial_order  # noqa: E402
from sphcore.sources import source_hash  # noqa: E402

SPEEDUP_TARGET = 1.7  # two threads over one, the target
SECONDS_PER_SIDE = 0.3  # a side's run is about this long on one thread: long against the
#                         clock, short against the drift


@njit(cache=True, parallel=True)
def _probe(items: int, iters: int) -> float:
    # eight independent multiply-add chains per item: bound by the cores' arithmetic alone
    out = np.empty(items)
    for i in prange(items):
        a0 = 1.0 + i * 1e-9
        a1, a2, a3, a4, a5, a6, a7 = a0 + 1e-3, a0 + 2e-3, a0 + 3e-3, a0 + 4e-3, a0 + 5e-3, \
            a0 + 6e-3, a0 + 7e-3
        for _ in range(iters):
            a0 = a0 * 0.9999999 + 1e-7
            a1 = a1 * 0.9999999 + 1e-7
            a2 = a2 * 0.9999999 + 1e-7
            a3 = a3 * 0.9999999 + 1e-7
            a4 = a4 * 0.9999999 + 1e-7
            a5 = a5 * 0.9999999 + 1e-7
            a6 = a6 * 0.9999999 + 1e-7
            a7 = a7 * 0.9999999 + 1e-7
        out[i] = a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7
    return out.sum()


def probe_seconds(threads: int) -> float:
    """Seconds of the compute-only probe (64 items of 20,000 iterations, about 2 ms on one
    thread here) on ``threads`` threads."""
    numba.set_num_threads(threads)
    t0 = time.perf_counter()
    _probe(64, 20000)
    return time.perf_counter() - t0


def paired_ratio(num: list[float], den: list[float]) -> Interval:
    """mean(num) / mean(den) over windows, with the paired bootstrap interval: num[k] and
    den[k] were timed in the same window [s]."""
    return ratio_interval(num, den, paired=True)


def best_ratio(num: list[float], den: list[float]) -> float:
    """min(num) / min(den): each side's best time [s] over the windows, one over the other."""
    return min(num) / min(den)


def window_orders(sides: tuple, windows: int) -> list[tuple]:
    """The order of the two sides in each window: as given, then reversed, alternately, so
    that neither side always runs first (on a warmer cache, or a later instant)."""
    return [sides if k % 2 == 0 else sides[::-1] for k in range(windows)]


def timed_windows(run: Callable[[object], float], sides: tuple, windows: int,
                  repeats: int) -> dict[object, list[float]]:
    """For each side, its best time over ``repeats`` calls ``run(side)`` [s] in each window,
    the sides back to back in the order window_orders gives."""
    times: dict[object, list[float]] = {s: [] for s in sides}
    for order in window_orders(sides, windows):
        for side in order:
            times[side].append(min(run(side) for _ in range(repeats)))
    return times


def spun_up(scheme: str, n: int, distribution: str):
    """The case's particles after 1000 steps (two threads: the same bits as one), and its
    run parameters; the flow's steady state is what a study pays for."""
    params = throughput.case_params(scheme, n, 1000)
    start = cavity_particles(fluid_layout(CaseSpec(distribution, n), params.length), n, params)
    warm = simulate(start, get_scheme(scheme), params, threads=2, progress=False)
    return warm.particles, params


def advance_seconds(state, scheme: str, params, steps: int, threads: int) -> float:
    """Seconds of ``steps`` steps from ``state`` in one call of the scheme's compiled loop,
    as a run does them (in cell order), on ``threads`` threads. One call, not simulate's
    chunks: at a step of 1-2 ms its per-chunk Python (about 30 us) would be serial time that
    a study's runs, in chunks of 75 steps, do not have."""
    numba.set_num_threads(threads)
    spec = get_scheme(scheme)
    stepper = spec.Stepper(state.take(spatial_order(state, spec.KERNEL_SUPPORT * state.h)),
                           params)
    hist = np.full((steps, len(HISTORY_FIELDS)), np.nan)
    t0 = time.perf_counter()
    done, *_ = stepper.advance(True, steps, hist)
    seconds = time.perf_counter() - t0
    if done != steps:
        raise RuntimeError(f"{scheme} stopped after {done} of {steps} steps")
    return seconds


def steps_for(state, params, scheme: str) -> int:
    """Steps that take about SECONDS_PER_SIDE on one thread here (from a short run, which also
    loads the compiled code)."""
    per_step = advance_seconds(state, scheme, params, 20, 1) / 20
    return max(10, round(SECONDS_PER_SIDE / per_step))


def thread_speedup(scheme: str, n: int, distribution: str, windows: int,
                   repeats: int) -> dict:
    """Two threads against one for one case, paired by window."""
    state, params = spun_up(scheme, n, distribution)
    steps = steps_for(state, params, scheme)

    probe_seconds(1)  # the compile, or the cache load

    def run(side: tuple[str, int]) -> float:
        what, threads = side
        if what == "probe":
            return min(probe_seconds(threads) for _ in range(3))
        return advance_seconds(state, scheme, params, steps, threads)

    sides = (("solver", 1), ("solver", 2), ("probe", 1), ("probe", 2))
    timed = timed_windows(run, sides, windows, repeats)
    t = {1: timed[sides[0]], 2: timed[sides[1]]}
    probe = paired_ratio(timed[sides[2]], timed[sides[3]])
    speedup = paired_ratio(t[1], t[2])
    reached = sum(a / b >= SPEEDUP_TARGET for a, b in zip(t[1], t[2], strict=True))
    return {"scheme": scheme, "n": n, "distribution": distribution, "steps": steps,
            "particles": state.n_total, "seconds_1": t[1], "seconds_2": t[2],
            "best": best_ratio(t[1], t[2]),
            "speedup": speedup.value, "lo": speedup.lo, "hi": speedup.hi,
            "probe_seconds_1": timed[sides[2]], "probe_seconds_2": timed[sides[3]],
            "probe_speedup": probe.value,
            "windows_reaching_target": reached, "windows": windows}


def ceiling_fraction(scheme: str, distribution: str, windows: int, repeats: int) -> dict:
    """A scheme at 80^2 on one thread over the tuned ceiling kernel, paired by window."""
    from benchmarks import ceiling

    numba.set_num_threads(1)
    kernel = ceiling.compiled_rows(False)
    x, v, rho, d, mass, dt = ceiling.spun_up_box(kernel, 84)
    state, params = spun_up(scheme, 80, distribution)
    steps = steps_for(state, params, scheme)
    kernel_steps = max(10, round(SECONDS_PER_SIDE * 7e6 / x.shape[0]))  # ~7 M/s here

    def run(side: str) -> float:
        if side == "ceiling":
            t0 = time.perf_counter()
            kernel(x.copy(), v.copy(), rho.copy(), kernel_steps, 1.0, d, mass, dt)
            return (time.perf_counter() - t0) / (x.shape[0] * kernel_steps)
        return advance_seconds(state, scheme, params, steps, 1) / (state.n_total * steps)

    t = timed_windows(run, ("ceiling", "scheme"), windows, repeats)
    # rates are the inverse of the seconds per particle-step: scheme rate / ceiling rate
    fraction = paired_ratio(t["ceiling"], t["scheme"])
    target = throughput.TARGETS[(scheme, distribution)] / throughput.CEILING_AT_TARGETS
    return {"scheme": scheme, "distribution": distribution,
            "seconds_ceiling": t["ceiling"], "seconds_scheme": t["scheme"],
            "best": best_ratio(t["ceiling"], t["scheme"]),
            "best_scheme_rate": float(1.0 / min(t["scheme"])),
            "best_ceiling_rate": float(1.0 / min(t["ceiling"])),
            "scheme_rate": float(1.0 / np.mean(t["scheme"])),
            "ceiling_rate": float(1.0 / np.mean(t["ceiling"])),
            "fraction": fraction.value, "lo": fraction.lo, "hi": fraction.hi,
            "target_fraction": target, "windows": windows}


def _interval(r: dict) -> str:
    lo, hi = r["lo"], r["hi"]
    return f"[{lo:.2f}, {hi:.2f}]" if math.isfinite(lo) and math.isfinite(hi) else "[-]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--windows", type=int, default=12)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--sizes", type=int, nargs="+", default=[80, 160])
    ap.add_argument("--schemes", nargs="+", default=list(REGISTRY))
    ap.add_argument("--distributions", nargs="+", default=["regular", "random"])
    ap.add_argument("--no-ceiling", action="store_true", help="skip the ceiling fractions")
    ap.add_argument("--no-threads", action="store_true", help="skip the thread speed-ups")
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("paired_speed.json"))
    args = ap.parse_args()
    if args.windows < 2 or args.repeats < 1:
        ap.error("--windows must be at least 2 (an interval needs two) and --repeats at least 1")
    speedups, fractions = [], []
    if not args.no_threads:
        print(f"two threads over one, {args.windows} windows (target {SPEEDUP_TARGET}x):")
        for scheme in args.schemes:
            for n in args.sizes:
                for dist in args.distributions:
                    r = thread_speedup(scheme, n, dist, args.windows, args.repeats)
                    speedups.append(r)
                    print(f"  {scheme:>5} {n:4d}^2 {dist:>8}: best {r['best']:.2f}x, "
                          f"paired {r['speedup']:.2f}x {_interval(r)}, "
                          f"{r['windows_reaching_target']}/{r['windows']} windows >= "
                          f"{SPEEDUP_TARGET}x; the probe {r['probe_speedup']:.2f}x", flush=True)
    if not args.no_ceiling:
        print(f"one thread at 80^2 over the tuned ceiling kernel, {args.windows} windows:")
        for scheme in args.schemes:
            for dist in args.distributions:
                r = ceiling_fraction(scheme, dist, args.windows, args.repeats)
                fractions.append(r)
                print(f"  {scheme:>5} {dist:>8}: best {r['best_scheme_rate'] / 1e6:.2f} M/s "
                      f"over {r['best_ceiling_rate'] / 1e6:.2f}, {r['best']:.2f} of the "
                      f"ceiling; paired {r['fraction']:.2f} {_interval(r)} (target "
                      f"{r['target_fraction']:.2f})", flush=True)
    meta = {"machine": platform.processor() or platform.machine(),
            "cpus": numba.config.NUMBA_NUM_THREADS, "source_hash": source_hash(),
            "windows": args.windows, "repeats": args.repeats,
            "speedups": speedups, "fractions": fractions}
    args.out.write_text(json.dumps(meta, indent=1))


if __name__ == "__main__":
    from sphcore.runtime import configure

    configure()
    main()
