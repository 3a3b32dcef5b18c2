"""Runs: stability limits, divergence handling, the cavity vortex, reproducibility, run files."""

from __future__ import annotations

import datetime
import json

import h5py
import numpy as np
import pytest

import sphcore
from sphcore.cavity.case import initial_particles, run_case
from sphcore.files.runs import read_run
from sphcore.params import CaseSpec
from sphcore.records import SimulationDiverged
from sphcore.reference import solve_reference
from sphcore.schemes import get_scheme
from sphcore.schemes import timestep_warnings as scheme_warnings
from sphcore.schemes.paper import scheme as paper
from sphcore.schemes.paper.params import PaperParams
from sphcore.schemes.paper.scheme import timestep_limits
from sphcore.schemes.tvf.params import TVFParams
from sphcore.solver.loop import simulate


def timestep_warnings(params, n):
    return scheme_warnings(paper, params, n)


def test_timestep_limits_follow_the_formulas() -> None:
    p = PaperParams()
    lim = timestep_limits(p, 40)
    h = 1e-3 / 40
    assert lim["viscous"] == pytest.approx(0.125 * h * h / 1e-6)
    assert lim["acoustic"] == pytest.approx(0.25 * h / 0.01)
    # wall force: 1/omega, omega^2 = (p1 - p2) D / r0^2 = 8 D / r0^2
    assert lim["wall_force"] == pytest.approx((h / 2) / np.sqrt(8 * 1e-2))


def test_stability_check_flags_dt_above_viscous_limit() -> None:
    assert timestep_warnings(PaperParams(), 40) == []  # the paper's dt is fine at 40^2
    warnings = timestep_warnings(PaperParams(dt=1e-4), 40)  # viscous limit 7.8e-5 s
    assert any("viscous" in w for w in warnings)
    # at 80^2 the paper's dt exceeds 0.125 h^2/nu = 1.95e-5 s, slightly
    assert any("viscous" in w for w in timestep_warnings(PaperParams(), 80))


def test_absurd_dt_diverges_with_a_file_marked_diverged(tmp_path) -> None:
    # on_divergence = fail: the last good state is kept beside, never at, the run file's path,
    # and the error names the file that holds it
    out = tmp_path / "bad.h5"
    kept = tmp_path / "bad.diverged.h5"
    with pytest.raises(SimulationDiverged, match=f"diverged at step.*{kept}"):
        run_case(CaseSpec("random", 20), PaperParams(dt=5e-2, steps=50), out, progress=False)
    assert not out.exists()
    data = read_run(kept)
    assert data.attrs["status"] == "diverged"
    assert data.attrs["steps_done"] < 50
    assert np.isfinite(data.final["x"]).all()  # the last good state, not the broken one
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp leftovers
    # on_divergence = record: the run file itself, marked diverged; the stale file goes
    run_case(CaseSpec("random", 20), PaperParams(dt=5e-2, steps=50), out, progress=False,
             on_divergence="record")
    assert read_run(out).attrs["status"] == "diverged"
    assert not kept.exists()


def test_a_good_rerun_removes_what_a_diverged_attempt_left(tmp_path) -> None:
    out = tmp_path / "run.h5"
    with pytest.raises(SimulationDiverged):
        run_case(CaseSpec("random", 10), PaperParams(dt=5e-2, steps=5), out, progress=False)
    assert (tmp_path / "run.diverged.h5").exists()
    (tmp_path / ".run.h5.tmp-999999999").write_bytes(b"half a file")  # a killed writer's
    run_case(CaseSpec("random", 10), PaperParams(steps=5), out, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]


@pytest.fixture(scope="module")
def stokes():
    """The Stokes cavity (non-dimensional: x/L, u/U); 32 graded cells resolve it to ~1e-4 U,
    far below the SPH deviations compared with it below."""
    return solve_reference(n_cells=32, grading=3.0)


def flow_against_stokes(x: np.ndarray, v: np.ndarray, n: int, stokes) -> tuple[float, float]:
    """(shape, return) of a final state [m, m/s] against the Stokes flow at the particles:
    shape = sum u.u_ref / sqrt(sum |u|^2 sum |u_ref|^2) over all fluid particles (1: the
    same flow pattern up to a factor), and return = the least-squares amplitude
    sum u u_ref / sum u_ref^2 of the horizontal velocity of the two particle columns next to
    x = L/2 where the reference flows back (u_ref < -0.05 U): 1 is the reference strength."""
    p = PaperParams()
    xo, u = x / p.length, v / p.lid_speed
    ref = stokes.velocity(np.clip(xo, 0.0, 1.0))
    shape = float((u * ref).sum() / np.sqrt((u * u).sum() * (ref * ref).sum()))
    back = (np.abs(xo[:, 0] - 0.5) < 1.0 / n) & (ref[:, 0] < -0.05)
    assert back.sum() >= n  # both columns, over about half the height
    strength = float((u[back, 0] * ref[back, 0]).sum() / (ref[back, 0] ** 2).sum())
    return shape, strength


@pytest.fixture(scope="module")
def regular_40():
    """The paper's 40^2 regular run, t = 0.15 s (7500 steps of 2e-5 s)."""
    p = PaperParams()
    result = simulate(initial_particles(CaseSpec("regular", 40), p), paper, p, progress=False)
    assert result.status == "complete"
    nf = result.particles.n_fluid
    return result.particles.x[:nf], result.particles.v[:nf]


def test_40_regular_cavity_has_the_stokes_shape_with_a_weaker_return_flow(regular_40,
                                                                          stokes) -> None:
    """FORMULATION, "What to expect" (measured with the book's code): "At t = 0.15 s the 40^2
    regular run has the Stokes shape with the return flow about 15-20 % weaker than the
    reference", i.e. a return strength of 0.80-0.85. Our strength is a least-squares amplitude
    over the particles of the two central columns, not the book's single reading, so the band
    is that range widened by 0.05 on either side: [0.75, 0.90] (this code: 0.843). "The Stokes
    shape": the velocity field at the particles correlates with the reference to better than
    0.95 (this code: 0.978; a 20^2 run, not spun up, gives 0.80). The band checks the flow, not
    each constant: doubling eta (0.74) or the XSPH eps_X (shape 0.21) leaves it, halving either
    does not; the transcription tests pin the equations themselves."""
    shape, strength = flow_against_stokes(*regular_40, 40, stokes)
    assert shape > 0.95, f"velocity field correlates with Stokes to only {shape:.3f}"
    assert 0.75 <= strength <= 0.90, f"return flow at {strength:.3f} of the Stokes strength"


def test_short_20_cavity_run_develops_a_clockwise_vortex(tmp_path, regular_40, stokes) -> None:
    """FORMULATION: at t = 0.15 s "20^2 has not yet spun up fully": a clockwise vortex of the
    Stokes pattern (correlation > 0.7, this code 0.80) whose return flow is there (strength
    > 0.1 of the reference) but clearly weaker than 40^2's (this code: 0.35 against 0.84), i.e.
    below the 40^2 band's lower edge 0.75."""
    steps = 7500
    data = run_case(CaseSpec("regular", 20), PaperParams(steps=steps), tmp_path / "r.h5",
                    snapshot_every=1500, progress=False)
    assert data.complete
    x = data.final["x"] / 1e-3
    u = data.final["v"][:, 0] / 1e-3
    assert np.isfinite(u).all()
    central = np.abs(x[:, 0] - 0.5) < 0.06  # the two columns next to x = L/2
    top = central & (x[:, 1] > 0.85)
    assert u[top].mean() > 0.2  # dragged along by the lid
    shape, strength = flow_against_stokes(data.final["x"], data.final["v"], 20, stokes)
    assert shape > 0.7
    assert 0.1 < strength < 0.75
    assert strength < flow_against_stokes(*regular_40, 40, stokes)[1] - 0.2
    assert np.allclose(data.final["rho"], 1000.0, rtol=1e-12)  # the scheme's constant density
    assert sorted(data.snapshots) == [1500, 3000, 4500, 6000, 7500]
    np.testing.assert_array_equal(data.snapshots[7500]["x"], data.final["x"])
    assert data.history["time"][-1] == pytest.approx(steps * 2e-5)
    assert len(data.history["kinetic_energy"]) == steps


def test_same_seed_same_run(tmp_path) -> None:
    p = PaperParams(steps=100)
    a = run_case(CaseSpec("random", 20, seed=9), p, tmp_path / "a.h5", progress=False)
    b = run_case(CaseSpec("random", 20, seed=9), p, tmp_path / "b.h5", progress=False)
    for key in ("x", "v", "rho"):
        np.testing.assert_array_equal(a.final[key], b.final[key])


RUN_ATTRS = ("format", "case_id", "distribution", "n", "seed", "jitter", "boundary", "scheme",
             "dt", "steps", "steps_done", "params", "timestep_limits", "sphcore_version",
             "source_hash", "solver_hash", "wall_seconds", "particle_steps_per_second", "status",
             "message", "n_fluid", "n_wall", "spacing", "h", "particle_mass", "relaxed",
             "created")  # README "Run files": the attributes of /
HISTORY_UNITS = {"time": "s", "kinetic_energy": "J/m", "max_speed": "m/s", "rho_min": "kg/m^3",
                 "rho_max": "kg/m^3", "min_distance": "m"}


def test_run_file_layout(tmp_path) -> None:
    """Every field of the run-file contract (README "Run files", sphcore.files.runs) for a
    pseudo-random 10^2 paper run of 20 steps, snapshots every 10 and history every 5 steps,
    each checked against what it means, not against what the code happened to write."""
    n, steps, dt, length, speed, rho0 = 10, 20, 2e-5, 1e-3, 1e-3, 1000.0
    d = length / n
    out = tmp_path / "run.h5"
    t0 = datetime.datetime.now(datetime.UTC)
    run_case(CaseSpec("pseudorandom", n, seed=2), PaperParams(steps=steps), out,
             snapshot_every=10, history_every=5, progress=False)
    with h5py.File(out, "r") as f:
        a = dict(f.attrs)
        assert sorted(set(RUN_ATTRS) - set(a)) == []
        assert a["format"] == "sphcore-run/1"
        assert (a["case_id"], a["distribution"], a["n"], a["seed"]) == \
            ("pseudorandom_10", "pseudorandom", n, 2)
        assert (a["jitter"], a["boundary"], a["scheme"]) == (0.3, "reflect", "paper")
        assert (a["dt"], a["steps"], a["steps_done"]) == (dt, steps, steps)
        assert json.loads(a["params"]) == PaperParams(steps=steps).to_dict()
        limits = json.loads(a["timestep_limits"])  # [s], h = d
        assert limits == pytest.approx({"viscous": 0.125 * d * d / 1e-6,
                                        "acoustic": 0.25 * d / 0.01,
                                        "wall_force": (d / 2) / np.sqrt(8 * 1e-2)})
        assert a["sphcore_version"] == sphcore.__version__
        for key in ("source_hash", "solver_hash"):
            assert len(a[key]) == 16 and int(a[key], 16) >= 0, key
        assert a["status"] == "complete" and str(steps) in a["message"]
        assert (a["n_fluid"], a["n_wall"]) == (n * n, 8 * n)
        assert a["spacing"] == pytest.approx(d) and a["h"] == pytest.approx(d)
        assert a["particle_mass"] == pytest.approx(rho0 * d * d)  # m = rho0 Delta^2
        assert not a["relaxed"]
        assert a["wall_seconds"] > 0
        assert a["particle_steps_per_second"] == pytest.approx(
            (n * n + 8 * n) * steps / a["wall_seconds"])
        created = datetime.datetime.fromisoformat(a["created"])
        assert t0 - datetime.timedelta(seconds=1) <= created <= datetime.datetime.now(
            datetime.UTC)

        # initial state: the lattice shifted by at most 0.3 d per coordinate, reflected to keep
        # d/2 off the walls; at rest
        x0 = f["initial/x"][()]
        assert x0.shape == (n * n, 2) and f["initial/v"].shape == (n * n, 2)
        shift = (x0 / d - 0.5) - np.round(x0 / d - 0.5)
        assert np.abs(shift).max() <= 0.3 + 1e-9
        assert x0.min() >= d / 2 - 1e-15 and x0.max() <= length - d / 2 + 1e-15
        np.testing.assert_array_equal(f["initial/v"][()], 0.0)

        # walls: 8n on the four wall lines at spacing d/2, the lid row (2n + 1, both top
        # corners) first, moving at (U, 0); all the others still
        wx, wv = f["walls/x"][()], f["walls/v"][()]
        assert wx.shape == wv.shape == (8 * n, 2)
        lid = 2 * n + 1
        np.testing.assert_allclose(wx[:lid, 1], length)
        np.testing.assert_allclose(np.sort(wx[:lid, 0]), np.arange(lid) * d / 2, atol=1e-15)
        np.testing.assert_array_equal(wv[:lid], np.tile([speed, 0.0], (lid, 1)))
        np.testing.assert_array_equal(wv[lid:], 0.0)
        on_a_wall = (np.isclose(wx, 0.0, rtol=0, atol=1e-15)
                     | np.isclose(wx, length, rtol=0, atol=1e-15)).any(axis=1)
        assert on_a_wall.all()

        # final state: constant density rho0, p = c^2 rho, energy finite
        for key, shape in (("x", (n * n, 2)), ("v", (n * n, 2)), ("rho", (n * n,)),
                           ("p", (n * n,)), ("e", (n * n,))):
            assert f[f"final/{key}"].shape == shape, key
            assert f[f"final/{key}"].dtype == np.float64, key
        xf, vf = f["final/x"][()], f["final/v"][()]
        np.testing.assert_allclose(f["final/rho"][()], rho0, rtol=1e-12)
        np.testing.assert_allclose(f["final/p"][()], 0.01**2 * rho0, rtol=1e-12)
        assert np.isfinite(f["final/e"][()]).all()
        assert ((xf > 0) & (xf < length)).all()

        # snapshots: zero-padded step names, attributes step and time, the last one = final
        assert sorted(f["snapshots"]) == ["000010", "000020"]
        for name, step in (("000010", 10), ("000020", 20)):
            g = f[f"snapshots/{name}"]
            assert g.attrs["step"] == step
            assert g.attrs["time"] == pytest.approx(step * dt)
            assert sorted(g) == ["p", "rho", "v", "x"]
        np.testing.assert_array_equal(f["snapshots/000020/x"][()], xf)
        np.testing.assert_array_equal(f["snapshots/000020/v"][()], vf)

        # history: every 5th step; units and descriptions; the last entry is the final state
        assert sorted(f["history"]) == sorted(HISTORY_UNITS)
        for key, unit in HISTORY_UNITS.items():
            assert f[f"history/{key}"].shape == (steps // 5,), key
            assert f[f"history/{key}"].attrs["unit"] == unit, key
            assert f[f"history/{key}"].attrs["description"], key
        h = {k: f[f"history/{k}"][()] for k in HISTORY_UNITS}
    np.testing.assert_allclose(h["time"], np.array([5, 10, 15, 20]) * dt, rtol=1e-12)
    mass = rho0 * d * d
    assert h["kinetic_energy"][-1] == pytest.approx(0.5 * mass * (vf**2).sum(), rel=1e-12)
    assert h["max_speed"][-1] == pytest.approx(np.hypot(vf[:, 0], vf[:, 1]).max(), rel=1e-12)
    np.testing.assert_allclose([h["rho_min"], h["rho_max"]], rho0, rtol=1e-12)
    assert (h["min_distance"] > 0).all() and (h["min_distance"] < 2 * d).all()


@pytest.mark.parametrize("scheme_name, params", [
    ("paper", PaperParams(dt=1e-3, steps=50)),  # breaks at step 3
    ("tvf", TVFParams(dt=2e-3, steps=50)),  # breaks at step 3
])
def test_a_diverged_run_keeps_exactly_the_state_after_its_last_good_step(scheme_name, params):
    """An absurd dt breaks the run within a few steps; the state it keeps is bit for bit the
    state of the same run stopped after its last good step (the failing step is undone)."""
    scheme = get_scheme(scheme_name)
    start = initial_particles(CaseSpec("random", 20), params)
    broken = simulate(start, scheme, params, progress=False)
    assert broken.status == "diverged" and 0 < broken.steps_done < 50
    good = simulate(start, scheme, params, steps=broken.steps_done, progress=False)
    assert good.status == "complete"
    for name in ("x", "v", "rho", "p"):
        np.testing.assert_array_equal(getattr(broken.particles, name),
                                      getattr(good.particles, name), err_msg=name)
