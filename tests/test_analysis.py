"""Tests of sphcore.post: interpolation, noise measure, metrics, claims, the fields step."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphcore import post as A
from sphcore.cavity.layouts import pseudorandom_layout, random_layout, regular_layout
from sphcore.cavity.walls import line_walls as wall_particles
from sphcore.files.runs import RunData, read_run
from sphcore.params import CaseSpec
from sphcore.post.study_tables import seed_summary
from sphcore.schemes.paper.params import PaperParams


def linear(points: np.ndarray) -> np.ndarray:
    x, y = points[:, 0], points[:, 1]
    return np.column_stack([0.3 + 2.0 * x - y, -1.0 + 0.5 * x + 3.0 * y])


LINEAR_GRAD = 3.0  # largest |derivative| of ``linear`` [1/length]


def cavity_like(points: np.ndarray) -> np.ndarray:
    """A smooth field in units of U: u = 1 on the lid, a vortex-like v."""
    x, y = points[:, 0], points[:, 1]
    u = y**2 * (3.0 - 2.0 * y) * (1.0 - 0.3 * x * (1.0 - x))
    v = 0.2 * np.sin(np.pi * x) * np.sin(np.pi * y)
    return np.column_stack([u, v])


def field_run(n: int, layout: str, field=cavity_like, seed: int = 0) -> RunData:
    """A run whose particles (fluid and wall) carry ``field`` exactly."""
    p = PaperParams()
    length, speed = p.length, p.lid_speed
    rng = np.random.default_rng(seed)
    x = {"regular": lambda: regular_layout(n, length),
         "pseudorandom": lambda: pseudorandom_layout(n, length, 0.3, rng),
         "random": lambda: random_layout(n, length, rng)}[layout]()
    wx, _ = wall_particles(n, length, speed)
    v = speed * field(x / length)
    mass = p.rho0 * (length / n) ** 2
    steps = 10
    attrs = {"scheme": p.scheme, "case_id": f"{layout}_{n}", "distribution": layout, "n": n,
             "seed": 1,
             "relaxed": False, "status": "complete", "dt": p.dt, "steps": steps,
             "steps_done": steps, "spacing": length / n, "h": length / n,
             "particle_mass": mass, "params": json.dumps(p.to_dict()), "wall_seconds": 1.0,
             "particle_steps_per_second": 1.0}
    ke = np.linspace(0.9, 1.0, steps) * 0.5 * mass * float((v**2).sum())
    final = {"x": x, "v": v, "rho": np.full(n * n, p.rho0), "p": np.zeros(n * n),
             "e": np.zeros(n * n)}
    history = {"time": np.arange(1, steps + 1) * p.dt, "kinetic_energy": ke,
               "min_distance": np.full(steps, length / n)}
    return RunData(attrs, x.copy(), np.zeros_like(x), wx, speed * field(wx / length), final,
                   history, {})


# --------------------------------------------------------------------------------------------
# interpolation


def test_linear_field_is_exact_at_symmetric_interior_points_of_a_regular_lattice():
    n = 30
    d = 1.0 / n
    x = regular_layout(n, 1.0)
    vol = np.full(len(x), d * d)
    nodes = x[(x.min(axis=1) > 2.5 * d) & (x.max(axis=1) < 1 - 2.5 * d)]
    midpoints = nodes + 0.5 * d  # cell corners of the lattice, also symmetric points
    for pts in (nodes, midpoints):
        out, ksum = A.shepard_interpolate(x, linear(x), vol, d, pts)
        np.testing.assert_allclose(out, linear(pts), rtol=0, atol=1e-12)
        assert np.all(ksum > 0.99)


def test_linear_field_is_close_at_arbitrary_points_regular_and_jittered():
    n = 30
    d = 1.0 / n
    rng = np.random.default_rng(3)
    pts = rng.uniform(2.5 * d, 1 - 2.5 * d, (400, 2))
    vol = np.full(n * n, d * d)
    x = regular_layout(n, 1.0)
    err = np.abs(A.shepard_interpolate(x, linear(x), vol, d, pts)[0] - linear(pts))
    # The radial kernel is not a tensor-product B-spline: off the symmetric points a regular
    # lattice leaves a tiny first-moment error.
    assert err.max() < 0.01 * LINEAR_GRAD * d
    xj = pseudorandom_layout(n, 1.0, 0.3, rng)
    err = np.abs(A.shepard_interpolate(xj, linear(xj), vol, d, pts)[0] - linear(pts))
    # Shepard is only zeroth-order consistent: on a 30 % jittered lattice the error is a
    # fraction of |grad u| * spacing.
    assert err.max() < 0.5 * LINEAR_GRAD * d
    assert err.mean() < 0.1 * LINEAR_GRAD * d


def test_interpolation_without_particles_in_reach_is_nan_with_zero_kernel_sum():
    x = np.array([[0.5, 0.5]])
    out, ksum = A.shepard_interpolate(x, np.array([1.0]), np.array([0.01]), 0.1,
                                      np.array([[0.5, 0.55], [0.0, 0.0]]))
    assert out[0] == pytest.approx(1.0)
    assert math.isnan(out[1]) and ksum[1] == 0.0


def test_particles_carrying_the_reference_give_near_zero_errors():
    fields = A.compute_case(field_run(40, "regular"), cavity_like, A.PostConfig())
    m = A.case_metrics(fields)
    # Measured 4e-4 / 2.5e-3 / 8e-4: kernel smoothing and the one-sided support at the walls.
    assert m["rms_abs_error_over_U"] < 2e-3
    assert m["max_abs_error_over_U"] < 1e-2
    assert m["rms_vector_error_over_U"] < 3e-3
    assert m["v_horizontal_rms_error_over_U"] < 2e-3
    assert m["u_vertical_rms_error_over_U"] < 2e-3
    assert m["rms_rel_error"] < 0.05
    assert m["profile_noise_over_U"] < 1e-3
    assert m["masked_fraction"] == 0.0


def test_error_of_a_perfect_field_grows_with_particle_disorder():
    err = {lay: A.case_metrics(A.compute_case(field_run(30, lay), cavity_like,
                                              A.PostConfig(grid_n=30)))["rms_abs_error_over_U"]
           for lay in ("regular", "random")}
    assert err["regular"] < err["random"] < 0.02


def test_error_fields_definitions_and_masks():
    run = field_run(20, "regular")

    def shifted(points):  # reference = field + 0.1 in u: |u_ref| changes by a known amount
        return cavity_like(points) + np.array([0.1, 0.0])

    cfg = A.PostConfig(grid_n=20, rel_floor=0.05)
    f = A.compute_case(run, shifted, cfg)
    sph, ref = f.speed_sph, f.speed_ref
    np.testing.assert_allclose(f.e_abs, np.abs(sph - ref))
    rel = f.e_rel
    assert np.all(np.isnan(rel[ref < 0.05]))
    np.testing.assert_allclose(rel[ref >= 0.05], (np.abs(sph - ref) / ref)[ref >= 0.05])
    cfg_mask = A.PostConfig(grid_n=20, kernel_sum_min=5.0)  # nothing reaches 5: all masked
    f2 = A.compute_case(run, shifted, cfg_mask)
    assert np.all(np.isnan(f2.e_abs)) and not f2.valid.any()
    assert math.isnan(A.case_metrics(f2)["rms_abs_error_over_U"])


# --------------------------------------------------------------------------------------------
# bands and noise


def test_band_keeps_both_lattice_rows_at_exactly_half_a_spacing():
    for n in (20, 40, 60, 80):
        x = regular_layout(n, 1.0)
        v = np.zeros_like(x)
        for line in A.LINES:
            band = A.particle_band(x, v, line, 1.0 / n, 0.5)
            assert band.value.size == 2 * n
            np.testing.assert_allclose(np.sort(np.unique(np.round(band.offset, 9))), [-0.5, 0.5])


def test_noise_is_zero_for_smooth_band_and_ignores_across_band_variation():
    s = np.linspace(0.01, 0.99, 80)
    smooth = np.sin(2 * np.pi * s) * 0.2
    assert A.band_noise(s, smooth).noise < 1e-4
    # Two rows either side of the line with a real gradient across the band are not noise.
    coord = np.concatenate([s, s])
    offset = np.concatenate([np.full(80, -0.5), np.full(80, 0.5)])
    value = np.concatenate([smooth, smooth]) + 0.05 * offset * np.concatenate([s, s])
    with_t = A.band_noise(coord, value, offset).noise
    assert with_t < 1e-4  # the degree-8 polynomial's own error for the sine
    assert A.band_noise(coord, value, None).noise > 100 * with_t  # no t-term: it would count


def test_noise_estimates_the_added_noise_and_grows_with_it():
    rng = np.random.default_rng(5)
    s = np.sort(rng.uniform(0, 1, 200))
    eps = rng.standard_normal(200)
    smooth = 0.3 * np.cos(3 * s)
    values = [A.band_noise(s, smooth + a * eps).noise for a in (0.0, 0.003, 0.01, 0.03, 0.1)]
    assert values[0] < 1e-6
    assert all(b > a for a, b in zip(values, values[1:], strict=False))
    assert values[-1] == pytest.approx(0.1, rel=0.2)


@settings(max_examples=25, deadline=None)
@given(a=st.floats(1e-4, 1.0), b=st.floats(1e-4, 1.0), seed=st.integers(0, 1000))
def test_noise_is_monotone_in_amplitude(a, b, seed):
    rng = np.random.default_rng(seed)
    s = np.sort(rng.uniform(0, 1, 60))
    eps = rng.standard_normal(60)
    base = np.tanh(4 * (s - 0.5))
    lo, hi = sorted((a, b))
    n_lo = A.band_noise(s, base + lo * eps).noise
    n_hi = A.band_noise(s, base + hi * eps).noise
    assert n_lo <= n_hi * (1 + 1e-9) + 1e-12


def test_noise_model_shrinks_for_small_bands_and_is_nan_when_hopeless():
    s = np.linspace(0, 1, 12)
    fit = A.band_noise(s, s**2, np.zeros(12), degree=8, cross_degree=4)
    assert fit.n_params <= 12 - 3 and fit.noise < 1e-9
    assert math.isnan(A.band_noise(s[:3], s[:3]).noise)


# --------------------------------------------------------------------------------------------
# helpers


def test_config_rejects_unknown_and_bad_keys():
    assert A.PostConfig.from_dict(None) == A.PostConfig()
    with pytest.raises(ValueError, match="unknown postprocessing key"):
        A.PostConfig.from_dict({"grid": 3})
    with pytest.raises(ValueError, match="grid_n"):
        A.PostConfig.from_dict({"grid_n": 0})
    with pytest.raises(ValueError, match="rel_floor"):
        A.PostConfig(rel_floor=-1.0)


def test_kinetic_energy_window_and_loglog_slope():
    t = np.linspace(0.01, 1.0, 100)
    drift, relstd = A.kinetic_energy_window(t, np.full(100, 2.0))
    assert drift == 0.0 and relstd == 0.0
    drift, _ = A.kinetic_energy_window(t, t)  # last 10 %: from ~0.9 to 1
    assert drift == pytest.approx((1.0 - t[t >= 0.9][0]) / 1.0)
    n = np.array([20, 40, 80])
    assert A.loglog_slope(n, 3.0 * n**-2.0) == pytest.approx(-2.0)
    assert math.isnan(A.loglog_slope([20], [1.0]))


def test_summary_std_is_nan_with_one_seed_and_finite_with_two():
    rows = [{"scheme": "paper", "case_id": f"regular_20_s{s}", "distribution": "regular",
             "n": 20, "seed": s, "relaxed": False, "status": "complete",
             "rms_abs_error_over_U": e} for s, e in ((1, 0.1), (2, 0.3))]
    rows.append({"scheme": "paper", "case_id": "random_20", "distribution": "random", "n": 20,
                 "seed": 1, "relaxed": False, "status": "complete", "rms_abs_error_over_U": 0.5})
    out = seed_summary(pd.DataFrame(rows))
    reg = out[out["distribution"] == "regular"].iloc[0]
    assert reg["n_seeds"] == 2 and reg["rms_abs_error_over_U_mean"] == pytest.approx(0.2)
    assert reg["rms_abs_error_over_U_std"] == pytest.approx(np.std([0.1, 0.3], ddof=1))
    assert math.isnan(out[out["distribution"] == "random"].iloc[0]["rms_abs_error_over_U_std"])


def test_summary_statistics_leave_diverged_runs_out_and_count_them():
    rows = [{"scheme": "paper", "case_id": f"random_80_s{s}", "distribution": "random", "n": 80,
             "seed": s, "relaxed": False, "status": st, "rms_abs_error_over_U": e}
            for s, st, e in ((1, "complete", 0.1), (2, "diverged", 50.0), (3, "complete", 0.3))]
    row = seed_summary(pd.DataFrame(rows)).iloc[0]
    assert row["n_seeds"] == 3 and row["n_complete"] == 2
    assert row["rms_abs_error_over_U_mean"] == pytest.approx(0.2)
    assert row["divergence_rate"] == pytest.approx(1 / 3)
    assert row["divergence_lo"] < 1 / 3 < row["divergence_hi"]


# --------------------------------------------------------------------------------------------
# claims


def metrics_table(error, noise, seeds=(1,), spread=0.0, relaxed=None, drop=(),
                  status=None) -> pd.DataFrame:
    """Synthetic metrics: error[(d, n)], noise[(d, n)], seeds offset by +-spread."""
    rows = []
    keys = [(d, n, False) for d, n in error]
    if relaxed is not None:
        keys.append(("random", 60, True))
    for d, n, rel in keys:
        cid = f"{d}_{n}" + ("_relaxed" if rel else "")
        if cid in drop:
            continue
        e, z = relaxed if rel else (error[(d, n)], noise[(d, n)])
        for k, s in enumerate(seeds):
            sign = (-1) ** k
            rows.append({"scheme": "paper",
                         "case_id": cid if len(seeds) == 1 else f"{cid}_s{s}",
                         "distribution": d, "n": n, "seed": s, "relaxed": rel,
                         "status": (status or {}).get(cid, "complete"),
                         "common_rms_error_over_U": e * (1 + sign * spread),
                         "rms_abs_error_over_U": e * (1 + sign * spread),
                         "profile_noise_over_U": z * (1 + sign * spread)})
    return pd.DataFrame(rows)


NS = (20, 40, 60, 80)
DISTS = ("regular", "pseudorandom", "random")


def paper_like():
    """Numbers that satisfy every claim."""
    base_err = {20: 0.3, 40: 0.1, 60: 0.05, 80: 0.06}
    factor = {"regular": 1.0, "pseudorandom": 1.3, "random": 1.6}
    error = {(d, n): base_err[n] * factor[d] for d in DISTS for n in NS}
    error[("random", 80)] = 0.05 * 1.6 * 1.5  # random gets worse the most
    noise = {(d, n): {"regular": 0.001, "pseudorandom": 0.01, "random": 0.03}[d] * 40 / n
             for d in DISTS for n in NS}
    return error, noise


def verdicts(df, cfg=None):
    """The six verdicts of sphcore.post.verdicts on a one-instant table."""
    from sphcore.post.verdicts import CLAIMS, VERDICTS, Sample, decide

    sample = Sample(df.assign(relaxed=df["relaxed"].astype(bool)) if not df.empty else
                    pd.DataFrame(columns=["scheme", "case_id", "distribution", "n", "seed",
                                          "relaxed", "status"]))
    out = {cid: decide(sample, cfg or A.PostConfig(), cid).verdict for cid in CLAIMS}
    assert set(out.values()) <= set(VERDICTS)
    return out


def test_claims_all_reproduced_on_paper_like_numbers():
    error, noise = paper_like()
    v = verdicts(metrics_table(error, noise, relaxed=(0.08, 0.03)))
    assert v == {i: "reproduced" for i in range(1, 7)}


def test_claims_partly_reproduced_when_some_parts_say_otherwise():
    # one failing comparison among holding ones makes a claim "partly reproduced"
    error, noise = paper_like()
    noise[("pseudorandom", 60)] = 0.0004  # quieter than regular at 60: claim 1 partly
    noise[("random", 80)] = 0.004  # quieter than pseudorandom at 80: claim 2 partly
    error[("random", 20)] = 1.1 * error[("random", 40)]  # not "clearly" larger: claim 3 partly
    error[("regular", 80)] = 0.9 * error[("regular", 60)]  # regular improves: claim 4 partly
    relaxed = (0.5 * error[("random", 60)], 0.03)  # relaxation halves the error: claim 5 partly
    v = verdicts(metrics_table(error, noise, relaxed=relaxed))
    # claim 6: the lowest error is regular and fine, the lowest noise now pseudo-random 60^2
    assert v == {1: "partly reproduced", 2: "partly reproduced", 3: "partly reproduced",
                 4: "partly reproduced", 5: "partly reproduced", 6: "partly reproduced"}


def test_claims_not_reproduced_when_every_part_says_otherwise():
    error, noise = paper_like()
    for n in (40, 60, 80):  # regular the noisiest, random the quietest everywhere
        noise[("regular", n)], noise[("random", n)] = noise[("random", n)], 1e-4
    for d in DISTS:  # 20^2 as good as 40^2, 80^2 better than 60^2, relaxation helps
        error[(d, 20)] = error[(d, 40)]
        error[(d, 80)] = 0.5 * error[(d, 60)]
    # a pseudo-random case has the lowest error (claim 6 fails), still 80^2 better than 60^2
    error[("pseudorandom", 60)], error[("pseudorandom", 80)] = 0.001, 0.0005
    v = verdicts(metrics_table(error, noise, relaxed=(0.01, 1e-5)))
    assert v == {i: "not reproduced" for i in range(1, 7)}


def test_claim_4_requires_random_to_worsen_the_most():
    error, noise = paper_like()
    error[("regular", 80)] = 3.0 * error[("regular", 60)]
    v = verdicts(metrics_table(error, noise, relaxed=(0.08, 0.03)))
    assert v[4] == "partly reproduced"  # every layout worse, but not random the most


def test_claims_undecided_for_missing_cases_and_a_divergence_counts_as_worse():
    error, noise = paper_like()
    # The tiny test grid: 2 distributions x 2 resolutions, no relaxed case.
    tiny = {k: v for k, v in error.items() if k[0] in ("regular", "random") and k[1] in (10, 12)}
    assert verdicts(metrics_table(tiny, noise)) == {i: "undecided" for i in range(1, 7)}
    v = verdicts(metrics_table(error, noise, drop=("random_60_relaxed",)))
    assert v[5] == "undecided" and v[4] == "reproduced"
    # a diverged 80^2 random run is lower quality, and random then worsens the most
    v = verdicts(metrics_table(error, noise, relaxed=(0.08, 0.03),
                               status={"random_80": "diverged"}))
    assert v[4] == "reproduced"
    assert verdicts(pd.DataFrame()) == {i: "undecided" for i in range(1, 7)}


def test_a_run_that_diverged_before_the_judged_instants_still_counts_as_diverged():
    """Three seeds, four instants; seed 2 of random 80^2 blew up after instant 2, so it has
    no rows at the last two instants the final verdict averages. It must still count: claim 4
    sees 80^2 random diverge in a third of its runs, at those instants and at each later one,
    and not before (at instant 1 the run was fine)."""
    from sphcore.post.verdicts import evaluate, select

    error, noise = paper_like()
    error[("random", 80)] = 0.05 * 1.6  # no worse than 60^2 on its values: only the divergence
    base = metrics_table(error, noise, seeds=(1, 2, 3), spread=0.01, relaxed=(0.08, 0.03))
    rows = []
    for k in (1, 2, 3, 4):
        t = base.assign(instant=k, time_s=0.05 * k)
        broken = t["case_id"] == "random_80_s2"
        if k > 2:
            t = t[~broken]
        else:
            t.loc[broken, "status"] = "diverged"
        rows.append(t)
    series = pd.concat(rows, ignore_index=True)
    sample = select(series, [3, 4])
    assert sample.divergence("random", 80).value == pytest.approx(1 / 3)
    assert select(series, [1]).divergence("random", 80).value == 0.0
    assert select(series, [2]).divergence("random", 80).value == pytest.approx(1 / 3)
    claims, parts, over_time = evaluate(series, A.PostConfig(spin_up_s=0.0,
                                                             claim_average_last=2))
    c4 = parts[(parts["claim_id"] == 4) & (parts["measure"] == "common_rms_error_over_U")]
    label = c4["part"].str.startswith("random 80²/60² (80² diverged in 33% of runs)")
    assert label.any() and (c4.loc[label, "answer"] == "yes").all()
    per_instant = over_time[over_time["claim_id"] == 4].set_index("instant")["verdict"]
    assert per_instant[1] != per_instant[3]  # fine at 1, diverged from 2 on


def test_claims_use_the_seed_intervals():
    error, noise = paper_like()
    seeds = (1, 2, 3, 4, 5, 6)
    # a 30 % seed-to-seed variation (alternating, not shared by the two resolutions of a
    # pair) swamps the 1.2x worsening of regular from 60 to 80 ...
    table = metrics_table(error, noise, seeds=seeds, spread=0.3, relaxed=(0.08, 0.03))
    flip = table["n"] == 80  # opposite sign at 80: the pairing does not cancel it
    table.loc[flip, "common_rms_error_over_U"] = [
        e / (1 + (-1) ** k * 0.3) * (1 - (-1) ** k * 0.3)
        for k, e in enumerate(table.loc[flip, "common_rms_error_over_U"])]
    wide = verdicts(table)
    assert wide[4] in ("undecided", "partly reproduced")
    assert wide[3] == "reproduced"  # ... but not the 3x ratios of 20 against 40
    narrow = verdicts(metrics_table(error, noise, seeds=seeds, spread=0.01,
                                    relaxed=(0.08, 0.03)))
    assert narrow == {i: "reproduced" for i in range(1, 7)}


def test_claim_thresholds_come_from_the_config():
    error, noise = paper_like()
    table = metrics_table(error, noise, relaxed=(0.08, 0.03))
    assert verdicts(table, A.PostConfig(claim_clear_ratio=5.0))[3] == "not reproduced"


# --------------------------------------------------------------------------------------------
# end to end on a real run file


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("run") / "run.h5"
    from sphcore.cavity.case import run_case

    run_case(CaseSpec("regular", 10), PaperParams(steps=50), path, snapshot_every=25,
             progress=False)
    return path


def test_fields_step_end_to_end(tiny_run, tmp_path):
    run = read_run(tiny_run)
    cfg = A.PostConfig(grid_n=24, average_last=2)
    out = {k: tmp_path / name for k, name in
           (("f", "fields.h5"), ("p", "profiles.csv"), ("m", "metrics.json"))}
    metrics = A.process_case(run, cavity_like, cfg, out["f"], out["p"], out["m"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fields.h5", "metrics.json",
                                                           "profiles.csv"]
    saved = json.loads(out["m"].read_text())
    assert saved["case_id"] == "regular_10" and saved["status"] == "complete"
    assert saved["averaged_states"] == 2 and saved["relaxed"] is False
    for key in ("rms_abs_error_over_U", "max_abs_error_over_U", "rms_rel_error",
                "v_horizontal_rms_error_over_U", "u_vertical_noise_over_U",
                "final_kinetic_energy_J_per_m", "kinetic_energy_drift_last10pct",
                "max_speed_over_U", "min_distance_over_spacing", "wall_seconds",
                "particle_steps_per_second"):
        assert math.isfinite(saved[key]), key
    assert 0.0 < saved["max_speed_over_U"] < 2.0
    assert saved["final_kinetic_energy_J_per_m"] == pytest.approx(run.history[
        "kinetic_energy"][-1])
    assert 0.5 < saved["min_distance_over_spacing"] <= 1.01

    prof = pd.read_csv(out["p"])
    assert list(prof.columns) == list(A.PROFILE_COLUMNS)
    assert set(prof["source"]) == {"interpolated", "particle", "reference"}
    assert (prof[prof["source"] == "interpolated"].groupby("line").size() == 101).all()

    f = A.read_fields(out["f"])
    assert f.meta["averaged_steps"] == [25, 50]
    assert f.sph.shape == (24, 24, 2) and f.grid[0] == pytest.approx(0.5 / 24)
    recomputed = A.case_metrics(f)
    assert recomputed["rms_abs_error_over_U"] == pytest.approx(metrics["rms_abs_error_over_U"])
    # The reference on the grid is the callable's value at the cell centres, [iy, ix].
    np.testing.assert_allclose(f.ref[3, 7], cavity_like(np.array([[7.5 / 24, 3.5 / 24]]))[0])
    with h5py.File(out["f"], "r") as h:
        assert h.attrs["format"] == A.FIELDS_FORMAT
        assert json.loads(h.attrs["config"])["grid_n"] == 24
        assert "u/U" in h["sph/u_over_U"].attrs["unit"]
        assert h["error/e_abs"].shape == (24, 24)

    # Aggregation of this one case does not crash and says undecided.
    table = A.read_metrics([out["m"]])
    assert len(table) == 1 and table.loc[0, "n"] == 10
    assert set(verdicts(table).values()) == {"undecided"}
    assert len(A.read_profiles([out["p"]])) == len(prof)


def test_final_state_only_by_default(tiny_run):
    states = A.select_states(read_run(tiny_run), 1)
    assert [s["step"] for s in states] == [50]
    assert [s["step"] for s in A.select_states(read_run(tiny_run), 9)] == [25, 50]
