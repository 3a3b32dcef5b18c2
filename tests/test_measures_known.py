"""Every measure the verdicts read, on fields with a known answer (docs/postprocessing.md,
"Noise of a particle band", "Errors on the grid", "Metrics", "Every stored instant", "The three
masks", "Steadiness").

The centreline noise, its floor and the bias come from a run built so that the least-squares
fit's residual is known in closed form: on three lattice rows t = -1, 0, 1 around the line, a
term c (t^2 - 2/3) sums to zero over the rows and so does t (t^2 - 2/3), so it is orthogonal to
every column P_k(s) and t P_k(s) of the fit and stays whole in the residual, while anything of
the form a(s) + t b(s) with deg a <= 8, deg b <= 4 is fitted exactly.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from doc_sections import check_citations
from numpy.polynomial import legendre

from sphcore.cavity.layouts import regular_layout
from sphcore.cavity.walls import line_walls
from sphcore.files.runs import RunData
from sphcore.post import study_tables
from sphcore.post.case_fields import CaseFields
from sphcore.post.centrelines import Band, Profile, band_noise, particle_band
from sphcore.post.config import PostConfig
from sphcore.post.fields import compute_case
from sphcore.post.metrics import case_metrics, kinetic_energy_change
from sphcore.post.study_measures import common_mask, lid_corner_mask, masked_rms, steadiness
from sphcore.post.verdicts import PRIMARY_ERROR
from sphcore.schemes.paper.params import PaperParams


def test_every_rule_and_its_tests_cite_the_same_section():
    """Each class below names a heading of docs/postprocessing.md; its docstring and the
    docstring of every rule it pins cite that heading by name."""
    import sys

    assert check_citations(sys.modules[__name__]) >= 7


def P(k, c):
    """Legendre polynomial P_k at s = 2c - 1."""
    return legendre.legval(2.0 * np.asarray(c) - 1.0, [0.0] * k + [1.0])


# --------------------------------------------------------------------------------------------
# noise, noise floor, bias


N = 21  # odd: lattice rows at t = -1, 0, 1 around each centre line
KAPPA = 0.004  # reference's curvature across the band: kappa t^2
DELTA = 0.002  # the particles' scatter: delta_j (t^2 - 2/3), delta_j = +-DELTA by column


def smooth(c):
    """The along-line profile a(s): degree 8, so a degree-7 fit would leave a residual."""
    return 0.1 * P(8, c) + 0.05 * P(1, c)


def across(c):
    """The across-band slope b(s): degree 4, so a degree-3 cross term would leave a residual."""
    return 0.02 * P(4, c) + 0.01


def solver_bias(c):
    """What the particles carry beyond the reference, smooth along the line (degree 3)."""
    return 0.003 * P(3, c) + 0.001


def scatter(c):
    """+-DELTA alternating by lattice column (sin(21 pi c) = (-1)^j at c = (j + 1/2)/21)."""
    return DELTA * np.sin(N * np.pi * np.asarray(c))


def reference(points):
    """u/U, v/U: a(s) + t b(s) + kappa t^2 along each centre line, t = offset / Delta."""
    x, y = points[:, 0], points[:, 1]
    tx, ty = (x - 0.5) * N, (y - 0.5) * N
    return np.column_stack([smooth(y) + tx * across(y) + KAPPA * tx**2,
                            smooth(x) + ty * across(x) + KAPPA * ty**2])


def band_run() -> RunData:
    """A 21 x 21 regular lattice whose particles carry reference + bias + scatter."""
    p = PaperParams()
    length, speed = p.length, p.lid_speed
    x = regular_layout(N, length)
    xl = x / length
    tx, ty = (xl[:, 0] - 0.5) * N, (xl[:, 1] - 0.5) * N
    ref = reference(xl)
    v = speed * np.column_stack([
        ref[:, 0] + solver_bias(xl[:, 1]) + scatter(xl[:, 1]) * (tx**2 - 2 / 3),
        ref[:, 1] + solver_bias(xl[:, 0]) + scatter(xl[:, 0]) * (ty**2 - 2 / 3)])
    wx, _ = line_walls(N, length, speed)
    mass = p.rho0 * (length / N) ** 2
    attrs = {"scheme": "paper", "case_id": "regular_21", "distribution": "regular", "n": N,
             "seed": 1,
             "relaxed": False, "status": "complete", "dt": p.dt, "steps": 10, "steps_done": 10,
             "spacing": length / N, "h": length / N, "particle_mass": mass,
             "params": json.dumps(p.to_dict()), "wall_seconds": 1.0,
             "particle_steps_per_second": 1.0}
    final = {"x": x, "v": v, "rho": np.full(N * N, p.rho0), "p": np.zeros(N * N),
             "e": np.zeros(N * N)}
    history = {"time": np.arange(1, 11) * p.dt, "kinetic_energy": np.linspace(0.9, 1.0, 10),
               "min_distance": np.full(10, length / N)}
    return RunData(attrs, x.copy(), np.zeros_like(x), wx, speed * reference(wx / length),
                   final, history, {})


@pytest.fixture(scope="module")
def band_fields():
    cfg = PostConfig(grid_n=10, profile_points=11, band_halfwidth=1.0)
    return compute_case(band_run(), reference, cfg)


# the band: 21 columns c_j = (j + 1/2)/21 (j = 0..20) x rows t = -1, 0, 1; the fit has
# p = (8 + 1) + (4 + 1) = 14 coefficients, N - p = 63 - 14 = 49
COLUMNS = (np.arange(N) + 0.5) / N
MEAN_T2 = 2 / 3  # mean of t^2 over t = -1, 0, 1; sum_t (t^2 - 2/3)^2 = 1/9 + 4/9 + 1/9 = 2/3


class TestNoiseOfABand:
    """docs/postprocessing.md, "Noise of a particle band": the noise is sqrt(SSR / (N - p)) of
    the least-squares fit sum_{k<=8} a_k P_k(s) + t sum_{k<=4} b_k P_k(s), the model shrinking
    (cross degree first) while N - p < 3; the floor is the same fit applied to the reference at
    the band's particles."""

    section = "Noise of a particle band"
    rules = (band_noise, compute_case)

    def test_noise_of_a_band_with_a_known_residual(self):
        """Ten columns x three rows; value a(s) + t b(s) + e_j (t^2 - 2/3): the fit returns
        a(s) + t b(s) exactly and SSR = sum_j e_j^2 * 2/3, N - p = 30 - 14 = 16."""
        c = np.repeat((np.arange(10) + 0.5) / 10, 3)
        t = np.tile([-1.0, 0.0, 1.0], 10)
        e = np.repeat([0.001, -0.003, 0.002, 0.0, 0.004, -0.001, 0.002, 0.003, -0.002, 0.001],
                      3)
        profile = smooth(c) + t * across(c)
        fit = band_noise(c, profile + e * (t**2 - 2 / 3), t)
        ssr = float(np.sum(e[::3] ** 2) * 2 / 3)
        assert (fit.n_points, fit.n_params) == (30, 14)
        assert fit.noise == pytest.approx(math.sqrt(ssr / 16), rel=1e-9)
        np.testing.assert_allclose(fit.fitted, profile, rtol=0, atol=1e-12)

    def test_a_small_band_lowers_the_cross_degree_first(self):
        """16 points: p = 14 leaves 2 < 3, so the cross degree drops to 3 (p = 13) and
        a(s) + t s^3 is still fitted exactly. 12 points: the cross term goes entirely (p = 9,
        degree 8 kept), and a degree-8 profile is fitted exactly; lowering the along-line
        degree first would leave P_8 in the residual."""
        c16 = (np.arange(16) + 0.5) / 16
        t16 = np.where(np.arange(16) % 2, 0.5, -0.5)
        fit = band_noise(c16, smooth(c16) + t16 * P(3, c16), t16)
        assert fit.n_params == 13 and fit.noise < 1e-12
        c12 = (np.arange(12) + 0.5) / 12
        t12 = np.where(np.arange(12) % 2, 0.5, -0.5)
        fit = band_noise(c12, smooth(c12), t12)
        assert fit.n_params == 9 and fit.noise < 1e-12

    def test_noise_and_floor_of_a_run_with_a_known_answer(self, band_fields):
        """The particles carry reference + bias + delta_j (t^2 - 2/3): the residual of their
        fit is (kappa + delta_j)(t^2 - 2/3), so noise^2 = sum_j (kappa + delta_j)^2 * 2/3 / 49;
        the reference alone leaves kappa (t^2 - 2/3): floor^2 = 21 kappa^2 * 2/3 / 49."""
        noise = math.sqrt(np.sum((KAPPA + scatter(COLUMNS)) ** 2) * MEAN_T2 / 49)
        floor = math.sqrt(N * KAPPA**2 * MEAN_T2 / 49)
        assert floor == pytest.approx(KAPPA * math.sqrt(2 / 7))
        m = case_metrics(band_fields)
        for line in ("v_horizontal", "u_vertical"):
            prof = band_fields.profiles[line]
            assert prof.band.value.size == 3 * N and prof.band_params == 14
            assert prof.noise == pytest.approx(noise, rel=1e-7)
            assert prof.noise_floor == pytest.approx(floor, rel=1e-7)
            assert m[f"{line}_noise_over_U"] == pytest.approx(noise, rel=1e-7)
            assert m[f"{line}_noise_floor_over_U"] == pytest.approx(floor, rel=1e-7)
            assert (m[f"{line}_band_points"], m[f"{line}_noise_params"]) == (3 * N, 14)
        assert m["profile_noise_over_U"] == pytest.approx(noise, rel=1e-7)


class TestCentrelineProfiles:
    """docs/postprocessing.md, "Centreline profiles": the band holds the fluid particles whose
    perpendicular distance from the line is at most band_halfwidth * Delta, inclusive."""

    section = "Centreline profiles"
    rules = (particle_band,)

    def test_rows_at_exactly_the_half_width_are_in(self):
        """Odd n, half-width 1: the rows at t = -1, 0, 1 (21 particles each) are in, t = +-2
        out; offsets are (coordinate - 1/2) / Delta, positive above / right of the line."""
        x = regular_layout(N, 1.0)
        for line in ("v_horizontal", "u_vertical"):
            # the "velocities" are the positions: the band's value is the perpendicular
            # coordinate (v = y on the horizontal line, u = x on the vertical one)
            band = particle_band(x, x, line, 1.0 / N, 1.0)
            assert band.value.size == 3 * N
            np.testing.assert_allclose(np.sort(np.unique(band.offset.round(9))), [-1, 0, 1])
            np.testing.assert_allclose(band.value, 0.5 + band.offset / N, atol=1e-12)
            assert np.all(np.diff(band.coordinate) >= 0)


class TestBias:
    """docs/postprocessing.md, "Every stored instant": the bias is the RMS over the band of
    (smooth fit - reference), the solver's systematic error with the scatter taken out."""

    section = "Every stored instant"
    rules = (compute_case, case_metrics)

    def test_bias_of_a_run_with_a_known_answer(self, band_fields):
        """The particles' fit is reference's fit + bias(s) = a + t b + kappa 2/3 + bias(s), so
        fit - reference = bias(s) - kappa (t^2 - 2/3), whose mean square over the band is
        mean_j bias_j^2 + kappa^2 * 2/9 (the cross term sums to zero over t)."""
        bias = math.sqrt(np.mean(solver_bias(COLUMNS) ** 2) + KAPPA**2 * 2 / 9)
        m = case_metrics(band_fields)
        for line in ("v_horizontal", "u_vertical"):
            assert band_fields.profiles[line].bias == pytest.approx(bias, rel=1e-7)
            assert m[f"{line}_bias_over_U"] == pytest.approx(bias, rel=1e-7)
        assert m["profile_bias_over_U"] == pytest.approx(bias, rel=1e-7)


# --------------------------------------------------------------------------------------------
# errors on the grid and the metrics


# a 3 x 3 grid, point k = 3 iy + ix: (reference (u, v), SPH (u, v), kernel sum S)
POINTS = [
    ((0.6, 0.8), (0.8, 0.6), 1.0),     # same speed, other direction: e_abs 0, e_vec sqrt(.08)
    ((0.0, 0.5), (0.0, 0.75), 1.0),    # e_abs .25, e_vec .25, e_rel .5
    ((0.3, 0.4), (0.0, 0.0), 1.0),     # e_abs .5, e_vec .5, e_rel 1
    ((0.01, 0.0), (0.02, 0.0), 1.0),   # |u_ref| = rel_floor: kept for e_rel (1); e_abs .01
    ((1.0, 0.0), (5.0, 0.0), 0.4),     # S < kernel_sum_min: masked everywhere
    ((0.0, -1.0), (0.0, -1.5), 1.0),   # e_abs .5, e_vec .5, e_rel .5
    ((0.005, 0.0), (0.105, 0.0), 1.0),  # |u_ref| < rel_floor: e_abs .1, no e_rel
    ((0.0, 0.25), (0.0, 0.25), 0.5),   # S = kernel_sum_min: valid; all 0
    ((0.25, 0.0), (0.0, 0.25), 1.0),   # same speed: e_abs 0, e_vec sqrt(.125)
]


def grid_fields() -> CaseFields:
    ref = np.array([p[0] for p in POINTS]).reshape(3, 3, 2)
    sph = np.array([p[1] for p in POINTS]).reshape(3, 3, 2)
    ksum = np.array([p[2] for p in POINTS]).reshape(3, 3)
    band = Band(np.linspace(0, 1, 6), np.zeros(6), np.zeros(6))

    def profile(diff, noise, bias):
        ref_line = np.array([0.0, 0.1, 0.2, 0.1, 0.0])
        return Profile(coordinate=np.linspace(0, 1, 5), interpolated=ref_line + diff,
                       reference=ref_line, kernel_sum=np.ones(5), band=band, noise=noise,
                       noise_floor=0.0005, band_params=5, bias=bias)

    # the wall points (first, last) carry errors of 10 and 7 that must not count; one
    # interior point is masked (NaN)
    profiles = {"v_horizontal": profile(np.array([10.0, 0.03, np.nan, -0.04, 10.0]), 0.002,
                                        0.001),
                "u_vertical": profile(np.array([-7.0, 0.01, 0.01, 0.01, 7.0]), 0.004, 0.003)}
    time = 0.1 * np.arange(1, 31)  # 0.1 .. 3 s
    meta = {"scheme": "paper", "case_id": "c", "distribution": "regular", "n": 3, "seed": 1,
            "relaxed": False, "start": "layout", "length": 1e-3, "lid_speed": 1e-3,
            "rho0": 1000.0, "spacing": 1e-3 / 3, "steps_done": 30, "dt": 0.1,
            "averaged_steps": [30], "wall_seconds": 1.0, "particle_steps_per_second": 1.0,
            "status": "complete"}
    return CaseFields(
        meta=meta, config=PostConfig(grid_n=3), grid=(np.arange(3) + 0.5) / 3, sph=sph,
        ref=ref, kernel_sum=ksum, profiles=profiles, initial_x=np.zeros((3, 2)),
        final_x=np.array([[0.1, 0.1], [0.1, 0.2], [0.5, 0.5]]),
        final_v=np.array([[0.3, 0.4], [0.0, 0.2], [1.0, 0.0]]), walls_x=np.zeros((0, 2)),
        history={"time": time, "kinetic_energy": 1e-10 * (1 + time**2 / 9),
                 "min_distance": np.array([5e-5, 2e-5, 4e-5])})


class TestErrorsOnTheGrid:
    """docs/postprocessing.md, "Errors on the grid": e_abs = | |u_SPH| - |u_ref| | / U and
    e_rel = e_abs / |u_ref|, NaN where S < kernel_sum_min, e_rel also where |u_ref| <
    rel_floor U."""

    section = "Errors on the grid"
    rules = (CaseFields.valid, CaseFields.rel_valid, CaseFields.e_abs, CaseFields.e_rel)

    def test_errors_and_masks_point_by_point(self):
        f = grid_fields()
        nan = math.nan
        np.testing.assert_allclose(f.e_abs.ravel(), [0, .25, .5, .01, nan, .5, .1, 0, 0],
                                   atol=1e-15)
        np.testing.assert_allclose(f.e_rel.ravel(), [0, .5, 1, 1, nan, .5, nan, 0, 0],
                                   atol=1e-13)
        assert f.valid.ravel().tolist() == [True] * 4 + [False] + [True] * 4


class TestMetrics:
    """docs/postprocessing.md, "Metrics": RMS / max of e_abs over the unmasked points, RMS of
    e_rel over its points, RMS of |u_SPH - u_ref|, the centreline RMS over the unmasked interior
    points (walls out), the means over the two lines, the kinetic energy over rho0 U^2 L^2 / 2,
    the smallest distances over Delta, the masked share."""

    section = "Metrics"
    rules = (case_metrics,)

    def test_metrics_of_the_hand_made_grid(self):
        m = case_metrics(grid_fields())
        # e_abs over the 8 valid points: .25^2 + .5^2 + .01^2 + .5^2 + .1^2 = .5726
        assert m["rms_abs_error_over_U"] == pytest.approx(math.sqrt(0.5726 / 8))
        assert m["max_abs_error_over_U"] == pytest.approx(0.5)
        # e_vec: .08 + .0625 + .25 + .0001 + .25 + .01 + 0 + .125 = .7776
        assert m["rms_vector_error_over_U"] == pytest.approx(math.sqrt(0.7776 / 8))
        # e_rel over the 7 points with S and |u_ref| high enough: .25 + 1 + 1 + .25 = 2.5
        assert m["rms_rel_error"] == pytest.approx(math.sqrt(2.5 / 7))
        assert m["masked_fraction"] == pytest.approx(1 / 9)
        # centrelines: interior finite points only: (.03, -.04) and (.01, .01, .01)
        v_rms, u_rms = math.sqrt((0.03**2 + 0.04**2) / 2), 0.01
        assert m["v_horizontal_rms_error_over_U"] == pytest.approx(v_rms)
        assert m["u_vertical_rms_error_over_U"] == pytest.approx(u_rms)
        assert m["profile_rms_error_over_U"] == pytest.approx((v_rms + u_rms) / 2)
        assert m["profile_noise_over_U"] == pytest.approx(0.003)
        assert m["profile_bias_over_U"] == pytest.approx(0.002)
        # KE(end) = 2e-10 J/m over 0.5 * 1000 * (1e-3)^2 * (1e-3)^2 = 5e-10
        assert m["final_kinetic_energy_over_KE_lid"] == pytest.approx(0.4)
        # smallest fluid distance 0.1 L over Delta = L/3; history 2e-5 m over (1e-3/3) m
        assert m["min_distance_over_spacing"] == pytest.approx(0.3)
        assert m["history_min_distance_over_spacing"] == pytest.approx(0.06)
        assert m["max_speed_over_U"] == pytest.approx(1.0)


class TestEveryStoredInstant:
    """docs/postprocessing.md, "Every stored instant": l1 is the mean of e_abs over the mask;
    the common measures are the RMS of e_abs over the common mask, and over it without the
    points within corner_radius of a lid corner (0, 1), (1, 1)."""

    section = "Every stored instant"
    rules = (case_metrics, lid_corner_mask, masked_rms, study_tables.add_common_mask_measures)

    def test_l1_of_the_hand_made_grid(self):
        # (.25 + .5 + .01 + .5 + .1) / 8 valid points
        assert case_metrics(grid_fields())["l1_abs_error_over_U"] == pytest.approx(1.36 / 8)

    def test_lid_corners_on_the_grid(self):
        """5 x 5 cells at 0.1 .. 0.9, radius 0.2: only [iy 4, ix 0] (0.1, 0.9) and [4, 4]
        (0.9, 0.9) lie within (0.14 L); the next nearest are 0.32 L away."""
        away = lid_corner_mask((np.arange(5) + 0.5) / 5, 0.2)
        assert sorted(zip(*np.nonzero(~away), strict=True)) == [(4, 0), (4, 4)]
        assert masked_rms(np.array([3.0, 4.0, np.nan, 100.0]),
                          np.array([True, True, True, False])) == pytest.approx(
                              math.sqrt(12.5))


def common_grids():
    """Four cases on a 5 x 5 grid, their Shepard-sum masks and e_abs per instant: complete
    paper a (instants 1, 2), paper b (1, 2), tvf c (1), and a diverged paper d."""
    def state(instant, invalid):
        valid = np.ones((5, 5), dtype=bool)
        for ij in invalid:
            valid[ij] = False
        e = np.full((5, 5), 0.5)
        e[4, 0] = e[4, 4] = 3.0  # the lid corners
        e[0, 4] = e[0, 0] = 2.0  # the bottom corners
        e[2, 2] = e[1, 3] = e[3, 1] = 9.0  # valid in some states only
        e = np.where(valid, e, np.nan)
        return {"step": instant, "time_s": 0.1 * instant, "instant": instant, "e_abs": e,
                "e_vec": e, "valid": valid.astype(np.uint8)}

    return {"a": (("paper", "a"), [state(1, [(0, 0)]), state(2, [(2, 2)])]),
            "b": (("paper", "b"), [state(1, [(1, 3)]), state(2, [])]),
            "c": (("tvf", "c"), [state(1, [(3, 1)])]),
            "d": (("paper", "d"), [state(1, [(i, j) for i in range(3) for j in range(5)])])}


class TestTheThreeMasks:
    """docs/postprocessing.md, "The three masks": the common mask is the intersection of the
    Shepard-sum masks of every complete case of one scheme at every instant."""

    section = "The three masks"
    rules = (common_mask, study_tables.add_common_mask_measures)

    def test_common_mask_measures(self, monkeypatch):
        """Invalid somewhere in a complete paper case: [0, 0] (a, 1), [2, 2] (a, 2), [1, 3]
        (b, 1): 22 of 25 points left for paper (the diverged d does not count, nor tvf's c,
        whose own mask lacks [3, 1] only). Over paper's e_abs is 3 at the two lid corners, 2
        at [0, 4], 9 at [3, 1] (valid in every paper case) and 0.5 at the 18 others: RMS
        sqrt(107.5 / 22); without the lid corners (radius 0.2): sqrt((4 + 81 + 4.5) / 20)."""
        grids = common_grids()
        monkeypatch.setattr(study_tables, "read_series", lambda path: grids[path])
        series = pd.DataFrame(
            [{"scheme": s, "case_id": c, "instant": k, "status": st}
             for s, c, ks, st in (("paper", "a", (1, 2), "complete"),
                                  ("paper", "b", (1, 2), "complete"),
                                  ("tvf", "c", (1,), "complete"),
                                  ("paper", "d", (1,), "diverged")) for k in ks])
        out, share = study_tables.add_common_mask_measures(series, list(grids),
                                                           PostConfig(corner_radius=0.2))
        assert share == {"paper": pytest.approx(22 / 25), "tvf": pytest.approx(24 / 25)}
        done = out[out["case_id"].isin(["a", "b"])]
        assert len(done) == 4
        np.testing.assert_allclose(done[PRIMARY_ERROR], math.sqrt(107.5 / 22))
        np.testing.assert_allclose(done["common_rms_error_no_lid_corners_over_U"],
                                   math.sqrt((4 + 81 + 4.5) / 20))
        # tvf's c on its own mask (all but [3, 1]): lid corners 3, [0, 4] and [0, 0] 2,
        # [2, 2] and [1, 3] 9, 18 points 0.5
        c = out[out["case_id"] == "c"]
        np.testing.assert_allclose(c[PRIMARY_ERROR], math.sqrt((18 + 8 + 162 + 4.5) / 24))
        m = [g["valid"] for key in "ab" for g in grids[key][1]]
        assert int(common_mask(m).sum()) == 22


# --------------------------------------------------------------------------------------------
# steadiness


def steadiness_series():
    """Instants at t = 0.1 .. 1.0 s (2/3 t_end is nearest 0.7 s), rows listed last first;
    the primary error 0.3 except at 0.6 and 0.8 s (0.5, decoys next to 0.7 s) and at 0.7 s and
    the end, which each run sets."""
    ends = {"steady": (0.100, 0.104), "falling": (0.110, 0.100), "ke_moves": (0.1, 0.1),
            "no_ke": (0.1, 0.1), "at_tolerance": (0.9375, 1.0)}
    rows = []
    for case, (at_07, at_end) in ends.items():
        for k in range(10, 0, -1):
            t = round(0.1 * k, 10)
            e = {0.6: 0.5, 0.7: at_07, 0.8: 0.5, 1.0: at_end}.get(t, 0.3)
            rows.append({"scheme": "paper", "case_id": case, "time_s": t, PRIMARY_ERROR: e})
    return pd.DataFrame(rows)


class TestSteadiness:
    """docs/postprocessing.md, "Steadiness": the change of the primary error and of the
    kinetic energy from 2/3 t_end to the end, over the end value; steady when both are below
    steady_tolerance in magnitude."""

    section = "Steadiness"
    rules = (steadiness, kinetic_energy_change, study_tables.final_metrics)

    def test_steadiness_of_known_series(self):
        ke = {("paper", "steady"): 0.01, ("paper", "falling"): 0.0,
              ("paper", "ke_moves"): -0.07, ("paper", "at_tolerance"): 0.0}
        out = steadiness(steadiness_series(), ke, 0.0625).set_index("case_id")
        change = out["error_change_last_third"]
        assert change["steady"] == pytest.approx((0.104 - 0.100) / 0.104)
        assert change["falling"] == pytest.approx((0.100 - 0.110) / 0.100)  # -10 %
        assert change["at_tolerance"] == 0.0625  # (1 - 0.9375) / 1, exactly the tolerance
        assert out["steady"].to_dict() == {"steady": True, "falling": False,
                                           "ke_moves": False, "no_ke": False,
                                           "at_tolerance": False}
        assert math.isnan(out.loc["no_ke", "kinetic_energy_change_last_third"])

    def test_kinetic_energy_change_over_the_last_third(self):
        """KE = 1 + t^2/9 at t = 0.1 .. 3 s: (KE(3) - KE(2)) / KE(3) = (2 - 13/9) / 2 = 5/18,
        as case_metrics reports it."""
        t = 0.1 * np.arange(1, 31)
        assert kinetic_energy_change(t, 1 + t**2 / 9, 1 / 3) == pytest.approx(5 / 18)
        assert case_metrics(grid_fields())["kinetic_energy_change_last_third"] == \
            pytest.approx(5 / 18)

    def test_the_metrics_table_judges_on_the_kinetic_energy_change(self):
        """final_metrics: the KE change of metrics.json (not the last-10 % drift) and the
        error change of the series decide ``steady``."""
        ids = {"distribution": "regular", "n": 40, "seed": 1, "relaxed": False,
               "start": "layout"}
        met = pd.DataFrame([
            {"scheme": "paper", "case_id": "steady", **ids,
             "kinetic_energy_change_last_third": 0.01, "kinetic_energy_drift_last10pct": 0.5},
            {"scheme": "paper", "case_id": "falling", **ids,
             "kinetic_energy_change_last_third": 0.5, "kinetic_energy_drift_last10pct": 0.0}])
        series = steadiness_series()
        series = series[series["case_id"].isin(["steady", "falling"])]
        series = series.assign(instant=(series["time_s"] * 10).round().astype(int),
                               common_rms_error_no_lid_corners_over_U=0.0)
        out = study_tables.final_metrics(met, series, PostConfig()).set_index("case_id")
        assert out["steady"].to_dict() == {"steady": True, "falling": False}
        assert out.loc["steady", PRIMARY_ERROR] == 0.104  # the last instant's
        assert out.loc["steady", "error_change_last_third"] == pytest.approx(0.004 / 0.104)
