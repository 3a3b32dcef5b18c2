"""This machine's ceiling for a WCSPH step: the particle-steps per second of a minimal,
single-pass Numba WCSPH kernel, to set the solver's throughput against on the same machine.

    python benchmarks/ceiling.py [--n 84] [--steps 300] [--repeats 5] [--threads 1]

The kernel does the least a weakly compressible SPH step can: particles in a periodic box
(no walls), kept in cell order by a counting sort every step; one gather pass over the 3 x 3
cells around each particle with the cubic spline (support 2h, h = spacing: about 12
neighbours, as in the `paper` scheme) giving the continuity equation's d rho/dt and the
pressure and Monaghan-viscosity acceleration; then symplectic Euler. Its arithmetic obeys the
solver's rules (float64, no fast-math, sums in a fixed order); a second figure allows
fast-math, which the solver does not, to show what reordering would buy. Before timing it
checks two facts: a lattice at rest stays at rest, and a disturbed box keeps its total
momentum to round-off. 84^2 = 7,056 particles matches the 7,040 of an 80^2 `paper` cavity.
"""

from __future__ import annotations

import argparse
import math
import time
import types

import numba
import numpy as np
from numba import njit, prange

from sphcore.solver.neighbours import bin_particles

RHO0 = 1.0
SOUND = 10.0  # [m/s]
ALPHA = 0.1  # Monaghan viscosity


def _pass(x, v, rho, start, cell_of, ncell, box, h, mass, drho, acc):
    """d rho/dt and dv/dt of every particle from the particles of its 3 x 3 cells (periodic).
    A candidate is tested and skipped by a branch: branch-free (every candidate's kernel
    computed and zeroed outside the support) ran 1.3x slower under IEEE rules, measured."""
    n = x.shape[0]
    radius2 = 4.0 * h * h
    sigma = 10.0 / (7.0 * math.pi * h * h)
    c2 = SOUND * SOUND
    for i in prange(n):
        ci = cell_of[i]
        cx = ci % ncell
        cy = ci // ncell
        xi = x[i, 0]
        yi = x[i, 1]
        vxi = v[i, 0]
        vyi = v[i, 1]
        pri = c2 * (rho[i] - RHO0) / (rho[i] * rho[i])
        dr = 0.0
        ax = 0.0
        ay = 0.0
        for oy in range(-1, 2):
            yy = cy + oy
            shift_y = -box if yy >= ncell else (box if yy < 0 else 0.0)
            yy %= ncell
            for ox in range(-1, 2):
                xx = cx + ox
                shift_x = -box if xx >= ncell else (box if xx < 0 else 0.0)
                xx %= ncell
                c = yy * ncell + xx
                for j in range(start[c], start[c + 1]):
                    dx = xi - x[j, 0] - shift_x
                    dy = yi - x[j, 1] - shift_y
                    r2 = dx * dx + dy * dy
                    if r2 < radius2 and j != i:
                        r = math.sqrt(r2)
                        q = r / h
                        dwdq = -3.0 * q + 2.25 * q * q if q < 1.0 else -0.75 * (2.0 - q) ** 2
                        f = sigma * dwdq / (h * r)  # grad W = f x_ij
                        dvx = vxi - v[j, 0]
                        dvy = vyi - v[j, 1]
                        vr = dvx * dx + dvy * dy
                        dr += mass * vr * f
                        mu = h * min(vr, 0.0) / (r2 + 0.01 * h * h)
                        visc = -ALPHA * SOUND * mu / (0.5 * (rho[i] + rho[j]))
                        pj = c2 * (rho[j] - RHO0)
                        g = mass * (pri + pj / (rho[j] * rho[j]) + visc) * f
                        ax -= g * dx
                        ay -= g * dy
        drho[i] = dr
        acc[i, 0] = ax
        acc[i, 1] = ay


def _sort(x, v, rho, ncell, box):
    """The particles in cell order (the solver's counting sort, solver.neighbours):
    (x, v, rho, cell start, cell of each)."""
    start, order, cell_of = bin_particles(x, 0.0, 0.0, box / ncell, ncell, ncell)
    return x[order], v[order], rho[order], start, cell_of[order]


def _steps(x, v, rho, nsteps, box, h, mass, dt):
    """nsteps of sort, pass, symplectic Euler (v, then x with v new, rho) in a periodic box."""
    ncell = int(box / (2.0 * h))
    drho = np.empty(x.shape[0])
    acc = np.empty_like(x)
    for _ in range(nsteps):
        x, v, rho, start, cell_of = _sort(x, v, rho, ncell, box)
        _pass(x, v, rho, start, cell_of, ncell, box, h, mass, drho, acc)
        for i in range(x.shape[0]):
            v[i, 0] += dt * acc[i, 0]
            v[i, 1] += dt * acc[i, 1]
            x[i, 0] = (x[i, 0] + dt * v[i, 0]) % box
            x[i, 1] = (x[i, 1] + dt * v[i, 1]) % box
            rho[i] += dt * drho[i]
    return x, v, rho


def compiled(fastmath: bool):
    """The step loop compiled with or without fast-math (the pass parallel over particles)."""
    sort = njit(fastmath=fastmath)(_sort)
    pas = njit(parallel=True, fastmath=fastmath)(_pass)
    scope = dict(_steps.__globals__, _sort=sort, _pass=pas)
    steps = types.FunctionType(_steps.__code__, scope, "_steps")
    return njit(fastmath=fastmath)(steps)


def box_state(n: int, jitter: float, seed: int = 0):
    """n x n particles in the unit box, lattice plus a uniform shift of jitter spacings,
    at rest (jitter 0) or with a Taylor-Green velocity of 1e-2 m/s."""
    d = 1.0 / n
    g = (np.arange(n) + 0.5) * d
    x = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    rng = np.random.default_rng(seed)
    x = (x + jitter * d * rng.uniform(-1, 1, x.shape)) % 1.0
    v = np.zeros_like(x)
    if jitter:
        v[:, 0] = 1e-2 * np.sin(2 * np.pi * x[:, 0]) * np.cos(2 * np.pi * x[:, 1])
        v[:, 1] = -1e-2 * np.cos(2 * np.pi * x[:, 0]) * np.sin(2 * np.pi * x[:, 1])
    return x, v, np.full(n * n, RHO0), d, RHO0 * d * d


def check(run) -> None:
    """A lattice at rest stays at rest; a disturbed box keeps its momentum to round-off."""
    x, v, rho, d, mass = box_state(20, 0.0)
    _, v1, _ = run(x.copy(), v.copy(), rho.copy(), 20, 1.0, d, mass, 0.1 * d / SOUND)
    assert np.abs(v1).max() < 1e-12, "a lattice at rest must stay at rest"
    x, v, rho, d, mass = box_state(20, 0.2)
    p0 = (mass * v).sum(0)
    _, v1, _ = run(x, v, rho, 50, 1.0, d, mass, 0.1 * d / SOUND)
    assert np.abs((mass * v1).sum(0) - p0).max() < 1e-14, "momentum must be conserved"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=84)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    for fast in (False, True):
        run = compiled(fast)
        check(run)
        x, v, rho, d, mass = box_state(args.n, 0.2)
        dt = 0.1 * d / SOUND
        x, v, rho = run(x, v, rho, 50, 1.0, d, mass, dt)  # spin-up
        best = math.inf
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            run(x.copy(), v.copy(), rho.copy(), args.steps, 1.0, d, mass, dt)
            best = min(best, time.perf_counter() - t0)
        rate = x.shape[0] * args.steps / best
        label = "fast-math" if fast else "IEEE, as the solver"
        print(f"ceiling ({label}): {rate / 1e6:.2f} M particle-steps/s "
              f"({x.shape[0]} particles, {args.threads} thread(s))", flush=True)


if __name__ == "__main__":
    main()
