"""The report's metrics tables: one row per case group (scheme, layout, n, relaxed), split into
errors, noise and bias, and run health; one notation per column, best values marked per scheme
over the cases the claims use, columns that never vary dropped, wide tables split to fit."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from sphcore.post.statistics import mean_interval
from sphcore.post.tables import table_bool
from sphcore.present.names import SCHEME_TITLES
from sphcore.present.report.formatting import (
    PRINT_WIDTH_MM,
    column_formatter,
    text_width_mm,
)

KEYS = ["scheme", "distribution", "n", "relaxed"]
MERGED_SPACING = 1e-3  # fluid particles closer than this many spacings have merged
LAYOUT_NAMES = {"regular": "regular", "pseudorandom": "pseudo-random", "random": "random"}
LAYOUT_ORDER = {"regular": 0, "pseudorandom": 1, "random": 2}


@dataclass(frozen=True)
class Col:
    """A metrics-table column: the metric, its header, and whether a best value is marked."""

    key: str
    label: str
    best: bool = False
    flag: str = ""  # "speed", "steady", "change": values to flag in the health table
    percent: bool = False  # shown as a signed percentage with one decimal


ERROR_COLUMNS = (
    Col("common_rms_error_over_U", "RMS, common mask /U", True),
    Col("common_rms_error_no_lid_corners_over_U", "RMS, common mask without lid corners /U",
        True),
    Col("rms_abs_error_over_U", "RMS, Shepard mask /U", True),
    Col("l1_abs_error_over_U", "mean (L1), Shepard mask /U", True),
    Col("max_abs_error_over_U", "max, Shepard mask /U", True),
    Col("rms_vector_error_over_U", "RMS of vector error /U", True),
    Col("rms_rel_error", "RMS relative error (rel_floor mask)", True),
    Col("profile_rms_error_over_U", "centreline RMS error /U", True),
)
NOISE_COLUMNS = (
    Col("profile_noise_over_U", "centreline noise (mean of both) /U", True),
    Col("v_horizontal_noise_over_U", "noise of v on y = L/2 /U", True),
    Col("u_vertical_noise_over_U", "noise of u on x = L/2 /U", True),
    Col("noise_floor_over_U", "noise floor (fit of the reference) /U"),
    Col("profile_bias_over_U", "bias (fit − reference) /U"),
    Col("profile_rms_error_over_U", "centreline RMS error /U"),
)
HEALTH_COLUMNS = (
    Col("max_speed_over_U", "max speed, final state /U", flag="speed"),
    Col("steady", "steady", flag="steady"),
    # the change from 2/3 of the end time to the end, over the value at the end
    Col("kinetic_energy_change_last_third", "KE change, last third, of the end value",
        flag="change", percent=True),
    Col("error_change_last_third", "error change, last third, of the end value", flag="change",
        percent=True),
    Col("kinetic_energy_drift_last10pct", "KE drift, last 10 %", percent=True),
    Col("min_distance_over_spacing", "min distance, final /Δ", flag="distance"),
    Col("history_min_distance_over_spacing", "min distance, whole run /Δ", flag="distance"),
    Col("masked_fraction", "grid share masked in this run's final state (Shepard sum)",
        percent=True),
    Col("steps_done", "steps"),
    Col("status", "status"),
)
TABLE_COLUMNS = {"errors": ERROR_COLUMNS, "noise": NOISE_COLUMNS, "health": HEALTH_COLUMNS}
INTERVAL_KEYS = tuple(dict.fromkeys(c.key for c in (*ERROR_COLUMNS, *NOISE_COLUMNS)))


def layout_label(distribution: str, relaxed: Any, start: Any = "layout") -> str:
    """'random', 'random, relaxed', 'random, packed'."""
    name = LAYOUT_NAMES.get(str(distribution), str(distribution))
    if table_bool(relaxed):
        return f"{name}, relaxed"
    return f"{name}, {start}" if isinstance(start, str) and start not in ("layout", "") \
        else name


def start_of(row: Any) -> str:
    """How a case started: layout, relaxed or packed (older tables: from ``relaxed``)."""
    start = row.get("start") if hasattr(row, "get") else None
    if isinstance(start, str) and start:
        return start
    return "relaxed" if table_bool(row.get("relaxed")) else "layout"


def plain_cases(df: pd.DataFrame) -> pd.Series:
    """Rows that started from their own layout (not relaxed, not packed)."""
    if "start" in df:
        return df["start"].fillna("layout").astype(str) == "layout"
    return ~df["relaxed"].map(table_bool)


def _sorted(df: pd.DataFrame, schemes: Sequence[str]) -> pd.DataFrame:
    s_order = {s: i for i, s in enumerate(schemes)}
    starts = {"layout": 0, "relaxed": 1, "packed": 2}
    return df.assign(
        _s=df["scheme"].map(lambda s: s_order.get(s, len(s_order))),
        _d=df["distribution"].map(lambda d: LAYOUT_ORDER.get(d, 9)),
        _r=df["start"].map(lambda v: starts.get(v, 3)),
    ).sort_values(["_s", "_d", "n", "_r"], kind="stable").drop(columns=["_s", "_d", "_r"])


def with_derived(metrics: pd.DataFrame) -> pd.DataFrame:
    """The metrics table with the report's derived columns (the mean noise floor of the two
    centrelines) and ``scheme``/``relaxed``/``steady`` in their plain types."""
    df = metrics.copy()
    df["relaxed"] = df["relaxed"].map(table_bool) if "relaxed" in df else False
    if "seed" not in df:
        df["seed"] = 1
    if "status" not in df:
        df["status"] = "complete"
    floors = [c for c in ("v_horizontal_noise_floor_over_U", "u_vertical_noise_floor_over_U")
              if c in df]
    if floors:
        df["noise_floor_over_U"] = df[floors].mean(axis=1)
    if "steady" in df:
        df["steady"] = df["steady"].map(lambda v: table_bool(v) if pd.notna(v) else np.nan)
    df["start"] = [start_of(r) for _, r in df.iterrows()]
    return df


def case_groups(metrics: pd.DataFrame, summary: pd.DataFrame | None,
                schemes: Sequence[str]) -> pd.DataFrame:
    """One row per (scheme, distribution, n, relaxed): ``runs``, ``complete``, the mean over
    complete runs of every numeric metric (a single run's values as they are, even when it
    did not complete), ``steady_runs``, the status text, and ``<m>_lo``/``<m>_hi`` (95 %
    bootstrap interval of the mean) from the seed summary where it has them."""
    df = with_derived(metrics)
    rows = []
    for key, sub in df.groupby([*KEYS, "start"], sort=False):
        done = sub[sub["status"].astype(str) == "complete"]
        use = done if len(sub) > 1 else sub
        row: dict[str, Any] = dict(zip([*KEYS, "start"], key, strict=True))
        row["runs"], row["complete"] = len(sub), len(done)
        for c in sub.columns:
            if c in KEYS or c in ("case_id", "seed", "status", "steady", "start"):
                continue
            if pd.api.types.is_numeric_dtype(sub[c]) and not pd.api.types.is_bool_dtype(sub[c]):
                row[c] = float(use[c].mean()) if len(use) else math.nan
        if len(use) > 1:  # the 95 % bootstrap interval of the mean, as the seed summary's
            for c in INTERVAL_KEYS:
                if c in use:
                    iv = mean_interval(use[c])
                    row[f"{c}_lo"], row[f"{c}_hi"] = iv.lo, iv.hi
        if "steady" in sub:
            st = use["steady"].dropna()
            row["steady_runs"] = int(st.map(bool).sum())
            row["steady_known"] = int(len(st))
            row["steady"] = bool(len(st) and st.map(bool).all()) if len(st) else np.nan
        statuses = sub["status"].astype(str)
        row["status"] = statuses.iloc[0] if len(sub) == 1 else (
            "complete" if (statuses == "complete").all()
            else f"{len(done)} of {len(sub)} complete")
        row["case_id"] = str(sub["case_id"].iloc[0]) if len(sub) == 1 else ""
        rows.append(row)
    out = pd.DataFrame(rows)
    if summary is not None and not summary.empty and len(out):
        s = summary.copy()
        s["relaxed"] = s["relaxed"].map(table_bool)
        if "start" not in s:
            s["start"] = np.where(s["relaxed"], "relaxed", "layout")
        bounds = [c for c in s.columns if c.endswith("_lo") or c.endswith("_hi")]
        out = out.drop(columns=[c for c in bounds if c in out]).merge(
            s[[*KEYS, "start", *bounds]], on=[*KEYS, "start"], how="left")
    return _sorted(out, schemes).reset_index(drop=True) if len(out) else out


def _percent(value: Any) -> str:
    """A fraction as a signed percentage with one decimal: '+1.7 %', '-104.7 %'."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        return "–"
    return f"{100 * x:+.1f}\u00a0%" if math.isfinite(x) else "–"


def _varies(values: pd.Series) -> bool:
    v = values.dropna().astype(str)
    return v.nunique() > 1


def best_marks(groups: pd.DataFrame, column: str, claim_min_n: int,
               artefacts: Mapping[str, set] | None = None) -> set[int]:
    """Row positions of the lowest mean of ``column`` per scheme among the groups the claims
    use: unrelaxed, n >= claim_min_n, at least one complete run, not an artefact group
    (``artefacts``: scheme -> (distribution, n, relaxed) keys, run_health.doubts); ties all
    win."""
    out: set[int] = set()
    if column not in groups:
        return out
    eligible = groups[plain_cases(groups) & (groups["n"] >= claim_min_n)
                      & (groups["complete"] > 0)]
    if artefacts:
        bad = [(str(r["distribution"]), int(r["n"]), False) in artefacts.get(str(r["scheme"]),
                                                                          set())
               for _, r in eligible.iterrows()]
        eligible = eligible[~np.array(bad, dtype=bool)] if len(eligible) else eligible
    for _, sub in eligible.groupby("scheme", sort=False):
        v = pd.to_numeric(sub[column], errors="coerce")
        v = v[np.isfinite(v)]
        if len(v):
            out |= set(v.index[v == v.min()])
    return out


def _health_class(col: Col, value: Any, row: pd.Series, tolerance: float) -> str:
    if col.flag == "speed" and isinstance(value, float) and math.isfinite(value):
        return "bad" if value > 10 else ("warn" if value > 1.5 else "")
    if col.flag == "steady":
        return "warn" if value is False or value == "no" or (
            isinstance(value, str) and "of" in value and not value.startswith(
                str(row.get("steady_known")))) else ""
    if col.flag == "change" and isinstance(value, float) and math.isfinite(value):
        return "warn" if abs(value) >= tolerance else ""
    if col.flag == "distance" and isinstance(value, float) and math.isfinite(value):
        return "bad" if value < MERGED_SPACING else ""
    if col.key == "status" and str(value) != "complete":
        return "bad"
    return ""


def _interval_text(mean_text: str, row: pd.Series, key: str, f: Any) -> str:
    """'0.0369 ± 0.0020': the mean and the larger half-width of its 95 % interval, both in the
    column's notation ``f``."""
    lo, hi, m = row.get(f"{key}_lo"), row.get(f"{key}_hi"), row.get(key)
    try:
        lo, hi, m = float(lo), float(hi), float(m)
    except (TypeError, ValueError):
        return mean_text
    if not all(math.isfinite(x) for x in (lo, hi, m)):
        return mean_text
    return f"{mean_text} ± {f(max(m - lo, hi - m))}"


def metrics_table(groups: pd.DataFrame, name: str, schemes: Sequence[str], *,
                  claim_min_n: int, steady_tolerance: float = 0.05,
                  digits: int = 3, artefacts: Mapping[str, set] | None = None
                  ) -> dict[str, Any]:
    """One of the three metrics tables (``name``: errors, noise, health) as template data:
    ``tables`` (one or more when the columns had to be split to fit the text width),
    ``dropped`` (columns that never vary, with their one value), ``marked`` (headers with
    best-value marks)."""
    cols = [c for c in TABLE_COLUMNS[name] if c.key in groups]
    several = bool(len(groups)) and int(groups["runs"].max()) > 1
    dropped = []
    keep = []
    for c in cols:
        values = groups[c.key]
        if c.key == "status" and (values.astype(str) == "complete").all():
            dropped.append(f"{c.label}: complete for every case")
            continue
        if values.notna().sum() == 0:
            continue
        if not _varies(values) and len(groups) > 1:
            dropped.append(f"{c.label}: {column_formatter(values, digits)(values.dropna().iloc[0])}"
                           " for every case")
            continue
        keep.append(c)
    formatters = {c.key: (_percent if c.percent else column_formatter(groups[c.key], digits))
                  for c in keep if c.key not in ("steady", "status")}
    marks = {c.key: best_marks(groups, c.key, claim_min_n, artefacts) for c in keep if c.best}
    id_header = ["layout", "n"] + (["runs"] if several else [])
    header = id_header + [c.label for c in keep]
    body: list[Any] = []
    scheme_now = None
    for idx, r in groups.iterrows():
        if r["scheme"] != scheme_now:
            scheme_now = r["scheme"]
            body.append({"group": SCHEME_TITLES.get(str(scheme_now), str(scheme_now))})
        row = [{"text": layout_label(r["distribution"], r["relaxed"], r["start"]), "cls": "",
                "title": ""},
               {"text": f"{int(r['n'])}²", "cls": "num", "title": ""}]
        if several:
            row.append({"text": f"{int(r['complete'])}/{int(r['runs'])}", "cls": "num",
                        "title": "complete runs / runs"})
        for c in keep:
            v = r[c.key]
            if c.key == "steady":
                if several and r.get("steady_known", 0):
                    text = f"{int(r['steady_runs'])} of {int(r['steady_known'])}"
                    value: Any = text
                else:
                    value = v if isinstance(v, bool | np.bool_) else None
                    text = "–" if value is None else ("yes" if value else "no")
                    value = None if value is None else bool(value)
                cls = _health_class(c, value, r, steady_tolerance)
                row.append({"text": text, "cls": cls, "title": ""})
                continue
            if c.key == "status":
                row.append({"text": str(v), "cls": _health_class(c, v, r, steady_tolerance),
                            "title": ""})
                continue
            text = formatters[c.key](v)
            if several:
                text = _interval_text(text, r, c.key, formatters[c.key])
            cls = ["num"]
            if idx in marks.get(c.key, set()):
                cls.append("best")
            flag = _health_class(c, float(v) if pd.notna(v) else math.nan, r, steady_tolerance)
            if flag:
                cls.append(flag)
            row.append({"text": text, "cls": " ".join(cls), "title": ""})
        body.append(row)
    tables = split_to_fit(header, body, len(id_header))
    return {"tables": tables, "dropped": dropped,
            "marked": [c.label for c in keep if c.best], "several": several}


def split_to_fit(header: Sequence[str], body: Sequence[Any], n_id: int,
                 max_mm: float = PRINT_WIDTH_MM) -> list[dict[str, Any]]:
    """The table as one or more tables whose estimated printed width fits ``max_mm``: the
    measure columns are split into consecutive chunks, each repeating the id columns."""
    rows = [r for r in body if isinstance(r, list)]

    def width(j: int) -> float:
        return text_width_mm([r[j]["text"] for r in rows], header[j])

    id_w = sum(width(j) for j in range(n_id))
    chunks: list[list[int]] = [[]]
    used = id_w
    for j in range(n_id, len(header)):
        w = width(j)
        if chunks[-1] and used + w > max_mm:
            chunks.append([])
            used = id_w
        chunks[-1].append(j)
        used += w
    out = []
    for chunk in chunks:
        cols = list(range(n_id)) + chunk
        new_body = [r if not isinstance(r, list) else [r[j] for j in cols] for r in body]
        out.append({"header": [header[j] for j in cols], "rows": new_body, "cls": "metrics",
                    "ncols": len(cols)})
    return out
