"""The claims page of the report: per claim and scheme the verdict, how often it holds over
time, the verdict without the 80² runs, the comparisons that decide it (ratios against the
threshold) and the verdicts on the other measures."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from sphcore.post.run_health import DECIDING

VERDICT_CLASSES = {"reproduced": "ok", "not reproduced": "bad", "partly reproduced": "warn",
                   "undecided": "none", "not testable": "none"}
ERROR = "common_rms_error_over_U"
NOISE = "profile_noise_over_U"


def _row(df: pd.DataFrame | None, scheme: str, cid: int) -> pd.Series | None:
    if df is None or df.empty:
        return None
    sel = df[(df["scheme"].astype(str) == scheme) & (df["claim_id"].astype(int) == cid)]
    return sel.iloc[0] if len(sel) else None


ABBREV = {"regular": "RE", "pseudorandom": "PR", "random": "RA"}


def _ratio_text(x: float) -> str:
    if not math.isfinite(x):
        return "–"
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def compact_label(label: str, measure: str = "") -> str:
    """A claim part's label, short: layouts as RE / PR / RA, case ids as 'RE 60²'."""
    text = str(label).replace("best regular fine", "best fine")
    text = re.sub(r"\b(regular|pseudorandom|random)_(\d+)\b",
                  lambda m: f"{ABBREV[m.group(1)]} {m.group(2)}²", text)
    text = re.sub(r"\b(pseudorandom|regular|random)\b", lambda m: ABBREV[m.group(1)], text)
    if measure == NOISE:
        text = text.removeprefix("noise ")
    return text


def _part_text(p: pd.Series) -> str:
    ratio = float(p["ratio"]) if pd.notna(p["ratio"]) else math.nan
    band = ""
    if pd.notna(p.get("lo")) and pd.notna(p.get("hi")) and math.isfinite(float(p["lo"])):
        band = f" [{_ratio_text(float(p['lo']))}, {_ratio_text(float(p['hi']))}]"
    mark = {"yes": "✓", "no": "✗", "not testable": "– not testable"}.get(str(p["answer"]), "?")
    why = str(p.get("why", "") or "") if pd.notna(p.get("why", "")) else ""
    if why:
        mark += f" ({why})"
    # a noise at its floor makes the ratio a bound (docs/postprocessing.md)
    sign = {"lower": "≥ ", "upper": "≤ "}.get(str(p.get("bound", "") or ""), "")
    return (f"{compact_label(p['part'], str(p['measure']))} {sign}{_ratio_text(ratio)}{band} "
            f"{mark}")


def claims_detail(claims: pd.DataFrame | None, parts: pd.DataFrame | None,
                  no80: pd.DataFrame | None, schemes: Sequence[str], claim_ids: Sequence[int],
                  texts: Mapping[int, str]) -> list[dict[str, Any]]:
    """Per claim and scheme: the verdict, how often it holds, the comparisons of the primary
    measure (ratio, interval, ✓ above / ✗ below the threshold) and the other measures."""
    rows = []
    for cid in claim_ids:
        for k, s in enumerate(schemes):
            r = _row(claims, s, cid)
            if r is None:
                continue
            comps: list[str] = []
            threshold = ""
            measure = str(r.get("measure", ""))
            if parts is not None and not parts.empty:
                sel = parts[(parts["scheme"].astype(str) == s)
                            & (parts["claim_id"].astype(int) == cid)]
                deciding = DECIDING.get(cid, (measure,))
                main = sel[sel["measure"].isin(deciding)]
                several = main["measure"].nunique() > 1
                comps = [(_measure_short(p["measure"]) + ": " if several else "")
                         + _part_text(p) for _, p in main.iterrows()]
                th = main["threshold"].dropna().round(6)
                threshold = f"{th.mode().iloc[0]:.3g}" if len(th) else ""
            elif pd.notna(r.get("values")):
                comps = [x.strip() for x in str(r["values"]).split(";") if x.strip()]
            nr = _row(no80, s, cid)
            rows.append({
                "id": cid, "claim": texts.get(cid, ""), "first": k == 0, "span": len(schemes),
                "scheme": s, "verdict": str(r["verdict"]),
                "badge": VERDICT_CLASSES.get(str(r["verdict"]), "none"),
                "holds": str(r.get("holds_at", "")),
                "no80": ("" if nr is None else "cannot be judged" if cid == 4 and
                         str(nr["verdict"]) == "undecided" else str(nr["verdict"])),
                "measure": " and ".join(_measure_short(m) for m in DECIDING.get(
                    cid, (measure,))), "threshold": threshold,
                "comparisons": comps,
                "holds_on": _measure_list(r.get("holds_on"), DECIDING.get(cid, (measure,))),
                "fails_on": _measure_list(r.get("fails_on"), DECIDING.get(cid, (measure,))),
                "other": _measure_list(r.get("partly_or_undecided_on"),
                                       DECIDING.get(cid, (measure,))),
            })
    return rows


MEASURE_SHORT = {
    "common_rms_error_over_U": "common RMS",
    "common_rms_error_no_lid_corners_over_U": "RMS without lid corners",
    "rms_abs_error_over_U": "Shepard-mask RMS",
    "l1_abs_error_over_U": "L1",
    "max_abs_error_over_U": "max",
    "rms_vector_error_over_U": "vector RMS",
    "profile_rms_error_over_U": "centreline RMS",
    "profile_noise_over_U": "noise",
}


def _measure_short(m: Any) -> str:
    return MEASURE_SHORT.get(str(m), str(m))


def _measure_list(value: Any, skip: Sequence[str] = ()) -> str:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return ""
    return ", ".join(_measure_short(m.strip()) for m in str(value).split(",")
                     if m.strip() and m.strip() not in skip)
