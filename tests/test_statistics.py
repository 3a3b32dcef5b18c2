"""The intervals and decision rules the verdicts rest on, on data with a known answer."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sphcore.post.config import PostConfig
from sphcore.post.statistics import mean_interval, ratio_interval, wilson_interval
from sphcore.post.study_measures import common_mask, lid_corner_mask, masked_rms
from sphcore.post.verdicts import Sample, answer, combine, decide, evaluate


def test_bootstrap_interval_of_a_mean_covers_the_true_mean_about_95_percent() -> None:
    # normal samples of 10 with known mean: the percentile bootstrap of the mean covers it in
    # close to 95 % of repetitions (it is known to undercover slightly at n = 10: ~92 %)
    rng = np.random.default_rng(3)
    hits = 0
    trials = 300
    for _ in range(trials):
        iv = mean_interval(rng.normal(2.0, 0.5, size=10), samples=1000)
        hits += iv.lo <= 2.0 <= iv.hi
    assert 0.87 <= hits / trials <= 0.99


def test_paired_ratio_interval_removes_the_shared_seed_variation() -> None:
    # both sides share a large seed-to-seed factor; the true ratio is 1.3 for every seed
    rng = np.random.default_rng(5)
    shared = rng.lognormal(0.0, 0.5, size=10)
    den = shared * (1 + 0.01 * rng.standard_normal(10))
    num = 1.3 * shared * (1 + 0.01 * rng.standard_normal(10))
    paired = ratio_interval(num, den, paired=True)
    apart = ratio_interval(num, den, paired=False)
    assert paired.lo <= 1.3 <= paired.hi
    assert paired.hi - paired.lo < 0.05 < apart.hi - apart.lo
    assert paired.above(1.2) and not apart.above(1.2)


def test_single_values_give_a_point_and_no_spread() -> None:
    iv = ratio_interval([2.0], [1.0], paired=True)
    assert iv.value == 2.0 and not iv.spread and math.isnan(iv.lo)
    assert iv.above(1.5) and iv.below(2.5)


def test_wilson_interval_matches_the_textbook_value() -> None:
    # 3 of 10: Wilson 95 % interval (0.1078, 0.6032) (e.g. Newcombe 1998, method 3)
    iv = wilson_interval(3, 10)
    assert iv.value == pytest.approx(0.3)
    assert iv.lo == pytest.approx(0.1078, abs=5e-4) and iv.hi == pytest.approx(0.6032, abs=5e-4)
    zero = wilson_interval(0, 10)
    assert zero.lo == pytest.approx(0.0, abs=1e-12) and zero.hi == pytest.approx(0.2775, abs=5e-4)


def test_answers_and_their_combination() -> None:
    from sphcore.post.statistics import Interval

    assert answer(Interval(1.5, 1.3, 1.7, 5), 1.2) == "yes"
    assert answer(Interval(1.5, 1.1, 1.7, 5), 1.2) == "undecided"  # the interval straddles
    assert answer(Interval(1.0, 0.9, 1.1, 5), 1.2) == "no"
    assert answer(Interval(1.25, math.nan, math.nan, 1), 1.2) == "yes"  # one seed: the point
    assert combine(["yes", "yes"]) == "reproduced"
    assert combine(["no", "no"]) == "not reproduced"
    assert combine(["yes", "no", "undecided"]) == "partly reproduced"
    assert combine(["yes", "undecided"]) == "undecided"
    assert combine([]) == "undecided"


def test_common_mask_is_the_intersection() -> None:
    a = np.array([[1, 1], [0, 1]], dtype=bool)
    b = np.array([[1, 0], [1, 1]], dtype=bool)
    np.testing.assert_array_equal(common_mask([a, b]), [[True, False], [False, True]])
    grid = (np.arange(10) + 0.5) / 10
    away = lid_corner_mask(grid, 0.1)
    assert not away[9, 0] and not away[9, 9] and away[0, 0] and away[9, 5]  # [iy, ix]
    assert masked_rms(np.array([3.0, 4.0, np.nan]), np.array([True, True, True])) == \
        pytest.approx(math.sqrt(12.5))


def _table(noise: dict[str, list[float]], n: int = 40) -> pd.DataFrame:
    rows = []
    for dist, values in noise.items():
        for seed, v in enumerate(values, start=1):
            rows.append({"scheme": "paper", "case_id": f"{dist}_{n}_s{seed}",
                         "distribution": dist, "n": n, "seed": seed, "relaxed": False,
                         "status": "complete", "profile_noise_over_U": v,
                         "common_rms_error_over_U": 0.05})
    return pd.DataFrame(rows)


def test_a_claim_turns_undecided_when_the_seed_intervals_overlap() -> None:
    cfg = PostConfig()
    clear = _table({"regular": [1.0, 1.1, 0.9, 1.0], "pseudorandom": [5.0, 5.5, 4.5, 5.2],
                    "random": [9.0, 9.5, 8.8, 9.1]})
    assert decide(Sample(clear), cfg, 1).verdict == "reproduced"
    assert decide(Sample(clear), cfg, 2).verdict == "reproduced"
    # regular and pseudo-random now overlap seed by seed: claim 1 cannot be decided
    close = _table({"regular": [1.0, 1.6, 0.7, 1.3], "pseudorandom": [1.2, 1.0, 1.5, 0.9],
                    "random": [9.0, 9.5, 8.8, 9.1]})
    assert decide(Sample(close), cfg, 1).verdict == "undecided"
    # with the order reversed beyond the spread it is not reproduced
    reversed_ = _table({"regular": [5.0, 5.5, 4.5, 5.2], "pseudorandom": [1.0, 1.1, 0.9, 1.0],
                        "random": [9.0, 9.5, 8.8, 9.1]})
    assert decide(Sample(reversed_), cfg, 1).verdict == "partly reproduced"  # yes vs random


def test_claims_over_time_count_the_instants_where_they_hold() -> None:
    # claim 1 holds at instants 1-3 and fails at 4 (regular becomes the noisiest)
    rows = []
    for k, reg in enumerate((1.0, 1.0, 1.0, 9.0), start=1):
        t = _table({"regular": [reg], "pseudorandom": [5.0], "random": [7.0]})
        rows.append(t.assign(instant=k, time_s=0.05 * k))
    series = pd.concat(rows, ignore_index=True)
    claims, parts, over_time = evaluate(series, PostConfig(spin_up_s=0.05,
                                                           claim_average_last=1))
    c1 = claims.set_index("claim_id").loc[1]
    assert c1["holds_at"] == "holds at 3 of 4 times" and c1["verdict"] != "reproduced"
    assert bool(c1["one_seed"])
    assert list(over_time.loc[over_time["claim_id"] == 1, "verdict"]) == [
        "reproduced", "reproduced", "reproduced", "not reproduced"]
