"""The scheme-agnostic run loop: chunks of compiled steps, snapshots, history, divergence
reporting and progress. The scheme (a module of sphcore.schemes) is passed in, never imported.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np

from sphcore.records import (
    FAIL_NONE,
    FAIL_REASONS,
    HISTORY_FIELDS,
    STATUS_COMPLETE,
    STATUS_DIVERGED,
)
from sphcore.runtime.compile_lock import first_compile
from sphcore.solver.particles import Particles
from sphcore.solver.resume import Checkpoint, Saved, carried_arrays, put_back

log = logging.getLogger("sphcore")


@dataclass
class RunResult:
    """Outcome of ``simulate``: final state, history, snapshots and timing."""

    particles: Particles
    steps_done: int
    status: str  # records.STATUS_COMPLETE or records.STATUS_DIVERGED
    message: str
    history: dict[str, np.ndarray]
    snapshots: list[tuple[int, dict[str, np.ndarray]]] = field(default_factory=list)
    wall_seconds: float = 0.0
    dt: float = math.nan

    @property
    def particle_steps_per_second(self) -> float:
        """(fluid + wall particles) x steps / wall time."""
        if self.wall_seconds <= 0:
            return math.nan
        return self.particles.n_total * self.steps_done / self.wall_seconds


class _Progress:
    """tqdm's bar (rate, time left) on a terminal; in a job's log one line per 10 % instead."""

    def __init__(self, total: int, label: str, enabled: bool, done: int = 0) -> None:
        self.total = total
        self.label = label
        self.enabled = enabled
        self.start = time.perf_counter()
        self.first = done
        self.next_log = 10 * (1 + int(10 * done / total)) if total else 10
        self.bar = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm  # only for a terminal: a job never loads it

            self.bar = tqdm(total=total, initial=done, desc=label, unit="step", leave=True,
                            dynamic_ncols=True)

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(done - self.bar.n)
            if done >= self.total:
                self.bar.close()
        elapsed = time.perf_counter() - self.start
        pct = 100.0 * done / self.total
        while pct >= self.next_log:
            rate = (done - self.first) / elapsed if elapsed > 0 else math.nan
            left = (self.total - done) / rate if rate > 0 else math.nan
            log.info("%s: %d/%d steps (%d%%) after %.1f s, %.3g steps/s, about %.0f s left",
                     self.label, done, self.total, self.next_log, elapsed, rate, left)
            self.next_log += 10

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def check_run_options(steps: int, snapshot_every: int, history_every: int, threads: int) -> None:
    """One error naming the first run option out of range (before any work starts)."""
    rules = (("steps", steps, 1), ("snapshot_every", snapshot_every, 0),
             ("history_every", history_every, 1), ("threads", threads, 1))
    for name, value, lowest in rules:
        if not (isinstance(value, int | np.integer) and value >= lowest):
            raise ValueError(f"run option {name} must be an integer >= {lowest}, got {value!r}")


def simulate(particles: Particles, scheme: ModuleType, params: Any, steps: int | None = None,
             snapshot_every: int = 0, history_every: int = 1, threads: int = 1,
             progress: bool = True, label: str = "run",
             stop: Callable[[int, dict[str, np.ndarray]], bool] | None = None,
             checkpoint: Checkpoint | None = None) -> RunResult:
    """Run ``scheme`` from ``particles`` (fluid at rest) for ``steps`` (default: the scheme's).

    Snapshots (the scheme's SNAPSHOT_FIELDS) every ``snapshot_every`` steps and at the last
    step (0: none), history
    every ``history_every`` steps. ``stop(step, history_so_far)`` is called after each chunk and
    ends the run early when it returns True (pre-relaxation). The particles are not modified.
    Never raises on divergence: the result's status says "diverged" and holds the last good state.

    ``checkpoint``: the run continues from its saved state when it has one, and saves the state
    after the first chunk that ends at least ``checkpoint.every`` steps after the last save
    (not at the end). Saving adds no chunk boundary, so a run with checkpoints, and a run
    resumed from one, has the bits of a run without.
    """
    n_side = round(math.sqrt(particles.n_fluid))
    dt = scheme.resolved_dt(params, n_side)
    steps = scheme.resolved_steps(params, n_side) if steps is None else int(steps)
    check_run_options(steps, snapshot_every, history_every, threads)
    import numba  # here, not at the top: writing an initial layout needs no Numba (slow to load)

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    # work in cell order: neighbours then sit close in memory, which matters for random layouts
    order = spatial_order(particles, scheme.KERNEL_SUPPORT * particles.h)
    state = particles.take(order)
    back = np.argsort(order)
    with first_compile(f"{scheme.NAME}.Stepper"):
        stepper = scheme.Stepper(state, params)
    hist = np.full((steps, len(HISTORY_FIELDS)), np.nan)
    hist[:, 0] = np.arange(1, steps + 1) * dt
    chunk = max(1, math.ceil(steps / 100))
    marks = set(range(chunk, steps, chunk)) | {steps}
    if snapshot_every:
        marks |= set(range(snapshot_every, steps + 1, snapshot_every))
    snapshots: list[tuple[int, dict[str, np.ndarray]]] = []
    done = saved_at = 0
    wall_before = 0.0
    if checkpoint is not None and (saved := checkpoint.load()) is not None:
        put_back(state, stepper, saved.arrays)
        hist[:saved.done] = saved.history
        snapshots = saved.snapshots
        done = saved_at = saved.done
        wall_before = saved.wall_seconds
        log.info("%s: resumed from step %d of %d", label, done, steps)
    bar = _Progress(steps, label, progress, done)
    code, bad = FAIL_NONE, -1
    t0 = time.perf_counter()
    compiled = False
    for mark in sorted(m for m in marks if m > done):
        with nullcontext() if compiled else first_compile(f"{scheme.NAME}.advance"):
            did, code, bad = stepper.advance(done == 0, mark - done, hist[done:mark])
        compiled = True
        done += did
        if code != FAIL_NONE:
            break
        bar.update(done)
        if snapshot_every and (done % snapshot_every == 0 or done == steps):
            snapshots.append((done, _snapshot(state, stepper, back)))
        if stop is not None and stop(done, _history(hist[:done], 1, scheme.HISTORY)):
            break
        if checkpoint is not None and done - saved_at >= checkpoint.every and done < steps:
            checkpoint.save(Saved(done, carried_arrays(state, stepper), hist[:done], snapshots,
                                  wall_before + time.perf_counter() - t0))
            saved_at = done
    bar.close()
    wall = wall_before + time.perf_counter() - t0
    if code == FAIL_NONE:
        status, message = STATUS_COMPLETE, f"completed {done} steps"
    else:
        status = STATUS_DIVERGED
        message = (f"diverged at step {done + 1} (t = {(done + 1) * dt:.6g} s): "
                   f"{FAIL_REASONS[code]} (fluid particle {order[bad]}); kept the state after "
                   f"step {done}")
        log.error("%s: %s", label, message)
    return RunResult(state.take(back), done, status, message,
                     _history(hist[:done], history_every, scheme.HISTORY), snapshots, wall, dt)


def spatial_order(particles: Particles, cell: float) -> np.ndarray:
    """Permutation of all particles that sorts the fluid by cells of side ``cell`` [m] (the
    kernel support; row by row), walls kept last in their order."""
    nf = particles.n_fluid
    c = np.floor(particles.x[:nf] / cell).astype(np.int64)
    key = c[:, 1] * (int(c[:, 0].max()) + 1) + c[:, 0]
    fluid = np.argsort(key, kind="stable")
    return np.concatenate([fluid, np.arange(nf, particles.n_total)])


def _snapshot(state: Particles, stepper: Any, back: np.ndarray) -> dict[str, np.ndarray]:
    idx = back[:state.n_fluid]
    out = {"x": state.x[idx], "v": state.v[idx], "rho": state.rho[idx], "p": state.p[idx]}
    out.update({k: arr[idx] for k, arr in stepper.snapshot_extra().items()})
    return out


def _history(hist: np.ndarray, every: int, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    rows = hist[every - 1 :: every]
    columns = list(HISTORY_FIELDS)
    return {name: rows[:, columns.index(name)].copy() for name in names}
