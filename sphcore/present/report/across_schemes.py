"""What the schemes say together on page 1: the bottom line a reader can quote and the
"Together" sentence (the layout's weight on error and noise, scheme by scheme)."""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from typing import Any

import pandas as pd

from sphcore.present.report.claims import ERROR, NOISE, _row
from sphcore.present.report.formatting import column_formatter
from sphcore.present.report.group_text import group_value as _g
from sphcore.present.report.group_text import lattice_at_floor, times_range
from sphcore.present.report.health import _finite, _num2

CENTRELINE_ERROR = "profile_rms_error_over_U"  # RMS of the centreline profiles' error /U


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

    floor = {s for s in schemes if lattice_at_floor(groups, s, fine, cfg)}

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
