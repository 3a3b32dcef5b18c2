"""The report's sensitivity section: the table of results/sensitivity/sensitivity.csv (ratios
80²/60² of error and noise per scheme, variant and layout) and the sentences that say whether
"80² is worse" survives each variant (sphcore.study.sensitivity.sensitivity_findings)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pandas as pd

from sphcore.present.report.formatting import PathLike
from sphcore.present.report.tables import LAYOUT_NAMES
from sphcore.study.sensitivity import WORSE_MARGIN, sensitivity_conclusions, sensitivity_findings

_COLUMNS = (("rms_abs_error_over_U", "error"), ("profile_noise_over_U", "noise"))


def _cell(value: float, worse: bool) -> dict[str, str]:
    text = "–" if not math.isfinite(value) else f"{value:.2f}"
    return {"text": text, "cls": "num" + (" warn" if worse else ""), "title": ""}


def sensitivity_section(table_path: PathLike | None, notes: list[str]) -> dict[str, Any] | None:
    """Table and findings of the sensitivity studies, or None when they were not run (no
    table); an unreadable table becomes a note."""
    if table_path is None or not Path(table_path).exists():
        return None
    try:
        table = pd.read_csv(table_path)
    except (OSError, ValueError) as exc:
        notes.append(f"The sensitivity table {table_path} could not be read ({exc}).")
        return None
    dists = list(dict.fromkeys(table["distribution"]))
    header = ["variant", "what changes"] + [
        f"{label} 80²/60², {LAYOUT_NAMES.get(d, d)}" for _, label in _COLUMNS for d in dists]
    header.append("runs")
    rows: list[Any] = []
    for scheme, g in table.groupby("scheme", sort=False):
        rows.append({"group": f"{scheme} scheme"})
        for variant, v in g.groupby("variant", sort=False):
            by = v.set_index("distribution")
            row = [{"text": str(variant), "cls": "mono", "title": ""},
                   {"text": str(v["change"].iloc[0]), "cls": "", "title": ""}]
            for metric, _ in _COLUMNS:
                for d in dists:
                    value = float(by.loc[d, f"{metric}_ratio_80_60"]) if d in by.index \
                        else math.nan
                    row.append(_cell(value, value > 1 + WORSE_MARGIN))
            row.append({"text": ", ".join(sorted(set(v["statuses"].astype(str)))), "cls": "",
                        "title": ""})
            rows.append(row)
    return {"table": {"header": header, "rows": rows, "cls": "sensitivity"},
            "conclusions": sensitivity_conclusions(table),
            "findings": sensitivity_findings(table), "margin": f"{WORSE_MARGIN:.0%}"}
