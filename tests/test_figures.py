"""Tests of sphcore.present.figures: panel counts, labels, shared colour scales, missing
panels."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure

from sphcore import post as A
from sphcore.cavity.layouts import random_layout, regular_layout
from sphcore.cavity.walls import line_walls as wall_particles
from sphcore.present.figures import assemble as F

GRID = (np.arange(10) + 0.5) / 10


def texts(fig: Figure) -> str:
    """All text of a figure: labels, titles, notes, legends."""
    out = [t.get_text() for t in fig.findobj(match=lambda a: hasattr(a, "get_text"))]
    return "\n".join(out)


def panels(fig: Figure) -> list:
    """Visible axes that are not colour bars."""
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]


def profiles_frame(cases) -> pd.DataFrame:
    rows = []
    s = np.linspace(0, 1, 11)
    for d, n, relaxed in cases:
        cid = f"{d}_{n}" + ("_relaxed" if relaxed else "")
        for line in A.LINES:
            for source, coord in (("interpolated", s), ("reference", s),
                                  ("particle", s[1:-1] + 0.01)):
                for c in coord:
                    rows.append({"case_id": cid, "distribution": d, "n": n, "seed": 1,
                                 "relaxed": relaxed, "line": line, "coordinate_over_L": c,
                                 "value_over_U": np.sin(3 * c), "source": source})
    return pd.DataFrame(rows)


def metrics_frame(cases) -> pd.DataFrame:
    rows = []
    for d, n, relaxed in cases:
        rows.append({"case_id": f"{d}_{n}" + ("_relaxed" if relaxed else ""),
                     "distribution": d, "n": n, "seed": 1, "relaxed": relaxed,
                     "status": "complete", "rms_abs_error_over_U": 1.0 / n,
                     "common_rms_error_over_U": 1.0 / n,
                     "v_horizontal_rms_error_over_U": 2.0 / n**2,
                     "u_vertical_rms_error_over_U": 1.0 / n,
                     "profile_rms_error_over_U": 1.0 / n, "profile_noise_over_U": 0.01})
    return pd.DataFrame(rows)


def test_initial_layout_grid_with_missing_panels():
    layouts = {}
    for d, n in (("regular", 10), ("random", 12)):
        x = regular_layout(n, 1.0) if d == "regular" else random_layout(
            n, 1.0, np.random.default_rng(1))
        layouts[(d, n)] = (x, wall_particles(n, 1.0, 1.0)[0])
    fig = F.fig_initial(layouts, resolutions=(10, 12))
    assert len(panels(fig)) == 2 * 3
    t = texts(fig)
    assert "x/L" in t and "y/L" in t and "pseudorandom_10: no run" in t
    assert "wall particles" in t and "fluid particles" in t
    # Fluid and wall particles are separate artists with different colours.
    ax = fig.axes[0]
    assert len(ax.collections) == 3
    colours = {tuple(c.get_facecolor()[0]) for c in ax.collections}
    assert len(colours) == 3


@pytest.mark.parametrize("kind", ["abs", "rel"])
def test_error_fields_share_one_colour_scale(kind):
    rng = np.random.default_rng(0)
    fields = {(d, n): (GRID, rng.uniform(0, s, (10, 10)))
              for (d, n), s in ((("regular", 20), 0.1), (("pseudorandom", 40), 0.5),
                                (("random", 80), 0.3))}
    fig = F.fig_error_field(fields, kind)
    assert len(panels(fig)) == 4 * 3
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(bars) == 1
    meshes = [m for ax in panels(fig) for m in ax.collections if isinstance(m, QuadMesh)]
    assert len(meshes) == 3
    assert len({id(m.norm) for m in meshes}) == 1
    assert meshes[0].norm.vmin == 0.0
    # one scale for all panels: the 99th percentile of all their values, so that a few hot
    # spots cannot make the other panels one colour (the colour bar then has an arrow)
    allv = np.concatenate([v.ravel() for _, v in fields.values()])
    assert meshes[0].norm.vmax == pytest.approx(np.percentile(allv, 99))
    assert meshes[0].norm.vmax < allv.max()
    # the bar lies below the grid: its label is on its x axis
    assert ("/ U" if kind == "abs" else "/ s_{ref}") in bars[0].get_xlabel()
    assert "no run" in texts(fig)


def test_error_field_with_no_case_at_all_still_builds():
    fig = F.fig_error_field({}, "abs", resolutions=(10,))
    assert len(panels(fig)) == 3


@pytest.mark.parametrize("line,xlabel,ylabel", [("v_horizontal", "x/L", "v/U"),
                                                ("u_vertical", "u/U", "y/L")])
def test_centreline_one_panel_per_resolution(line, xlabel, ylabel):
    prof = profiles_frame([("regular", 10, False), ("random", 10, False), ("random", 12, False),
                           ("random", 12, True)])
    fig = F.fig_centreline(prof, line, resolutions=(10, 12, 14))
    axes = panels(fig)
    assert len(axes) == 3
    assert axes[0].get_xlabel() == xlabel and axes[0].get_ylabel() == ylabel
    labels = axes[0].get_legend_handles_labels()[1]
    assert labels == ["RE", "reference", "RA"]
    # The relaxed twin is not one of the paper's panels.
    assert len(axes[1].get_legend_handles_labels()[1]) == 2
    assert "n = 14: no run" in texts(fig)


def test_history_convergence_relaxation_reference():
    curves = [{"case_id": f"{d}_{n}", "distribution": d, "n": n, "relaxed": False,
               "t": np.linspace(0, 1, 5), "ke": np.linspace(0, 0.1, 5)}
              for d in ("regular", "random") for n in (10, 12)]
    fig = F.fig_history(curves)
    assert len(panels(fig)) == 3 and "time t [s]" in texts(fig) and "pseudorandom: no run" in \
        texts(fig)
    # the curve's time stays in seconds, as every instant the report quotes; the energy is
    # divided by the lid's, rho0 U^2 L^2 / 2 = 1000 * (2e-3)^2 * (1e-3)^2 / 2 = 2e-9 J/m
    from sphcore.post.metrics import history_curve

    t, ke = history_curve({"time": np.array([0.05, 0.1]), "kinetic_energy": np.array([1e-9,
                           4e-9])}, 1e-3, 2e-3, 1000.0)
    np.testing.assert_allclose(t, [0.05, 0.1], rtol=0)
    np.testing.assert_allclose(ke, [0.5, 2.0], rtol=1e-12)

    cases = [(d, n, False) for d in ("regular", "random") for n in (20, 40, 80)]
    fig = F.fig_convergence(metrics_frame(cases))
    axes = panels(fig)
    assert len(axes) == 3 and all(ax.get_xscale() == "log" for ax in axes)
    assert "RE (slope -1.00)" in axes[0].get_legend_handles_labels()[1]
    assert "RE (slope -2.00)" in axes[1].get_legend_handles_labels()[1]
    # an artefact run (here a regular 80^2 at ten times its error) is drawn but not fitted
    odd = metrics_frame(cases)
    hit = (odd["distribution"] == "regular") & (odd["n"] == 80)
    odd.loc[hit, "common_rms_error_over_U"] *= 10.0
    fitted = panels(F.fig_convergence(odd))[0].get_legend_handles_labels()[1]
    assert "RE (slope -1.00)" not in fitted
    odd["artefact"] = hit
    fitted = panels(F.fig_convergence(odd))[0].get_legend_handles_labels()[1]
    assert "RE (slope -1.00)" in fitted and "RA (slope -1.00)" in fitted

    both = [("random", 60, False), ("random", 60, True), ("regular", 60, False)]
    ids = {"relaxed": "random_60_relaxed", "unrelaxed": "random_60", "regular": "regular_60"}
    fig = F.fig_relaxation(profiles_frame(both), metrics_frame(both), ids,
                           (np.linspace(0, 1, 5), np.geomspace(1, 1e-3, 5)))
    assert len(panels(fig)) == 4
    assert "random_60_relaxed" in panels(fig)[0].get_legend_handles_labels()[1]
    fig = F.fig_relaxation(pd.DataFrame(), pd.DataFrame(),
                           {"relaxed": None, "unrelaxed": None, "regular": None})
    assert len(panels(fig)) == 4 and "no relaxation history given" in texts(fig)
    # a relaxation in which nothing moved (delta's start at rho0 and at rest) says so
    fig = F.fig_relaxation(profiles_frame(both), metrics_frame(both), ids,
                           (np.linspace(0, 1, 5), np.zeros(5)))
    assert "no particle moved" in texts(fig)

    u = np.tile(GRID, (10, 1)).T  # u = y
    fig = F.fig_reference(GRID, u, np.zeros_like(u), (0.5, 0.76))
    assert len(fig.axes) == 2
    assert fig.axes[0].get_xlabel() == "x/L" and fig.axes[1].get_ylabel() == "|u|/U"
    assert "vortex centre (0.500, 0.760)" in texts(fig)


def test_save_figure_writes_png_and_pdf(tmp_path):
    fig = F.fig_reference(GRID, np.ones((10, 10)), np.zeros((10, 10)))
    paths = [tmp_path / "a.png", tmp_path / "a.pdf"]
    F.save_figure(fig, paths, dpi=50)
    assert paths[0].read_bytes()[:4] == b"\x89PNG"
    assert paths[1].read_bytes()[:4] == b"%PDF"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.pdf", "a.png"]


def test_every_format_shows_the_layout_of_the_first(tmp_path):
    """The PDF is not laid out again: its axes sit where the PNG's constrained layout put
    them (laying out again for the PDF renderer moves them by its own text metrics)."""
    def positions(fig):
        return [tuple(ax.get_position().bounds) for ax in fig.axes]

    fig = F.fig_reference(GRID, np.ones((10, 10)), np.zeros((10, 10)))
    fig.savefig(tmp_path / "alone.png", dpi=50)
    png_layout = positions(fig)
    fig = F.fig_reference(GRID, np.ones((10, 10)), np.zeros((10, 10)))
    F.save_figure(fig, [tmp_path / "a.png", tmp_path / "a.pdf"], dpi=50)
    assert positions(fig) == png_layout


def synthetic_case(distribution: str, n: int, relaxed: bool = False) -> A.CaseFields:
    """CaseFields of a run whose particles carry u = y, v = 0 (no solver involved)."""
    import json

    from sphcore.files.runs import RunData
    from sphcore.schemes.paper.params import PaperParams

    p = PaperParams()
    x = regular_layout(n, p.length) if distribution == "regular" else random_layout(
        n, p.length, np.random.default_rng(n))
    wx, wv = wall_particles(n, p.length, p.lid_speed)
    v = np.column_stack([x[:, 1] / p.length * p.lid_speed, np.zeros(n * n)])
    attrs = {"scheme": p.scheme, "case_id": f"{distribution}_{n}" + ("_relaxed" if relaxed else ""),
             "distribution": distribution, "n": n, "seed": 1, "relaxed": relaxed,
             "status": "complete", "dt": p.dt, "steps": 3, "steps_done": 3,
             "spacing": p.length / n, "h": p.length / n,
             "particle_mass": p.rho0 * (p.length / n) ** 2, "params": json.dumps(p.to_dict())}
    run = RunData(attrs, x, np.zeros_like(x), wx, wv,
                  {"x": x, "v": v, "rho": np.full(n * n, p.rho0)},
                  {"time": np.arange(1, 4) * p.dt, "kinetic_energy": np.array([1, 2, 3e-12])},
                  {})
    return A.compute_case(run, lambda pts: np.column_stack([pts[:, 1], 0 * pts[:, 1]]),
                          A.PostConfig(grid_n=8))


def test_study_figures_on_a_partial_grid():
    cases = [synthetic_case(d, n) for d in ("regular", "random") for n in (8, 10)]
    cases.append(synthetic_case("random", 10, relaxed=True))
    metrics = pd.DataFrame([A.case_metrics(c) for c in cases])
    profiles = pd.concat([A.profile_frame(c) for c in cases], ignore_index=True)
    assert F.relaxation_cases(metrics) == {"relaxed": "random_10_relaxed",
                                           "unrelaxed": "random_10", "regular": "regular_10"}
    figs = F.study_figures(cases, metrics, profiles, ("regular", "pseudorandom", "random"),
                           (8, 10), reference=None, relax_curves={})
    assert list(figs) == list(F.FIGURE_NAMES)
    assert all(isinstance(f, Figure) for f in figs.values())
    assert len(panels(figs["fig1_initial"])) == 2 * 3
    assert len(panels(figs["fig2_abs_error"])) == 2 * 3
    assert len(panels(figs["fig4_v_horizontal_centreline"])) == 2
    assert "no reference given" in texts(figs["fig_reference"])


def test_no_axis_of_the_study_figures_is_labelled_with_a_column_name():
    # a reader sees words and units on every axis, never a table column such as
    # rms_abs_error_over_U (the report's own figures and the headline ones)
    cases = [synthetic_case(d, n) for d in ("regular", "random") for n in (8, 10)]
    metrics = pd.DataFrame([A.case_metrics(c) for c in cases])
    profiles = pd.concat([A.profile_frame(c) for c in cases], ignore_index=True)
    figs = F.study_figures(cases, metrics, profiles, ("regular", "pseudorandom", "random"),
                           (8, 10), reference=None, relax_curves={})
    from sphcore.present.figures.headline import fig_schemes

    figs["fig_schemes"] = fig_schemes(metrics.assign(scheme="paper"))
    columns = set(metrics.columns)
    for name, fig in figs.items():
        for ax in fig.axes:
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                assert label not in columns and "_over_" not in label, (name, label)
