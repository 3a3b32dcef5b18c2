"""The paper's six conclusions ("claims") decided from the metrics table by comparisons of
seed means beyond their spread (definitions and thresholds: docs/postprocessing.md, Claims)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..params import DISTRIBUTIONS
from .config import ID_COLUMNS, PostConfig

CLAIMS = {
    1: "A regular distribution gives the least noisy results.",
    2: "A random distribution gives the noisiest results.",
    3: "20x20 is too coarse: clearly larger error than 40x40 for every distribution.",
    4: "Going from 60x60 to 80x80 lowers the quality, especially for the random distribution.",
    5: "Pre-relaxing the 60x60 random case brings no improvement.",
    6: "A regular, fine distribution gives the best overall result.",
}

ERROR_METRIC = "rms_abs_error_over_U"
NOISE_METRIC = "profile_noise_over_U"


@dataclass(frozen=True)
class _Stat:
    mean: float
    std: float

    @property
    def spread(self) -> float:
        return 0.0 if not math.isfinite(self.std) else self.std


def _compare(a: _Stat, b: _Stat, ratio: float) -> str:
    """'yes' if a exceeds ratio * b beyond the seed spread, 'no' if it falls short beyond it,
    otherwise 'undecided' (see docs/postprocessing.md)."""
    if not (math.isfinite(a.mean) and math.isfinite(b.mean)):
        return "undecided"
    d = a.mean - ratio * b.mean
    s = math.hypot(a.spread, ratio * b.spread)
    if d > s:
        return "yes"
    if d < -s or (s == 0 and d <= 0):
        return "no"
    return "undecided"


def _verdict(answers: Sequence[str]) -> str:
    if answers and all(a == "yes" for a in answers):
        return "reproduced"
    if any(a == "no" for a in answers):
        return "not reproduced"
    return "inconclusive"


class _Groups:
    """Group means/stds over seeds of complete cases, keyed by (distribution, n, relaxed)."""

    def __init__(self, metrics: pd.DataFrame) -> None:
        df = metrics
        if not df.empty and "status" in df:
            self.incomplete = sorted(df.loc[df["status"] != "complete", "case_id"].astype(str))
            df = df[df["status"] == "complete"]
        else:
            self.incomplete = []
        self.df = df
        self.resolutions = sorted({int(n) for n in metrics["n"]}) if not metrics.empty else []

    def has(self, dist: str, n: int, relaxed: bool = False) -> bool:
        df = self.df
        return bool(((df["distribution"] == dist) & (df["n"] == n)
                     & (df["relaxed"] == relaxed)).any()) if not df.empty else False

    def stat(self, metric: str, dist: str, n: int, relaxed: bool = False) -> _Stat:
        df = self.df
        sel = df.loc[(df["distribution"] == dist) & (df["n"] == n) & (df["relaxed"] == relaxed),
                     metric].astype(float) if not df.empty and metric in df else pd.Series([])
        sel = sel[np.isfinite(sel)]
        if sel.empty:
            return _Stat(math.nan, math.nan)
        return _Stat(float(sel.mean()), float(sel.std(ddof=1)) if sel.size > 1 else math.nan)

    def missing(self, needed: Iterable[tuple[str, int, bool]]) -> list[str]:
        return [f"{d}_{n}" + ("_relaxed" if r else "") for d, n, r in needed
                if not self.has(d, n, r)]


def _fmt(label: str, s: _Stat) -> str:
    if not math.isfinite(s.mean):
        return f"{label}=nan"
    return f"{label}={s.mean:.3g}" + (f"±{s.std:.2g}" if math.isfinite(s.std) else "")


def _row(cid: int, metric: str, values: list[str], threshold: str, verdict: str,
         note: str = "") -> dict[str, Any]:
    return {"claim_id": cid, "claim": CLAIMS[cid], "metric": metric, "values": "; ".join(values),
            "threshold": threshold, "verdict": verdict, "note": note}


def _missing_note(groups: _Groups, missing: list[str]) -> str:
    note = "missing or incomplete cases: " + ", ".join(missing)
    if groups.incomplete:
        note += f" (not complete: {', '.join(groups.incomplete)})"
    return note


def _claim_order(groups: _Groups, cfg: PostConfig, cid: int) -> dict[str, Any]:
    """Claims 1 (regular least noisy) and 2 (random noisiest)."""
    target = "regular" if cid == 1 else "random"
    others = [d for d in DISTRIBUTIONS if d != target]
    res = [n for n in groups.resolutions if n >= cfg.claim_min_n]
    rel = "lower than" if cid == 1 else "higher than"
    threshold = (f"noise of {target} {rel} that of each other distribution (ratio > "
                 f"{cfg.claim_order_ratio:g}, beyond the seed spread) at every n >= "
                 f"{cfg.claim_min_n}")
    needed = [(d, n, False) for n in res for d in DISTRIBUTIONS]
    missing = groups.missing(needed)
    if not res or missing:
        note = _missing_note(groups, missing) if missing else \
            f"no resolution n >= {cfg.claim_min_n} in the table"
        return _row(cid, NOISE_METRIC, [], threshold, "inconclusive", note)
    values, answers = [], []
    for n in res:
        t = groups.stat(NOISE_METRIC, target, n)
        values.append(_fmt(f"{target}_{n}", t))
        for d in others:
            o = groups.stat(NOISE_METRIC, d, n)
            values.append(_fmt(f"{d}_{n}", o))
            answers.append(_compare(o, t, cfg.claim_order_ratio) if cid == 1
                           else _compare(t, o, cfg.claim_order_ratio))
    return _row(cid, NOISE_METRIC, values, threshold, _verdict(answers))


def _error_ratios(groups: _Groups, cid: int, n_lo: int, n_hi: int, worse: str,
                  ratio: float, threshold: str):
    """Error of the ``worse`` resolution over the other one, per distribution: (values,
    answers, ratios), or an inconclusive row when a case is missing."""
    missing = groups.missing([(d, n, False) for d in DISTRIBUTIONS for n in (n_lo, n_hi)])
    if missing:
        return _row(cid, ERROR_METRIC, [], threshold, "inconclusive",
                    _missing_note(groups, missing))
    values, answers, ratios = [], [], {}
    for d in DISTRIBUTIONS:
        lo, hi = groups.stat(ERROR_METRIC, d, n_lo), groups.stat(ERROR_METRIC, d, n_hi)
        a, b = (lo, hi) if worse == n_lo else (hi, lo)
        ratios[d] = a.mean / b.mean
        values.append(f"{_fmt(f'{d}_{n_lo}', lo)}, {_fmt(f'{d}_{n_hi}', hi)} "
                      f"(ratio {ratios[d]:.3g})")
        answers.append(_compare(a, b, ratio))
    return values, answers, ratios


def _claim_coarse(groups: _Groups, cfg: PostConfig) -> dict[str, Any]:
    threshold = (f"error(20)/error(40) > {cfg.claim_clear_ratio:g} for every distribution "
                 "(beyond the seed spread)")
    out = _error_ratios(groups, 3, 20, 40, 20, cfg.claim_clear_ratio, threshold)
    if isinstance(out, dict):
        return out
    values, answers, _ = out
    return _row(3, ERROR_METRIC, values, threshold, _verdict(answers))


def _claim_fine(groups: _Groups, cfg: PostConfig) -> dict[str, Any]:
    threshold = (f"error(80)/error(60) > {cfg.claim_worse_ratio:g} for every distribution "
                 "(beyond the seed spread), and the ratio of random the largest")
    out = _error_ratios(groups, 4, 60, 80, 80, cfg.claim_worse_ratio, threshold)
    if isinstance(out, dict):
        return out
    values, answers, ratios = out
    especially = all(ratios["random"] >= r for r in ratios.values())
    answers.append("yes" if especially else "no")
    note = "" if especially else "the ratio of random is not the largest"
    return _row(4, ERROR_METRIC, values, threshold, _verdict(answers), note)


def _claim_relaxed(groups: _Groups, cfg: PostConfig) -> dict[str, Any]:
    keep = 1.0 - cfg.claim_improvement
    threshold = (f"relaxed / unrelaxed > {keep:g} for both error and noise (i.e. not lower by "
                 f"more than {cfg.claim_improvement:.0%}, beyond the seed spread)")
    metric = f"{ERROR_METRIC}, {NOISE_METRIC}"
    missing = groups.missing([("random", 60, False), ("random", 60, True)])
    if missing:
        return _row(5, metric, [], threshold, "inconclusive", _missing_note(groups, missing))
    values, answers = [], []
    for m in (ERROR_METRIC, NOISE_METRIC):
        a, b = groups.stat(m, "random", 60, True), groups.stat(m, "random", 60)
        values.append(f"{m}: {_fmt('random_60', b)}, {_fmt('random_60_relaxed', a)}")
        answers.append(_compare(a, b, keep))
    return _row(5, metric, values, threshold, _verdict(answers))


def _claim_best(groups: _Groups, cfg: PostConfig) -> dict[str, Any]:
    threshold = (f"the lowest error and the lowest noise both belong to regular with n >= "
                 f"{cfg.claim_fine_n} (among unrelaxed cases with n >= {cfg.claim_min_n}; "
                 "margin beyond the seed spread)")
    metric = f"{ERROR_METRIC}, {NOISE_METRIC}"
    res = [n for n in groups.resolutions if n >= cfg.claim_min_n]
    needed = [(d, n, False) for n in res for d in DISTRIBUTIONS]
    missing = groups.missing(needed)
    if missing or not any(n >= cfg.claim_fine_n for n in res):
        note = _missing_note(groups, missing) if missing else \
            f"no resolution n >= {cfg.claim_fine_n} in the table"
        return _row(6, metric, [], threshold, "inconclusive", note)
    values, answers = [], []
    for m in (ERROR_METRIC, NOISE_METRIC):
        cand = [(groups.stat(m, "regular", n), f"regular_{n}") for n in res
                if n >= cfg.claim_fine_n]
        rest = [(groups.stat(m, d, n), f"{d}_{n}") for d, n, _ in needed
                if not (d == "regular" and n >= cfg.claim_fine_n)]
        best_c = min(cand, key=lambda s: s[0].mean if math.isfinite(s[0].mean) else math.inf)
        best_r = min(rest, key=lambda s: s[0].mean if math.isfinite(s[0].mean) else math.inf)
        values.append(f"{m}: best regular fine {_fmt(best_c[1], best_c[0])}, best other "
                      f"{_fmt(best_r[1], best_r[0])}")
        answers.append(_compare(best_r[0], best_c[0], 1.0))
    return _row(6, metric, values, threshold, _verdict(answers))


def evaluate_claims(metrics: pd.DataFrame, config: PostConfig | None = None) -> pd.DataFrame:
    """Check the paper's six conclusions against a metrics table (one row per case, columns as
    written by ``case_metrics``). Columns: claim_id, claim, metric, values, threshold, verdict
    (reproduced | not reproduced | inconclusive), note. Never raises on missing cases."""
    cfg = config or PostConfig()
    needed_cols = {"case_id", "distribution", "n", "relaxed"}
    if metrics.empty or not needed_cols <= set(metrics.columns):
        groups = _Groups(pd.DataFrame(columns=[*ID_COLUMNS, "status", ERROR_METRIC,
                                               NOISE_METRIC]))
    else:
        metrics = metrics.assign(relaxed=metrics["relaxed"].astype(bool),
                                 n=metrics["n"].astype(int))
        groups = _Groups(metrics)
    rows = [
        _claim_order(groups, cfg, 1),
        _claim_order(groups, cfg, 2),
        _claim_coarse(groups, cfg),
        _claim_fine(groups, cfg),
        _claim_relaxed(groups, cfg),
        _claim_best(groups, cfg),
    ]
    return pd.DataFrame(rows, columns=["claim_id", "claim", "metric", "values", "threshold",
                                       "verdict", "note"])


def evaluate_claims_per_scheme(metrics: pd.DataFrame, config: PostConfig | None = None
                               ) -> pd.DataFrame:
    """``evaluate_claims`` for each scheme's cases, one block of rows per scheme (a leading
    ``scheme`` column), schemes in the table's order."""
    if "scheme" not in metrics or metrics.empty:
        return evaluate_claims(metrics, config).assign(scheme="paper")
    blocks = [evaluate_claims(sub, config).assign(scheme=scheme)
              for scheme, sub in metrics.groupby("scheme", sort=False)]
    out = pd.concat(blocks, ignore_index=True)
    return out[["scheme", *[c for c in out.columns if c != "scheme"]]]
