"""benchmarks/limits.py times the same work in each form: its IEEE copies of the passes give
the solver's own results bit for bit, and the fast-math copies the same formulas to
round-off (so a time difference is the arithmetic's, not different work)."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def limits():
    from benchmarks import limits as module

    return module


def _outputs(limits, state, params, fastmath) -> dict[str, np.ndarray]:
    calls, out, _ = limits.pass_calls("paper", state, params, fastmath)
    for name in limits.PASSES["paper"]:
        calls[name]()
    return {k: v.copy() for k, v in out.items()}


def test_the_forms_do_the_solvers_work(limits) -> None:
    """`paper` 20^2 random after 1000 steps: the IEEE copies of the three passes reproduce
    the solver's evaluation exactly (the densities it stored, and its accelerations, XSPH
    increments and energy rates for the same state), and the reassociated copies agree to
    1e-9 of each field's largest value (the same formulas summed in another order)."""
    from benchmarks import paired_speed
    from sphcore.records import HISTORY_FIELDS
    from sphcore.schemes import get_scheme

    state, params = paired_speed.spun_up("paper", 20, "random")
    ieee = _outputs(limits, state, params, False)
    solver = get_scheme("paper").Stepper(limits.in_cell_order("paper", state), params)
    solver.advance(True, 1, np.full((1, len(HISTORY_FIELDS)), np.nan))  # one evaluation first
    # the solver's first step evaluates at the state's x and v (v_pred = v^0 there); the
    # copies start from nan outputs, so each value compared is one a copy wrote
    nf = solver.k.n_fluid
    np.testing.assert_array_equal(ieee["rho"], solver.state.rho)
    np.testing.assert_array_equal(ieee["eps"], solver.eps)
    for key in ("a", "av", "de"):
        np.testing.assert_array_equal(ieee[key][:nf], getattr(solver, key)[:nf], err_msg=key)
    fast = _outputs(limits, state, params, limits.FORMS["reassoc"])
    for key, want in ieee.items():
        want, got = (v[:nf] if key in ("a", "av", "de") else v for v in (want, fast[key]))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.abs(want).max(),
                                   err_msg=key)
