"""Runs: stability limits, divergence handling, the cavity vortex, reproducibility, run files."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from sphcore.cavity.case import run_case
from sphcore.io import read_run
from sphcore.params import CaseSpec, SchemeParams
from sphcore.records import SimulationDiverged
from sphcore.schemes import paper
from sphcore.schemes import timestep_warnings as scheme_warnings
from sphcore.schemes.paper import timestep_limits


def timestep_warnings(params, n):
    return scheme_warnings(paper, params, n)


def test_timestep_limits_follow_the_formulas() -> None:
    p = SchemeParams()
    lim = timestep_limits(p, 40)
    h = 1e-3 / 40
    assert lim["viscous"] == pytest.approx(0.125 * h * h / 1e-6)
    assert lim["acoustic"] == pytest.approx(0.25 * h / 0.01)
    # wall force: 1/omega, omega^2 = (p1 - p2) D / r0^2 = 8 D / r0^2
    assert lim["wall_force"] == pytest.approx((h / 2) / np.sqrt(8 * 1e-2))


def test_stability_check_flags_dt_above_viscous_limit() -> None:
    assert timestep_warnings(SchemeParams(), 40) == []  # the paper's dt is fine at 40^2
    warnings = timestep_warnings(SchemeParams(dt=1e-4), 40)  # viscous limit 7.8e-5 s
    assert any("viscous" in w for w in warnings)
    # at 80^2 the paper's dt exceeds 0.125 h^2/nu = 1.95e-5 s, slightly
    assert any("viscous" in w for w in timestep_warnings(SchemeParams(), 80))


def test_absurd_dt_diverges_with_a_file_marked_diverged(tmp_path) -> None:
    # on_divergence = fail: the last good state is kept beside, never at, the run file's path,
    # and the error names the file that holds it
    out = tmp_path / "bad.h5"
    kept = tmp_path / "bad.diverged.h5"
    with pytest.raises(SimulationDiverged, match=f"diverged at step.*{kept}"):
        run_case(CaseSpec("random", 20), SchemeParams(dt=5e-2, steps=50), out, progress=False)
    assert not out.exists()
    data = read_run(kept)
    assert data.attrs["status"] == "diverged"
    assert data.attrs["steps_done"] < 50
    assert np.isfinite(data.final["x"]).all()  # the last good state, not the broken one
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp leftovers
    # on_divergence = record: the run file itself, marked diverged; the stale file goes
    run_case(CaseSpec("random", 20), SchemeParams(dt=5e-2, steps=50), out, progress=False,
             on_divergence="record")
    assert read_run(out).attrs["status"] == "diverged"
    assert not kept.exists()


def test_a_good_rerun_removes_what_a_diverged_attempt_left(tmp_path) -> None:
    out = tmp_path / "run.h5"
    with pytest.raises(SimulationDiverged):
        run_case(CaseSpec("random", 10), SchemeParams(dt=5e-2, steps=5), out, progress=False)
    assert (tmp_path / "run.diverged.h5").exists()
    (tmp_path / ".run.h5.tmp-999999999").write_bytes(b"half a file")  # a killed writer's
    run_case(CaseSpec("random", 10), SchemeParams(steps=5), out, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]


def test_short_20_cavity_run_develops_a_clockwise_vortex(tmp_path) -> None:
    # the paper's 7500 steps (t = 0.15 s); at t = 0.05 s the return flow has not formed yet
    steps = 7500
    data = run_case(CaseSpec("regular", 20), SchemeParams(steps=steps), tmp_path / "r.h5",
                    snapshot_every=1500, progress=False)
    assert data.complete
    x = data.final["x"] / 1e-3
    u = data.final["v"][:, 0] / 1e-3
    assert np.isfinite(u).all()
    central = np.abs(x[:, 0] - 0.5) < 0.06  # the two columns next to x = L/2
    top = central & (x[:, 1] > 0.85)
    below_centre = central & (x[:, 1] > 0.25) & (x[:, 1] < 0.5)
    assert u[top].mean() > 0.2  # dragged along by the lid
    assert u[below_centre].max() < -0.02  # the return flow: clockwise circulation
    assert np.allclose(data.final["rho"], 1000.0, rtol=1e-12)  # the scheme's constant density
    assert sorted(data.snapshots) == [1500, 3000, 4500, 6000, 7500]
    np.testing.assert_array_equal(data.snapshots[7500]["x"], data.final["x"])
    assert data.history["time"][-1] == pytest.approx(steps * 2e-5)
    assert len(data.history["kinetic_energy"]) == steps


def test_same_seed_same_run(tmp_path) -> None:
    p = SchemeParams(steps=100)
    a = run_case(CaseSpec("random", 20, seed=9), p, tmp_path / "a.h5", progress=False)
    b = run_case(CaseSpec("random", 20, seed=9), p, tmp_path / "b.h5", progress=False)
    for key in ("x", "v", "rho"):
        np.testing.assert_array_equal(a.final[key], b.final[key])


def test_run_file_layout(tmp_path) -> None:
    out = tmp_path / "run.h5"
    run_case(CaseSpec("pseudorandom", 10, seed=2), SchemeParams(steps=20), out,
             snapshot_every=10, history_every=5, progress=False)
    with h5py.File(out, "r") as f:
        assert f.attrs["format"] == "sphcore-run/1"
        assert f.attrs["status"] == "complete"
        assert f.attrs["case_id"] == "pseudorandom_10"
        for key in ("distribution", "n", "seed", "scheme", "dt", "steps", "params",
                    "sphcore_version", "source_hash", "wall_seconds",
                    "particle_steps_per_second"):
            assert key in f.attrs, key
        assert f["initial/x"].shape == (100, 2)
        assert f["walls/x"].shape == (80, 2)
        assert f["final/v"].shape == (100, 2)
        assert sorted(f["snapshots"]) == ["000010", "000020"]
        assert f["history/time"].shape == (4,)
        assert f["history/kinetic_energy"].attrs["unit"] == "J/m"
