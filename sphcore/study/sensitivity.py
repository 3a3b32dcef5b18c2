"""The sensitivity studies: the variants of each scheme's parameters (config block
``sensitivity``) and the table that compares their runs with the main study's."""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from sphcore.schemes import VARIANTS as _REGISTERED

# variant name -> {scheme: what it changes}, as each scheme registers them
VARIANTS = {name: {scheme: v.description for scheme, v in by.items()}
            for name, by in _REGISTERED.items()}
# the same in a few characters, for sentences
SHORT = {name: next(iter(by.values())).short for name, by in _REGISTERED.items()}


def variant_params(base: Any, variant: str, n: int) -> Any:
    """The parameters of a variant at resolution n (the main study's ``base`` changed)."""
    if variant not in _REGISTERED:
        raise ValueError(f"unknown sensitivity variant {variant!r}; known: {list(VARIANTS)}")
    by = _REGISTERED[variant]
    if base.scheme not in by:
        raise ValueError(f"variant {variant!r} belongs to the {' and '.join(by)} scheme(s), "
                         f"not {base.scheme}")
    return by[base.scheme].apply(base, n)


def sensitivity_table(main: pd.DataFrame, variants: pd.DataFrame) -> pd.DataFrame:
    """Per scheme, variant (``baseline`` = the main study), distribution: the field error and
    noise at 60² and 80² and their ratio 80²/60² ("80² is worse" when above 1)."""
    rows = []
    frames = [main.assign(variant="baseline"), variants]
    table = pd.concat(frames, ignore_index=True)
    table = table[(table["start"] == "layout") & table["n"].isin([60, 80])]
    for (scheme, variant, dist), g in table.groupby(["scheme", "variant", "distribution"],
                                                    sort=False):
        if variant != "baseline" and scheme not in VARIANTS.get(variant, {scheme: ""}):
            continue
        row: dict[str, Any] = {"scheme": scheme, "variant": variant, "distribution": dist,
                               "change": "as the main study" if variant == "baseline"
                               else VARIANTS[variant][scheme]}
        for metric in ("rms_abs_error_over_U", "profile_noise_over_U"):
            v = {int(n): float(s[metric].mean()) for n, s in g.groupby("n")}
            row[f"{metric}_60"] = v.get(60, math.nan)
            row[f"{metric}_80"] = v.get(80, math.nan)
            row[f"{metric}_ratio_80_60"] = v.get(80, math.nan) / v.get(60, math.nan) \
                if v.get(60) else math.nan
        row["statuses"] = ", ".join(sorted(set(g["status"])))
        rows.append(row)
    return pd.DataFrame(rows)


# "80^2 is worse" when the error (or noise) ratio 80^2/60^2 exceeds 1 by more than this margin
WORSE_MARGIN = 0.10
_METRICS = (("rms_abs_error_over_U", "field error"), ("profile_noise_over_U", "centreline noise"))


def _ratio_text(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{value:.2f}"


def _by_variant(rows: pd.DataFrame, column: str) -> tuple[pd.Series, dict[str, pd.Series]]:
    """One scheme's ratios of ``column`` by layout: the main study's, then each variant's."""
    base = rows[rows["variant"] == "baseline"].set_index("distribution")[column]
    variants = {str(v): g.set_index("distribution")[column]
                for v, g in rows[rows["variant"] != "baseline"].groupby("variant", sort=False)}
    return base, variants


def _no_longer_worse(worse: list[str], ratios: pd.Series, margin: float) -> list[str]:
    """The layouts of ``worse`` whose ratio under a variant is at most 1 + margin."""
    return [d for d in worse if d in ratios.index and math.isfinite(ratios[d])
            and float(ratios[d]) <= 1 + margin]


def sensitivity_findings(table: pd.DataFrame, margin: float = WORSE_MARGIN) -> list[str]:
    """Plain sentences, one per scheme and metric, from ``sensitivity_table``'s rows: whether
    "80² is worse than 60²" (ratio > 1 + margin) holds in the main study (``baseline``) and
    whether it survives each variant."""
    out: list[str] = []
    for scheme, rows in table.groupby("scheme", sort=False):
        for metric, label in _METRICS:
            column = f"{metric}_ratio_80_60"
            if column not in rows:
                continue
            base, variants = _by_variant(rows, column)
            if base.empty:
                continue
            worse = [d for d, v in base.items() if float(v) > 1 + margin]
            sentence = (f"Under {scheme}, the {label} ratio 80²/60² is {_shown(base)} in the "
                        "main study" + ("" if worse else ": 80² is not worse"))
            clauses = []
            for variant, ratios in variants.items():
                change = rows.loc[rows["variant"] == variant, "change"].iloc[0]
                clause = f"{_shown(ratios)} with {change}"
                if worse:
                    gone = _no_longer_worse(worse, ratios, margin)
                    clause += (" (80² is no longer worse)" if len(gone) == len(worse) else
                               " (80² stays worse)" if not gone else
                               f" (80² is no longer worse for {', '.join(gone)} only)")
                clauses.append(clause)
            out.append(sentence + "".join(f"; {c}" for c in clauses) + ".")
    return out


def sensitivity_conclusions(table: pd.DataFrame, metric: str = "rms_abs_error_over_U",
                            margin: float = WORSE_MARGIN) -> list[str]:
    """One plain conclusion per scheme on ``metric``: is "80² is worse than 60²" (ratio above
    1 + margin for some layout in the main study) a property of resolution (it survives every
    variant) or of the parameter a variant changes (some variant removes it for every layout
    where it held)?"""
    column = f"{metric}_ratio_80_60"
    out = []
    for scheme, rows in table.groupby("scheme", sort=False):
        base, variants = _by_variant(rows, column)
        worse = [d for d, v in base.items() if float(v) > 1 + margin]
        if not worse:
            also = [v for v, r in variants.items() if (r > 1 + margin).any()]
            out.append(f"Under {scheme}, 80² is not worse than 60² in the main study"
                       + (f", but it is with {_names(also)}." if also else
                          (f" nor with {_names(list(variants))}." if variants else ".")))
            continue
        cures = [v for v, r in variants.items()
                 if len(_no_longer_worse(worse, r, margin)) == len(worse)]
        if cures:
            out.append(f"Under {scheme}, 80² is worse than 60² in the main study "
                       f"({', '.join(worse)}) but not with {_names(cures, ' or ')}: an effect of "
                       "the parameter that variant changes, not of resolution.")
        else:
            out.append(f"Under {scheme}, 80² is worse than 60² ({', '.join(worse)}) in the main "
                       "study and with every variant: an effect of resolution.")
    return out


def _shown(ratios: pd.Series) -> str:
    return ", ".join(f"{d} {_ratio_text(float(v))}" for d, v in ratios.items())


def _names(variants: list[str], sep: str = ", ") -> str:
    return sep.join(f"{SHORT.get(v, v)} ({v})" for v in variants)
