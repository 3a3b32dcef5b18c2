"""Every rule behind the verdict table, pinned with numbers (docs/postprocessing.md, "Claims"
and "Statistics").

Each claim is decided on small hand-made metrics tables whose right verdict is known by
construction: one where the claim holds, one where it fails, one exactly at the threshold and
one where the interval over seeds straddles it; each test checks the verdict, the ratio every
part reports, its threshold and the pair of cases it names. The thresholds are set apart
(``CFG``: 0.75 for claim 5, 1 for claim 6, 1.25, 1.5, 2 for claims 4, 1-2, 3) and every table
puts its ratio between the right threshold and the next one, so that a rule reading another
key turns a verdict. Measures a claim must not read carry the opposite answer.

The statistics are checked against independent computations: ``scipy.stats.bootstrap`` (its
percentile interval from many more resamples), bootstrap distributions whose quantiles are
known exactly, and the Wilson interval found by inverting the score test numerically.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from doc_sections import check_citations
from scipy import optimize, stats

from sphcore.post import claim_sample, statistics, study_tables, verdicts
from sphcore.post.config import CLAIM_KEYS, PostConfig
from sphcore.post.statistics import Interval, mean_interval, ratio_interval, wilson_interval
from sphcore.post.verdicts import (
    ERROR_MEASURES,
    NOISE,
    PRIMARY_ERROR,
    Sample,
    answer,
    combine,
    compare,
    decide,
    evaluate,
)

ROOT = Path(__file__).resolve().parents[1]
DISTS = ("regular", "pseudorandom", "random")
MEASURES = (*ERROR_MEASURES, NOISE)
# thresholds set apart: claim 5 0.75 (= 1 - 0.25), claim 6 1.0 (fixed), claim 4 1.25,
# claims 1-2 1.5, claim 3 2.0; every ratio below is a dyadic fraction, exact in binary
CFG = PostConfig(claim_min_n=40, claim_fine_n=60, claim_order_ratio=1.5, claim_clear_ratio=2.0,
                 claim_worse_ratio=1.25, claim_improvement=0.25)
VERDICT = {"yes": "reproduced", "no": "not reproduced", "undecided": "undecided"}


def table(values, seeds=(1,), status=None, order=None) -> pd.DataFrame:
    """One row per run. ``values``: {(dist, n, relaxed): {measure: value or one per seed}}; a
    measure not given is 1.0 in every group. ``status``: {(dist, n, relaxed, seed): status}.
    ``order``: {(dist, n, relaxed): seeds in the order the rows are listed}."""
    rows = []
    for (d, n, rel), given in values.items():
        listed = (order or {}).get((d, n, rel), seeds)
        for seed in listed:
            k = seeds.index(seed)
            row = {"scheme": "paper", "case_id": f"{d}_{n}{'_relaxed' if rel else ''}_s{seed}",
                   "distribution": d, "n": n, "seed": seed, "relaxed": rel,
                   "status": (status or {}).get((d, n, rel, seed), "complete")}
            for m in MEASURES:
                v = given.get(m, 1.0)
                row[m] = float(v[k] if isinstance(v, list | tuple) else v)
            rows.append(row)
    return pd.DataFrame(rows)


def parts(result, measure):
    """(label, ratio, threshold, answer) of the parts of one measure."""
    return [(p.label, p.ratio.value, p.threshold, p.answer) for p in result.parts
            if p.measure == measure]


def scipy_percentile(data, statistic, paired):
    """The 95 % percentile-bootstrap interval of scipy (200000 resamples: its own Monte Carlo
    error is negligible) and the spread (std) of its bootstrap distribution."""
    res = stats.bootstrap(data, statistic, paired=paired, vectorized=True, axis=-1,
                          n_resamples=200_000, method="percentile", confidence_level=0.95,
                          rng=np.random.default_rng(7))
    ci = res.confidence_interval
    return ci.low, ci.high, float(np.std(res.bootstrap_distribution))


def mean_stat(a, axis=-1):
    return np.mean(a, axis=axis)


def ratio_stat(a, b, axis=-1):
    return np.mean(a, axis=axis) / np.mean(b, axis=axis)


def wilson_by_score_test(k: int, m: int, z: float) -> tuple[float, float]:
    """The Wilson interval as its definition: the rates p not rejected by the score test,
    (k/m - p)^2 <= z^2 p (1 - p) / m, found by root finding (not the closed form)."""
    phat = k / m

    def f(p):
        return (phat - p) ** 2 - z * z * p * (1 - p) / m

    eps = 1e-15
    lo = 0.0 if k == 0 else optimize.brentq(f, eps, min(phat, 1 - eps), xtol=1e-14)
    hi = 1.0 if k == m else optimize.brentq(f, max(phat, eps), 1 - eps, xtol=1e-14)
    return lo, hi


# --------------------------------------------------------------------------------------------
# the rules and their tests cite the same sections


def test_every_rule_and_its_tests_cite_the_same_section():
    """Each class below names a heading of docs/postprocessing.md; its docstring and the
    docstring of every rule it pins cite that heading by name."""
    import sys

    assert check_citations(sys.modules[__name__]) >= 12


def test_the_thresholds_readers_quote_are_the_studys():
    """The claim keys of config.yaml (what the study runs with) are PostConfig's defaults, and
    the values docs/postprocessing.md quotes ("Instants and measures", "Steadiness") are them."""
    block = yaml.safe_load((ROOT / "config.yaml").read_text())["postprocessing"]
    default = PostConfig()
    for key in CLAIM_KEYS:
        assert block[key] == getattr(default, key), key
    # docs: "the last `claim_average_last` (3) instants", "from `spin_up_s` (0.05 s) on",
    # "`steady_tolerance` (5 %)", "`corner_radius` L (default 0.1)"
    assert (default.claim_average_last, default.spin_up_s, default.steady_tolerance,
            default.corner_radius) == (3, 0.05, 0.05, 0.1)
    # statistics: 95 %, 4000 resamples (docs, "Parts and answers")
    assert (statistics.CONFIDENCE, statistics.BOOTSTRAP_SAMPLES) == (0.95, 4000)


# --------------------------------------------------------------------------------------------
# parts, answers, verdicts


class TestPartsAndAnswers:
    """docs/postprocessing.md, "Parts and answers": a part is measure(A)/measure(B) with an
    interval over seeds, paired by seed when both groups ran the same seeds; yes when the whole
    interval lies above the threshold, no when below, undecided when it straddles it; with one
    value the point ratio decides."""

    section = "Parts and answers"
    rules = (answer, compare, Interval.above, Interval.below)

    @pytest.mark.parametrize("iv, expected", [
        (Interval(2.0, 1.6, 3.0, 4), "yes"),
        (Interval(2.0, 1.0, 3.0, 4), "undecided"),  # the value is above, the interval is not
        (Interval(2.0, 1.5, 3.0, 4), "undecided"),  # lo at the threshold: not above it
        (Interval(1.0, 0.5, 1.5, 4), "undecided"),  # hi at the threshold: not below it
        (Interval(1.0, 0.5, 1.4, 4), "no"),
        (Interval(1.75, math.nan, math.nan, 1), "yes"),  # one value: the point decides
        (Interval(1.5, math.nan, math.nan, 1), "undecided"),
        (Interval(1.375, math.nan, math.nan, 1), "no"),
        (Interval(math.nan, math.nan, math.nan, 0), "undecided"),
    ])
    def test_the_answer_against_a_threshold_of_one_and_a_half(self, iv, expected):
        assert answer(iv, 1.5) == expected

    def test_groups_with_the_same_seeds_are_paired_seed_by_seed(self):
        """pseudo-random = 2 x regular seed by seed, with a factor 8 between seeds that both
        share: paired, every resample has the ratio 2, so the interval is [2, 2] and the part
        is yes against 1.5, even with the rows of one group listed in reverse seed order."""
        reg = [1.0, 2.0, 4.0, 8.0]
        t = table({("regular", 40, False): {NOISE: reg},
                   ("pseudorandom", 40, False): {NOISE: [2 * v for v in reg]}},
                  seeds=(1, 2, 3, 4), order={("pseudorandom", 40, False): (4, 3, 2, 1)})
        p = compare(Sample(t), "x", NOISE, ("pseudorandom", 40, False),
                    ("regular", 40, False), 1.5)
        assert p.ratio.value == pytest.approx(2.0)
        assert p.ratio.lo == pytest.approx(2.0) and p.ratio.hi == pytest.approx(2.0)
        assert p.ratio.n == 4 and p.answer == "yes" and p.threshold == 1.5

    def test_groups_with_other_seeds_are_resampled_apart(self):
        """The same values with the pseudo-random runs on seeds 5-8: nothing pairs them, each
        side is resampled on its own, and the shared factor 8 makes the interval straddle 1.5
        (scipy's unpaired percentile bootstrap of the same ratio of means says where)."""
        reg = [1.0, 2.0, 4.0, 8.0]
        rows = [table({("regular", 40, False): {NOISE: reg}}, seeds=(1, 2, 3, 4)),
                table({("pseudorandom", 40, False): {NOISE: [2 * v for v in reg]}},
                      seeds=(5, 6, 7, 8))]
        p = compare(Sample(pd.concat(rows, ignore_index=True)), "x", NOISE,
                    ("pseudorandom", 40, False), ("regular", 40, False), 1.5)
        lo, hi, spread = scipy_percentile((np.array(reg) * 2, np.array(reg)), ratio_stat,
                                          paired=False)
        assert p.ratio.value == pytest.approx(2.0)
        assert abs(p.ratio.lo - lo) < 0.15 * spread and abs(p.ratio.hi - hi) < 0.15 * spread
        assert p.ratio.lo < 1.5 < p.ratio.hi and p.answer == "undecided"


class TestFromPartsToAVerdict:
    """docs/postprocessing.md, "From parts to a verdict": all yes - reproduced, all no - not
    reproduced, yes and no mixed - partly reproduced, an undecided part and none
    contradicting - undecided."""

    section = "From parts to a verdict"
    rules = (combine,)

    @pytest.mark.parametrize("answers, verdict", [
        ([], "undecided"),
        (["yes"], "reproduced"),
        (["yes", "yes", "yes"], "reproduced"),
        (["no"], "not reproduced"),
        (["no", "no"], "not reproduced"),
        (["undecided"], "undecided"),
        (["yes", "no"], "partly reproduced"),
        (["no", "yes", "yes"], "partly reproduced"),
        (["yes", "undecided", "no"], "partly reproduced"),
        (["yes", "undecided"], "undecided"),
        (["no", "undecided"], "undecided"),
    ])
    def test_combination(self, answers, verdict):
        assert combine(answers) == verdict


# --------------------------------------------------------------------------------------------
# claims 1 and 2


def order_table(noise, seeds=(1,)):
    """Claims 1 and 2: ``noise[(d, n)]`` (a value or one per seed), and every error measure
    in the opposite order (1/noise: the noisiest layout the most accurate), so that a rule
    reading an error instead of the noise gets the other answer."""
    vals = {}
    for (d, n), z in noise.items():
        inv = [1.0 / v for v in z] if isinstance(z, list) else 1.0 / z
        vals[(d, n, False)] = {NOISE: z, **{m: inv for m in ERROR_MEASURES}}
    return table(vals, seeds)


class TestClaim1:
    """docs/postprocessing.md, "Claim 1": noise(d)/noise(regular) > claim_order_ratio (1.5
    here) for d = pseudorandom, random, at each n >= claim_min_n (40 here; 20² left out)."""

    section = "Claim 1"
    rules = (verdicts.claim_order,)

    @staticmethod
    def noise(r):
        """Regular 1, the others r at 40² and 60²; at 20² regular the noisiest (4 against 1),
        which would turn the verdict if 20² were judged."""
        z = {}
        for n in (40, 60):
            z.update({("regular", n): 1.0, ("pseudorandom", n): r, ("random", n): r})
        z.update({("regular", 20): 4.0, ("pseudorandom", 20): 1.0, ("random", 20): 1.0})
        return z

    @pytest.mark.parametrize("r, ans", [(1.75, "yes"), (1.375, "no"), (1.5, "undecided")])
    def test_holds_fails_and_at_the_threshold(self, r, ans):
        res = decide(Sample(order_table(self.noise(r))), CFG, 1)
        assert parts(res, NOISE) == [
            ("noise pseudorandom/regular at 40²", r, 1.5, ans),
            ("noise random/regular at 40²", r, 1.5, ans),
            ("noise pseudorandom/regular at 60²", r, 1.5, ans),
            ("noise random/regular at 60²", r, 1.5, ans)]
        assert res.verdict == VERDICT[ans] and res.by_measure == {NOISE: VERDICT[ans]}
        assert res.primary == NOISE

    def test_an_interval_straddling_the_threshold_leaves_it_undecided(self):
        """Four seeds, regular 1 each; pseudo-random (1, 1, 3, 3): the paired ratio is 2 and
        its bootstrap distribution is that of a mean of four draws from {1, 3}, all four 1
        with probability 1/16 > 2.5 % (and all 3 likewise), so the interval is exactly
        [1, 3]; random 2 on every seed: [2, 2], yes."""
        z = {("regular", 40): [1.0] * 4, ("pseudorandom", 40): [1.0, 1.0, 3.0, 3.0],
             ("random", 40): [2.0] * 4}
        res = decide(Sample(order_table(z, seeds=(1, 2, 3, 4))), CFG, 1)
        (pr, rr) = res.parts
        assert (pr.label, pr.ratio.value, pr.ratio.lo, pr.ratio.hi, pr.answer) == (
            "noise pseudorandom/regular at 40²", 2.0, 1.0, 3.0, "undecided")
        assert (rr.label, rr.ratio.value, rr.answer) == ("noise random/regular at 40²", 2.0,
                                                          "yes")
        assert res.verdict == "undecided"


class TestClaim2:
    """docs/postprocessing.md, "Claim 2": noise(random)/noise(d) > claim_order_ratio (1.5
    here) for d = regular, pseudorandom, at each n >= claim_min_n (40 here)."""

    section = "Claim 2"
    rules = (verdicts.claim_order,)

    @staticmethod
    def noise(r):
        """Random r, the others 1 at 40² and 60²; at 20² random the quietest (1/4)."""
        z = {}
        for n in (40, 60):
            z.update({("regular", n): 1.0, ("pseudorandom", n): 1.0, ("random", n): r})
        z.update({("regular", 20): 1.0, ("pseudorandom", 20): 1.0, ("random", 20): 0.25})
        return z

    @pytest.mark.parametrize("r, ans", [(1.75, "yes"), (1.375, "no"), (1.5, "undecided")])
    def test_holds_fails_and_at_the_threshold(self, r, ans):
        res = decide(Sample(order_table(self.noise(r))), CFG, 2)
        assert parts(res, NOISE) == [
            ("noise random/regular at 40²", r, 1.5, ans),
            ("noise random/pseudorandom at 40²", r, 1.5, ans),
            ("noise random/regular at 60²", r, 1.5, ans),
            ("noise random/pseudorandom at 60²", r, 1.5, ans)]
        assert res.verdict == VERDICT[ans] and res.by_measure == {NOISE: VERDICT[ans]}

    def test_an_interval_straddling_the_threshold_leaves_it_undecided(self):
        """Random (1, 1, 3, 3) over regular 1 on four seeds: ratio 2, interval exactly [1, 3]
        (see claim 1); over pseudo-random 0.5: ratio 4, interval [2, 6], yes."""
        z = {("regular", 40): [1.0] * 4, ("pseudorandom", 40): [0.5] * 4,
             ("random", 40): [1.0, 1.0, 3.0, 3.0]}
        res = decide(Sample(order_table(z, seeds=(1, 2, 3, 4))), CFG, 2)
        assert [(p.label, p.ratio.value, p.ratio.lo, p.ratio.hi, p.answer)
                for p in res.parts] == [
            ("noise random/regular at 40²", 2.0, 1.0, 3.0, "undecided"),
            ("noise random/pseudorandom at 40²", 4.0, 2.0, 6.0, "yes")]
        assert res.verdict == "undecided"


# --------------------------------------------------------------------------------------------
# claim 3


# the ratio 20²/40² of each error measure but the primary one, and the verdict each gives
# against 2: a rule reading the wrong column gets a different verdict on some measure
OTHER_20_40 = {"common_rms_error_no_lid_corners_over_U": (1.75, "not reproduced"),
               "l1_abs_error_over_U": (2.0, "undecided"),
               "max_abs_error_over_U": (2.5, "reproduced"),
               "rms_vector_error_over_U": (1.75, "not reproduced"),
               "profile_rms_error_over_U": (2.5, "reproduced")}


class TestClaim3:
    """docs/postprocessing.md, "Claim 3": error(d, 20)/error(d, 40) > claim_clear_ratio (2
    here) for every distribution d, on every error measure; the verdict is the primary
    measure's."""

    section = "Claim 3"
    rules = (verdicts.claim_coarse,)

    @staticmethod
    def errors(r, per_dist=None):
        """error(d, 40) = 1, error(d, 20) = r on the primary measure (``per_dist`` overrides
        it for some d), the ratios of OTHER_20_40 on the others; error(d, 60) = 1/4 (a rule
        comparing 20² with 60² would see 4r)."""
        vals = {}
        for d in DISTS:
            rd = (per_dist or {}).get(d, r)
            vals[(d, 20, False)] = {PRIMARY_ERROR: rd,
                                    **{m: v for m, (v, _) in OTHER_20_40.items()}}
            vals[(d, 40, False)] = {}
            vals[(d, 60, False)] = {m: 0.25 for m in ERROR_MEASURES}
        return vals

    @pytest.mark.parametrize("r, ans", [(2.5, "yes"), (1.75, "no"), (2.0, "undecided")])
    def test_holds_fails_and_at_the_threshold(self, r, ans):
        res = decide(Sample(table(self.errors(r))), CFG, 3)
        assert parts(res, PRIMARY_ERROR) == [(f"{d} 20²/40²", r, 2.0, ans) for d in DISTS]
        assert res.verdict == VERDICT[ans] and res.primary == PRIMARY_ERROR
        assert res.by_measure == {PRIMARY_ERROR: VERDICT[ans],
                                  **{m: v for m, (_, v) in OTHER_20_40.items()}}
        for m, (v, _) in OTHER_20_40.items():
            assert [p[1] for p in parts(res, m)] == [v] * 3

    def test_one_distribution_not_clearly_coarser_makes_it_partly_reproduced(self):
        res = decide(Sample(table(self.errors(2.5, per_dist={"random": 1.75}))), CFG, 3)
        assert [p[3] for p in parts(res, PRIMARY_ERROR)] == ["yes", "yes", "no"]
        assert res.verdict == "partly reproduced"

    def test_an_interval_straddling_the_threshold_leaves_it_undecided(self):
        """Regular 20² on four seeds (1.5, 1.5, 3.5, 3.5) over 1: ratio 2.5, interval exactly
        [1.5, 3.5] (all four draws alike has probability 1/16 > 2.5 %)."""
        vals = self.errors(2.5)
        vals[("regular", 20, False)][PRIMARY_ERROR] = [1.5, 1.5, 3.5, 3.5]
        res = decide(Sample(table(vals, seeds=(1, 2, 3, 4))), CFG, 3)
        p = res.parts[0]
        assert (p.label, p.ratio.value, p.ratio.lo, p.ratio.hi, p.answer) == (
            "regular 20²/40²", 2.5, 1.5, 3.5, "undecided")
        assert res.verdict == "undecided"


# --------------------------------------------------------------------------------------------
# claim 4


class TestClaim4:
    """docs/postprocessing.md, "Claim 4": per layout, error(d, 80)/error(d, 60) >
    claim_worse_ratio (1.25 here), a divergence at 80² more often than at 60² counting as
    worse; then random's ratio the largest, not testable where no layout is worse; partly
    reproduced when some layouts show it."""

    section = "Claim 4"
    rules = (verdicts.claim_fine,)

    @staticmethod
    def errors(r80):
        """error(d, 60) = 1, error(d, 80) = r80[d] on the primary measure, 1 on the others
        (ratio 1: no layout worse there); error(d, 40) = 4 (a rule comparing with 40² sees
        r/4 < 1)."""
        vals = {}
        for d in DISTS:
            vals[(d, 40, False)] = {m: 4.0 for m in ERROR_MEASURES}
            vals[(d, 60, False)] = {}
            vals[(d, 80, False)] = {PRIMARY_ERROR: r80[d]}
        return vals

    @pytest.mark.parametrize("r80, answers, top, verdict", [
        # every layout worse, random the most
        ({"regular": 1.375, "pseudorandom": 1.375, "random": 1.75}, ["yes"] * 3,
         (1.75, 1.375, "yes"), "reproduced"),
        # no layout worse: which one loses most is not testable
        ({"regular": 1.125, "pseudorandom": 1.125, "random": 1.125}, ["no"] * 3,
         (1.125, 1.125, "not testable"), "not reproduced"),
        # no layout worse, random's ratio the largest (delta's 0.89, 0.96, 1.03): still
        # not reproduced, not "partly"
        ({"regular": 0.875, "pseudorandom": 1.0, "random": 1.125}, ["no"] * 3,
         (1.125, 1.0, "not testable"), "not reproduced"),
        # at the threshold: no sure loss, so the ranking is undecided as well
        ({"regular": 1.25, "pseudorandom": 1.25, "random": 1.25}, ["undecided"] * 3,
         (1.25, 1.25, "undecided"), "undecided"),
        # some layouts worse
        ({"regular": 1.125, "pseudorandom": 1.375, "random": 1.75}, ["no", "yes", "yes"],
         (1.75, 1.375, "yes"), "partly reproduced"),
        # every layout worse, regular the most
        ({"regular": 2.5, "pseudorandom": 1.375, "random": 1.75}, ["yes"] * 3,
         (1.75, 2.5, "no"), "partly reproduced"),
    ])
    def test_layouts_and_random_the_largest(self, r80, answers, top, verdict):
        res = decide(Sample(table(self.errors(r80))), CFG, 4)
        expected = [(f"{d} 80²/60²", r80[d], 1.25, a) for d, a in zip(DISTS, answers,
                                                                       strict=True)]
        assert parts(res, PRIMARY_ERROR) == [*expected, ("random's ratio the largest", *top)]
        assert res.verdict == verdict and res.primary == PRIMARY_ERROR
        others = {m: res.by_measure[m] for m in ERROR_MEASURES[1:]}
        assert others == {m: "not reproduced" for m in ERROR_MEASURES[1:]}

    def test_an_interval_straddling_the_threshold_leaves_it_undecided(self):
        """Pseudo-random 80² on four seeds (1, 1, 2, 2) over 1: ratio 1.5, interval exactly
        [1, 2]."""
        vals = self.errors({"regular": 1.375, "pseudorandom": 1.5, "random": 1.75})
        vals[("pseudorandom", 80, False)][PRIMARY_ERROR] = [1.0, 1.0, 2.0, 2.0]
        res = decide(Sample(table(vals, seeds=(1, 2, 3, 4))), CFG, 4)
        p = res.parts[1]
        assert (p.label, p.ratio.value, p.ratio.lo, p.ratio.hi, p.answer) == (
            "pseudorandom 80²/60²", 1.5, 1.0, 2.0, "undecided")
        assert res.verdict == "undecided"

    def test_a_ranking_without_a_sure_loss_is_undecided(self):
        """Random 80² on four seeds (1, 1, 1.5, 1.5) over 1: ratio 1.25 [1, 1.5] across the
        threshold, undecided; regular and pseudo-random 1.125, no. No layout surely loses
        quality, so random's ranking first (1.25 > 1.125) is undecided too (delta's ensemble:
        0.999, 0.966 and 1.03 [0.986, 1.07] against 1.05), and so is the claim, not partly."""
        vals = self.errors({"regular": 1.125, "pseudorandom": 1.125, "random": 1.25})
        vals[("random", 80, False)][PRIMARY_ERROR] = [1.0, 1.0, 1.5, 1.5]
        res = decide(Sample(table(vals, seeds=(1, 2, 3, 4))), CFG, 4)
        assert [(p.label, p.answer) for p in res.parts if p.measure == PRIMARY_ERROR] == [
            ("regular 80²/60²", "no"), ("pseudorandom 80²/60²", "no"),
            ("random 80²/60²", "undecided"), ("random's ratio the largest", "undecided")]
        assert res.verdict == "undecided"

    def test_a_divergence_at_80_counts_as_worse_and_ranks_first(self):
        """Two seeds; random 80² seed 2 diverged, its complete run no worse than 60² (ratio
        1): diverged in 1 of 2 runs at 80² against 0 at 60², so the part is yes, and random
        ranks first although its ratio (1) is below the others' (1.375)."""
        vals = self.errors({"regular": 1.375, "pseudorandom": 1.375, "random": 1.0})
        t = table(vals, seeds=(1, 2), status={("random", 80, False, 2): "diverged"})
        res = decide(Sample(t), CFG, 4)
        assert parts(res, PRIMARY_ERROR) == [
            ("regular 80²/60²", 1.375, 1.25, "yes"),
            ("pseudorandom 80²/60²", 1.375, 1.25, "yes"),
            ("random 80²/60² (80² diverged in 50% of runs)", 1.0, 1.25, "yes"),
            ("random's ratio the largest", 1.0, 1.375, "yes")]
        assert res.verdict == "reproduced"

    def test_every_run_at_80_diverged_is_an_infinite_ratio(self):
        vals = self.errors({"regular": 1.375, "pseudorandom": 1.375, "random": 1.0})
        t = table(vals, seeds=(1, 2), status={("random", 80, False, 1): "diverged",
                                              ("random", 80, False, 2): "diverged"})
        res = decide(Sample(t), CFG, 4)
        assert parts(res, PRIMARY_ERROR)[2:] == [
            ("random 80²/60² (80² diverged in 100% of runs)", math.inf, 1.25, "yes"),
            ("random's ratio the largest", math.inf, 1.375, "yes")]

    def test_a_divergence_as_frequent_at_60_does_not_count(self):
        """Random diverged on seed 2 at both 60² and 80²: no more often at 80², so the part
        is decided on the complete runs' ratio, 1 < 1.25."""
        vals = self.errors({"regular": 1.375, "pseudorandom": 1.375, "random": 1.0})
        t = table(vals, seeds=(1, 2), status={("random", 80, False, 2): "diverged",
                                              ("random", 60, False, 2): "diverged"})
        res = decide(Sample(t), CFG, 4)
        assert parts(res, PRIMARY_ERROR)[2] == ("random 80²/60²", 1.0, 1.25, "no")


# --------------------------------------------------------------------------------------------
# claim 5


class TestClaim5:
    """docs/postprocessing.md, "Claim 5": relaxed/unrelaxed random 60² > 1 -
    claim_improvement (0.75 here) on the primary error and on the noise, reported apart; the
    verdict combines the two."""

    section = "Claim 5"
    rules = (verdicts.claim_relaxed,)

    @staticmethod
    def values(r_err, r_noise):
        """Unrelaxed random 60² 1 on every measure; relaxed r_err on the primary error,
        r_noise on the noise, 0.625 on the other errors (a rule reading one of them says no);
        regular 60² relaxed 4 (a rule reading another layout sees 4)."""
        return {("random", 60, False): {},
                ("random", 60, True): {PRIMARY_ERROR: r_err, NOISE: r_noise,
                                       **{m: 0.625 for m in ERROR_MEASURES[1:]}},
                ("regular", 60, False): {},
                ("regular", 60, True): {m: 4.0 for m in MEASURES}}

    @pytest.mark.parametrize("r_err, r_noise, a_err, a_noise, verdict", [
        (0.875, 0.875, "yes", "yes", "reproduced"),
        (0.625, 0.625, "no", "no", "not reproduced"),
        (0.75, 0.75, "undecided", "undecided", "undecided"),
        (0.875, 0.625, "yes", "no", "partly reproduced"),
        (0.625, 0.875, "no", "yes", "partly reproduced"),
    ])
    def test_error_and_noise(self, r_err, r_noise, a_err, a_noise, verdict):
        res = decide(Sample(table(self.values(r_err, r_noise))), CFG, 5)
        label = "random 60² relaxed/unrelaxed"
        assert parts(res, PRIMARY_ERROR) == [(label, r_err, 0.75, a_err)]
        assert parts(res, NOISE) == [(label, r_noise, 0.75, a_noise)]
        assert len(res.parts) == 2
        assert res.by_measure == {PRIMARY_ERROR: VERDICT[a_err], NOISE: VERDICT[a_noise]}
        assert res.verdict == verdict

    def test_a_relaxation_that_moved_nothing_tests_nothing(self):
        """delta's start is at rest in equilibrium, so its relaxation moves no particle and
        the relaxed run is the unrelaxed one: ratio exactly 1 on every measure, which would
        read as "no improvement" (1 > 0.75: yes). Both parts are not testable, so the claim
        is; a relaxed noise that differs by one part in 1e12 is a different run and decides."""
        same = self.values(1.0, 1.0)
        same[("random", 60, True)] = {}
        res = decide(Sample(table(same)), CFG, 5)
        assert [(p.ratio.value, p.answer) for p in res.parts] == [(1.0, "not testable")] * 2
        assert all("moved no particle" in p.why for p in res.parts)
        assert res.verdict == "not testable"
        same[("random", 60, True)] = {NOISE: 1.0 + 1e-12}
        res = decide(Sample(table(same)), CFG, 5)
        assert [p.answer for p in res.parts] == ["not testable", "yes"]

    def test_an_interval_straddling_the_threshold_leaves_it_undecided(self):
        """Relaxed error (0.625, 0.625, 1.125, 1.125) over 1 on four seeds: ratio 0.875,
        interval exactly [0.625, 1.125]."""
        vals = self.values(0.875, 0.875)
        vals[("random", 60, True)][PRIMARY_ERROR] = [0.625, 0.625, 1.125, 1.125]
        res = decide(Sample(table(vals, seeds=(1, 2, 3, 4))), CFG, 5)
        p = res.parts[0]
        assert (p.measure, p.ratio.value, p.ratio.lo, p.ratio.hi, p.answer) == (
            PRIMARY_ERROR, 0.875, 0.625, 1.125, "undecided")
        assert res.verdict == "undecided"


# --------------------------------------------------------------------------------------------
# claim 6


class TestClaim6:
    """docs/postprocessing.md, "Claim 6": on each measure the best case (lowest mean over
    seeds, unrelaxed, n >= claim_min_n = 40) is regular with n >= claim_fine_n (60). With
    seeds the ratio best-other / best-regular-fine decides beyond its interval against 1; with
    one seed above claim_clear_ratio (2 here) is yes, below 1/2 no, and between the two a tie,
    undecided. The verdict combines the primary error and the noise."""

    section = "Claim 6"
    rules = (verdicts.claim_best,)

    @staticmethod
    def values(r_err, r_noise):
        """Primary error: regular 40² r_err (the best other), regular 60² 1 (the best fine),
        regular 80² 1.5 (the worst fine); pseudo-random 4, random 6. Noise: regular 80² 1 (best
        fine), 60² 1.5, 40² 4; pseudo-random 60² r_noise (the best other), the rest 6.
        Decoys, both 1/4 on every measure: every 20² case (below claim_min_n) and relaxed
        random 60². The other error measures: pseudo-random 40² 0.375, clearly below regular's
        1."""
        err = {("regular", 40): r_err, ("regular", 60): 1.0, ("regular", 80): 1.5}
        noise = {("regular", 40): 4.0, ("regular", 60): 1.5, ("regular", 80): 1.0,
                 ("pseudorandom", 60): r_noise}
        vals = {}
        for n in (20, 40, 60, 80):
            for d in DISTS:
                if n == 20:
                    vals[(d, n, False)] = {m: 0.25 for m in MEASURES}
                    continue
                rest = {m: 1.0 for m in ERROR_MEASURES[1:]}
                if (d, n) == ("pseudorandom", 40):
                    rest = {m: 0.375 for m in ERROR_MEASURES[1:]}
                vals[(d, n, False)] = {
                    PRIMARY_ERROR: err.get((d, n), {"pseudorandom": 4.0, "random": 6.0}.get(d)),
                    NOISE: noise.get((d, n), 6.0), **rest}
        vals[("random", 60, True)] = {m: 0.25 for m in MEASURES}
        return vals

    @pytest.mark.parametrize("r_err, r_noise, a_err, a_noise, verdict", [
        (2.5, 2.5, "yes", "yes", "reproduced"),
        (0.375, 0.375, "no", "no", "not reproduced"),
        # 12.5 % apart either way, like one seed's 5-11 %: a tie
        (1.125, 0.875, "undecided", "undecided", "undecided"),
        # at either edge of the margin
        (2.0, 0.5, "undecided", "undecided", "undecided"),
        (2.5, 0.375, "yes", "no", "partly reproduced"),
        (2.5, 0.875, "yes", "undecided", "undecided"),
    ])
    def test_best_other_against_best_regular_fine(self, r_err, r_noise, a_err, a_noise,
                                                  verdict):
        res = decide(Sample(table(self.values(r_err, r_noise))), CFG, 6)
        assert parts(res, PRIMARY_ERROR) == [
            ("best other regular_40 / best regular fine regular_60", r_err, 2.0, a_err)]
        assert parts(res, NOISE) == [
            ("best other pseudorandom_60 / best regular fine regular_80", r_noise, 2.0,
             a_noise)]
        # the other error measures say no (pseudo-random 40² is clearly best there) but do
        # not count
        assert res.by_measure == {PRIMARY_ERROR: VERDICT[a_err],
                                  **{m: "not reproduced" for m in ERROR_MEASURES[1:]},
                                  NOISE: VERDICT[a_noise]}
        assert res.verdict == verdict and res.primary == PRIMARY_ERROR

    def test_a_tie_says_why(self):
        res = decide(Sample(table(self.values(0.875, 2.5))), CFG, 6)
        assert [(p.answer, p.why) for p in res.parts if p.measure == PRIMARY_ERROR] == [
            ("undecided", "a tie within the clear margin")]

    def test_an_interval_straddling_the_threshold_leaves_it_undecided(self):
        """Regular 40² error (0.875, 0.875, 1.375, 1.375) on four seeds over regular 60²'s 1:
        mean 1.125 (still the best other), ratio interval exactly [0.875, 1.375] across 1."""
        vals = self.values(2.5, 2.5)
        vals[("regular", 40, False)][PRIMARY_ERROR] = [0.875, 0.875, 1.375, 1.375]
        res = decide(Sample(table(vals, seeds=(1, 2, 3, 4))), CFG, 6)
        p = res.parts[0]
        assert (p.label, p.ratio.value, p.ratio.lo, p.ratio.hi, p.threshold, p.answer) == (
            "best other regular_40 / best regular fine regular_60", 1.125, 0.875, 1.375, 1.0,
            "undecided")
        assert res.verdict == "undecided"

    def test_with_seeds_a_small_difference_beyond_its_interval_decides(self):
        """Four seeds: regular 40² error (1.0625, 1.0625, 1.1875, 1.1875) over 1, interval
        [1.0625, 1.1875] above 1: yes, although within the one-seed margin of 2; pseudo-random
        60² noise (0.8125, 0.8125, 0.9375, 0.9375) over 1: no, interval [0.8125, 0.9375]."""
        vals = self.values(2.5, 2.5)
        vals[("regular", 40, False)][PRIMARY_ERROR] = [1.0625, 1.0625, 1.1875, 1.1875]
        vals[("pseudorandom", 60, False)][NOISE] = [0.8125, 0.8125, 0.9375, 0.9375]
        res = decide(Sample(table(vals, seeds=(1, 2, 3, 4))), CFG, 6)
        assert [(p.ratio.lo, p.ratio.hi, p.threshold, p.answer) for p in res.parts
                if p.measure in (PRIMARY_ERROR, NOISE)] == [(1.0625, 1.1875, 1.0, "yes"),
                                                            (0.8125, 0.9375, 1.0, "no")]
        assert res.verdict == "partly reproduced"


# --------------------------------------------------------------------------------------------
# which instants, which measures


def over_time_series():
    """Claim 1 over five instants at t = 0.01 .. 0.05 s, one seed at 40²: pseudo-random noise
    2, random 4, regular (3, 3, 1/2, 1/2, 5/2). Per instant (threshold 1.5): 1, 2 not
    reproduced (2/3, 4/3), 3, 4 reproduced (4, 8), 5 partly (0.8 no, 1.6 yes). The regular
    run's instant 2 is stored at 0.019 s, the others' at 0.02 s."""
    regular = (3.0, 3.0, 0.5, 0.5, 2.5)
    rows = []
    for k in range(5):
        for d, z in (("regular", regular[k]), ("pseudorandom", 2.0), ("random", 4.0)):
            t = table({(d, 40, False): {NOISE: z}})
            time = 0.019 if (d, k) == ("regular", 1) else (0.01, 0.02, 0.03, 0.04, 0.05)[k]
            rows.append(t.assign(instant=k + 1, time_s=time))
    return pd.concat(rows, ignore_index=True)


class TestInstantsAndMeasures:
    """docs/postprocessing.md, "Instants and measures": the main verdict on every run's
    measures averaged over the last claim_average_last instants; the same rule at each instant
    whose time (the latest of the runs) is at or after spin_up_s, counted in holds_at; the
    error measure is common_rms_error_over_U, the noise profile_noise_over_U, and claims 3, 4
    and 6 list the measures where they hold and fail."""

    section = "Instants and measures"
    rules = (evaluate, claim_sample.select, claim_sample.instants_after, decide)

    def test_holds_at_counts_the_judged_instants_where_the_claim_holds(self):
        """spin_up_s = 0.02 judges instants 2-5: not reproduced, reproduced, reproduced,
        partly: "holds at 2 of 4 times". The main verdict averages instants 3-5: regular
        (1/2 + 1/2 + 5/2)/3 = 7/6, ratios 12/7 and 24/7, both above 1.5: reproduced (the last
        instant alone, or the first three, would give partly)."""
        cfg = PostConfig(**{**CFG.to_dict(), "spin_up_s": 0.02, "claim_average_last": 3})
        claims, part_rows, over_time = evaluate(over_time_series(), cfg)
        c1 = claims.set_index("claim_id").loc[1]
        assert c1["holds_at"] == "holds at 2 of 4 times"
        assert (c1["times_holding"], c1["times_judged"]) == (2, 4)
        assert c1["verdict"] == "reproduced" and c1["averaged_instants"] == 3
        assert bool(c1["one_seed"])
        mine = over_time[over_time["claim_id"] == 1]
        assert list(mine["instant"]) == [2, 3, 4, 5]
        assert list(mine["time_s"]) == [0.02, 0.03, 0.04, 0.05]
        assert list(mine["verdict"]) == ["not reproduced", "reproduced", "reproduced",
                                         "partly reproduced"]
        p1 = part_rows[part_rows["claim_id"] == 1].set_index("part")
        assert p1.loc["noise pseudorandom/regular at 40²", "ratio"] == pytest.approx(12 / 7)
        assert p1.loc["noise random/regular at 40²", "ratio"] == pytest.approx(24 / 7)

    def test_the_measure_of_each_claim_and_where_it_holds(self):
        """Claims 1-2 on the noise, 3-6 on the primary error; claim 3 on the table of
        TestClaim3 (ratio 2.5) holds on the primary, L-infinity and centreline measures, fails
        on the no-lid-corner and vector ones, is undecided on L1."""
        t = table(TestClaim3.errors(2.5)).assign(instant=1, time_s=0.1)
        claims, _, _ = evaluate(t, CFG)
        c = claims.set_index("claim_id")
        assert list(c["measure"]) == [NOISE, NOISE] + [PRIMARY_ERROR] * 4
        assert c.loc[3, "holds_on"] == ", ".join(
            [PRIMARY_ERROR, "max_abs_error_over_U", "profile_rms_error_over_U"])
        assert c.loc[3, "fails_on"] == ", ".join(
            ["common_rms_error_no_lid_corners_over_U", "rms_vector_error_over_U"])
        assert c.loc[3, "partly_or_undecided_on"] == "l1_abs_error_over_U"
        assert c.loc[3, "verdict"] == "reproduced"


# --------------------------------------------------------------------------------------------
# statistics


SAMPLES = {  # fixed data sets for the comparisons with scipy
    "normal 8": np.random.default_rng(1).normal(2.0, 0.5, 8),
    "lognormal 12": np.random.default_rng(2).lognormal(0.0, 0.4, 12),
    "exponential 20": np.random.default_rng(3).exponential(1.0, 20),
}


class TestBootstrapIntervalOfAMean:
    """docs/postprocessing.md, "Bootstrap interval of a mean": the mean of the finite values
    and the 2.5th and 97.5th percentiles of resampled means."""

    section = "Bootstrap interval of a mean"
    rules = (mean_interval, study_tables.seed_summary)

    @pytest.mark.parametrize("name", list(SAMPLES))
    def test_against_scipy(self, name):
        """scipy.stats.bootstrap's percentile interval of the mean; the difference is the
        Monte Carlo error of 4000 resamples (below 0.06 of the bootstrap spread here), far below
        what the 5th/95th percentiles would move (0.2-0.4 of the spread here)."""
        x = SAMPLES[name]
        lo, hi, spread = scipy_percentile((x,), mean_stat, paired=False)
        iv = mean_interval(x)
        assert iv.value == pytest.approx(x.mean(), rel=1e-12) and iv.n == x.size
        assert abs(iv.lo - lo) < 0.15 * spread and abs(iv.hi - hi) < 0.15 * spread

    def test_a_distribution_with_known_quantiles(self):
        """Values (a, a, b, b): a resampled mean is a + (b - a) K/4, K binomial(4, 1/2); K = 0
        has probability 1/16 > 2.5 %, so the interval is exactly [a, b] (the 25th/75th
        percentiles would give [a + (b - a)/4, b - (b - a)/4]). A NaN is left out."""
        iv = mean_interval([0.5, np.nan, 0.5, 2.5, 2.5])
        assert (iv.value, iv.lo, iv.hi, iv.n) == (1.5, 0.5, 2.5, 4)
        one = mean_interval([0.7])
        assert one.value == 0.7 and not one.spread and math.isnan(one.lo)

    def test_the_summary_table_gives_it_over_the_complete_runs(self):
        """metrics_summary: four complete runs (a, a, b, b) and a diverged one (its value 50
        left out): mean (a + b)/2 and interval [a, b]; divergence 1 of 5 with its Wilson
        interval (the score test inverted)."""
        rows = [{"scheme": "paper", "case_id": f"random_60_s{s}", "distribution": "random",
                 "n": 60, "seed": s, "relaxed": False, "status": st, PRIMARY_ERROR: v}
                for s, st, v in ((1, "complete", 0.5), (2, "complete", 0.5),
                                 (3, "diverged", 50.0), (4, "complete", 2.5),
                                 (5, "complete", 2.5))]
        row = study_tables.seed_summary(pd.DataFrame(rows)).iloc[0]
        assert (row[f"{PRIMARY_ERROR}_mean"], row[f"{PRIMARY_ERROR}_lo"],
                row[f"{PRIMARY_ERROR}_hi"]) == (1.5, 0.5, 2.5)
        assert row[f"{PRIMARY_ERROR}_std"] == pytest.approx(np.std([0.5, 0.5, 2.5, 2.5],
                                                                   ddof=1))
        lo, hi = wilson_by_score_test(1, 5, stats.norm.ppf(0.975))
        assert row["divergence_rate"] == 0.2
        assert row["divergence_lo"] == pytest.approx(lo, abs=1e-9)
        assert row["divergence_hi"] == pytest.approx(hi, abs=1e-9)


class TestBootstrapIntervalOfARatio:
    """docs/postprocessing.md, "Bootstrap interval of a ratio": mean(A)/mean(B) and the 2.5th
    and 97.5th percentiles of the resampled ratio; paired: seeds resampled with both their
    values (a pair missing either left out); unpaired: each side on its own, a single value
    held fixed."""

    section = "Bootstrap interval of a ratio"
    rules = (ratio_interval,)

    def test_paired_against_scipy(self):
        """A shared seed factor (lognormal, sd 0.5) and 5 % independent scatter."""
        rng = np.random.default_rng(5)
        shared = rng.lognormal(0.0, 0.5, 10)
        den = shared * (1 + 0.05 * rng.standard_normal(10))
        num = 1.3 * shared * (1 + 0.05 * rng.standard_normal(10))
        lo, hi, spread = scipy_percentile((num, den), ratio_stat, paired=True)
        iv = ratio_interval(num, den, paired=True)
        assert iv.value == pytest.approx(num.mean() / den.mean(), rel=1e-12) and iv.n == 10
        assert abs(iv.lo - lo) < 0.15 * spread and abs(iv.hi - hi) < 0.15 * spread

    def test_unpaired_against_scipy(self):
        """Groups of 10 and 7 runs resampled apart."""
        rng = np.random.default_rng(6)
        num, den = rng.lognormal(0.3, 0.3, 10), rng.lognormal(0.0, 0.3, 7)
        lo, hi, spread = scipy_percentile((num, den), ratio_stat, paired=False)
        iv = ratio_interval(num, den, paired=False)
        assert iv.value == pytest.approx(num.mean() / den.mean(), rel=1e-12)
        assert abs(iv.lo - lo) < 0.15 * spread and abs(iv.hi - hi) < 0.15 * spread

    def test_distributions_with_known_quantiles(self):
        """Paired (1, 1, 3, 3) over ones: the resampled ratio is a mean of four draws from
        {1, 3}, so the interval is exactly [1, 3] (25th/75th percentiles: [1.5, 2.5]).
        Paired A = 1.5 B seed by seed: every resample gives 1.5. Unpaired 2 (one value, held
        fixed) over (1, 1, 3, 3): 2/mean, a decreasing map of the mean, so [2/3, 2]."""
        iv = ratio_interval([1.0, 1.0, 3.0, 3.0], [1.0] * 4, paired=True)
        assert (iv.value, iv.lo, iv.hi, iv.n) == (2.0, 1.0, 3.0, 4)
        b = np.array([0.3, 1.0, 7.0, 2.0, 0.01])
        iv = ratio_interval(1.5 * b, b, paired=True)
        assert iv.lo == pytest.approx(1.5) and iv.hi == pytest.approx(1.5)
        iv = ratio_interval([2.0], [1.0, 1.0, 3.0, 3.0], paired=False)
        assert iv.value == 1.0
        assert iv.lo == pytest.approx(2 / 3) and iv.hi == pytest.approx(2.0) and iv.spread

    def test_a_pair_missing_a_value_is_left_out(self):
        """Paired, seed 3 lacks its numerator: the ratio and its interval are those of seeds
        1, 2, 4 alone (A = 2 B there: [2, 2])."""
        iv = ratio_interval([2.0, 4.0, np.nan, 6.0], [1.0, 2.0, 100.0, 3.0], paired=True)
        assert (iv.value, iv.n) == (2.0, 3)
        assert iv.lo == pytest.approx(2.0) and iv.hi == pytest.approx(2.0)


class TestWilsonInterval:
    """docs/postprocessing.md, "Wilson interval": the rates p with |k/m - p| <= z sqrt(p (1 -
    p) / m), z = 1.96."""

    section = "Wilson interval"
    rules = (wilson_interval, Sample.divergence)

    @pytest.mark.parametrize("k, m", [(0, 1), (1, 2), (0, 10), (3, 10), (10, 10), (1, 29),
                                      (81, 263)])
    def test_against_the_score_test_inverted(self, k, m):
        lo, hi = wilson_by_score_test(k, m, stats.norm.ppf(0.975))
        iv = wilson_interval(k, m)
        assert iv.value == k / m and iv.n == m
        assert iv.lo == pytest.approx(lo, abs=1e-9) and iv.hi == pytest.approx(hi, abs=1e-9)

    @pytest.mark.parametrize("k, m, lo, hi", [
        # Newcombe (1998), Statistics in Medicine 17, 857, Table II, method 3 (Wilson score)
        (81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605), (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718)])
    def test_textbook_values(self, k, m, lo, hi):
        iv = wilson_interval(k, m)
        assert iv.lo == pytest.approx(lo, abs=5e-5) and iv.hi == pytest.approx(hi, abs=5e-5)

    def test_the_divergence_rate_of_a_case_group(self):
        """1 of 4 runs of random 80² diverged; no run of a group: NaN."""
        t = table({("random", 80, False): {}}, seeds=(1, 2, 3, 4),
                  status={("random", 80, False, 3): "diverged"})
        iv = Sample(t).divergence("random", 80)
        lo, hi = wilson_by_score_test(1, 4, stats.norm.ppf(0.975))
        assert iv.value == 0.25 and iv.n == 4
        assert iv.lo == pytest.approx(lo, abs=1e-9) and iv.hi == pytest.approx(hi, abs=1e-9)
        assert math.isnan(Sample(t).divergence("regular", 80).value)


# --------------------------------------------------------------------------------------------
# bounds and untestable parts


def with_floor(t: pd.DataFrame, floors: dict) -> pd.DataFrame:
    """``t`` with a noise-floor column: ``floors`` {(dist, n, relaxed): floor}, others 0.125
    (far below every noise of 1 or more: not at the floor with margin 2)."""
    key = zip(t["distribution"], t["n"], t["relaxed"], strict=True)
    return t.assign(**{claim_sample.NOISE_FLOOR: [floors.get(k, 0.125) for k in key]})


class TestBoundsAndUntestableParts:
    """docs/postprocessing.md, "Bounds and untestable parts": a comparison with an artefact
    group is not testable; a noise within noise_floor_margin (2) times its floor makes a ratio
    a bound that decides its part only in its own direction; two floor noises decide nothing;
    a claim with no testable part is not testable."""

    section = "Bounds and untestable parts"
    rules = (verdicts.testable, Sample.at_floor)

    @staticmethod
    def noises(noise: dict) -> dict:
        """noise(d, n) for claim 1 at 40² only (CFG: claim_min_n 40): ``noise`` {d: value}."""
        return {(d, 40, False): {NOISE: noise[d]} for d in DISTS}

    @pytest.mark.parametrize("noise, floor, expected, verdict", [
        # regular's noise 1 against a floor of 0.5: exactly at the margin 2, so at the floor;
        # 4/1 and 8/1 are lower bounds above 1.5: yes
        ({"regular": 1.0, "pseudorandom": 4.0, "random": 8.0}, 0.5,
         [(4.0, "lower", "yes"), (8.0, "lower", "yes")], "reproduced"),
        # the same floor, pseudo-random 1.25: a lower bound below 1.5 cannot say no
        ({"regular": 1.0, "pseudorandom": 1.25, "random": 8.0}, 0.5,
         [(1.25, "lower", "not testable"), (8.0, "lower", "yes")], "reproduced"),
        # a floor of 0.375 (margin: 0.75 < 1): regular's noise is measured, 1.25 says no
        ({"regular": 1.0, "pseudorandom": 1.25, "random": 8.0}, 0.375,
         [(1.25, "", "no"), (8.0, "", "yes")], "partly reproduced"),
    ])
    def test_a_denominator_at_its_floor_is_a_lower_bound(self, noise, floor, expected,
                                                         verdict):
        t = with_floor(table(self.noises(noise)), {("regular", 40, False): floor})
        res = decide(Sample(t), CFG, 1)
        got = [(p.ratio.value, p.bound, p.answer) for p in res.parts]
        assert got == expected and res.verdict == verdict
        assert [p.label for p in res.parts] == ["noise pseudorandom/regular at 40²",
                                                "noise random/regular at 40²"]

    def test_a_numerator_at_its_floor_is_an_upper_bound(self):
        """Claim 2 at 40²: random's noise 1 at its floor 0.5. random/regular = 1/2 = 0.5 is
        an upper bound below 1.5: no; random/pseudorandom = 1/0.5 = 2 would be yes, but an
        upper bound cannot say yes."""
        t = with_floor(table(self.noises({"regular": 2.0, "pseudorandom": 0.5, "random": 1.0})),
                       {("random", 40, False): 0.5})
        res = decide(Sample(t), CFG, 2)
        got = [(p.label, p.ratio.value, p.bound, p.answer) for p in res.parts]
        assert got == [("noise random/regular at 40²", 0.5, "upper", "no"),
                       ("noise random/pseudorandom at 40²", 2.0, "upper", "not testable")]
        assert res.verdict == "not reproduced"

    def test_two_noises_at_their_floor_decide_nothing(self):
        """Every layout's noise at its floor (noise 1, floor 0.5): no part is testable, and
        the claim is not testable, not reproduced."""
        t = with_floor(table(self.noises({d: 1.0 for d in DISTS})),
                       {(d, 40, False): 0.5 for d in DISTS})
        res = decide(Sample(t), CFG, 1)
        assert [(p.answer, p.why) for p in res.parts] == [
            ("not testable", "both noises at the measurement floor")] * 2
        assert res.verdict == "not testable"

    def test_the_floor_rule_reads_the_margin(self):
        """A floor of 0.375 under a noise of 1: at the floor with margin 3 (1 <= 1.125), not
        with the default margin 2 (1 > 0.75)."""
        t = with_floor(table(self.noises({"regular": 1.0, "pseudorandom": 1.25,
                                          "random": 8.0})), {("regular", 40, False): 0.375})
        group = ("regular", 40, False)
        assert not Sample(t).at_floor(NOISE, group)
        assert Sample(t, floor_margin=3.0).at_floor(NOISE, group)
        assert not Sample(t, floor_margin=3.0).at_floor(PRIMARY_ERROR, group)  # noise only

    def test_artefact_groups_make_their_comparisons_not_testable(self):
        """Claim 4 with regular and pseudo-random 80² artefacts (their ratios 1.375 would be
        yes): those parts and the ranking are not testable, random's 1.75 decides alone."""
        vals = TestClaim4.errors({"regular": 1.375, "pseudorandom": 1.375, "random": 1.75})
        bad = frozenset({("regular", 80, False), ("pseudorandom", 80, False)})
        res = decide(Sample(table(vals), artefacts=bad), CFG, 4)
        assert [(p.label, p.ratio.value, p.answer, p.why) for p in parts_of(res)] == [
            ("regular 80²/60²", 1.375, "not testable", "artefact run regular_80"),
            ("pseudorandom 80²/60²", 1.375, "not testable", "artefact run pseudorandom_80"),
            ("random 80²/60²", 1.75, "yes", ""),
            ("random's ratio the largest", 1.75, "not testable",
             "regular, pseudorandom not testable")]
        assert res.verdict == "reproduced"
        # every 80² group an artefact (a dt above the viscous limit at 80²): not testable
        every = frozenset((d, 80, False) for d in DISTS)
        assert decide(Sample(table(vals), artefacts=every), CFG, 4).verdict == "not testable"

    def test_an_artefact_group_is_never_the_best_case(self):
        """Claim 6 (CFG: fine = n >= 60, noise and error, margin 2): regular 80² has the
        lowest values (0.5) but is an artefact; the best fine regular case is then regular 60²
        (1), the best other pseudo-random 40² (2.5): 2.5/1 = 2.5 > 2, yes."""
        vals = {(d, n, False): {m: 4.0 for m in MEASURES} for d in DISTS for n in (40, 60, 80)}
        vals[("regular", 80, False)] = {m: 0.5 for m in MEASURES}
        vals[("regular", 60, False)] = {m: 1.0 for m in MEASURES}
        vals[("pseudorandom", 40, False)] = {m: 2.5 for m in MEASURES}
        bad = frozenset({("regular", 80, False)})
        res = decide(Sample(table(vals), artefacts=bad), CFG, 6)
        primary = [p for p in res.parts if p.measure == PRIMARY_ERROR]
        assert [(p.label, p.ratio.value, p.answer) for p in primary] == [
            ("best other pseudorandom_40 / best regular fine regular_60", 2.5, "yes")]
        assert res.verdict == "reproduced"
        # without the artefact mark regular 80² is the best fine case: 2.5/0.5 = 5
        plain = decide(Sample(table(vals)), CFG, 6)
        assert [p.ratio.value for p in plain.parts if p.measure == PRIMARY_ERROR] == [5.0]

    def test_the_claim_row_names_the_untestable_parts(self):
        """evaluate: the claims table's not_testable column and the parts' why and bound."""
        vals = TestClaim4.errors({"regular": 1.375, "pseudorandom": 1.375, "random": 1.75})
        t = table(vals).assign(instant=1, time_s=0.15)
        claims, claim_parts, _ = evaluate(t, CFG, frozenset({("regular", 80, False)}))
        row = claims.set_index("claim_id").loc[4]
        assert row["not_testable"] == ("regular 80²/60² (artefact run regular_80); random's "
                                       "ratio the largest (regular not testable)")
        assert row["verdict"] == "reproduced"
        mine = claim_parts[(claim_parts["claim_id"] == 4)
                           & (claim_parts["measure"] == PRIMARY_ERROR)]
        assert list(mine["answer"]) == ["not testable", "yes", "yes", "not testable"]


def parts_of(result):
    """The parts of the primary measure."""
    return [p for p in result.parts if p.measure == result.primary]
