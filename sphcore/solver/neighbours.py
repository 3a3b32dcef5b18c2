"""Cell-linked-list neighbour search, O(N): exactly the pairs with r < radius (strict).

Particles are binned into square cells of side ``radius`` by a counting sort; each particle's
row is then sorted by neighbour index, so sums over a row run in ascending j whatever the cell
layout, the thread count or when the list was built (the order in which the book's pair loop
accumulates into particle i). Rows have a fixed capacity that grows when a row overflows.

For time stepping, ``refresh_verlet_rows`` keeps Verlet candidate rows (radius = support +
skin) and rebuilds them when the two largest fluid displacements since the last build add up to
the skin;
a scheme filters them to the exact r < support pairs every evaluation and stores each pair's
kernel values once in ``PairRows``, so its pairs are exactly those of a fresh search.

The rows of a run are stored back to back: row i holds entries start[i] .. start[i+1] - 1 of
flat arrays, and the pairs of row i the first cnt[i] of the same slots (a build fills rows of
a fixed width first, then packs them). Rows of a fixed width (room for the most candidates any
particle has) left 60 % of every row empty, and once a run's rows outgrew the L3 cache (from
about 120^2 particles on a 16 MB L3) the passes that stream them slowed markedly per particle;
packed, the time per particle-step no longer grows with N (docs/performance.md).
The passes index entry k of the row that starts at o as an unsigned o + k
(solver.row_blocks.entry): signed, an offset read from memory costs a negative-index fix-up.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from sphcore.solver.particle_loops import serial_twin
from sphcore.solver.row_blocks import LANES, ROW_BLOCK, block_end, entry, n_blocks


@njit(cache=True)
def bin_particles(x: np.ndarray, origin_x: float, origin_y: float, cell: float, ncx: int,
                  ncy: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stable counting sort of particles into cells; positions beyond the grid are clamped.

    Returns (cell_start (ncell+1), order (N), cell_of (N)).
    """
    n = x.shape[0]
    ncell = ncx * ncy
    cell_of = np.empty(n, np.int64)
    start = np.zeros(ncell + 1, np.int64)
    inv = 1.0 / cell
    for i in range(n):
        cx = int(math.floor((x[i, 0] - origin_x) * inv))
        cy = int(math.floor((x[i, 1] - origin_y) * inv))
        cx = min(max(cx, 0), ncx - 1)
        cy = min(max(cy, 0), ncy - 1)
        c = cy * ncx + cx
        cell_of[i] = c
        start[c + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    cursor = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cell_of[i]
        order[cursor[c]] = i
        cursor[c] += 1
    return start, order, cell_of


@njit(cache=True, parallel=True)
def _fill_rows(x, radius, start, order, cell_of, ncx, ncy, nbr, dist, cnt):
    # Branch-free throughout: in a disordered layout whether a candidate is kept is a coin
    # toss, and the branches of a test-and-append scan and of an insertion sort mispredicted
    # so often that a rebuild took far longer than for the lattice (docs/performance.md).
    n = x.shape[0]
    cap = nbr.shape[1]
    # coordinates in cell order: the inner loop then reads contiguous memory
    xs = np.empty(n)
    ys = np.empty(n)
    for s in range(n):
        xs[s] = x[order[s], 0]
        ys[s] = x[order[s], 1]
    most = 0  # the most particles a 3 x 3 block of cells can hold
    for c in range(ncx * ncy):
        most = max(most, start[c + 1] - start[c])
    most *= 9
    r2max = radius * radius * (1.0 + 1e-12)
    for b in prange(n_blocks(n)):
        near_s = np.empty(most, np.int64)
        near_d2 = np.empty(most)
        js = np.empty(most, np.int64)
        rs = np.empty(most)
        for i in range(b * ROW_BLOCK, block_end(b, n)):
            c = cell_of[i]
            cx = c % ncx
            cy = c // ncx
            xi = x[i, 0]
            yi = x[i, 1]
            k = 0
            for oy in range(-1, 2):
                yy = cy + oy
                if yy < 0 or yy >= ncy:
                    continue
                x_lo = max(cx - 1, 0)
                x_hi = min(cx + 1, ncx - 1)
                # cells x_lo..x_hi of one row are adjacent in the sorted order
                for s in range(start[yy * ncx + x_lo], start[yy * ncx + x_hi + 1]):
                    dx = xi - xs[s]
                    dy = yi - ys[s]
                    d2 = dx * dx + dy * dy
                    near_s[k] = s
                    near_d2[k] = d2
                    k += d2 < r2max
            m = 0
            for q in range(k):
                r = math.sqrt(near_d2[q])  # the strict test on r itself, as the book does
                j = order[near_s[q]]
                js[m] = j
                rs[m] = r
                m += (r < radius) & (j != i)
            cnt[i] = m
            # rank sort by index (indices are distinct): canonical summation order
            for q in range(m):
                rank = 0
                for t in range(m):
                    rank += js[t] < js[q]
                if rank < cap:
                    nbr[i, rank] = js[q]
                    dist[i, rank] = rs[q]


@njit(cache=True)
def find_neighbours_into(x: np.ndarray, radius: float, lo: float, hi: float, nbr: np.ndarray,
                         dist: np.ndarray, cnt: np.ndarray) -> int:
    """Fill preallocated rows with all j != i, |x_i - x_j| < radius, in the box [lo, hi]^2 [m].

    Returns the largest row length found; when it exceeds nbr.shape[1] the rows are truncated and
    the caller must enlarge them and search again.
    """
    origin = lo - radius
    ncx = int(math.ceil((hi - lo) / radius)) + 3
    start, order, cell_of = bin_particles(x, origin, origin, radius, ncx, ncx)
    _fill_rows(x, radius, start, order, cell_of, ncx, ncx, nbr, dist, cnt)
    return cnt.max() if x.shape[0] > 0 else 0


# Neighbour indices are unsigned: Numba then indexes with them directly, where a signed index
# costs a negative-index fix-up on every array access of the pair loops (the tvf density and
# acceleration passes ran faster with uint32, docs/performance.md; bit-identical).
INDEX = np.uint32

# Verlet candidate rows, back to back: row i is cand[start[i] : start[i] + ncand[i]] (INDEX,
# ascending j; start (N + 1,)); xref (N, 2) positions at the last build [m] (nan: never built);
# grid (N, width) INDEX and dist (N, width) [m] the fixed-width rows a build fills first.
VerletRows = namedtuple("VerletRows", ["cand", "ncand", "start", "xref", "grid", "dist"])
# The exact pairs of one evaluation, in the slots of the candidate rows: row i is
# nbr[start[i] : start[i] + cnt[i]] (INDEX), with w = W_ij [1/m^2] and f = F_ij [1/m^4]
# (grad_i W_ij = F_ij (x_i - x_j)) at the same entries; filled by a scheme's first pass and
# read by the later ones. The later passes form grad W from F and the separation they gather
# anyway: the same bits as a stored gradient (one product either way) with 20 instead of 28
# bytes per pair to write and read back (a markedly faster density pass, docs/performance.md).
PairRows = namedtuple("PairRows", ["nbr", "cnt", "w", "f"])


@njit(cache=True)
def new_verlet_rows(n: int, width: int) -> VerletRows:
    """Empty candidate rows for n particles, built at first in rows of ``width`` entries
    (widened when a row needs more); the first refresh builds them."""
    return VerletRows(np.empty(0, INDEX), np.zeros(n, np.int64), np.zeros(n + 1, np.int64),
                      np.full((n, 2), np.nan), np.empty((n, width), INDEX),
                      np.empty((n, width)))


@njit(cache=True)
def new_pair_rows(n: int, size: int) -> PairRows:
    """Pair rows for n particles in ``size`` slots (at least the candidate rows' size). W and F
    start at zero: a padded loop (solver.row_blocks.padded) reads up to LANES - 1 slots past
    a row's pairs, and those are then finite whatever was written before."""
    return PairRows(np.empty(size, INDEX), np.zeros(n, np.int64), np.zeros(size),
                    np.zeros(size))


@njit(cache=True, inline="always")
def row_width(rows: VerletRows) -> int:
    """An upper bound of every row's length (candidates and pairs): scratch size of a pass."""
    return rows.grid.shape[1]


@njit(cache=True, parallel=True)
def _pack_rows(grid, ncand, start, cand):
    # row i of the fixed-width build into its place in the back-to-back rows
    for i in prange(ncand.shape[0]):
        o = start[i]
        for c in range(ncand[i]):
            cand[entry(o, c)] = grid[i, c]


@njit(cache=True)
def _back_to_back(rows: VerletRows) -> VerletRows:
    """The rows of a fresh build (rows.grid) stored back to back; cand is enlarged (with an
    eighth to spare, so that a growing flow does not reallocate at every build) when needed."""
    ncand = rows.ncand
    start = rows.start
    n = ncand.shape[0]
    for i in range(n):
        start[i + 1] = start[i] + ncand[i]
    cand = rows.cand
    if start[n] + LANES > cand.shape[0]:  # LANES slots to spare for the padded loops
        cand = np.empty(start[n] + start[n] // 8 + 64, INDEX)
    _pack_rows(rows.grid, ncand, start, cand)
    return VerletRows(cand, ncand, start, rows.xref, rows.grid, rows.dist)


@njit(cache=True, inline="always")
def _top_two(first: float, second: float, d2: float) -> tuple[float, float]:
    # the largest two values with d2 among them; a nan (rows never built) goes to the top
    if not d2 <= second:
        if not d2 <= first:
            return d2, first
        return first, d2
    return first, second


@njit(cache=True, parallel=True)
def largest_two_displacements(x: np.ndarray, xref: np.ndarray, n_fluid: int
                              ) -> tuple[float, float]:
    """The largest and second largest squared displacement [m^2] of the fluid particles
    from xref (nan when never built), each block of particles in parallel and the blocks'
    two largest merged after (solver.particle_loops: the same two values as a serial scan)."""
    nb = n_blocks(n_fluid)
    tops = np.zeros((nb, 2))
    for b in prange(nb):
        first = 0.0
        second = 0.0
        for i in range(b * ROW_BLOCK, block_end(b, n_fluid)):
            d2 = (x[i, 0] - xref[i, 0]) ** 2 + (x[i, 1] - xref[i, 1]) ** 2
            first, second = _top_two(first, second, d2)
        tops[b, 0] = first
        tops[b, 1] = second
    first = 0.0
    second = 0.0
    for b in range(nb):
        first, second = _top_two(first, second, tops[b, 0])
        first, second = _top_two(first, second, tops[b, 1])
    return first, second


largest_two_displacements_serial = serial_twin(largest_two_displacements)


@njit(cache=True)
def refresh_verlet_rows(x: np.ndarray, n_fluid: int, support: float, skin: float,
                        rows: VerletRows, threaded: bool = True) -> VerletRows:
    """(Re)build the candidate rows (radius support + skin [m]) when the two largest
    displacements of fluid particles since the last build add up to the skin: a pair's
    distance changes by at most the sum of its two displacements, so the rows always hold
    every pair closer than the support. (Twice the largest, the usual test, rebuilt random
    layouts twice as often: their fastest particle sits alone in a lid corner.) Returns the
    rows, enlarged when a row outgrew them. Walls never move. ``threaded``: the displacement
    scan on Numba's threads, else its serial twin (solver.particle_loops; the same values)."""
    if threaded:
        first, second = largest_two_displacements(x, rows.xref, n_fluid)
    else:
        first, second = largest_two_displacements_serial(x, rows.xref, n_fluid)
    if math.sqrt(first) + math.sqrt(second) < skin:
        return rows
    nt = x.shape[0]
    lo = 0.0
    hi = 0.0
    for i in range(nt):
        lo = min(lo, x[i, 0], x[i, 1])
        hi = max(hi, x[i, 0], x[i, 1])
    radius = support + skin
    need = find_neighbours_into(x, radius, lo, hi, rows.grid, rows.dist, rows.ncand)
    if need > rows.grid.shape[1]:
        rows = new_verlet_rows(nt, need + 8)  # _back_to_back sizes its cand
        find_neighbours_into(x, radius, lo, hi, rows.grid, rows.dist, rows.ncand)
    rows.xref[:, :] = x
    return _back_to_back(rows)
