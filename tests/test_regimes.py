"""Regimes (study.regimes): the viscosity follows from Re with L, U and rho0 fixed, the end time
replaces each scheme's own, `paper` keeps the paper's dt in the paper's regime and takes its
stability limits outside it, the default regime is the configured study exactly, and each
bad regime is one sentence naming its key before anything runs."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from sphcore.schemes import get_scheme
from sphcore.study.config import ConfigError, case_table, scheme_params, validate_config
from sphcore.study.regimes import physics_reynolds, regime_params, regimes

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow/schemas/config.schema.yaml"
BASE = yaml.safe_load((ROOT / "config.yaml").read_text())
TWO = [{"reynolds": 1, "t_end": 0.6}, {"reynolds": 100, "t_end": 10.0}]


def config(regime_list=None, spin_up_s=None, **study) -> dict:
    c = copy.deepcopy(BASE)
    if regime_list is not None:
        c["study"]["regimes"] = regime_list
    if spin_up_s is not None:
        c["postprocessing"]["spin_up_s"] = spin_up_s
    c["study"].update(study)
    return validate_config(c, SCHEMA)


def test_the_default_regime_is_the_configured_study() -> None:
    c = config()
    (only,) = regimes(c)
    assert only.reynolds == pytest.approx(1.0) and only.t_end is None and only.paper_regime
    for scheme in c["study"]["schemes"]:
        assert regime_params(c, scheme, only) == scheme_params(c, scheme)
    table = case_table(c)
    assert "regular_20" in set(table["case_id"])  # ids and paths as without regimes
    assert set(table["regime"]) == {only.name}


def test_the_viscosity_follows_from_re_with_l_u_and_rho0_fixed() -> None:
    c = config(TWO)
    low, high = regimes(c)
    p = c["physics"]
    for scheme in c["study"]["schemes"]:
        params = regime_params(c, scheme, high)
        assert params.eta == pytest.approx(p["rho0"] * p["lid_speed"] * p["length"] / 100)
        assert physics_reynolds({**p, "eta": params.eta}) == pytest.approx(100)
        assert regime_params(c, scheme, low).eta == p["eta"]


def test_the_end_time_replaces_each_schemes_own() -> None:
    c = config(TWO)
    for regime in regimes(c):
        for scheme in c["study"]["schemes"]:
            params = regime_params(c, scheme, regime)
            module = get_scheme(scheme)
            for n in (20, 80):
                dt = module.resolved_dt(params, n)
                steps = module.resolved_steps(params, n)
                assert (steps - 1) * dt < regime.t_end <= steps * dt * (1 + 1e-12)


def test_paper_keeps_the_papers_dt_in_its_regime_and_takes_its_limits_outside() -> None:
    c = config(TWO)
    low, high = regimes(c)
    paper = get_scheme("paper")
    assert paper.resolved_dt(regime_params(c, "paper", low), 80) == 2e-5
    params = regime_params(c, "paper", high)
    for n in (20, 40, 60, 80):
        limits = paper.timestep_limits(params, n)
        assert paper.resolved_dt(params, n) == min(limits.values())
    # at Re = 100 the wall force is the binding limit: 1/omega with omega^2 = 8 D / r0^2
    d = c["physics"]["length"] / 80
    assert paper.resolved_dt(params, 80) == pytest.approx((0.5 * d) / (8 * 1e-2) ** 0.5)


def test_several_regimes_put_the_regime_in_every_case_id() -> None:
    table = case_table(config(TWO))
    assert len(table) == 2 * len(case_table(config()))
    assert all(cid.startswith(("re1_t0.6_", "re100_t10_")) for cid in table["case_id"])
    assert set(table.loc[table["relaxed"], "parent"]) == {"re1_t0.6_random_60",
                                                          "re100_t10_random_60"}


@pytest.mark.parametrize(("regime_list", "key", "words"), [
    ([{"reynolds": 0}], "study.regimes[0].reynolds", "valid under"),
    ([{"reynolds": -5, "t_end": 1.0}], "study.regimes[0].reynolds", "valid under"),
    ([{"reynolds": 100, "t_end": 0.04}], "study.regimes[0].t_end", "spin-up"),
    # with a short spin-up: 5 tvf steps of 1.1 ms at 20^2, fewer than the 10 snapshots
    ([{"reynolds": 100, "t_end": 0.005}], "study.regimes[0].t_end", "fewer than the"),
    ([{"reynolds": 100, "t_end": 1.0, "numerics": {"paper": {"dt": 1e-4}}}],
     "study.regimes[0].numerics.paper.dt", "exceeds paper's wall_force limit"),
    ([{"reynolds": 1, "t_end": 1.0, "numerics": {"tvf": {"dt": 1e-4}}}],
     "study.regimes[0].numerics.tvf.dt", "exceeds tvf's acoustic limit"),
    ([{"name": "a", "reynolds": 1}, {"name": "a", "reynolds": 100}],
     "study.regimes[1].name", "names two regimes"),
    ([{"reynolds": 100, "numerics": {"tvf": {"xsph_eps": 0.3}}}],
     "study.regimes[0].numerics.tvf", "unknown"),
])
def test_a_bad_regime_is_one_sentence_naming_its_key(regime_list, key, words) -> None:
    with pytest.raises(ConfigError) as err:
        config(regime_list, spin_up_s=0.001 if words == "fewer than the" else None)
    text = str(err.value)
    assert f"config key {key}" in text and words in text, text

