"""Validation of the scikit-fem reference cavity (sphcore.reference).

Everything is non-dimensional: x/L, y/L in [0, 1], velocity in U, stream function in U L.
Accuracy target of the reference: 1e-3 U anywhere it is sampled, ideally 1e-5 U.  Each
tolerance below says where it comes from; observed values (this machine, default mesh
128x128, grading 3) are quoted next to them.
"""

import json
import runpy
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pandas as pd
import pytest
from scipy.integrate import cumulative_trapezoid
from scipy.optimize import brentq

from sphcore.reference import (
    DEFAULT_GRADING,
    DEFAULT_N_CELLS,
    load_reference,
    solve_reference,
    write_reference,
)

TARGET = 1e-3  # U: the accuracy the reference must have anywhere it is sampled
SCRIPT = Path(__file__).resolve().parents[1] / "workflow" / "scripts" / "reference.py"


def grid(n: int = 201) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)
    x, y = np.meshgrid(s, s)
    return np.column_stack((x.ravel(), y.ravel()))


def centreline_points(n: int = 101) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)
    half = np.full_like(s, 0.5)
    return np.vstack((np.column_stack((half, s)), np.column_stack((s, half))))


def lid_corner_distance(p: np.ndarray) -> np.ndarray:
    return np.minimum(np.hypot(p[:, 0], p[:, 1] - 1.0), np.hypot(p[:, 0] - 1.0, p[:, 1] - 1.0))


@pytest.fixture(scope="module")
def ref():
    return solve_reference()


@pytest.fixture(scope="module")
def ref_96():
    return solve_reference(96, DEFAULT_GRADING)


@pytest.fixture(scope="module")
def ref_64():
    return solve_reference(64, DEFAULT_GRADING)


@pytest.fixture(scope="module")
def written(ref, tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    write_reference(ref, out, config={"n_cells": ref.n_cells, "note": "test"})
    return out


# --- mesh convergence --------------------------------------------------------------------


def test_default_mesh(ref):
    assert ref.n_cells == DEFAULT_N_CELLS == 128
    assert "128x128" in ref.mesh and "65536 P2/P1 triangles" in ref.mesh


def test_mesh_convergence(ref, ref_96, ref_64):
    cl = centreline_points()
    d_fine = np.abs(ref.velocity(cl) - ref_96.velocity(cl)).max()
    d_coarse = np.abs(ref_96.velocity(cl) - ref_64.velocity(cl)).max()
    # Observed order p from e(n) = C n^-p: d_coarse / d_fine = (64^-p - 96^-p)/(96^-p - 128^-p).
    ratio = d_coarse / d_fine

    def mismatch(p: float) -> float:
        return (64.0**-p - 96.0**-p) / (96.0**-p - 128.0**-p) - ratio

    order = brentq(mismatch, 0.1, 10.0)
    print(f"centreline change 64->96: {d_coarse:.2e} U, 96->128: {d_fine:.2e} U, order {order:.2f}")
    # Observed: 4.8e-5 -> 1.3e-5 U, order 2.6 (P2 gives 3 for smooth flow; the singular lid
    # corners pollute a little).  The change between the two finest meshes must be 10x below
    # the target; against a 256x256 solve the default mesh differs by 4.6e-6 U here.
    assert d_fine < 0.1 * TARGET
    assert order > 2.0

    p = grid()
    diff = np.abs(ref.velocity(p) - ref_96.velocity(p)).max(axis=1)
    # Anywhere on the 201^2 sample grid, corners included (observed 4.7e-5 U; the default
    # mesh differs from a 256x256 solve by 1.8e-5 U, largest at (0.005, 0.995)).
    assert diff.max() < TARGET
    # Away from the lid corners (observed 3.8e-5 U): 10x below the target.
    assert diff[lid_corner_distance(p) > 0.05].max() < 0.1 * TARGET
    # The integral quantities converge much faster (observed 2.7e-9 and 6e-11 U L).
    assert abs(ref.psi_min - ref_96.psi_min) < 1e-8
    assert abs(ref.corner_eddy_psi - ref_96.corner_eddy_psi) < 1e-9


# --- literature (Stokes flow in the unit cavity) -------------------------------------------


def test_primary_vortex_matches_literature(ref):
    # psi_min = -0.10008 U L (5 digits): allow half a unit in the last digit.  Observed -0.1000763.
    assert ref.psi_min == pytest.approx(-0.10008, abs=5e-6)
    # Centre on the symmetry line: the discrete psi is symmetric, the optimiser stops within
    # ~1e-11; 1e-6 leaves room for the piecewise-polynomial kink at the grid line x = 1/2.
    assert ref.vortex_x == pytest.approx(0.5, abs=1e-6)
    # y ~= 0.765 (3 digits): observed 0.76503.
    assert ref.vortex_y == pytest.approx(0.765, abs=5e-4)
    assert ref.stream_function(np.array([[ref.vortex_x, ref.vortex_y]]))[0] == ref.psi_min


def test_moffatt_corner_eddies(ref):
    # First corner eddy: opposite sign to the primary vortex, |psi| ~ 2.2e-6 U L (2 digits)
    # at ~(0.038, 0.038).  Observed 2.2276e-6 at (0.0377, 0.0381).
    assert ref.corner_eddy_psi > 0
    assert ref.corner_eddy_psi == pytest.approx(2.2e-6, abs=0.05e-6)
    assert ref.corner_eddy_x == pytest.approx(0.038, abs=2e-3)
    assert ref.corner_eddy_y == pytest.approx(0.038, abs=2e-3)
    # The bottom-right eddy is its mirror image.
    mirror = np.array([[1.0 - ref.corner_eddy_x, ref.corner_eddy_y]])
    assert ref.stream_function(mirror)[0] == pytest.approx(ref.corner_eddy_psi, rel=1e-8)
    # Second eddy, deeper in the corner: sign flips again and Moffatt's intensity ratio for
    # a right-angle corner is exp(pi xi/eta) ~ 3.6e4 (observed psi -6.13e-11 at
    # (0.0023, 0.0023), ratio 3.63e4; the mesh resolves it with ~10 cells).  20% tolerance.
    s = np.linspace(0.0, 0.012, 121)
    x, y = np.meshgrid(s, s)
    psi = ref.stream_function(np.column_stack((x.ravel(), y.ravel())))
    second = psi.min()
    assert second < 0
    assert ref.corner_eddy_psi / -second == pytest.approx(3.6e4, rel=0.2)


def test_stream_function_consistent_with_velocity(ref):
    # psi solves -Lap(psi) = curl u globally; integrating u = dpsi/dy up from the bottom wall
    # (and -v = dpsi/dx in from the side wall) must give the same eddy strength.  Observed
    # relative differences 4e-5 and 5e-5.
    x0, y0 = ref.corner_eddy_x, ref.corner_eddy_y
    y = np.linspace(0.0, y0, 4001)
    x = np.linspace(0.0, x0, 4001)
    up = np.trapezoid(ref.velocity(np.column_stack((np.full_like(y, x0), y)))[:, 0], y)
    across = -np.trapezoid(ref.velocity(np.column_stack((x, np.full_like(x, y0))))[:, 1], x)
    assert up == pytest.approx(ref.corner_eddy_psi, rel=1e-3)
    assert across == pytest.approx(ref.corner_eddy_psi, rel=1e-3)
    # Along a whole vertical line the two differ by the weak (Taylor-Hood) mass conservation
    # near the singular lid (observed 5.5e-7 U L at x = 0.2), far below psi_min = 0.1 U L.
    y = np.linspace(0.0, 1.0, 20001)
    line = np.column_stack((np.full_like(y, 0.2), y))
    integral = cumulative_trapezoid(ref.velocity(line)[:, 0], y, initial=0.0)
    assert np.abs(ref.stream_function(line) - integral).max() < 2e-6


def test_evaluation_matches_skfem_probes():
    # The direct cell location and the NumPy P2 evaluation (velocity) and scikit-fem's basis
    # (stream function) must equal scikit-fem's own probes.
    small = solve_reference(8, 1.0)
    rng = np.random.default_rng(7)
    xs = small.fem.xs
    # random points, and points on the grid lines and diagonals (shared edges and vertices)
    on_lines = np.column_stack([rng.choice(xs, 100), rng.random(100)])
    t = rng.random(100)
    p = np.vstack([rng.random((300, 2)), on_lines, on_lines[:, ::-1], np.column_stack([t, t]),
                   np.column_stack([t, 1.0 - t])])
    u = (small.fem.ubasis.probes(p.T) @ small.fem.u_dofs).reshape(2, -1).T
    psi = small.fem.psibasis.probes(p.T) @ small.fem.psi_dofs
    np.testing.assert_allclose(small.velocity(p), u, rtol=0, atol=1e-14)
    np.testing.assert_allclose(small.stream_function(p), psi, rtol=0, atol=1e-15)


# --- symmetry and conservation -------------------------------------------------------------


def test_mirror_symmetry(ref):
    p = grid()
    q = np.column_stack((1.0 - p[:, 0], p[:, 1]))
    up, uq = ref.velocity(p), ref.velocity(q)
    # Round-off of a mirror-symmetric mesh and LU solve (observed 4e-14 U), far below target.
    assert np.abs(up[:, 0] - uq[:, 0]).max() < 1e-11
    assert np.abs(up[:, 1] + uq[:, 1]).max() < 1e-11
    assert np.abs(ref.stream_function(p) - ref.stream_function(q)).max() < 1e-12


def test_incompressibility(ref):
    p = grid()
    g = ref.velocity_gradient(p)
    div = np.abs(g[:, 0, 0] + g[:, 1, 1])
    away = p[:, 1] <= 0.9
    # Taylor-Hood velocity is divergence-free only weakly (against P1), so the pointwise
    # divergence is an O(h^2) discretisation error; near the lid corners grad u ~ 1/r.
    # Observed for y <= 0.9: max 1.4e-2, median 1.6e-4 U/L (typical |grad u| ~ 1-10 U/L).
    assert div[away].max() < 0.03
    assert np.median(div[away]) < 1e-3
    # Mass flux through vertical lines (observed <= 3.5e-7 U L).
    y = np.linspace(0.0, 1.0, 20001)
    for x0 in (0.1, 0.25, 0.5):
        u = ref.velocity(np.column_stack((np.full_like(y, x0), y)))[:, 0]
        assert abs(np.trapezoid(u, y)) < 2e-6


def test_linear_solve_residual(ref, ref_64):
    # Relative residual of the LU solve with one refinement step (observed ~1e-15).
    assert ref.residual < 1e-12
    assert ref_64.residual < 1e-12


def test_boundary_values(ref):
    # Lid u = (1, 0) except at the two corner nodes, which belong to the still side walls.
    lid = np.column_stack((np.linspace(0.01, 0.99, 50), np.ones(50)))
    np.testing.assert_allclose(ref.velocity(lid), np.tile([1.0, 0.0], (50, 1)), atol=1e-13)
    corners = np.array([[0.0, 1.0], [1.0, 1.0], [0.0, 0.0], [1.0, 0.0]])
    np.testing.assert_allclose(ref.velocity(corners), 0.0, atol=1e-13)
    s = np.linspace(0.0, 1.0, 31)
    z, up = np.zeros_like(s[:-1]), s[:-1]
    walls = np.vstack((np.column_stack((s, 0 * s)), np.column_stack((z, up)),
                       np.column_stack((z + 1, up))))
    np.testing.assert_allclose(ref.velocity(walls), 0.0, atol=1e-13)
    assert np.abs(ref.stream_function(walls)).max() < 1e-15
    # Just below the lid the fluid is dragged along at nearly lid speed.
    u = ref.velocity(np.array([[0.5, 0.999]]))[0]
    assert 0.99 < u[0] < 1.0 and abs(u[1]) < 1e-12


def test_lid_corner_treatment(ref):
    other = solve_reference(ref.n_cells, ref.grading, lid_corners="lid")
    p = grid()
    diff = np.abs(other.velocity(p) - ref.velocity(p)).max(axis=1)
    # Letting the corner nodes carry the lid speed leaks fluid through the side walls in the
    # corner element; the difference scales with the corner cell size (2.4e-4 L here).
    # Observed for y < 0.9: 2.5e-4 U, below the target; near the lid it is larger.
    assert diff[p[:, 1] < 0.9].max() < TARGET
    assert abs(other.psi_min - ref.psi_min) < 1e-5


# --- Navier-Stokes -------------------------------------------------------------------------


def test_navier_stokes_re1_small_shift():
    stokes = solve_reference(48, DEFAULT_GRADING)
    ns1 = solve_reference(48, DEFAULT_GRADING, re=1.0)
    ns_half = solve_reference(48, DEFAULT_GRADING, re=0.5)
    p = grid(101)
    d1 = np.abs(ns1.velocity(p) - stokes.velocity(p)).max()
    d_half = np.abs(ns_half.velocity(p) - stokes.velocity(p)).max()
    # At Re = 1 inertia changes the velocity by 2.1e-3 U (observed), i.e. more than the
    # accuracy target: an Re = 1 comparison should use re=1.0.  The change is O(Re).
    assert 1e-3 < d1 < 4e-3
    assert d1 / d_half == pytest.approx(2.0, rel=0.05)
    # Inertia carries the vortex centre downstream (observed x = 0.5017).
    assert 0.501 < ns1.vortex_x < 0.503
    assert ns1.residual < 1e-12
    assert ns1.nonlinear_iterations <= 10


def test_navier_stokes_re100_ghia():
    ns = solve_reference(64, DEFAULT_GRADING, re=100.0)
    # Ghia, Ghia & Shin (1982), 129^2 grid: centre (0.6172, 0.7344), psi -0.103423.  Their
    # grid spacing 1/128 = 0.0078 bounds how well they locate the centre; observed
    # (0.6157, 0.7373), psi -0.103520.
    assert ns.vortex_x > 0.6
    assert ns.vortex_x == pytest.approx(0.6172, abs=4e-3)
    assert ns.vortex_y == pytest.approx(0.7344, abs=4e-3)
    assert ns.psi_min == pytest.approx(-0.103423, abs=3e-4)


# --- output files --------------------------------------------------------------------------


def test_written_files(ref, written):
    names = sorted(f.name for f in written.iterdir())
    # No temporary file is left behind.
    assert names == ["centreline_u.csv", "centreline_v.csv", "stokes.h5", "summary.json"]

    cu = pd.read_csv(written / "centreline_u.csv")
    cv = pd.read_csv(written / "centreline_v.csv")
    assert list(cu.columns) == ["y_over_L", "u_over_U"]
    assert list(cv.columns) == ["x_over_L", "v_over_U"]
    for frame, col in ((cu, "y_over_L"), (cv, "x_over_L")):
        assert len(frame) == 101
        np.testing.assert_allclose(frame[col], np.linspace(0.0, 1.0, 101), atol=1e-15)
    assert cu["u_over_U"].iloc[0] == 0.0 and cu["u_over_U"].iloc[-1] == 1.0
    assert cv["v_over_U"].iloc[0] == 0.0 and cv["v_over_U"].iloc[-1] == 0.0

    summ = json.loads((written / "summary.json").read_text())
    for key in ("psi_min", "vortex_x_over_L", "vortex_y_over_L", "u_min", "u_min_y_over_L",
                "v_max", "v_max_x_over_L", "v_min", "v_min_x_over_L", "mesh", "solve_seconds",
                "corner_eddy_psi", "residual", "re"):
        assert key in summ, key
    assert summ["psi_min"] == ref.psi_min and summ["re"] is None
    # Refined extrema are at least as extreme as the samples, and close to them.
    assert summ["u_min"] <= cu["u_over_U"].min() < summ["u_min"] + 1e-3
    assert summ["v_max"] >= cv["v_over_U"].max() > summ["v_max"] - 1e-3
    assert summ["v_min"] <= cv["v_over_U"].min() < summ["v_min"] + 1e-3
    # Stokes symmetry: v extrema mirror each other about x = 1/2.
    assert summ["v_max"] == pytest.approx(-summ["v_min"], abs=1e-10)
    assert summ["v_max_x_over_L"] == pytest.approx(1.0 - summ["v_min_x_over_L"], abs=1e-6)

    with h5py.File(written / "stokes.h5", "r") as f:
        assert f["grid/u_over_U"].shape == (201, 201)
        assert f["grid/u_over_U"].attrs["units"] == "U"
        assert f["grid/x_over_L"].attrs["units"] == "L"
        assert f.attrs["equations"] == "Stokes"
        assert f.attrs["length_m"] == 1e-3 and f.attrs["speed_m_per_s"] == 1e-3
        assert json.loads(f.attrs["config"]) == {"n_cells": ref.n_cells, "note": "test"}
        u = f["grid/u_over_U"][()]
        np.testing.assert_allclose(u[-1, 1:-1], 1.0, atol=1e-13)  # lid row, j = y index
        np.testing.assert_allclose(f["centreline_u/u_over_U"][()], cu["u_over_U"])
        speed = np.hypot(u, f["grid/v_over_U"][()])
        np.testing.assert_allclose(f["grid/speed_over_U"][()], speed)


def test_load_reference_round_trip(ref, written):
    loaded = load_reference(written / "stokes.h5")
    rng = np.random.default_rng(20240611)
    p = rng.random((2000, 2))
    # Rebuilt from the stored mesh and dofs: agreement to round-off, well within 1e-4 U.
    assert np.abs(loaded.velocity(p) - ref.velocity(p)).max() < 1e-12
    assert np.abs(loaded.stream_function(p) - ref.stream_function(p)).max() < 1e-14
    assert loaded.psi_min == ref.psi_min and loaded.mesh == ref.mesh and loaded.re is None
    np.testing.assert_allclose(loaded.velocity(np.array([[0.5, 1.0]])), [[1.0, 0.0]])


def test_snakemake_script(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(SCRIPT.parent))  # as Snakemake does for a local script

    class Params(SimpleNamespace):
        def items(self):
            return vars(self).items()

    out = tmp_path / "results" / "reference"
    smk = SimpleNamespace(
        params=Params(n_cells=8, grading=1.0, re=None, grid_n=11, line_n=11, length=2e-3,
                      speed=1e-3, code="abc"),
        output=[str(out / n) for n in ("stokes.h5", "centreline_u.csv", "centreline_v.csv",
                                       "summary.json")],
        log=[str(tmp_path / "reference.log")],
    )
    runpy.run_path(str(SCRIPT), init_globals={"snakemake": smk})
    assert all(Path(o).is_file() for o in smk.output)
    assert len(pd.read_csv(out / "centreline_u.csv")) == 11
    with h5py.File(out / "stokes.h5", "r") as f:
        assert f.attrs["length_m"] == 2e-3
        assert json.loads(f.attrs["config"])["code"] == "abc"
    assert "wrote" in (tmp_path / "reference.log").read_text()


# --- bad input -----------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [0, -4, 1, 2.5, 64.0, "64", None, True])
def test_bad_n_cells(bad):
    with pytest.raises(ValueError, match="n_cells"):
        solve_reference(bad)


def test_bad_arguments(ref, tmp_path):
    with pytest.raises(ValueError, match="grading"):
        solve_reference(8, grading=-1.0)
    with pytest.raises(ValueError, match="re must be"):
        solve_reference(8, re=float("nan"))
    with pytest.raises(ValueError, match="lid_corners"):
        solve_reference(8, lid_corners="both")
    with pytest.raises(ValueError, match="unit square"):
        ref.velocity(np.array([[0.5, 0.5], [1.01, 0.5]]))
    with pytest.raises(ValueError, match="unit square"):
        ref.stream_function(np.array([[-0.001, 0.5]]))
    with pytest.raises(ValueError, match="shape"):
        ref.velocity(np.array([0.5, 0.5]))
    with pytest.raises(FileNotFoundError, match="run the reference step"):
        load_reference(tmp_path / "missing.h5")
    (tmp_path / "junk.h5").write_text("not hdf5")
    with pytest.raises(ValueError, match="rerun the reference step"):
        load_reference(tmp_path / "junk.h5")


def test_navier_stokes_reference_of_the_re100_regime_matches_ghia_on_both_centrelines():
    # the mesh a study's Re = 100 regime solves on (reference.n_cells and grading of
    # config.yaml: the defaults), against the independent table of Ghia, Ghia & Shin (1982)
    ns = solve_reference(DEFAULT_N_CELLS, DEFAULT_GRADING, re=100.0)
    table = pd.read_csv(Path(__file__).resolve().parents[1] / "validation/ghia1982_re100.csv")
    table = table[(table["coord"] > 0) & (table["coord"] < 1)]  # the wall ends are boundary data
    u = table[table["line"] == "u_vs_y"]
    v = table[table["line"] == "v_vs_x"]
    got_u = ns.velocity(np.column_stack([np.full(len(u), 0.5), u["coord"]]))[:, 0]
    got_v = ns.velocity(np.column_stack([v["coord"], np.full(len(v), 0.5)]))[:, 1]
    assert len(u) >= 15 and len(v) >= 15
    assert np.abs(got_u - u["value"].to_numpy()).max() < 0.01  # U
    assert np.abs(got_v - v["value"].to_numpy()).max() < 0.01
    assert ns.residual < 1e-10
