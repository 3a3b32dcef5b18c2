"""Cell-linked-list neighbour search equals brute force (strict r < radius)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphcore.cavity.case import initial_particles
from sphcore.params import CaseSpec
from sphcore.records import FAIL_NONE, HISTORY_FIELDS
from sphcore.schemes import get_scheme
from sphcore.schemes.paper.params import PaperParams
from sphcore.schemes.tvf.params import TVFParams
from sphcore.solver.neighbours import INDEX, find_neighbours_into, new_verlet_rows
from sphcore.solver.row_blocks import LANES


def distances(x: np.ndarray) -> np.ndarray:
    return np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(-1))


def brute_pairs(x: np.ndarray, radius: float) -> set[tuple[int, int]]:
    i, j = np.nonzero(distances(x) < radius)
    return {(a, b) for a, b in zip(i.tolist(), j.tolist(), strict=True) if a != b}


def off_boundary(pairs: set[tuple[int, int]], x: np.ndarray, radius: float) -> set:
    """Pairs not within round-off of r = radius: on a lattice with radius = 2d, pairs exactly
    2d apart pass or fail the strict test depending on the last bit (and carry zero weight)."""
    d = distances(x)
    return {(i, j) for i, j in pairs if abs(d[i, j] - radius) > 1e-12 * radius}


def cell_pairs(x: np.ndarray, radius: float) -> set[tuple[int, int]]:
    """The cell-list pairs as the solver obtains them: find_neighbours_into with preallocated
    rows, enlarged to the returned need and searched again while a row overflowed."""
    lo, hi = float(x.min()), float(x.max())
    n = x.shape[0]
    cap = 4
    while True:
        nbr = np.empty((n, cap), INDEX)
        dist = np.empty((n, cap))
        cnt = np.zeros(n, np.int64)
        need = find_neighbours_into(x, radius, lo, hi, nbr, dist, cnt)
        assert need == (cnt.max() if n else 0)
        if need <= cap:
            break
        cap = int(need)
    out = set()
    for i in range(x.shape[0]):
        row = nbr[i, : cnt[i]]
        assert np.all(np.diff(row) > 0), "rows are sorted by index with no duplicates"
        np.testing.assert_allclose(dist[i, : cnt[i]], np.hypot(*(x[i] - x[row]).T), rtol=1e-14,
                                   atol=1e-300)
        out |= {(i, int(j)) for j in row}
    return out


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 300), seed=st.integers(0, 2**31 - 1),
       radius=st.floats(0.01, 0.4))
def test_random_sets_match_brute_force(n: int, seed: int, radius: float) -> None:
    x = np.random.default_rng(seed).uniform(0, 1, size=(n, 2))
    assert cell_pairs(x, radius) == brute_pairs(x, radius)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 20), seed=st.integers(0, 2**31 - 1), jitter=st.floats(0, 0.49))
def test_jittered_lattices_match_brute_force(n: int, seed: int, jitter: float) -> None:
    d = 1.0 / n
    c = (np.arange(n) + 0.5) * d
    xx, yy = np.meshgrid(c, c)
    x = np.column_stack([xx.ravel(), yy.ravel()])
    x += np.random.default_rng(seed).uniform(-jitter * d, jitter * d, size=x.shape)
    radius = 2 * d  # the solver's support: lattice pairs sit exactly on the boundary
    got, want = cell_pairs(x, radius), brute_pairs(x, radius)
    assert off_boundary(got, x, radius) == off_boundary(want, x, radius)
    assert got <= brute_pairs(x, radius * (1 + 1e-12))  # nothing beyond round-off of 2d


def test_coincident_particles_are_neighbours() -> None:
    x = np.array([[0.5, 0.5], [0.5, 0.5], [0.9, 0.9]])
    assert cell_pairs(x, 0.1) == {(0, 1), (1, 0)}


# --- the solver's Verlet bookkeeping over a run long enough to rebuild ------------------------
#
# The schemes keep Verlet candidate rows (radius support + 0.15h) and must rebuild them once the
# two largest displacements add up to 0.15h; whatever the bookkeeping, the pairs each evaluation
# sums over are by definition every pair closer than the support at that evaluation's positions.


def _stepper(scheme_name: str, n: int = 20, seed: int = 3):
    params = PaperParams() if scheme_name == "paper" else TVFParams()
    scheme = get_scheme(scheme_name)
    parts = initial_particles(CaseSpec("random", n, seed=seed), params)
    return scheme, scheme.Stepper(parts, params), parts


def _advance(stepper, first: bool, nsteps: int) -> None:
    hist = np.full((nsteps, len(HISTORY_FIELDS)), np.nan)
    done, code, _ = stepper.advance(first, nsteps, hist)
    assert (done, code) == (nsteps, FAIL_NONE)


def _used_pairs(stepper) -> set[tuple[int, int]]:
    nbr, cnt, start = stepper.pairs.nbr, stepper.pairs.cnt, stepper.rows.start
    out = set()
    for i in range(cnt.shape[0]):
        row = nbr[start[i] : start[i] + cnt[i]]
        assert np.all(np.diff(row) > 0), f"row {i} is not ascending without duplicates"
        out |= {(i, int(j)) for j in row}
    return out


@pytest.mark.parametrize("scheme_name, steps, support", [("paper", 1000, 2.0), ("tvf", 50, 3.0)])
def test_scheme_sums_over_exactly_the_pairs_within_the_support_after_particles_moved(
        scheme_name: str, steps: int, support: float) -> None:
    """A random 20^2 layout run until particles have moved far beyond the skin = 0.15h that
    forces a rebuild (paper: 1000 steps of 2e-5 s, the background pressure spreads the random
    layout, max displacement 0.66h; tvf: 50 auto steps, the violent random start moves them
    2.3h): the pairs of the last evaluation are every pair with r < support at its positions."""
    _, stepper, parts = _stepper(scheme_name)
    x_start = parts.x.copy()
    if scheme_name == "paper":
        # the paper scheme evaluates at x^k at the start of step k+1: keep those positions
        _advance(stepper, True, steps - 1)
        x_eval = parts.x.copy()
        _advance(stepper, False, 1)
    else:
        # tvf evaluates at the end of each step, at the positions it leaves
        _advance(stepper, True, steps)
        x_eval = parts.x.copy()
    h = parts.h
    moved = np.linalg.norm(x_eval - x_start, axis=1).max()
    assert moved > 4 * 0.15 * h, "the run must be long enough to need several rebuilds"
    radius = support * h
    want = brute_pairs(x_eval, radius)
    # docs/schemes/tvf.md: a pair at r = 0 contributes nothing (none here anyway)
    if scheme_name == "tvf":
        r = distances(x_eval)
        want = {(i, j) for i, j in want if r[i, j] > 0}
    got = _used_pairs(stepper)
    # wall-wall pairs sit on a lattice, some exactly at r = support: not counted either way
    got_c, want_c = off_boundary(got, x_eval, radius), off_boundary(want, x_eval, radius)
    missing, extra = want_c - got_c, got_c - want_c
    assert not missing and not extra, (
        f"{len(missing)} pairs with r < {support:g}h missing from the scheme's rows, "
        f"{len(extra)} spurious (e.g. {sorted(missing)[:3]} / {sorted(extra)[:3]})")


@pytest.mark.parametrize("scheme_name, steps", [("paper", 1000), ("tvf", 50)])
def test_run_equals_the_same_run_with_rows_rebuilt_every_step(scheme_name: str,
                                                              steps: int) -> None:
    """When the candidate rows are rebuilt does not change which pairs are summed, nor their
    order (ascending j), so a run must equal, bit for bit, the same run in which the rows are
    thrown away before every step (a fresh, never-built row set always builds)."""
    _, normal, a = _stepper(scheme_name)
    _advance(normal, True, steps)
    _, fresh, b = _stepper(scheme_name)
    for s in range(steps):
        fresh.rows = new_verlet_rows(b.n_total, 32)
        _advance(fresh, s == 0, 1)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.v, b.v)
    np.testing.assert_array_equal(a.rho, b.rho)


def test_rows_are_rebuilt_exactly_when_the_two_largest_displacements_reach_the_skin() -> None:
    """Step by step through a violent tvf random start (20^2): after every evaluation the rows
    hold every pair within the support (brute force), and they were rebuilt at that evaluation
    exactly when the two largest fluid displacements since the previous build summed to at
    least the skin (0.15h): never later (pairs would be missed), never earlier (wasted work);
    and the rows always keep the slots the padded loops read past the last row."""
    scheme, stepper, parts = _stepper("tvf")
    h = parts.h
    skin = 0.15 * h
    nf = parts.n_fluid
    _advance(stepper, True, 1)
    rebuilds = 0
    for _ in range(40):
        xref = stepper.rows.xref[:nf].copy()
        _advance(stepper, False, 1)
        d = np.sort(np.linalg.norm(parts.x[:nf] - xref, axis=1))
        rebuilt = not np.array_equal(stepper.rows.xref[:nf], xref)
        assert rebuilt == (d[-1] + d[-2] >= skin), (d[-1], d[-2], rebuilt)
        rebuilds += rebuilt
        # the padded loops (row_blocks.padded) read up to LANES - 1 slots past the last row
        spare = LANES - 1
        assert stepper.rows.cand.shape[0] >= stepper.rows.start[-1] + spare
        assert stepper.pairs.f.shape[0] >= stepper.rows.start[-1] + spare
        want = {(i, j) for i, j in brute_pairs(parts.x, 3.0 * h)}
        got = _used_pairs(stepper)
        got_c = off_boundary(got, parts.x, 3.0 * h)
        want_c = off_boundary(want, parts.x, 3.0 * h)
        assert got_c == want_c
    assert 3 <= rebuilds < 40, f"{rebuilds} rebuilds: the test must see both outcomes"


@pytest.mark.parametrize("scheme_name", ["paper", "tvf"])
def test_nearest_fluid_neighbour_is_the_brute_force_minimum(scheme_name: str) -> None:
    """Each density pass keeps every fluid particle's nearest fluid neighbour within the
    support (walls and particles beyond the support do not count; tvf, whose pairs need
    0 < r, skips a coincident twin that paper counts at r = 0), inf where there is none. Here:
    a random set of fluid and wall particles; one fluid particle far from all others, one whose
    only neighbour is a wall particle, two fluid particles just beyond the support of each
    other (Verlet candidates, not pairs) and a pair of coincident fluid particles. The minimum
    must be the brute-force one, bit for bit (the same separations, squares and square root)."""
    from sphcore.schemes.paper import equations as pe
    from sphcore.schemes.tvf import equations as te
    from sphcore.solver.neighbours import new_pair_rows, refresh_verlet_rows

    rng = np.random.default_rng(5)
    h = 0.1
    n_fluid, n_wall = 300, 80
    x = np.vstack([rng.uniform(0.0, 1.0, (n_fluid, 2)), rng.uniform(-0.3, 1.3, (n_wall, 2))])
    support = (2.0 if scheme_name == "paper" else 3.0) * h
    skin = (pe.SKIN if scheme_name == "paper" else te.SKIN) * h
    x[7] = (5.0, 5.0)  # no particle within 3h
    x[8], x[-1] = (3.0, 3.0), (3.0 + 0.5 * h, 3.0)  # a wall particle its only neighbour
    x[9], x[10] = (4.0, 4.0), (4.0 + support + 0.5 * skin, 4.0)  # candidates, not pairs
    x[11] = x[12]  # a coincident fluid pair
    nt = x.shape[0]
    rows = refresh_verlet_rows(x, n_fluid, support, skin, new_verlet_rows(nt, 8))
    nbr, cnt, w, f = new_pair_rows(nt, rows.cand.shape[0])
    start, width = rows.start, rows.grid.shape[1]
    dmin = np.full(nt, -1.0)
    if scheme_name == "paper":
        mass = np.full(nt, 1e-3)
        pe.summation_density(x, rows.cand, rows.ncand, start, width, h, n_fluid, mass,
                             mass / 1000.0, 10.0,
                             np.zeros(nt), np.zeros(nt), np.zeros(nt), dmin, nbr, cnt, w, f)
    else:
        te.density_pass(x, rows.cand, rows.ncand, start, width, h, n_fluid, 1e-3, 10.0, 1000.0,
                        np.zeros(nt),
                        np.zeros(nt), np.zeros(nt), dmin, nbr, cnt, w, f)
    fx = x[:n_fluid]
    dx = fx[:, None, 0] - fx[None, :, 0]
    dy = fx[:, None, 1] - fx[None, :, 1]
    r = np.sqrt(dx * dx + dy * dy)
    counts = r < support
    np.fill_diagonal(counts, False)
    if scheme_name == "tvf":
        counts &= r > 0.0
    want = np.where(counts, r, np.inf).min(axis=1)
    assert np.isinf(want[7:11]).all() and (want[11] == 0.0) == (scheme_name == "paper")
    assert rows.ncand[8] == 1 and rows.ncand[9] == rows.ncand[10] == 1
    np.testing.assert_array_equal(dmin[:n_fluid], want)


def _density_pairs(scheme_name: str, stepper, skin: float) -> dict[str, np.ndarray]:
    """The scheme's density pass at the stepper's positions on candidate rows of radius
    support + ``skin`` h: each row's pairs (j, W, F in row order) and the densities."""
    from sphcore.schemes.paper import equations as paper_equations
    from sphcore.schemes.tvf import equations as tvf_equations
    from sphcore.solver.neighbours import new_pair_rows, refresh_verlet_rows, row_width

    s, k_ = stepper.state, stepper.k
    n = s.x.shape[0]
    support = (2.0 if scheme_name == "paper" else 3.0) * k_.h
    rows = refresh_verlet_rows(s.x, k_.n_fluid, support, skin * k_.h, new_verlet_rows(n, 16),
                               False)
    nbr, cnt, w, f = new_pair_rows(n, rows.cand.shape[0])
    rho, p, dmin, vol = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)  # tvf: fluid rho
    width = row_width(rows)
    if scheme_name == "paper":
        vol_old = s.mass / s.rho
        paper_equations.summation_density(s.x, rows.cand, rows.ncand, rows.start, width, k_.h,
                                          k_.n_fluid, s.mass, vol_old, k_.c, rho, p, vol, dmin,
                                          nbr, cnt, w, f)
    else:
        tvf_equations.density_pass(s.x, rows.cand, rows.ncand, rows.start, width, k_.h,
                                   k_.n_fluid, k_.mass, k_.c0, k_.rho0, vol, rho, p, dmin, nbr,
                                   cnt, w, f)
    rows_of = [slice(rows.start[i], rows.start[i] + cnt[i]) for i in range(n)]
    return {"candidates": rows.ncand.copy(), "rho": rho, "dmin": dmin,
            "j": np.concatenate([nbr[r] for r in rows_of]),
            "w": np.concatenate([w[r] for r in rows_of]),
            "f": np.concatenate([f[r] for r in rows_of]), "cnt": cnt.copy()}


@pytest.mark.parametrize("scheme_name, steps", [("paper", 300), ("tvf", 30)])
def test_the_skin_changes_the_candidates_but_not_the_pairs_or_their_order(scheme_name: str,
                                                                          steps: int) -> None:
    """The Verlet skin is a speed setting only (benchmarks/limits.py times it): candidate
    rows of radius support + 0.02h and support + 0.6h, at positions a random start has
    disordered, give the density pass the same pairs in the same order, so the same W, F and
    densities bit for bit, while the rows themselves differ."""
    _, stepper, _ = _stepper(scheme_name)
    _advance(stepper, True, steps)
    tight = _density_pairs(scheme_name, stepper, 0.02)
    wide = _density_pairs(scheme_name, stepper, 0.6)
    assert wide["candidates"].sum() > 1.3 * tight["candidates"].sum()
    for key in ("cnt", "j", "w", "f", "rho", "dmin"):
        np.testing.assert_array_equal(tight[key], wide[key], err_msg=key)
