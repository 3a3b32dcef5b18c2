"""Pre-relaxation: the stopping rule (README "Pre-relaxation", sphcore.cavity.relax) on
kinetic-energy histories built by hand, and a real relaxation that hits its step cap.

The rule: stop once the kinetic energy has peaked and fallen below ``ke_fraction`` of its peak,
not before ``min_steps``, at the latest after ``max_steps``.
"""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest

from sphcore.cavity.relax import relax_case, settled, stop_summary
from sphcore.params import CaseSpec
from sphcore.schemes.paper.params import PaperParams

PEAK_STEP = 50
TAU = 10.0  # decay time of the synthetic history [steps]
PEAK = 3.0e-12  # J/m


def rise_then_decay(steps: int) -> np.ndarray:
    """KE after step s = 1..steps: a linear rise to PEAK at PEAK_STEP, then PEAK e^{-(s-P)/TAU}."""
    s = np.arange(1, steps + 1, dtype=float)
    return np.where(s <= PEAK_STEP, PEAK * s / PEAK_STEP, PEAK * np.exp(-(s - PEAK_STEP) / TAU))


def first_step_below(fraction: float) -> int:
    """The decay falls below fraction * PEAK once s - PEAK_STEP > TAU ln(1/fraction)."""
    return PEAK_STEP + math.floor(TAU * math.log(1.0 / fraction)) + 1


@pytest.mark.parametrize("fraction", [1e-1, 1e-3, 1e-6])
def test_a_decaying_history_settles_exactly_when_it_falls_below_the_fraction(fraction) -> None:
    stop = first_step_below(fraction)  # 74, 120, 189
    ke = rise_then_decay(stop + 20)
    assert ke[stop - 2] >= fraction * PEAK > ke[stop - 1]  # the construction itself
    for step in range(1, stop + 20):
        assert settled(step, ke[:step], fraction, min_steps=1) == (step >= stop), step


def test_no_stop_before_min_steps_even_when_decayed() -> None:
    ke = rise_then_decay(400)
    stop = first_step_below(1e-3)
    min_steps = stop + 100
    for step in (stop, stop + 50, min_steps - 1):
        assert not settled(step, ke[:step], 1e-3, min_steps)
    assert settled(min_steps, ke[:min_steps], 1e-3, min_steps)


def test_a_history_that_never_decays_never_settles() -> None:
    constant = np.full(500, PEAK)  # a steady motion: the last value is the peak
    rising = PEAK * np.arange(1, 501) / 500  # still speeding up
    slow = PEAK * np.exp(-np.arange(500) / 1e4)  # decays, but only to 95 % of the peak
    for ke in (constant, rising, slow):
        for step in (1, 10, 100, 500):
            assert not settled(step, ke[:step], 1e-3, min_steps=1)


def test_a_layout_that_never_moves_is_at_rest_after_min_steps() -> None:
    # nothing moves (a peak of exactly 0): the layout is an equilibrium of the scheme already
    at_rest = np.zeros(500)
    assert not settled(9, at_rest[:9], 1e-3, min_steps=10)
    assert settled(10, at_rest[:10], 1e-3, min_steps=10)
    summary = stop_summary(at_rest[:10], 10, True, 1e-3, min_steps=10)
    assert summary["relax_stop_reason"] == "at_rest" and summary["ke_peak"] == 0.0
    # a single moving step is not rest
    assert not settled(10, np.r_[np.zeros(9), 1e-30], 1e-3, min_steps=10)


def test_a_delta_relaxation_of_a_random_layout_stops_at_rest(tmp_path) -> None:
    """Under delta any layout at rho0 and rest is an exact equilibrium (docs/schemes/delta.md,
    "What to expect"): the relaxation stops after min_steps, every particle where it was."""
    from sphcore.schemes.delta.params import DeltaParams

    data = relax_case(CaseSpec("random", 10, seed=5), DeltaParams(), tmp_path / "r.h5",
                      ke_fraction=1e-6, max_steps=400, min_steps=7, progress=False)
    assert data.attrs["relax_stop_reason"] == "at_rest"
    assert 7 <= data.attrs["steps_done"] <= 8  # the stop is checked per chunk of 4 steps
    np.testing.assert_array_equal(data.final["x"], data.initial_x)


def test_stop_summary_reasons_and_energies() -> None:
    stop = first_step_below(1e-3)
    ke = rise_then_decay(stop)
    done = stop_summary(ke, stop, True, 1e-3, min_steps=10)
    assert done["relax_stop_reason"] == "ke_fraction"
    assert done["relax_steps"] == stop
    assert done["ke_peak"] == pytest.approx(PEAK, rel=1e-15)
    assert done["ke_final"] == pytest.approx(PEAK * math.exp(-(stop - PEAK_STEP) / TAU),
                                             rel=1e-12)
    assert done["ke_final"] < 1e-3 * done["ke_peak"]
    # the same history cut off before it fell far enough: the cap came first
    early = stop_summary(ke[: stop - 1], stop - 1, True, 1e-3, min_steps=10)
    assert early["relax_stop_reason"] == "max_steps"
    assert early["ke_final"] >= 1e-3 * early["ke_peak"]
    # a decayed history that ended before min_steps did not meet the rule either
    assert stop_summary(ke, stop, True, 1e-3, min_steps=stop + 1)["relax_stop_reason"] == \
        "max_steps"
    never = stop_summary(np.full(300, PEAK), 300, True, 1e-3, min_steps=10)
    assert never["relax_stop_reason"] == "max_steps"
    assert never["ke_final"] == never["ke_peak"] == PEAK
    # a run that diverged says so, whatever its energy did
    broken = stop_summary(ke, stop, False, 1e-3, min_steps=10)
    assert broken["relax_stop_reason"] == "diverged"
    assert broken["ke_peak"] == pytest.approx(PEAK, rel=1e-15)


def test_relaxation_that_has_not_settled_stops_at_max_steps(tmp_path) -> None:
    """A random 10^2 layout, walls still: the background pressure starts to spread the
    particles from rest, so after 30 steps the kinetic energy is far above 1e-6 of its peak:
    the relaxation runs to max_steps and says why."""
    out = tmp_path / "relax.h5"
    data = relax_case(CaseSpec("random", 10, seed=5), PaperParams(), out, ke_fraction=1e-6,
                      max_steps=30, min_steps=5, progress=False)
    assert data.attrs["relax_stop_reason"] == "max_steps"
    with h5py.File(out, "r") as f:
        attrs = dict(f.attrs)
        ke = f["history/kinetic_energy"][()]
        walls_v = f["walls/v"][()]
    assert attrs["status"] == "complete"
    assert attrs["relax_stop_reason"] == "max_steps"
    assert attrs["relax_steps"] == attrs["steps_done"] == attrs["steps"] == 30
    assert attrs["max_steps"] == 30 and attrs["min_steps"] == 5
    assert attrs["ke_fraction"] == 1e-6
    assert len(ke) == 30 and ke.max() > 0
    assert attrs["ke_peak"] == pytest.approx(ke.max(), rel=1e-12)
    assert attrs["ke_final"] == pytest.approx(ke[-1], rel=1e-12)
    assert attrs["ke_final"] > 1e-6 * attrs["ke_peak"]
    # every wall is still during a relaxation, the lid included
    assert attrs["lid_speed_during_relaxation"] == 0.0
    np.testing.assert_array_equal(walls_v, 0.0)
    assert json.loads(attrs["params"])["lid_speed"] == PaperParams().lid_speed


def test_the_lid_at_rest_flow_is_read_from_the_relaxation_file(tmp_path) -> None:
    """The report's lid-at-rest flow (present/report/coherent.rest_flow) from a real `tvf`
    relaxation of a random 10^2 layout: its RMS speed at the last step, taken from the kinetic
    energy, equals the RMS of the final fluid velocities computed directly; the density of a
    disordered layout by kernel summation is not rho0 at the first step. Under `delta` the same
    layout stays at rest at rho0."""
    from sphcore.present.report.coherent import rest_flow
    from sphcore.schemes.delta.params import DeltaParams
    from sphcore.schemes.tvf.params import TVFParams

    case = CaseSpec("random", 10, seed=3)
    params = TVFParams()
    data = relax_case(case, params, tmp_path / "tvf.h5", ke_fraction=1e-6, max_steps=40,
                      min_steps=40, progress=False)
    flow = rest_flow(tmp_path / "tvf.h5")
    v = data.final["v"][: data.attrs["n_fluid"]]
    direct = math.sqrt(float(np.mean(np.sum(v**2, axis=1)))) / params.lid_speed
    assert flow["time"][-1] == pytest.approx(40 * data.attrs["dt"], rel=1e-12)
    assert flow["speed"][-1] == pytest.approx(direct, rel=1e-9) and direct > 0
    lo, hi = flow["rho"]
    assert lo < 1.0 < hi
    relax_case(case, DeltaParams(), tmp_path / "delta.h5", ke_fraction=1e-6, max_steps=40,
               min_steps=8, progress=False)
    still = rest_flow(tmp_path / "delta.h5")
    assert not np.any(still["speed"] > 0) and still["rho"] == (1.0, 1.0)
    assert rest_flow(tmp_path / "missing.h5") is None
