"""Packed starts: a random layout moved by residual descent on the kernel-gradient sum, with the
scheme's own kernel and walls held fixed, and the quality measures of any initial layout.

Each iteration moves every fluid particle by r_i <- r_i + 1/2 dt^2 a_i with
a_i = -2 sum_j V_j grad_i W_ij over fluid and wall neighbours (V_j = d^2) and keeps it at least
d/2 from the walls. dt^2 = 0.0625 h / max_i |a_i| taken literally would make the largest move
0.03125 h at every iteration, so the move criterion could never be met: dt^2 is set from the
first iteration's residual and held (lowered only if a later residual exceeds it), so that the
moves shrink with the residual; the descent stops when the largest move is below
``tolerance`` h, or at ``max_iterations`` (reported).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from sphcore.cavity.case import (
    initial_particles,
    read_start,
    result_to_run_data,
    run_checkpoint,
)
from sphcore.files.checkpoints import checkpoint_path
from sphcore.files.runs import prepare_output, read_run, write_run
from sphcore.records import CHECKPOINT_EVERY, STATUS_COMPLETE
from sphcore.runtime.compile_lock import first_compile
from sphcore.schemes import get_scheme
from sphcore.solver.kernels import (
    cubic_pair,
    cubic_sigma,
    quintic_pair,
    quintic_sigma,
    wendland_pair,
    wendland_sigma,
)
from sphcore.solver.loop import RunResult
from sphcore.solver.neighbours import new_verlet_rows, refresh_verlet_rows, row_width
from sphcore.solver.resume import Checkpoint, Saved, held_arrays, put_held_arrays
from sphcore.solver.row_blocks import ROW_BLOCK, block_end, kernel_row, n_blocks, row_scratch

log = logging.getLogger("sphcore")

# kernel name -> (id in the compiled loops, support in h)
KERNELS = {"cubic_spline": (0, 2.0), "quintic_spline": (1, 3.0), "wendland_c2": (2, 2.0)}
SKIN = 0.3  # Verlet skin for packing, in units of h


@njit(cache=True, inline="always")
def _support(kernel: int) -> float:
    """The support radius of kernel id ``kernel`` (see KERNELS), in units of h."""
    return 2.0 if kernel == 0 else (3.0 if kernel == 1 else 2.0)


@njit(cache=True, parallel=True)
def gradient_sum(x, n_fluid, h, kernel, volume, cand, ncand, start, width, out):
    """sum_j V_j grad_i W_ij [1/m] for the fluid particles over the candidate rows (fluid and
    walls; back to back from start, none longer than width); ``kernel`` 0 = cubic spline
    (support 2h), 1 = quintic spline (3h), 2 = Wendland C2 (2h). Blocked rows
    (solver.row_blocks): the gather, the vectorised kernel, then the sums in ascending j; the
    pair loop with the kernel inside it gave the same bits, slower (docs/performance.md).
    The scratch arrays are allocated one per statement, as in the schemes' passes (row_blocks
    says why)."""
    inv_h = 1.0 / h
    radius = _support(kernel) * h
    sigma = cubic_sigma(h) if kernel == 0 else (quintic_sigma(h) if kernel == 1 else
                                                wendland_sigma(h))
    for b in prange(n_blocks(n_fluid)):
        dxs = row_scratch(width)
        dys = row_scratch(width)
        rs = row_scratch(width)
        ws = row_scratch(width)
        fs = row_scratch(width)
        for i in range(b * ROW_BLOCK, block_end(b, n_fluid)):
            m = ncand[i]
            o = start[i]
            if kernel == 0:
                kernel_row(x, cand, o, i, m, cubic_pair, radius, inv_h, sigma, dxs, dys, rs, ws,
                           fs)
            elif kernel == 1:
                kernel_row(x, cand, o, i, m, quintic_pair, radius, inv_h, sigma, dxs, dys, rs,
                           ws, fs)
            else:
                kernel_row(x, cand, o, i, m, wendland_pair, radius, inv_h, sigma, dxs, dys, rs,
                           ws, fs)
            sx = 0.0
            sy = 0.0
            for c in range(m):
                sx += volume * fs[c] * dxs[c]
                sy += volume * fs[c] * dys[c]
            out[i, 0] = sx
            out[i, 1] = sy


@njit(cache=True)
def _descend(x, n_fluid, h, kernel, volume, lo, hi, tolerance, it, stop_at, dt2, rows, grad):
    """The descent loop in place from iteration ``it`` up to ``stop_at`` with the step dt2
    held so far; returns (iterations, last largest move [m], dt2, rows, ended): ended when
    the largest move fell below ``tolerance`` h or nothing moves, so a descent run in chunks
    has the bits of one run whole."""
    support = _support(kernel) * h
    move = math.inf
    while it < stop_at:
        rows = refresh_verlet_rows(x, n_fluid, support, SKIN * h, rows)
        gradient_sum(x, n_fluid, h, kernel, volume, rows.cand, rows.ncand, rows.start,
                     row_width(rows), grad)
        amax = 0.0
        for i in range(n_fluid):
            amax = max(amax, 2.0 * math.hypot(grad[i, 0], grad[i, 1]))
        if amax == 0.0:
            return it, 0.0, dt2, rows, True
        step = 0.0625 * h / amax
        dt2 = step if it == 0 else min(dt2, step)
        move = 0.0
        for i in range(n_fluid):
            for c in range(2):
                new = x[i, c] - dt2 * grad[i, c]  # 1/2 dt^2 a with a = -2 grad
                new = min(max(new, lo), hi)
                move = max(move, abs(new - x[i, c]))
                x[i, c] = new
        it += 1
        if move < tolerance * h:
            return it, move, dt2, rows, True
    return it, move, dt2, rows, False


@dataclass(frozen=True)
class PackingResult:
    """A packed layout [m] and how the descent ended."""

    x: np.ndarray
    iterations: int
    last_move_over_h: float
    converged: bool


def use_threads(threads: int) -> None:
    """Run the parallel loops on ``threads`` Numba threads (at most the machine's): a job
    claims that many cores from its scheduler, and the loops would otherwise take them all."""
    if not (isinstance(threads, int | np.integer) and threads >= 1):
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    numba.set_num_threads(min(int(threads), numba.config.NUMBA_NUM_THREADS))


def pack(fluid_x: np.ndarray, wall_x: np.ndarray, spacing: float, h: float, kernel: str,
         length: float, tolerance: float = 1e-4, max_iterations: int = 20000,
         threads: int = 1, checkpoint: Checkpoint | None = None) -> PackingResult:
    """Pack fluid positions [m] against fixed walls with the named kernel (see the module), on
    ``threads`` Numba threads (the same positions with any number). ``checkpoint``: continue
    from its saved descent, and save it every ``checkpoint.every`` iterations."""
    use_threads(threads)
    kid = KERNELS[kernel][0]
    n_fluid = fluid_x.shape[0]
    x = np.ascontiguousarray(np.vstack([fluid_x, wall_x]), dtype=np.float64)
    grad = np.zeros((n_fluid, 2))
    lo, hi = 0.5 * spacing, length - 0.5 * spacing
    args = (n_fluid, float(h), kid, float(spacing * spacing), lo, hi, float(tolerance))
    with first_compile("packing"):  # zero iterations: compiles or loads, changes nothing
        rows = new_verlet_rows(x.shape[0], 64)
        _descend(x, *args, 0, 0, 0.0, rows, grad)
    it, dt2, move, ended = 0, 0.0, math.inf, False
    descent = _Descent(x, rows)
    if checkpoint is not None and (saved := checkpoint.load()) is not None:
        put_held_arrays(descent, saved.arrays)
        x, rows = descent.x, descent.rows
        it = saved.done
        dt2, move = (float(v) for v in saved.history)
        log.info("packing: resumed from iteration %d of at most %d", it, max_iterations)
    every = max_iterations if checkpoint is None else checkpoint.every
    while not ended and it < max_iterations:
        it, move, dt2, rows, ended = _descend(x, *args, it, min(max_iterations, it + every),
                                              dt2, rows, grad)
        if checkpoint is not None and not ended and it < max_iterations:
            descent.x, descent.rows = x, rows
            checkpoint.save(Saved(it, held_arrays(descent), np.array([dt2, move])))
    return PackingResult(x[:n_fluid].copy(), int(it), float(move / h),
                         bool(move < tolerance * h))


class _Descent:
    """What the descent carries between chunks besides its iteration, dt2 and last move: the
    positions of fluid and walls [m] and the Verlet rows (their reference positions)."""

    def __init__(self, x: np.ndarray, rows: object) -> None:
        self.x = x
        self.rows = rows


def layout_quality(fluid_x: np.ndarray, wall_x: np.ndarray, spacing: float, h: float,
                   kernel: str, length: float, threads: int = 1) -> dict[str, object]:
    """Quality of an initial layout: the kernel-gradient residual |sum_j V_j grad W_ij| h
    (mean and max, interior particles (> support from every wall) and near-wall apart), the
    number-density error |V_i sum_j W_ij - 1| (self included; mean and max), the minimum pair
    distance / d and the nearest-neighbour distances / d (for a histogram). ``threads``:
    Numba threads for the residual."""
    from scipy.spatial import cKDTree

    from sphcore.solver.kernel_arrays import cubic_w, quintic_w, wendland_w

    use_threads(threads)
    kid, support = KERNELS[kernel]
    n_fluid = fluid_x.shape[0]
    x = np.ascontiguousarray(np.vstack([fluid_x, wall_x]), dtype=np.float64)
    rows = refresh_verlet_rows(x, n_fluid, support * h, SKIN * h, new_verlet_rows(x.shape[0], 64))
    grad = np.zeros((n_fluid, 2))
    gradient_sum(x, n_fluid, float(h), kid, float(spacing * spacing), rows.cand, rows.ncand,
                 rows.start, row_width(rows), grad)
    residual = np.hypot(grad[:, 0], grad[:, 1]) * h
    tree = cKDTree(x)
    pairs = tree.query_ball_point(fluid_x, support * h)
    w_of = (cubic_w, quintic_w, wendland_w)[kid]
    # all pairs at once (a loop over particles took half the layout-quality step)
    counts = np.fromiter((len(js) for js in pairs), dtype=np.intp, count=n_fluid)
    owner = np.repeat(np.arange(n_fluid), counts)
    js = np.concatenate([np.asarray(j, dtype=np.intp) for j in pairs])
    r = np.hypot(*(x[js] - fluid_x[owner]).T)
    density = spacing * spacing * np.bincount(owner, weights=w_of(r, h), minlength=n_fluid)
    wall_gap = np.minimum.reduce([fluid_x[:, 0], fluid_x[:, 1], length - fluid_x[:, 0],
                                  length - fluid_x[:, 1]])
    interior = wall_gap > support * h
    dist, _ = cKDTree(fluid_x).query(fluid_x, k=2)
    nearest = dist[:, 1] / spacing
    err = np.abs(density - 1.0)

    def stats(values: np.ndarray) -> tuple[float, float]:
        return (float(values.mean()), float(values.max())) if values.size else (math.nan,
                                                                                math.nan)

    out: dict[str, object] = {}
    for name, sel in (("interior", interior), ("near_wall", ~interior)):
        out[f"residual_mean_{name}"], out[f"residual_max_{name}"] = stats(residual[sel])
    out["number_density_error_mean"], out["number_density_error_max"] = stats(err)
    out["min_pair_distance_over_spacing"] = float(nearest.min())
    out["nearest_neighbour_over_spacing"] = nearest
    return out


def pack_case(case, params, initial_file, out, *, tolerance: float = 1e-4,
              max_iterations: int = 20000, threads: int = 1,
              checkpoint_every: int = CHECKPOINT_EVERY, resume: bool = False):
    """Pack the layout of ``initial_file`` (a case's initial state) with the scheme's kernel and
    walls and write it as a zero-step run file (stage "packing") whose final positions start
    the ``_packed`` run; attributes say how the descent ended. ``threads``: Numba threads.
    The descent is saved beside ``out`` every ``checkpoint_every`` iterations; ``resume``
    continues from there (cavity.case.run_case)."""

    out = prepare_output(out)
    src = read_start(initial_file)
    d = params.length / case.n
    h = params.h_factor * d
    saves = run_checkpoint(out, "packing", case, params,
                           initial_particles(case, params, src.final["x"]), checkpoint_every,
                           resume, tolerance=tolerance, max_iterations=max_iterations)
    res = pack(src.final["x"], src.walls_x, d, h, params.kernel, params.length, tolerance,
               max_iterations, threads, checkpoint=saves)
    if not res.converged:
        log.warning("%s: packing stopped at the cap of %d iterations (largest move %.3g h)",
                    case.case_id, max_iterations, res.last_move_over_h)
    particles = initial_particles(case, params, res.x)
    scheme = get_scheme(params.scheme)
    result = RunResult(particles, 0, STATUS_COMPLETE,
                       f"packed in {res.iterations} iterations",
                       {k: np.empty(0) for k in scheme.HISTORY})
    data = result_to_run_data(result, particles, case, params, {
        "stage": "packing", "packing_iterations": res.iterations,
        "packing_last_move_over_h": res.last_move_over_h, "packing_converged": res.converged,
        "packing_tolerance": tolerance, "packing_max_iterations": max_iterations,
        "initial_file": str(initial_file)})
    data.attrs["steps"] = 0
    write_run(out, data)
    checkpoint_path(out).unlink(missing_ok=True)
    log.info("%s: packed in %d iterations (largest move %.3g h)", case.case_id,
             res.iterations, res.last_move_over_h)
    return data


def quality_row(path) -> tuple[dict[str, object], np.ndarray]:
    """One layout-quality table row (ids and the measures of ``layout_quality``) of a run
    file's final positions, and its nearest-neighbour distances / d."""
    run = read_run(path, snapshots=False)
    a = run.attrs
    p = run.params
    n = int(a["n"])
    d = p["length"] / n
    q = layout_quality(run.final["x"], run.walls_x, d, p["h_factor"] * d, p["kernel"],
                       p["length"])
    nearest = q.pop("nearest_neighbour_over_spacing")
    ids = {"scheme": a["scheme"], "case_id": a["case_id"], "distribution": a["distribution"],
           "n": n, "seed": a["seed"], "start": a.get("start", "layout"),
           "stage": a.get("stage", "initial")}
    return {**ids, **q}, np.asarray(nearest)
