"""Page 1 of the report: the answer to "regular or random?" per scheme in a few sentences
generated from the tables (run health: report_health), and the verdict matrix
(claims x schemes, with and without the 80^2 runs); the claims page is report_claims."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Collection, Mapping, Sequence
from typing import Any

import pandas as pd

from sphcore.post.claim_sample import NOISE_FLOOR
from sphcore.post.run_health import Doubt, claim_cases, doubts, resting_claims
from sphcore.present.names import SCHEME_IN_TEXT, SCHEME_TITLES
from sphcore.present.report.claims import ERROR, NOISE, VERDICT_CLASSES, _row, claims_detail
from sphcore.present.report.formatting import column_formatter
from sphcore.present.report.health import _finite, _num2, health_sentence

CENTRELINE_ERROR = "profile_rms_error_over_U"  # RMS of the centreline profiles' error /U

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


def _g(groups: pd.DataFrame, scheme: str, dist: str, n: int, col: str,
       relaxed: bool = False) -> float:
    if col not in groups:
        return math.nan
    sel = groups[(groups["scheme"] == scheme) & (groups["distribution"] == dist)
                 & (groups["n"] == n) & (groups["start"] == ("relaxed" if relaxed else "layout"))
                 & (groups["complete"] > 0)]
    return float(sel[col].iloc[0]) if len(sel) else math.nan


def range_text(values: Sequence[float]) -> str:
    """'0.00055–0.0023' in one notation (column_formatter, two significant digits)."""
    v = _finite(values)
    if not v:
        return "–"
    f = column_formatter([min(v), max(v)], 2)
    lo, hi = f(min(v)), f(max(v))
    return lo if lo == hi else f"{lo}–{hi}"


def times_range(values: Sequence[float]) -> str:
    """'8.7–15×' (or '1.2×' when the range collapses)."""
    v = _finite(values)
    if not v:
        return "–"
    lo, hi = _num2(min(v)), _num2(max(v))
    if lo != hi and "." in lo + hi and max(v) < 10:
        lo, hi = (f"{x:.{max(len(lo.split('.')[-1]) if '.' in lo else 0, 1)}f}"
                  for x in (min(v), max(v)))
    return f"{lo}×" if lo == hi else f"{lo}–{hi}×"


def percent_range(ratios: Sequence[float]) -> str:
    """Ratios as signed per-cent changes: '−8 % to +3 %'."""
    v = _finite(ratios)
    if not v:
        return "–"

    def pc(r: float) -> str:
        d = round(100 * (r - 1))
        return f"{'+' if d > 0 else ('−' if d < 0 else '±')}{abs(d)}\u00a0%"
    lo, hi = pc(min(v)), pc(max(v))
    return lo if lo == hi else f"{lo} to {hi}"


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
        floored = [n for n in clean if _g(groups, scheme, "regular", n, NOISE)
                   <= cfg.noise_floor_margin * _g(groups, scheme, "regular", n, NOISE_FLOOR)]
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


def together_sentences(groups: pd.DataFrame, schemes: Sequence[str], cfg: Any,
                       own_flow: Sequence[str] = (), where: str = "") -> list[str]:
    """What the schemes say together, in one sentence: at the fine resolution
    (``claim_fine_n``, or the finest the schemes share), each scheme's random/regular field
    error and noise ratios (a lower bound, ≥, where the lattice's noise is at its floor), and
    under which scheme the layout weighs most and least on the error; ``own_flow``: the
    schemes whose random-start error is the start's own flow (coherent.coherent_findings),
    ``where`` the section that shows it."""
    if len(schemes) < 2:
        return []
    shared = set.intersection(*[
        {int(n) for n in groups.loc[(groups["scheme"] == s) & (groups["start"] == "layout"),
                                     "n"]} for s in schemes])
    fine = cfg.claim_fine_n if cfg.claim_fine_n in shared else max(shared, default=None)
    if fine is None:
        return []

    def ratio(s: str, col: str) -> float:
        return _g(groups, s, "random", fine, col) / _g(groups, s, "regular", fine, col)

    err = {s: ratio(s, ERROR) for s in schemes}
    noise = {s: ratio(s, NOISE) for s in schemes}
    if not all(math.isfinite(v) for v in (*err.values(), *noise.values())):
        return []

    floor = {s for s in schemes if _g(groups, s, "regular", fine, NOISE)
             <= cfg.noise_floor_margin * _g(groups, s, "regular", fine, NOISE_FLOOR)}

    def listed(values: Mapping[str, float], names: bool, bound: Collection[str] = ()) -> str:
        parts = [("≥ " if s in bound else "") + _num2(v) + (f" under {s}" if names else "")
                 for s, v in values.items()]
        return ", ".join(parts[:-1]) + " and " + parts[-1]

    most, least = max(err, key=err.get), min(err, key=err.get)
    # each field-error ratio is on its own scheme's common mask; the centreline error needs
    # no mask, so it tells whether the masks' differences change the order
    line = {s: ratio(s, CENTRELINE_ERROR) for s in schemes}
    check = ""
    if all(math.isfinite(v) for v in line.values()):
        order = sorted(err, key=err.get) == sorted(line, key=line.get)
        check = (f"; centreline error, free of the masks: {listed(line, False)}"
                 + ("" if order else ", in another order"))
    why = (f" (its random start's own flow{', ' + where if where else ''})"
           if most in own_flow else "")
    return [f"At {fine}² the field error of the random start over the lattice's is "
            f"{listed(err, True)} (noise: {listed(noise, False, floor)}{check}): the layout "
            f"weighs most on the error under {most}{why}, least under {least}."]


def _names(schemes: Sequence[str], conjunction: str = "and") -> str:
    """'paper, tvf and delta': the scheme names as the verdict table heads them."""
    names = list(schemes)
    return names[0] if len(names) == 1 else (", ".join(names[:-1]) + f" {conjunction} "
                                             + names[-1])


def _pair(a: float, b: float) -> str:
    """'0.0093 against 0.012': in one notation, with the digits that tell them apart."""
    for digits in (2, 3, 4):
        f = column_formatter([a, b], digits)
        if f(a) != f(b):
            break
    return f"{f(a)} against {f(b)}"


def _below_everywhere(groups: pd.DataFrame, scheme: str, ns: Sequence[int], low: int) -> bool:
    """Pseudo-random's field error is below the lattice's at every n >= low."""
    pairs = [(_g(groups, scheme, "pseudorandom", n, ERROR), _g(groups, scheme, "regular", n,
                                                                ERROR)) for n in ns if n >= low]
    pairs = [(a, b) for a, b in pairs if math.isfinite(a) and math.isfinite(b)]
    return bool(pairs) and all(a < b for a, b in pairs)


def bottom_line(groups: pd.DataFrame, claims: pd.DataFrame | None, schemes: Sequence[str],
                cfg: Any, bad_n: Mapping[str, set[int]] | None = None) -> list[str]:
    """The answer a reader can quote, in four sentences drawn from the verdicts and the
    tables: where the layout orders the noise (claims 1 and 2), under which schemes it also
    separates the field error (random over regular beyond claim_clear_ratio at every n >=
    claim_min_n outside ``bad_n``, the artefact resolutions per scheme), what a prepared random
    start does to the field error against the lattice at the relaxed case's n, and under
    which schemes the paper's recommendation (claim 6) holds."""
    if claims is None or claims.empty:
        return []

    def verdict(s: str, cid: int) -> str:
        r = _row(claims, s, cid)
        return "" if r is None else str(r["verdict"])

    out = []
    ordered = [s for s in schemes if verdict(s, 1) == verdict(s, 2) == "reproduced"]
    if ordered:
        rest = [s for s in schemes if s not in ordered]
        out.append(f"The layout orders the noise under {_names(ordered)}: the lattice least "
                   "noisy, the fully random start noisiest"
                   + (f" (under {_names(rest)} not on every comparison)." if rest else "."))
    apart, close = [], []
    for s in schemes:
        ns = sorted({int(x) for x in groups.loc[groups["scheme"] == s, "n"]
                     if int(x) >= cfg.claim_min_n and int(x) not in (bad_n or {}).get(s, set())})
        r = _finite([_g(groups, s, "random", k, ERROR) / _g(groups, s, "regular", k, ERROR)
                     for k in ns])
        if r:
            (apart if min(r) > cfg.claim_clear_ratio else close).append((s, times_range(r)))
    if apart or close:
        text = "It tells the field errors apart "
        text += (f"under {_names([s for s, _ in apart])} (random "
                 + " and ".join(t for _, t in apart) + " the lattice's)") if apart else "nowhere"
        if close:
            text += (f"{',' if apart else ';'} not under {_names([s for s, _ in close], 'or')}"
                     " (" + " and ".join(t for _, t in close) + ")")
        out.append(text + ".")
    n = next(iter(sorted({int(x) for x in groups.loc[groups["start"] == "relaxed", "n"]})),
             None) if "start" in groups else None
    if n is not None:
        # "lower" or "larger" only beyond the claims' clear margin (claim_clear_ratio, 1.2)
        better, worse, level = [], [], []
        for s in schemes:
            relaxed = _g(groups, s, "random", n, ERROR, relaxed=True)
            regular = _g(groups, s, "regular", n, ERROR)
            if math.isfinite(relaxed) and math.isfinite(regular):
                group = (better if relaxed * cfg.claim_clear_ratio < regular else
                         worse if relaxed > cfg.claim_clear_ratio * regular else level)
                group.append((s, relaxed, regular))
        ns = sorted({int(x) for x in groups["n"]})
        pseudo = [s for s in schemes if _below_everywhere(groups, s, ns, cfg.claim_min_n)]
        also = (f"; under {_names(pseudo)} the pseudo-random start has a lower field "
                "error than the lattice at every n ≥ " + str(cfg.claim_min_n)) if pseudo else ""
        said = []
        for group, how in ((better, "beats the lattice's field error"),
                           (level, "reaches the lattice's field error"),
                           (worse, "stays above the lattice's field error")):
            if group:
                vals = "; ".join(f"{_pair(a, b)} U" for s, a, b in group)
                said.append(f"{how} under {_names([s for s, _, _ in group])} ({vals})")
        if said:
            out.append(f"Pre-relaxed, a random {n}² start " + ", but ".join(said)
                       + f"{also}.")
    best = [s for s in schemes if verdict(s, 6) == "reproduced"]
    not_best = [s for s in schemes if verdict(s, 6) in ("not reproduced", "partly reproduced")]
    held_counts = {s: int((claims.loc[claims["scheme"] == s, "verdict"] == "reproduced").sum())
                   for s in schemes}
    counts = ", ".join(f"{s} {k}" for s, k in held_counts.items())
    if best or not_best:
        held = f"holds under {_names(best)}" if best else "holds under no scheme"
        out.append(f"The paper's recommendation (a regular fine layout is best) {held}"
                   + (f", not under {_names(not_best, 'or')}" if best and not_best else "")
                   + f"; claims reproduced of six: {counts}.")
    return out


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
