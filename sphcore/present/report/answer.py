"""Page 1 of the report: the answer to "regular or random?" per scheme in a few sentences
generated from the tables (run health: health.py), and the verdict matrix (claims x schemes,
with and without the 80^2 runs); what the schemes say together is across_schemes.py, the
claims page claims.py."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from sphcore.post.run_health import Doubt, claim_cases, doubts, resting_claims
from sphcore.present.names import SCHEME_IN_TEXT, SCHEME_TITLES
from sphcore.present.report.across_schemes import bottom_line, together_sentences
from sphcore.present.report.claims import ERROR, NOISE, VERDICT_CLASSES, _row, claims_detail
from sphcore.present.report.group_text import group_value as _g
from sphcore.present.report.group_text import (
    lattice_at_floor,
    percent_range,
    range_text,
    times_range,
)
from sphcore.present.report.health import _finite, health_sentence

# the finest resolution a claim may be judged on without the doubtful runs
DROPPED_N = 80


def post_config(config: Mapping[str, Any]):
    """PostConfig from the configuration's postprocessing block (keys it knows only)."""
    from sphcore.post.config import PostConfig

    known = {f.name for f in dataclasses.fields(PostConfig)}
    block = dict(config.get("postprocessing") or {})
    return PostConfig.from_dict({k: v for k, v in block.items() if k in known})


def without_n(series: pd.DataFrame | None, config: Mapping[str, Any], n: int = DROPPED_N,
              notes: list[str] | None = None) -> pd.DataFrame | None:
    """The claims re-judged on the metrics over time without the n x n runs (the same
    function as the tables step: sphcore.post.verdicts.evaluate_per_scheme), or None when
    the series is missing or has no such runs."""
    if series is None or series.empty or "n" not in series or not (series["n"] == n).any():
        return None
    from sphcore.post.verdicts import evaluate_per_scheme

    try:
        claims, _, _ = evaluate_per_scheme(series[series["n"] != n].reset_index(drop=True),
                                           post_config(config))
    except (KeyError, ValueError) as exc:
        if notes is not None:
            notes.append(f"The claims without the {n}² runs could not be evaluated ({exc}).")
        return None
    return claims


def _n_text(ns: Sequence[int], every: bool, low: int) -> str:
    """'n ≥ 40' (every resolution from ``low`` on), '40²–60²' or '60²'."""
    if every and len(ns) > 1:
        return f"n ≥ {low}"
    return f"{ns[0]}²" if len(ns) == 1 else f"{ns[0]}²–{ns[-1]}²"


def _ratio_sentence(kind: str, ratios: Mapping[str, Sequence[float]], where: str,
                    bound: bool = False) -> str:
    """'at 40²–60² pseudo-random is 8.6–15× and random 18–33× as noisy as regular' and the
    like (without 'at ...' when ``where`` is empty; '≥ 8.6–15×' when ``bound``)."""
    pr, ra = ratios["pseudorandom"], ratios["random"]
    at = f"at {where} " if where else ""
    if kind == "noise":
        ge = "≥\u00a0" if bound else ""
        return (f"{at}pseudo-random is {ge}{times_range(pr)} and random "
                f"{ge}{times_range(ra)} as noisy as regular")
    flat = _finite([*pr, *ra])
    if flat and (max(flat) > 2 or min(flat) < 0.5):
        return (f"{at}pseudo-random has {times_range(pr)} and random "
                f"{times_range(ra)} the error of regular")
    return (f"{at}pseudo-random is {percent_range(pr)} and random "
            f"{percent_range(ra)} off regular")


def _log_spread(values: Sequence[float]) -> float:
    v = [abs(math.log(x)) for x in _finite(values) if x > 0]
    return max(v) if v else math.nan


def scheme_sentences(groups: pd.DataFrame, scheme: str, cfg: Any, doubt: Doubt,
                     affected: Sequence[int]) -> list[str]:
    """Three plain sentences answering "regular or random?" for one scheme: the noise, the
    field error, the runs' health (how the error falls with n is the bias section's). Ranges
    over n >= claim_min_n leave out the resolutions whose runs are artefacts and give those
    apart."""
    sub = groups[(groups["scheme"] == scheme) & (groups["start"] == "layout")]
    ns = sorted(int(n) for n in set(sub["n"]))
    high = [n for n in ns if n >= cfg.claim_min_n] or ns
    bad_n = {n for _, n, _ in doubt.groups} | set(doubt.over_limit)
    clean = [n for n in high if n not in bad_n] or high
    odd = [n for n in high if n not in clean]
    out = []

    def ratios(col: str, among: Sequence[int]) -> dict[str, list[float]]:
        return {d: [_g(groups, scheme, d, n, col) / _g(groups, scheme, "regular", n, col)
                    for n in among] for d in ("pseudorandom", "random")}

    def aside(kind: str, col: str) -> str:
        """'; at 80², where the runs are artefacts: 2.6× and 4.2×'"""
        if not odd:
            return ""
        r = ratios(col, odd)
        pr, ra = r["pseudorandom"], r["random"]
        big = kind == "noise" or any(x > 2 or x < 0.5 for x in _finite([*pr, *ra]))
        text = (lambda v: times_range(v)) if big else percent_range
        return (f"; at {', '.join(f'{n}²' for n in odd)} (artefact runs) "
                f"{text(pr)} and {text(ra)}")

    where = _n_text(clean, clean == high, cfg.claim_min_n)
    noise = ratios(NOISE, clean)
    flat = _finite(noise["pseudorandom"] + noise["random"])
    if flat:
        verb = "separates the layouts" if min(flat) > 2 else (
            "barely separates the layouts" if _log_spread(flat) < math.log(1.25)
            else "separates the layouts somewhat")
        reg = _finite([_g(groups, scheme, "regular", n, NOISE) for n in clean])
        # a lattice noise at its measurement floor makes the ratios lower bounds (post.verdicts)
        floored = [n for n in clean if lattice_at_floor(groups, scheme, n, cfg)]
        at = ""
        if floored:
            at = (", at its measurement floor" + ("" if floored == clean else " at "
                                                 + ", ".join(f"{n}²" for n in floored)))
        level = f" ({range_text(reg)} U{at})" if reg else ""
        out.append(f"Centreline noise {verb}: "
                   f"{_ratio_sentence('noise', noise, where, bound=bool(floored))}"
                   f"{level}{aside('noise', NOISE)}.")
    err = ratios(ERROR, clean)
    flat_e = _finite(err["pseudorandom"] + err["random"])
    if flat_e:
        spread = _log_spread(flat_e)
        noise_min = min((abs(math.log(x)) for x in flat if x > 0), default=math.nan)
        how = ("differs far less" if spread < math.log(1.25) else
               "separates them less" if spread < 0.5 * noise_min else
               "also separates the layouts")
        out.append(f"The field error {how}: "
                   f"{_ratio_sentence('error', err, where)}{aside('error', ERROR)}.")
    out.append(health_sentence(doubt, affected, groups, scheme, cfg.hot_speed))
    return out


def verdict_cell(row: pd.Series | None, no80: pd.Series | None, cid: int,
                 doubtful: bool) -> dict[str, Any]:
    if row is None:
        return {"verdict": "not judged", "badge": "none", "lines": []}
    verdict = str(row.get("verdict", "")).strip()
    holds = str(row.get("holds_at", "")).strip()
    # the seeds are said once, under the table; "reproduced at k of m times" is explained
    # there (named so, a "partly" verdict's "0 of 7" does not read as its own count)
    line = "reproduced at " + holds.removeprefix("holds at ") if holds else ""
    # claim 4 is the comparison with 80²: without those runs it is never judged, which the
    # claims table (section 2) says once
    if no80 is not None and cid != 4:
        v = str(no80.get("verdict", "")).strip()
        if v != verdict:  # said only where leaving out the 80² runs changes the verdict
            line = f"{line} · without 80²: {v}" if line else f"without 80²: {v}"
    lines = [line] if line else []
    return {"verdict": verdict, "badge": VERDICT_CLASSES.get(verdict, "none"), "lines": lines,
            "doubtful": doubtful}


def answer_section(groups: pd.DataFrame, claims: pd.DataFrame | None,
                   no80: pd.DataFrame | None, parts: pd.DataFrame | None,
                   schemes: Sequence[str], config: Mapping[str, Any],
                   timestep: Mapping[str, Any], own_flow: Sequence[str] = (),
                   own_flow_where: str = "") -> dict[str, Any]:
    """Page 1 and the claims page as template data; ``own_flow`` and ``own_flow_where`` as
    ``own_flow`` and ``where`` of ``together_sentences``."""
    cfg = post_config(config)
    resolutions = sorted(int(n) for n in set(groups["n"])) if len(groups) else []
    claim_ids = sorted({int(c) for c in claims["claim_id"]}) if claims is not None \
        and not claims.empty else []
    texts = {}
    if claims is not None and not claims.empty:
        for _, r in claims.iterrows():
            texts.setdefault(int(r["claim_id"]), str(r.get("claim", "")))
    per_scheme = []
    doubtful: dict[str, set[int]] = {}
    for s in schemes:
        d = doubts(groups, s, timestep.get("viscous_ratio", {}).get(s, {}), cfg)
        touched = {cid for cid in claim_ids if claim_cases(cid, resolutions, cfg) & d.groups}
        changed = set()
        for cid in claim_ids:
            a, b = _row(claims, s, cid), _row(no80, s, cid)
            if a is not None and b is not None and a["verdict"] != b["verdict"]:
                changed.add(cid)
        affected = resting_claims(claim_ids, resolutions, cfg, d, changed, parts, s)
        doubtful[s] = touched
        per_scheme.append({
            "scheme": s, "title": SCHEME_TITLES.get(s, s),
            "name": SCHEME_IN_TEXT.get(s, s),
            "sentences": scheme_sentences(groups, s, cfg, d, affected),
            "doubt": d, "affected": affected,
        })
    matrix = []
    for cid in claim_ids:
        matrix.append({"id": cid, "claim": texts.get(cid, ""),
                       "cells": [verdict_cell(_row(claims, s, cid), _row(no80, s, cid), cid,
                                              cid in doubtful.get(s, set()))
                                 for s in schemes]})
    seeds = sorted({int(x) for x in claims["seeds"]}) if claims is not None and \
        "seeds" in claims and not claims.empty else []
    one_seed = bool(seeds) and max(seeds) <= 1
    return {
        "bottom": bottom_line(groups, claims, schemes, cfg,
                              {p["scheme"]: {k for _, k, _ in p["doubt"].groups}
                               | set(p["doubt"].over_limit) for p in per_scheme}),
        "schemes": per_scheme,
        "together": together_sentences(groups, schemes, cfg, own_flow, own_flow_where),
        "matrix": matrix,
        "one_seed": one_seed,
        "seeds": seeds,
        "no80": no80 is not None,
        "averaged": int(claims["averaged_instants"].max()) if claims is not None and
        "averaged_instants" in claims and not claims.empty else None,
        "detail": claims_detail(claims, parts, no80, schemes, claim_ids, texts),
        "spin_up_s": cfg.spin_up_s,
        "claim_min_n": cfg.claim_min_n,
    }
