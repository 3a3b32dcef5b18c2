"""This machine's ceiling for a WCSPH step: the particle-steps per second of a minimal,
single-pass Numba WCSPH kernel, to set the solver's throughput against on the same machine.

    python benchmarks/ceiling.py [--n 84] [--steps 300] [--repeats 5] [--threads 1]

The kernel does the least a weakly compressible SPH step can: particles in a periodic box
(no walls); the cubic spline (support 2h, h = spacing: about 12 neighbours, as in the `paper`
scheme) giving the continuity equation's d rho/dt and the pressure and Monaghan-viscosity
acceleration in one pass; then symplectic Euler. It is timed in two forms:
- cell search every step: particles kept in cell order by a counting sort every step, one
  gather pass over the 3 x 3 cells around each particle, a branch per candidate;
- tuned, the yardstick: Verlet rows (radius 2h + 0.15h, rebuilt when the two largest
  displacements reach the skin), stored back to back, and the pass in the solver's blocked
  row loops (gather, a vectorised loop of pair terms, the sums): the form of the solver's
  own passes, doing one pass of work where the `paper` scheme does three.
Its arithmetic obeys the solver's rules (float64, no fast-math, sums in a fixed order); a
second figure of each form allows fast-math, which the solver does not, to show what
reordering would buy. Before timing it checks two facts: a lattice at rest stays at rest, and
a disturbed box keeps its total momentum to round-off (tests/test_ceiling_kernel.py also
checks that both forms give the same particles to round-off). 84^2 = 7,056 particles matches
the 7,040 of an 80^2 `paper` cavity.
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
from sphcore.solver.row_blocks import (
    ROW_BLOCK,
    block_end,
    entry,
    gather_separations,
    n_blocks,
    padded,
    row_scratch,
)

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
            # j's periodic image sits at x_j + shift (a cell past the edge wraps to the start)
            shift_y = box if yy >= ncell else (-box if yy < 0 else 0.0)
            yy %= ncell
            for ox in range(-1, 2):
                xx = cx + ox
                shift_x = box if xx >= ncell else (-box if xx < 0 else 0.0)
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
        _euler(x, v, rho, acc, drho, dt, box)
    return x, v, rho


def _euler(x, v, rho, acc, drho, dt, box):
    """Symplectic Euler in the periodic box: v, then x with the new v, and rho."""
    for i in range(x.shape[0]):
        v[i, 0] += dt * acc[i, 0]
        v[i, 1] += dt * acc[i, 1]
        x[i, 0] = (x[i, 0] + dt * v[i, 0]) % box
        x[i, 1] = (x[i, 1] + dt * v[i, 1]) % box
        rho[i] += dt * drho[i]


def _compile(steps, fastmath: bool, parallel_pass, **serial):
    """``steps`` compiled with or without fast-math, calling its pass compiled parallel over
    particles and its other helpers (``serial``, by the names it calls them) serial."""
    scope = dict(steps.__globals__, _euler=njit(fastmath=fastmath)(_euler))
    scope[parallel_pass.__name__] = njit(parallel=True, fastmath=fastmath)(parallel_pass)
    scope.update({name: njit(fastmath=fastmath)(fn) for name, fn in serial.items()})
    return njit(fastmath=fastmath)(types.FunctionType(steps.__code__, scope, steps.__name__))


def compiled(fastmath: bool):
    """The cell-search step loop compiled with or without fast-math."""
    return _compile(_steps, fastmath, _pass, _sort=_sort)


# --- the tuned form: Verlet rows and blocked row loops, as the solver's passes --------------

SKIN = 0.15  # Verlet skin [h], as the solver's schemes


def _periodic_rows(x, box, radius, ncell):
    """Candidate rows of every particle: all j != i closer than radius in the periodic box
    (minimum image), back to back from offsets start (N + 1), ascending j."""
    n = x.shape[0]
    cstart, order, cell_of = bin_particles(x, 0.0, 0.0, box / ncell, ncell, ncell)
    r2 = radius * radius
    ncand = np.zeros(n, np.int64)
    most = 0
    for c in range(ncell * ncell):
        most = max(most, cstart[c + 1] - cstart[c])
    grid = np.empty((n, 9 * most), np.uint32)
    for i in range(n):
        ci = cell_of[i]
        cx = ci % ncell
        cy = ci // ncell
        k = 0
        for oy in range(-1, 2):
            for ox in range(-1, 2):
                c = ((cy + oy) % ncell) * ncell + (cx + ox) % ncell
                for s in range(cstart[c], cstart[c + 1]):
                    j = order[s]
                    dx = x[i, 0] - x[j, 0]
                    dy = x[i, 1] - x[j, 1]
                    dx -= box * np.round(dx / box)
                    dy -= box * np.round(dy / box)
                    if j != i and dx * dx + dy * dy < r2:
                        grid[i, k] = j
                        k += 1
        grid[i, :k] = np.sort(grid[i, :k])
        ncand[i] = k
    start = np.zeros(n + 1, np.int64)
    for i in range(n):
        start[i + 1] = start[i] + ncand[i]
    cand = np.empty(start[n], np.uint32)
    for i in range(n):
        cand[start[i]:start[i + 1]] = grid[i, :ncand[i]]
    return cand, ncand, start, int(ncand.max())


def _row_pass(x, v, rho, cand, ncand, start, width, box, h, mass, drho, acc):
    """d rho/dt and dv/dt from the candidate rows, one row at a time in three loops: gather
    the candidates' x, v, rho into contiguous scratch; the pair terms in a loop of pure
    arithmetic (vectorised, run to whole vectors: row_blocks.padded; a candidate beyond 2h
    gives exactly 0); the sums in row order."""
    n = x.shape[0]
    radius = 2.0 * h
    sigma = 10.0 / (7.0 * math.pi * h * h)
    c2 = SOUND * SOUND
    inv_box = 1.0 / box
    for b in prange(n_blocks(n)):
        # the lanes past a row (row_blocks.padded) compute on earlier rows' values or on
        # zeros (a density of zero gives inf or nan there); none is read after
        dxs = row_scratch(width)
        dys = row_scratch(width)
        dvx = row_scratch(width)
        dvy = row_scratch(width)
        rj = row_scratch(width)
        tr = row_scratch(width)
        tx = row_scratch(width)
        ty = row_scratch(width)
        for i in range(b * ROW_BLOCK, block_end(b, n)):
            o = start[i]
            m = ncand[i]
            vxi = v[i, 0]
            vyi = v[i, 1]
            gather_separations(x, cand, o, i, m, dxs, dys)
            for k in range(m):
                j = cand[entry(o, k)]
                dvx[k] = vxi - v[j, 0]
                dvy[k] = vyi - v[j, 1]
                rj[k] = rho[j]
            pri = c2 * (rho[i] - RHO0) / (rho[i] * rho[i])
            rhoi = rho[i]
            for k in range(padded(m)):
                dx = dxs[k] - box * np.round(dxs[k] * inv_box)
                dy = dys[k] - box * np.round(dys[k] * inv_box)
                r2 = dx * dx + dy * dy
                r = math.sqrt(r2)
                q = r / h
                dwdq = -3.0 * q + 2.25 * q * q if q < 1.0 else -0.75 * max(2.0 - q, 0.0) ** 2
                f = sigma * dwdq / (h * r) if r < radius else 0.0  # grad W = f x_ij
                vr = dvx[k] * dx + dvy[k] * dy
                mu = h * min(vr, 0.0) / (r2 + 0.01 * h * h)
                visc = -ALPHA * SOUND * mu / (0.5 * (rhoi + rj[k]))
                pj = c2 * (rj[k] - RHO0)
                g = mass * (pri + pj / (rj[k] * rj[k]) + visc) * f
                tr[k] = mass * vr * f
                tx[k] = g * dx
                ty[k] = g * dy
            dr = 0.0
            ax = 0.0
            ay = 0.0
            for k in range(m):
                dr += tr[k]
                ax -= tx[k]
                ay -= ty[k]
            drho[i] = dr
            acc[i, 0] = ax
            acc[i, 1] = ay


def _verlet_steps(x, v, rho, nsteps, box, h, mass, dt):
    """nsteps of pass and symplectic Euler, the rows rebuilt (in cell order) when the two
    largest displacements since the last build reach the skin."""
    ncell = int(box / ((2.0 + SKIN) * h))
    drho = np.empty(x.shape[0])
    acc = np.empty_like(x)
    start, order, cell_of = bin_particles(x, 0.0, 0.0, box / ncell, ncell, ncell)
    x, v, rho = x[order], v[order], rho[order]
    cand, ncand, start, width = _periodic_rows(x, box, (2.0 + SKIN) * h, ncell)
    xref = x.copy()
    for _ in range(nsteps):
        first = 0.0
        second = 0.0
        for i in range(x.shape[0]):
            dx = x[i, 0] - xref[i, 0]
            dy = x[i, 1] - xref[i, 1]
            dx -= box * np.round(dx / box)
            dy -= box * np.round(dy / box)
            d = math.sqrt(dx * dx + dy * dy)
            if d > second:
                second = min(d, first)
                first = max(d, first)
        if first + second >= SKIN * h:
            cand, ncand, start, width = _periodic_rows(x, box, (2.0 + SKIN) * h, ncell)
            xref[:, :] = x
        _row_pass(x, v, rho, cand, ncand, start, width, box, h, mass, drho, acc)
        _euler(x, v, rho, acc, drho, dt, box)
    return x, v, rho


def compiled_rows(fastmath: bool):
    """The tuned step loop (Verlet rows, blocked row pass) with or without fast-math."""
    return _compile(_verlet_steps, fastmath, _row_pass, _periodic_rows=_periodic_rows)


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


def spun_up_box(run, n: int):
    """``run`` checked (check), and a disturbed box of n^2 after 50 of its steps (which also
    compile it): x, v, rho, spacing d [m], mass and dt [s]."""
    check(run)
    x, v, rho, d, mass = box_state(n, 0.2)
    dt = 0.1 * d / SOUND
    x, v, rho = run(x, v, rho, 50, 1.0, d, mass, dt)
    return x, v, rho, d, mass, dt


def timed(run, n: int, steps: int, repeats: int) -> float:
    """Best particle-steps per second of ``run`` over repeats, a disturbed box of n^2."""
    x, v, rho, d, mass, dt = spun_up_box(run, n)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(x.copy(), v.copy(), rho.copy(), steps, 1.0, d, mass, dt)
        best = min(best, time.perf_counter() - t0)
    return x.shape[0] * steps / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=84)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    forms = (("cell search every step", compiled), ("Verlet rows, blocked pass", compiled_rows))
    for name, make in forms:
        for fast in (False, True):
            rate = timed(make(fast), args.n, args.steps, args.repeats)
            label = "fast-math" if fast else "IEEE, as the solver"
            print(f"ceiling, {name} ({label}): {rate / 1e6:.2f} M particle-steps/s "
                  f"({args.n ** 2} particles, {args.threads} thread(s))", flush=True)


if __name__ == "__main__":
    from sphcore.runtime import configure

    configure()
    main()
