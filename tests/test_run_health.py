"""Run health (docs/postprocessing.md, "Run health"): which runs are artefacts, by the
``hot_speed`` and viscous-limit rules, and which claims rest on them, on hand-made tables."""

from __future__ import annotations

import pandas as pd

from sphcore.post.config import PostConfig
from sphcore.post.run_health import claim_cases, doubts, resting_claims


def _groups(speeds: dict[tuple[str, int], float], steady: bool = True) -> pd.DataFrame:
    return pd.DataFrame([{"scheme": "s", "distribution": d, "n": n, "relaxed": False,
                          "start": "layout", "steady": steady, "max_speed_over_U": v}
                         for (d, n), v in speeds.items()])


def test_a_particle_faster_than_hot_speed_makes_its_group_an_artefact() -> None:
    cfg = PostConfig(hot_speed=2.0)
    groups = _groups({("regular", 60): 1.9, ("random", 80): 2.1, ("regular", 80): 2.0})
    d = doubts(groups, "s", {}, cfg)
    assert d.hot == [("random_80", 2.1)]  # 2.0 is not above 2.0
    assert d.groups == {("random", 80, False)}
    # the threshold is the key's: at 1.5 the 1.9 and 2.0 runs flare too
    d = doubts(groups, "s", {}, PostConfig(hot_speed=1.5))
    assert {name for name, _ in d.hot} == {"regular_60", "random_80", "regular_80"}


def test_dt_above_the_viscous_limit_marks_every_group_at_that_n() -> None:
    groups = _groups({("regular", 60): 1.0, ("regular", 80): 1.0, ("random", 80): 1.0})
    d = doubts(groups, "s", {60: 0.51, 80: 1.02}, PostConfig())
    assert d.over_limit == {80: 1.02}
    assert d.groups == {("regular", 80, False), ("random", 80, False)}


def test_which_claims_rest_on_the_artefacts() -> None:
    cfg = PostConfig(claim_min_n=40)
    groups = _groups({("regular", 40): 1.0, ("random", 80): 3.0})
    d = doubts(groups, "s", {}, cfg)
    assert claim_cases(3, [20, 40, 60, 80], cfg) == {
        (x, n, False) for x in ("regular", "pseudorandom", "random") for n in (20, 40)}
    parts = pd.DataFrame([
        {"scheme": "s", "claim_id": 1, "measure": "profile_noise_over_U",
         "part": "random_80 / regular_80"},
        {"scheme": "s", "claim_id": 6, "measure": "l1_abs_error_over_U",  # not deciding
         "part": "random_80 / regular_60"}])
    # claim 4 compares 80^2 and is about it; claim 1's deciding part names random_80; claim 6
    # compares it but neither changes nor names it in a deciding part; claim 3 never sees 80^2
    assert resting_claims([1, 3, 4, 6], [20, 40, 60, 80], cfg, d, set(), parts, "s") == [1, 4]
    # a verdict that changes without the 80^2 runs rests on them
    assert resting_claims([6], [20, 40, 60, 80], cfg, d, {6}, parts, "s") == [6]
