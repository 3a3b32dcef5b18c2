"""The paper's six claims decided per scheme on intervals over seeds, at every stored instant
and on the average of the last instants, on several measures (docs/postprocessing.md)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from sphcore.params import DISTRIBUTIONS
from sphcore.post.claim_sample import (
    NOISE,
    CaseGroup,
    Sample,
    instants_after,
    runs_for_claims,
    select,
)
from sphcore.post.config import PostConfig
from sphcore.post.statistics import Interval, ratio_interval

CLAIMS = {
    1: "A regular distribution gives the least noisy results.",
    2: "A random distribution gives the noisiest results.",
    3: "20x20 is too coarse: clearly larger error than 40x40 for every distribution.",
    4: "Going from 60x60 to 80x80 lowers the quality, especially for the random distribution.",
    5: "Pre-relaxing the 60x60 random case brings no improvement.",
    6: "A regular, fine distribution gives the best overall result.",
}
PRIMARY_ERROR = "common_rms_error_over_U"
# the error measures claims 3, 4 and 6 are tested on, the primary one first
ERROR_MEASURES = (PRIMARY_ERROR, "common_rms_error_no_lid_corners_over_U",
                  "l1_abs_error_over_U", "max_abs_error_over_U", "rms_vector_error_over_U",
                  "profile_rms_error_over_U")
NOT_TESTABLE = "not testable"
VERDICTS = ("reproduced", "partly reproduced", "not reproduced", "undecided", NOT_TESTABLE)
YES, NO, UNDECIDED = "yes", "no", "undecided"


@dataclass(frozen=True)
class Part:
    """One comparison behind a claim: ratio num/den of a measure against a threshold."""

    label: str
    measure: str
    ratio: Interval
    threshold: float
    answer: str  # yes (above the threshold), no (below), undecided (the interval straddles),
    # not testable (an artefact group, or a noise at its floor that cannot decide it)
    bound: str = ""  # "lower" / "upper": the ratio is a bound (a noise at its floor)
    why: str = ""  # why the part is not testable


def answer(ratio: Interval, threshold: float) -> str:
    """yes when the ratio's interval (its value, with one seed) lies above the threshold, no
    when below, undecided when it straddles it or cannot be computed (docs/postprocessing.md,
    "Parts and answers")."""
    if not math.isfinite(ratio.value):
        return UNDECIDED
    if ratio.above(threshold):
        return YES
    if ratio.below(threshold):
        return NO
    return UNDECIDED


def compare(sample: Sample, label: str, measure: str, num: tuple, den: tuple,
            threshold: float) -> Part:
    """Part "measure(num) / measure(den) > threshold", paired by seed when both groups ran
    the same seeds. ``num``, ``den``: (distribution, n, relaxed) (docs/postprocessing.md,
    "Parts and answers")."""
    a, b = sample.values(measure, *num), sample.values(measure, *den)
    paired = len(a) > 1 and sorted(a.index) == sorted(b.index)
    if paired:
        b = b.loc[a.index]
    r = ratio_interval(a.to_numpy(), b.to_numpy(), paired=paired)
    return testable(sample, Part(label, measure, r, threshold, answer(r, threshold)),
                    num, den)


def testable(sample: Sample, part: Part, num: CaseGroup, den: CaseGroup) -> Part:
    """``part`` with the rules of docs/postprocessing.md, "Bounds and untestable parts": a
    comparison with an artefact group is not testable; a noise at its floor makes the ratio a
    bound (denominator at the floor: a lower bound, numerator: an upper bound), which decides
    the part only in its own direction; two noises at their floor decide nothing."""
    bad = [g for g in (num, den) if g in sample.artefacts]
    if bad:
        names = " and ".join(f"{d}_{n}" + ("_relaxed" if r else "") for d, n, r in bad)
        return dataclasses.replace(part, answer=NOT_TESTABLE, why=f"artefact run {names}")
    low, high = sample.at_floor(part.measure, den), sample.at_floor(part.measure, num)
    if low and high:
        return dataclasses.replace(part, answer=NOT_TESTABLE,
                                   why="both noises at the measurement floor")
    if low:
        keep = part.answer == YES
        return dataclasses.replace(part, bound="lower", answer=part.answer if keep else
                                   NOT_TESTABLE, why="" if keep else
                                   "the denominator's noise at the measurement floor")
    if high:
        keep = part.answer == NO
        return dataclasses.replace(part, bound="upper", answer=part.answer if keep else
                                   NOT_TESTABLE, why="" if keep else
                                   "the numerator's noise at the measurement floor")
    return part


def combine(answers: Sequence[str]) -> str:
    """A claim from its parts: all yes -> reproduced, all no -> not reproduced, yes and no
    mixed -> partly reproduced, otherwise (an undecided part, none contradicting) undecided;
    not testable parts are left out, and a claim with no other part is not testable
    (docs/postprocessing.md, "From parts to a verdict")."""
    if answers and all(a == NOT_TESTABLE for a in answers):
        return NOT_TESTABLE
    answers = [a for a in answers if a != NOT_TESTABLE]
    yes, no = answers.count(YES), answers.count(NO)
    if yes and no:
        return "partly reproduced"
    if not answers or answers.count(UNDECIDED):
        return "undecided"
    return "reproduced" if yes else "not reproduced"


def _resolutions(sample: Sample, low: int) -> list[int]:
    t = sample.table
    return sorted(int(n) for n in set(t["n"]) if n >= low) if not t.empty else []


def _have(sample: Sample, groups: Sequence[tuple]) -> bool:
    return all(len(sample.values(NOISE, *g)) or len(sample.values(PRIMARY_ERROR, *g))
               for g in groups)


def claim_order(sample: Sample, cfg: PostConfig, cid: int) -> list[Part]:
    """Claims 1 and 2: regular least noisy / random noisiest at every n >= claim_min_n
    (docs/postprocessing.md, "Claim 1" and "Claim 2")."""
    target = "regular" if cid == 1 else "random"
    parts = []
    for n in _resolutions(sample, cfg.claim_min_n):
        for d in (x for x in DISTRIBUTIONS if x != target):
            num, den = ((d, n, False), (target, n, False)) if cid == 1 else \
                ((target, n, False), (d, n, False))
            parts.append(compare(sample, f"noise {num[0]}/{den[0]} at {n}²", NOISE, num, den,
                                 cfg.claim_order_ratio))
    return parts


def claim_coarse(sample: Sample, cfg: PostConfig, measure: str) -> list[Part]:
    """Claim 3: error(20²)/error(40²) > claim_clear_ratio for every distribution
    (docs/postprocessing.md, "Claim 3")."""
    return [compare(sample, f"{d} 20²/40²", measure, (d, 20, False), (d, 40, False),
                    cfg.claim_clear_ratio)
            for d in DISTRIBUTIONS if _have(sample, [(d, 20, False), (d, 40, False)])]


def claim_fine(sample: Sample, cfg: PostConfig, measure: str) -> list[Part]:
    """Claim 4, per layout: error(80²)/error(60²) > claim_worse_ratio, a divergence at 80²
    (more frequent than at 60²) counting as lower quality; then "especially random": the
    random ratio above every other layout's (docs/postprocessing.md, "Claim 4")."""
    parts = []
    for d in DISTRIBUTIONS:
        if (d, 60) not in sample.present and (d, 80) not in sample.present:
            continue
        part = compare(sample, f"{d} 80²/60²", measure, (d, 80, False), (d, 60, False),
                       cfg.claim_worse_ratio)
        hi, lo = sample.divergence(d, 80), sample.divergence(d, 60)
        if part.answer != NOT_TESTABLE and hi.value > 0 and (
                not math.isfinite(lo.value) or hi.value > lo.value):
            # a divergence is the lowest quality: for the comparison below its ratio is +inf
            ratio = part.ratio if math.isfinite(part.ratio.value) else \
                Interval(math.inf, math.nan, math.nan, 0)
            part = Part(f"{d} 80²/60² (80² diverged in {hi.value:.0%} of runs)", measure,
                        ratio, part.threshold, YES)
        parts.append(part)
    ratios = {p.label.split()[0]: p.ratio.value for p in parts}
    if "random" in ratios and len(ratios) > 1:
        others = [v for k, v in ratios.items() if k != "random"]
        # the worst first diverges more often, then has the larger ratio
        rank = {d: (sample.divergence(d, 80).value, ratios[d]) for d in ratios}
        top = not math.isnan(ratios["random"]) and all(
            rank["random"] > rank[d] for d in ratios if d != "random")
        rank_part = Part("random's ratio the largest", measure,
                         Interval(ratios["random"], math.nan, math.nan, 1),
                         max(others), YES if top else NO)
        unfit = [p.label.split()[0] for p in parts if p.answer == NOT_TESTABLE]
        if unfit:
            # a ranking against a ratio that cannot be tested is no ranking
            rank_part = dataclasses.replace(rank_part, answer=NOT_TESTABLE,
                                            why=f"{', '.join(unfit)} not testable")
        elif all(p.answer == NO for p in parts):
            # "especially for random" qualifies a loss of quality: where no layout loses any,
            # which one loses least or most says nothing about the claim
            rank_part = dataclasses.replace(rank_part, answer=NOT_TESTABLE,
                                            why="no layout's quality falls from 60² to 80²")
        elif not any(p.answer == YES for p in parts):
            # no sure loss, some undecided: so is the ranking
            rank_part = dataclasses.replace(rank_part, answer=UNDECIDED,
                                            why="whether a layout's quality falls is undecided")
        parts.append(rank_part)
    return parts


def claim_relaxed(sample: Sample, cfg: PostConfig, measure: str) -> list[Part]:
    """Claim 5 on one measure: relaxed / unrelaxed random 60² > 1 - claim_improvement
    (docs/postprocessing.md, "Claim 5")."""
    if not _have(sample, [("random", 60, True), ("random", 60, False)]):
        return []
    part = compare(sample, "random 60² relaxed/unrelaxed", measure, ("random", 60, True),
                   ("random", 60, False), 1.0 - cfg.claim_improvement)
    relaxed, unrelaxed = (sample.values(measure, "random", 60, r) for r in (True, False))
    if len(relaxed) and len(relaxed) == len(unrelaxed) and np.array_equal(
            np.sort(relaxed.to_numpy()), np.sort(unrelaxed.to_numpy())):
        # a relaxation that moved no particle (a start already at rest in equilibrium) made
        # the same run twice: the claim is about a relaxation that did not happen
        part = dataclasses.replace(part, answer=NOT_TESTABLE,
                                   why="the relaxation moved no particle: the relaxed run is "
                                       "the unrelaxed one")
    return [part]


def claim_best(sample: Sample, cfg: PostConfig, measure: str) -> list[Part]:
    """Claim 6 on one measure: the best (lowest, mean over seeds) unrelaxed case with
    n >= claim_min_n is regular with n >= claim_fine_n: with seeds, beyond the interval of the
    ratio best-other / best-regular-fine (threshold 1); with one seed, which has no interval,
    clearly: above claim_clear_ratio yes, below its inverse no, and between the two the cases
    tie, undecided (docs/postprocessing.md, "Claim 6")."""
    # an artefact group cannot be the best (or the reference) result
    groups = [(d, n, False) for n in _resolutions(sample, cfg.claim_min_n)
              for d in DISTRIBUTIONS if (d, n, False) not in sample.artefacts]
    means = {g: sample.values(measure, *g).mean() for g in groups}
    means = {g: m for g, m in means.items() if math.isfinite(m)}
    fine = {g: m for g, m in means.items() if g[0] == "regular" and g[1] >= cfg.claim_fine_n}
    rest = {g: m for g, m in means.items() if g not in fine}
    if not fine or not rest:
        return []
    best_fine = min(fine, key=fine.get)
    best_rest = min(rest, key=rest.get)
    label = f"best other {best_rest[0]}_{best_rest[1]} / best regular fine regular_{best_fine[1]}"
    part = compare(sample, label, measure, best_rest, best_fine, 1.0)
    if part.ratio.spread:
        return [part]
    # one seed: a difference of a few per cent lies inside the seed-to-seed scatter, which one
    # run cannot measure, so only a clear one decides (the same ratio, judged again)
    margin = cfg.claim_clear_ratio
    part = testable(sample, Part(label, measure, part.ratio, margin,
                                 answer(part.ratio, margin)), best_rest, best_fine)
    if part.answer == NO and not part.ratio.below(1.0 / margin):
        part = dataclasses.replace(part, answer=UNDECIDED, why="a tie within the clear margin")
    return [part]


@dataclass
class ClaimResult:
    """One claim at one time selection: its verdict, per-measure verdicts and parts."""

    verdict: str
    by_measure: dict[str, str]
    parts: list[Part]
    primary: str


def decide(sample: Sample, cfg: PostConfig, cid: int) -> ClaimResult:
    """The verdict of claim ``cid`` on one sample (see the claim functions for the parts) and
    on which measures (docs/postprocessing.md, "Instants and measures")."""
    if cid in (1, 2):
        parts = claim_order(sample, cfg, cid)
        return ClaimResult(combine([p.answer for p in parts]), {NOISE: combine(
            [p.answer for p in parts])}, parts, NOISE)
    if cid == 5:
        by, parts = {}, []
        for m in (PRIMARY_ERROR, NOISE):
            ps = claim_relaxed(sample, cfg, m)
            by[m] = combine([p.answer for p in ps])
            parts += ps
        # error and noise reported apart; the claim holds fully only when both show no gain
        return ClaimResult(combine([p.answer for p in parts]), by, parts, PRIMARY_ERROR)
    rule = {3: claim_coarse, 4: claim_fine, 6: claim_best}[cid]
    measures = (*ERROR_MEASURES, NOISE) if cid == 6 else ERROR_MEASURES
    by, parts = {}, []
    for m in measures:
        ps = rule(sample, cfg, m)
        by[m] = combine([p.answer for p in ps])
        parts += ps
    if cid == 6:
        # claim 6 is about the overall result: lowest error on the primary measure and lowest
        # noise together
        answers = [p.answer for p in parts if p.measure in (PRIMARY_ERROR, NOISE)]
        return ClaimResult(combine(answers), by, parts, PRIMARY_ERROR)
    return ClaimResult(by[PRIMARY_ERROR], by, parts, PRIMARY_ERROR)


def _values_text(parts: Sequence[Part], measure: str) -> str:
    out = []
    for p in parts:
        if p.measure != measure:
            continue
        r = p.ratio
        band = f" [{r.lo:.3g}, {r.hi:.3g}]" if r.spread else ""
        sign = {"lower": "≥ ", "upper": "≤ "}.get(p.bound, "")
        why = f": {p.why}" if p.why else ""
        out.append(f"{p.label}: {sign}{r.value:.3g}{band} ({p.answer}{why})")
    return "; ".join(out)


def evaluate(series: pd.DataFrame, cfg: PostConfig | None = None,
             artefacts: frozenset[CaseGroup] = frozenset()
             ) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(claims, claim_parts, claims_over_time) for one scheme's metrics over time.

    The main verdict uses the measures averaged over the last ``claim_average_last`` instants;
    every instant after ``spin_up_s`` is judged on its own for ``holds_at``
    (docs/postprocessing.md, "Instants and measures"). ``artefacts``: the scheme's case
    groups whose runs cannot test a claim (sphcore.post.run_health.doubts)."""
    cfg = cfg or PostConfig()
    scheme = str(series["scheme"].iloc[0]) if not series.empty else ""
    series = series.assign(relaxed=series["relaxed"].astype(bool), n=series["n"].astype(int))
    all_instants = sorted(int(k) for k in series["instant"].unique())
    judged = instants_after(series, cfg.spin_up_s)
    runs = runs_for_claims(series)
    final = Sample(pd.DataFrame()) if not all_instants else \
        select(runs, all_instants[-cfg.claim_average_last:], artefacts, cfg.noise_floor_margin)
    rows, part_rows, time_rows = [], [], []
    one_seed = final.seeds() <= 1
    # one selection per instant, for every claim
    at = {k: select(runs, [k], artefacts, cfg.noise_floor_margin) for k in judged}
    for cid, text in CLAIMS.items():
        res = decide(final, cfg, cid)
        over_time = []
        for k in judged:
            r = decide(at[k], cfg, cid)
            t = float(series.loc[series["instant"] == k, "time_s"].max())
            over_time.append(r.verdict)
            time_rows.append({"scheme": scheme, "claim_id": cid, "instant": k, "time_s": t,
                              "verdict": r.verdict})
        holds = sum(v == "reproduced" for v in over_time)
        by = res.by_measure
        rows.append({
            "scheme": scheme, "claim_id": cid, "claim": text, "verdict": res.verdict,
            "measure": res.primary,
            "holds_at": f"holds at {holds} of {len(over_time)} times",
            "times_holding": holds, "times_judged": len(over_time),
            "holds_on": ", ".join(m for m, v in by.items() if v == "reproduced"),
            "fails_on": ", ".join(m for m, v in by.items() if v == "not reproduced"),
            "partly_or_undecided_on": ", ".join(m for m, v in by.items()
                                                if v in ("partly reproduced", "undecided")),
            "by_measure": "; ".join(f"{m}: {v}" for m, v in by.items()),
            "seeds": final.seeds(), "one_seed": one_seed,
            "values": _values_text(res.parts, res.primary) if cid != 5 else
            "; ".join(_values_text(res.parts, m) for m in (PRIMARY_ERROR, NOISE)),
            "averaged_instants": len(all_instants[-cfg.claim_average_last:]),
            "not_testable": "; ".join(f"{p.label} ({p.why})" for p in res.parts
                                      if p.answer == NOT_TESTABLE and p.measure in
                                      (res.primary, NOISE)),
        })
        for p in res.parts:
            part_rows.append({"scheme": scheme, "claim_id": cid, "measure": p.measure,
                              "part": p.label, "ratio": p.ratio.value, "lo": p.ratio.lo,
                              "hi": p.ratio.hi, "runs": p.ratio.n, "threshold": p.threshold,
                              "answer": p.answer, "bound": p.bound, "why": p.why})
    return pd.DataFrame(rows), pd.DataFrame(part_rows), pd.DataFrame(time_rows)


def evaluate_per_scheme(series: pd.DataFrame, cfg: PostConfig | None = None,
                        artefacts: Mapping[str, frozenset[CaseGroup]] | None = None
                        ) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """``evaluate`` for each scheme of ``series``, the tables stacked in scheme order;
    ``artefacts``: scheme -> its artefact case groups."""
    out: list[list[pd.DataFrame]] = [[], [], []]
    for scheme, sub in series.groupby("scheme", sort=False):
        bad = (artefacts or {}).get(str(scheme), frozenset())
        for k, table in enumerate(evaluate(sub, cfg, bad)):
            out[k].append(table)
    return tuple(pd.concat(t, ignore_index=True) if t else pd.DataFrame() for t in out)
