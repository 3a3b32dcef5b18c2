"""Time stepping: the book's leapfrog, stability limits, divergence checks and the run loop.

Time level k holds x^k and the half-step velocity v^{k-1/2}. Step s = 1 evaluates at (x^0, v^0)
and sets v^{1/2} = v^0 + dt/2 a^0 + av^0; step s >= 2 (k = s - 1) evaluates at
(x^k, v^{k-1/2} + dt/2 a^{k-1}) and sets v^{k+1/2} = v^{k-1/2} + dt a^k + av^k. Both then move
x^{k+1} = x^k + dt v^{k+1/2}. XSPH's av is added once per step, not multiplied by dt.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numba
import numpy as np
from numba import njit

from .params import SchemeParams
from .particles import Particles
from .scheme import evaluate, new_workspace

log = logging.getLogger("sphcore")

HISTORY_FIELDS = {
    # name: (unit, description)
    "time": ("s", "t = s dt of the state x^s, v^{s-1/2}"),
    "kinetic_energy": ("J/m", "sum over fluid of m |v|^2 / 2 with v = v^{s-1/2} (per unit depth)"),
    "max_speed": ("m/s", "max fluid |v^{s-1/2}|"),
    "rho_min": ("kg/m^3", "min fluid density of the evaluation of step s"),
    "rho_max": ("kg/m^3", "max fluid density of the evaluation of step s"),
    "min_distance": ("m", "min fluid-fluid distance (< 2h) at the evaluation of step s"),
}

FAIL_NONE, FAIL_NONFINITE, FAIL_LEFT = 0, 1, 2


class SimulationDiverged(RuntimeError):
    """A run produced NaN/inf or a particle left the cavity."""


@dataclass
class RunResult:
    """Outcome of ``simulate``: final state, history, snapshots and timing."""

    particles: Particles
    steps_done: int
    status: str  # "complete" or "diverged"
    message: str
    history: dict[str, np.ndarray]
    snapshots: list[tuple[int, dict[str, np.ndarray]]] = field(default_factory=list)
    wall_seconds: float = 0.0

    @property
    def particle_steps_per_second(self) -> float:
        """(fluid + wall particles) x steps / wall time."""
        if self.wall_seconds <= 0:
            return math.nan
        return self.particles.n_total * self.steps_done / self.wall_seconds


def timestep_limits(params: SchemeParams, n: int) -> dict[str, float]:
    """Time-step limits [s] for spacing L/n: viscous 0.125 h^2/nu, acoustic 0.25 h/c, and the
    wall force's 1/omega with omega^2 = 8 D / r0^2 its stiffness at r = r0 (leapfrog is stable
    below 2/omega; one half of that leaves the margin the other two limits also keep)."""
    d = params.length / n
    h = params.h_factor * d
    r0 = params.wall_r0_factor * d
    stiffness = (params.wall_p1 - params.wall_p2) * params.wall_strength / r0**2
    wall = math.inf if stiffness <= 0 else 1.0 / math.sqrt(stiffness)
    return {
        "viscous": 0.125 * h * h / params.nu,
        "acoustic": 0.25 * h / params.sound_speed,
        "wall_force": wall,
    }


def timestep_warnings(params: SchemeParams, n: int) -> list[str]:
    """One sentence per limit that params.dt exceeds."""
    out = []
    for name, limit in timestep_limits(params, n).items():
        if params.dt > limit:
            out.append(
                f"dt = {params.dt:.3g} s exceeds the {name} limit {limit:.3g} s "
                f"(ratio {params.dt / limit:.2f}) at n = {n}; the run may diverge"
            )
    return out


@njit(cache=True)
def _advance(x, v, rho, p, e, mass, n_fluid, h, rho0, c, eta, r0, wall_d, p1, p2, xsph_eps,
             length, dt, a, av, de, eps, first, nsteps, hist, ws):
    """Advance nsteps in place; returns (steps done, fail code, failing particle, workspace)."""
    nt = x.shape[0]
    vv = v.copy()
    xn = np.empty((n_fluid, 2))
    vn = np.empty((n_fluid, 2))
    rho_keep = rho.copy()
    p_keep = p.copy()
    for s in range(nsteps):
        is_first = first and s == 0
        for i in range(nt):
            rho_keep[i] = rho[i]
            p_keep[i] = p[i]
        half = 0.0 if is_first else 0.5 * dt
        for i in range(n_fluid):
            vv[i, 0] = v[i, 0] + half * a[i, 0]
            vv[i, 1] = v[i, 1] + half * a[i, 1]
        for i in range(n_fluid, nt):
            vv[i, 0] = v[i, 0]
            vv[i, 1] = v[i, 1]
        ws, dmin = evaluate(x, vv, rho, p, mass, n_fluid, h, rho0, c, eta, r0, wall_d, p1, p2,
                            xsph_eps, ws, a, av, de, eps)
        kick = 0.5 * dt if is_first else dt
        code = FAIL_NONE
        bad = -1
        for i in range(n_fluid):
            vx = v[i, 0] + kick * a[i, 0] + av[i, 0]
            vy = v[i, 1] + kick * a[i, 1] + av[i, 1]
            px = x[i, 0] + dt * vx
            py = x[i, 1] + dt * vy
            if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(vx)
                    and math.isfinite(vy)):
                code = FAIL_NONFINITE
                bad = i
                break
            if px < 0.0 or px > length or py < 0.0 or py > length:
                code = FAIL_LEFT
                bad = i
                break
            vn[i, 0] = vx
            vn[i, 1] = vy
            xn[i, 0] = px
            xn[i, 1] = py
        if code != FAIL_NONE:
            for i in range(nt):
                rho[i] = rho_keep[i]
                p[i] = p_keep[i]
            return s, code, bad, ws
        ke = 0.0
        vmax = 0.0
        rmin = math.inf
        rmax = -math.inf
        for i in range(n_fluid):
            x[i, 0] = xn[i, 0]
            x[i, 1] = xn[i, 1]
            v[i, 0] = vn[i, 0]
            v[i, 1] = vn[i, 1]
            e[i] += kick * de[i]
            sp2 = vn[i, 0] ** 2 + vn[i, 1] ** 2
            ke += 0.5 * mass[i] * sp2
            vmax = max(vmax, math.sqrt(sp2))
            rmin = min(rmin, rho[i])
            rmax = max(rmax, rho[i])
        hist[s, 1] = ke
        hist[s, 2] = vmax
        hist[s, 3] = rmin
        hist[s, 4] = rmax
        hist[s, 5] = dmin
    return nsteps, 0, -1, ws


class _Progress:
    """A bar on a terminal, a log line every 10 % otherwise."""

    def __init__(self, total: int, label: str, enabled: bool) -> None:
        self.total = total
        self.label = label
        self.enabled = enabled
        self.tty = enabled and sys.stderr.isatty()
        self.next_log = 10
        self.start = time.perf_counter()

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        pct = 100.0 * done / self.total
        elapsed = time.perf_counter() - self.start
        if self.tty:
            bar = "#" * int(pct // 4)
            sys.stderr.write(f"\r{self.label} [{bar:<25}] {pct:5.1f}% {elapsed:6.1f}s")
            if done >= self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()
        while pct >= self.next_log:
            log.info("%s: %d/%d steps (%d%%) after %.1f s", self.label, done, self.total,
                     self.next_log, elapsed)
            self.next_log += 10


def simulate(particles: Particles, params: SchemeParams, steps: int | None = None,
             snapshot_every: int = 0, history_every: int = 1, threads: int = 1,
             progress: bool = True, label: str = "run",
             stop: Callable[[int, dict[str, np.ndarray]], bool] | None = None) -> RunResult:
    """Run the scheme from ``particles`` (fluid at v^0) for ``steps`` (default params.steps).

    Snapshots of (x, v, rho, p) are taken every ``snapshot_every`` steps (0: none), history
    every ``history_every`` steps. ``stop(step, history_so_far)`` is called after each chunk and
    ends the run early when it returns True (pre-relaxation). The particles are not modified.
    Never raises on divergence: the result's status says "diverged" and holds the last good state.
    """
    steps = params.steps if steps is None else int(steps)
    if steps < 1 or snapshot_every < 0 or history_every < 1 or threads < 1:
        raise ValueError("steps >= 1, snapshot_every >= 0, history_every >= 1, threads >= 1")
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    # work in cell order: neighbours then sit close in memory, which matters for random layouts
    order = spatial_order(particles)
    state = particles.take(order)
    back = np.argsort(order)
    nf = state.n_fluid
    a = np.zeros((state.n_total, 2))
    av = np.zeros((state.n_total, 2))
    de = np.zeros(state.n_total)
    eps = np.zeros((state.n_total, 3))
    hist = np.full((steps, 6), np.nan)
    hist[:, 0] = np.arange(1, steps + 1) * params.dt
    r0 = params.wall_r0_factor * state.spacing
    ws = new_workspace(state.x, 32)
    chunk = max(1, math.ceil(steps / 100))
    marks = set(range(chunk, steps, chunk)) | {steps}
    if snapshot_every:
        marks |= set(range(snapshot_every, steps + 1, snapshot_every))
    bar = _Progress(steps, label, progress)
    snapshots: list[tuple[int, dict[str, np.ndarray]]] = []
    done = 0
    code, bad = FAIL_NONE, -1
    t0 = time.perf_counter()
    for mark in sorted(marks):
        n_chunk = mark - done
        # scalars cast explicitly: one compiled specialisation whatever types the caller used
        did, code, bad, ws = _advance(
            state.x, state.v, state.rho, state.p, state.e, state.mass, int(nf), float(state.h),
            float(params.rho0), float(params.sound_speed), float(params.eta), float(r0),
            float(params.wall_strength), int(params.wall_p1), int(params.wall_p2),
            float(params.xsph_eps), float(params.length), float(params.dt),
            a, av, de, eps, done == 0, int(n_chunk), hist[done:mark], ws)
        done += did
        if code != FAIL_NONE:
            break
        bar.update(done)
        if snapshot_every and done % snapshot_every == 0:
            snapshots.append((done, _snapshot(state, back)))
        if stop is not None and stop(done, _history(hist[:done], 1)):
            break
    wall = time.perf_counter() - t0
    if code == FAIL_NONE:
        status, message = "complete", f"completed {done} steps"
    else:
        why = "a non-finite velocity or position" if code == FAIL_NONFINITE else \
            "a fluid particle leaving the cavity"
        status = "diverged"
        message = (f"diverged at step {done + 1} (t = {(done + 1) * params.dt:.6g} s): "
                   f"{why} (fluid particle {order[bad]}); kept the state after step {done}")
        log.error("%s: %s", label, message)
    return RunResult(state.take(back), done, status, message,
                     _history(hist[:done], history_every), snapshots, wall)


def spatial_order(particles: Particles) -> np.ndarray:
    """Permutation of all particles that sorts the fluid by cells of side 2h (row by row),
    walls kept last in their order."""
    nf = particles.n_fluid
    cell = 2.0 * particles.h
    c = np.floor(particles.x[:nf] / cell).astype(np.int64)
    key = c[:, 1] * (int(c[:, 0].max()) + 1) + c[:, 0]
    fluid = np.argsort(key, kind="stable")
    return np.concatenate([fluid, np.arange(nf, particles.n_total)])


def _snapshot(state: Particles, back: np.ndarray) -> dict[str, np.ndarray]:
    nf = state.n_fluid
    idx = back[:nf]
    return {"x": state.x[idx], "v": state.v[idx], "rho": state.rho[idx], "p": state.p[idx]}


def _history(hist: np.ndarray, every: int) -> dict[str, np.ndarray]:
    rows = hist[every - 1 :: every]
    return {name: rows[:, k].copy() for k, name in enumerate(HISTORY_FIELDS)}
