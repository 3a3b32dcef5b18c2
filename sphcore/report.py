"""The study's summary report: one self-contained HTML file and the same content as an A4 PDF.

``gather`` reads the study outputs (tables, figures, reference summary, relaxation run files,
benchmark files), the configuration used and the provenance of this environment into one plain
context dict; ``render_html`` fills the Jinja2 template with it; ``render_report`` writes the HTML
and, from the same HTML, the PDF (WeasyPrint), both atomically.

Every input except the metrics table may be missing: a missing piece becomes a note in the
report, never an exception, so that a small test configuration still gets a report.
Numbers are shown with ``significant_digits`` significant digits (default 4).
"""

from __future__ import annotations

import base64
import dataclasses
import datetime as _dt
import importlib.metadata
import json
import logging
import math
import os
import platform
import subprocess
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import __version__
from .io import read_run, source_hash, write_atomically
from .params import SchemeParams

log = logging.getLogger(__name__)

PathLike = str | os.PathLike[str]

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_TEMPLATE = ROOT / "workflow" / "report" / "summary.html.j2"

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# A4 portrait text block (summary.css: 14 mm side margins) and the tallest printed figure
# that still leaves room for its caption on the page.
PRINT_WIDTH_MM = 182.0
PRINT_MAX_HEIGHT_MM = 200.0

# Literature values for Stokes flow in the unit cavity (psi in U L, lengths in L).
LITERATURE = {
    "psi_min": -0.10008,
    "vortex_x_over_L": 0.5,
    "vortex_y_over_L": 0.765,
}

# Which metric columns get a "best value" mark: the first rule whose key is a substring of the
# column name decides; "min" lower is better, "max" higher is better, "absmin" closest to zero
# (a drift may have either sign). Columns that match no rule are not marked.
BEST_RULES: dict[str, str] = {
    "error": "min",
    "noise": "min",
    "drift": "absmin",
}

# Columns that identify a case rather than measure it (never marked, never averaged).
ID_COLUMNS = ("case_id", "distribution", "n", "seed", "relaxed", "status", "parent")

MAIN_FIGURES = (
    "fig1_initial",
    "fig2_abs_error",
    "fig3_rel_error",
    "fig4_v_horizontal_centreline",
    "fig5_u_vertical_centreline",
)
EXTRA_FIGURES = ("fig_history", "fig_convergence", "fig_relaxation")
REFERENCE_FIGURE = "fig_reference"

CAPTIONS: dict[str, str] = {
    "fig1_initial": (
        "Initial fluid particles, top to bottom 20², 40², 60², 80², left to right regular, "
        "pseudo-random (30\u00a0% shift) and random (the paper's Figure 1 arrangement). Look "
        "at the gaps and clumps of the random layout: they are what the scheme has to undo."
    ),
    "fig2_abs_error": (
        "Absolute error of the velocity magnitude, ||u_SPH| − |u_ref||/U, at the final time, "
        "arranged as Figure 1 with one colour scale. Look at where the error sits (lid "
        "corners, vortex core), whether it shrinks downward (finer) and grows to the right "
        "(more disorder)."
    ),
    "fig3_rel_error": (
        "Relative error of the velocity magnitude, ||u_SPH| − |u_ref||/|u_ref|, arranged as "
        "Figure 1 (masked where |u_ref| < 1\u00a0% of U). It is large "
        "wherever the reference speed is small (bottom corners, vortex centre): judge it away "
        "from those points."
    ),
    "fig4_v_horizontal_centreline": (
        "Vertical velocity v/U along the horizontal centreline y = L/2 against x/L: regular (RE), "
        "pseudo-random (PR), random (RA) and the Stokes reference. Look at the two peak "
        "amplitudes and at the scatter of the random curves."
    ),
    "fig5_u_vertical_centreline": (
        "Horizontal velocity u/U along the vertical centreline x = L/2 against y/L, same curves. "
        "Look at the depth of the return-flow minimum against the reference (section 3) and at "
        "the noise."
    ),
    "fig_history": (
        "Kinetic energy of the fluid against time for every case, log scale. Look at whether "
        "the flow has settled by the final time; the spikes at 80² are single particles near "
        "the top-right corner flaring up to hundreds of U for a few steps, and random layouts "
        "start with a burst from the initial disorder."
    ),
    "fig_convergence": (
        "Velocity error against particles per side. Look at the slope and at whether the "
        "distributions separate or collapse as n grows."
    ),
    "fig_relaxation": (
        "Effect of pre-relaxing the random start: centreline profiles of the relaxed case, its "
        "unrelaxed twin and the regular case at the same resolution, their errors and noise, "
        "and the kinetic energy of the relaxation (all walls still). Look at whether the "
        "relaxed curves move toward the regular ones."
    ),
    "fig_reference": (
        "The Stokes reference (scikit-fem, Taylor–Hood P2/P1): speed |u|/U with streamlines "
        "and the primary vortex centre marked. Look at the centre above mid-height and the "
        "slow bottom corners."
    ),
}

SECTION_TITLES = {
    "answer": "1 Question and answer",
    "setup": "2 Setup",
    "reference": "3 Reference validation",
    "figures": "4 Figures",
    "metrics": "5 Metrics",
    "relaxation": "6 Pre-relaxation",
    "performance": "7 Performance",
    "provenance": "8 Provenance",
    "formulation": "A Formulation",
}

PACKAGES = (
    "numpy", "numba", "scipy", "h5py", "pandas", "matplotlib", "scikit-fem", "snakemake",
    "jinja2", "weasyprint", "pyyaml",
)

# Units and meanings of the configuration keys that the report tabulates.
PARAM_INFO: dict[str, tuple[str, str]] = {
    "length": ("m", "cavity side L"),
    "lid_speed": ("m/s", "lid velocity U"),
    "rho0": ("kg/m³", "reference density ρ0"),
    "eta": ("Pa s", "dynamic viscosity η"),
    "sound_speed": ("m/s", "c in p = c²ρ"),
    "scheme": ("", "SPH scheme"),
    "kernel": ("", "smoothing kernel"),
    "dt": ("s", "time step"),
    "steps": ("", "number of time steps"),
    "snapshot_every": ("steps", "snapshot interval"),
    "xsph_eps": ("", "XSPH coefficient (added once per step)"),
    "wall_r0_factor": ("Δ", "wall-force cut-off r0 / spacing"),
    "wall_strength": ("m²/s²", "D of the Lennard-Jones wall force"),
    "wall_p1": ("", "repulsive exponent"),
    "wall_p2": ("", "attractive exponent"),
    "h_factor": ("Δ", "smoothing length h / spacing"),
    "threads": ("", "Numba threads per run"),
    "e0": ("J/kg", "initial specific internal energy"),
    "history_every": ("steps", "time-history sampling interval"),
    "threads_per_run": ("", "Numba threads per SPH run"),
    "mem_mb_per_run": ("MB", "memory requested per SPH job"),
    "runtime_min_per_run": ("min", "wall time requested per SPH job"),
    "boundary": ("", "pseudo-random shifts near the walls"),
    "min_steps": ("", "relaxation runs at least this many steps"),
    "distributions": ("", "initial layouts"),
    "resolutions": ("", "particles per side n"),
    "seeds": ("", "random seeds"),
    "jitter": ("Δ", "pseudo-random shift, fraction of the spacing"),
    "cases": ("", "cases that are pre-relaxed"),
    "ke_fraction": ("", "stop when KE < fraction × peak KE"),
    "max_steps": ("", "relaxation step cap"),
}

VERDICT_CLASSES = {
    "reproduced": "ok",
    "not reproduced": "bad",
    "inconclusive": "warn",
}


# --------------------------------------------------------------------------------------------
# formatting


def fmt(value: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits ("1.234e-5" style for very small or large
    magnitudes), integers as integers, NaN/None as an en dash, anything else as its text."""
    if value is None:
        return "–"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if math.isnan(x):
            return "–"
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
        if x == 0:
            return "0"
        if x.is_integer() and abs(x) < 1e6:
            return str(int(x))
        text = f"{x:.{digits}g}"
        if "e" in text:
            mant, exp = text.split("e")
            text = f"{mant}e{int(exp)}"
        return text
    if isinstance(value, list | tuple):
        return ", ".join(fmt(v, digits) for v in value)
    return str(value)


def _num(value: Any) -> float | None:
    """``value`` as a finite-or-not float, None when it is not a number."""
    if isinstance(value, bool | np.bool_) or value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def column_label(name: str) -> str:
    """Readable header for a metric column: '_over_U' -> '/U', underscores -> spaces."""
    label = name.replace("_over_spacing", " /Δ").replace("_over_U", " /U").replace("_over_L", " /L")
    return label.replace("_", " ")


def cell(text: Any, cls: str = "", title: str = "", digits: int = 4) -> dict[str, str]:
    """One table cell: formatted text, CSS class, tooltip."""
    numeric = _num(text) is not None and not isinstance(text, str)
    return {
        "text": fmt(text, digits),
        "cls": " ".join(c for c in (cls, "num" if numeric else "") if c),
        "title": title,
    }


def table(header: Sequence[str], rows: Iterable[Sequence[Any]], digits: int = 4,
          cls: str = "") -> dict[str, Any]:
    """A table for the template's ``table`` macro; a row item may already be a cell dict."""
    out_rows = []
    for row in rows:
        out_rows.append([c if isinstance(c, dict) else cell(c, digits=digits) for c in row])
    return {"header": list(header), "rows": out_rows, "cls": cls}


# --------------------------------------------------------------------------------------------
# small readers


def embed_png(path: PathLike) -> str:
    """``path`` as a base64 ``data:image/png`` URI; ValueError when it is not a PNG file."""
    data = Path(path).read_bytes()
    if not data.startswith(PNG_SIGNATURE):
        raise ValueError(f"{path} is not a PNG file")
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def png_size(path: PathLike) -> tuple[int, int]:
    """(width, height) in pixels from a PNG file's IHDR chunk."""
    with open(path, "rb") as f:
        head = f.read(24)
    if not head.startswith(PNG_SIGNATURE) or head[12:16] != b"IHDR":
        raise ValueError(f"{path} is not a PNG file")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def print_width(size: tuple[int, int], page_width_mm: float = PRINT_WIDTH_MM,
                max_height_mm: float = PRINT_MAX_HEIGHT_MM) -> float:
    """Printed width of a figure in % of the text width: full width unless that would make it
    taller than ``max_height_mm`` (the aspect ratio is kept either way)."""
    w, h = size
    if w <= 0 or h <= 0:
        return 100.0
    return round(min(100.0, 100.0 * max_height_mm * w / (h * page_width_mm)), 1)


def _read_csv(path: PathLike | None, what: str, notes: list[str]) -> pd.DataFrame | None:
    if path is None:
        notes.append(f"No {what} was given.")
        return None
    path = Path(path)
    if not path.exists():
        notes.append(f"{what.capitalize()} {path} is missing.")
        return None
    try:
        return pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        notes.append(f"{what.capitalize()} {path} could not be read ({exc}).")
        return None


def _as_bool(value: Any) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1", "yes")
    try:
        return bool(value) and not (isinstance(value, float) and math.isnan(value))
    except (TypeError, ValueError):
        return False


def numeric_columns(df: pd.DataFrame) -> list[str]:
    """Metric columns: numeric (not bool) and not an identifying column."""
    return [
        c for c in df.columns
        if c not in ID_COLUMNS
        and pd.api.types.is_numeric_dtype(df[c])
        and not pd.api.types.is_bool_dtype(df[c])
    ]


def best_rule(column: str, rules: Mapping[str, str]) -> str | None:
    """The rule ('min', 'max', 'absmin') for ``column``, None when no key matches."""
    for key, rule in rules.items():
        if key in column:
            return rule
    return None


def best_index(values: pd.Series, rule: str) -> list[Any]:
    """Index labels of the best finite value(s) of ``values`` under ``rule`` (ties all win)."""
    v = pd.to_numeric(values, errors="coerce")
    v = v[np.isfinite(v)]
    if v.empty:
        return []
    key = {"min": v, "max": -v, "absmin": v.abs()}.get(rule)
    if key is None:
        raise ValueError(f"best-value rule must be 'min', 'max' or 'absmin', got {rule!r}")
    return list(key.index[key == key.min()])


# --------------------------------------------------------------------------------------------
# sections


def claims_section(claims: pd.DataFrame | None, digits: int) -> dict[str, Any]:
    """Claims rows with verdict badges, and the verdict counts."""
    if claims is None:
        return {"rows": [], "counts": {}, "sentence": "No claims table was produced."}
    rows = []
    counts: dict[str, int] = {}
    for _, r in claims.iterrows():
        verdict = str(r.get("verdict", "")).strip()
        counts[verdict] = counts.get(verdict, 0) + 1
        rows.append({
            "claim_id": fmt(r.get("claim_id", "")),
            "claim": fmt(r.get("claim", "")),
            "metric": fmt(r.get("metric", "")),
            "values": fmt(r.get("values", ""), digits),
            "threshold": fmt(r.get("threshold", ""), digits),
            "verdict": verdict,
            "badge": VERDICT_CLASSES.get(verdict.lower(), "none"),
        })
    if rows:
        sentence = f"Of {len(rows)} claims of the paper tested here: " + ", ".join(
            f"{n} {verdict}" for verdict, n in counts.items()) + "."
    else:
        sentence = "The claims table has no rows."
    return {"rows": rows, "counts": counts, "sentence": sentence}


def _status_ok(df: pd.DataFrame) -> pd.Series:
    if "status" not in df:
        return pd.Series(True, index=df.index)
    return df["status"].astype(str).str.lower().isin(("complete", "ok", "completed"))


def metrics_section(metrics: pd.DataFrame, rules: Mapping[str, str],
                    digits: int) -> dict[str, Any]:
    """All cases, every numeric column, best value per marked column in bold."""
    cols = numeric_columns(metrics)
    ok = _status_ok(metrics)
    best: dict[str, set[Any]] = {}
    for c in cols:
        rule = best_rule(c, rules)
        if rule:
            best[c] = set(best_index(metrics.loc[ok, c], rule))
    id_cols = [c for c in ("case_id", "distribution", "n", "seed", "relaxed", "status")
               if c in metrics]
    header = [column_label(c) for c in id_cols + cols]
    rows = []
    for idx, r in metrics.iterrows():
        row = []
        for c in id_cols:
            value = r[c]
            cls = ""
            if c == "relaxed":
                value = "yes" if _as_bool(value) else "no"
            if c == "status" and not ok[idx]:
                cls = "bad"
            row.append(cell(value, cls, digits=digits))
        for c in cols:
            is_best = idx in best.get(c, set())
            row.append(cell(r[c], "best" if is_best else "", "best" if is_best else "",
                            digits=digits))
        rows.append(row)
    marked = [column_label(c) for c in best]
    return {
        "table": table(header, rows, digits, cls="metrics"),
        "marked": marked,
        "columns": cols,
        "n_rows": len(rows),
    }


def seed_summary(metrics: pd.DataFrame, summary: pd.DataFrame | None,
                 digits: int) -> dict[str, Any] | None:
    """mean ± std per (distribution, n, relaxed) when more than one seed ran, else None.

    From ``summary`` (columns ``<metric>_mean`` / ``<metric>_std``) when given, otherwise
    computed from the per-case table."""
    n_seeds = metrics["seed"].nunique() if "seed" in metrics else 1
    keys = [k for k in ("distribution", "n", "relaxed") if k in metrics]
    if n_seeds <= 1:
        return None
    if summary is not None and any(c.endswith("_mean") for c in summary):
        df = summary
        keys = [k for k in ("distribution", "n", "relaxed") if k in df]
        metric_names = [c[: -len("_mean")] for c in df.columns if c.endswith("_mean")]
        count_col = next((c for c in ("n_seeds", "seeds", "count") if c in df), None)
        source = "metrics_summary.csv"
    else:
        cols = numeric_columns(metrics)
        grouped = metrics.groupby(keys, sort=True)
        df = grouped[cols].mean().add_suffix("_mean").join(
            grouped[cols].std(ddof=1).add_suffix("_std")
        )
        df["n_seeds"] = grouped.size()
        df = df.reset_index()
        metric_names = cols
        count_col = "n_seeds"
        source = "metrics.csv (computed here)"
    header = [column_label(k) for k in keys] + (["seeds"] if count_col else []) + [
        column_label(m) for m in metric_names]
    rows = []
    for _, r in df.iterrows():
        row: list[Any] = [("yes" if _as_bool(r[k]) else "no") if k == "relaxed" else r[k]
                          for k in keys]
        if count_col:
            row.append(r[count_col])
        for m in metric_names:
            mean = r.get(f"{m}_mean")
            std = r.get(f"{m}_std")
            text = fmt(mean, digits)
            if _num(std) is not None and np.isfinite(float(std)):
                text += f" ± {fmt(std, 2)}"
            row.append({"text": text, "cls": "num", "title": ""})
        rows.append(row)
    return {"table": table(header, rows, digits, cls="metrics"), "source": source}


def _block(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    value = config.get(name) or {}
    return dict(value) if isinstance(value, Mapping) else {}


def param_table(block: Mapping[str, Any], digits: int) -> dict[str, Any]:
    """key / value / unit / meaning for one configuration block."""
    rows = []
    for key, value in block.items():
        unit, meaning = PARAM_INFO.get(key, ("", ""))
        if isinstance(value, Mapping):
            value = json.dumps(value, sort_keys=True)
        rows.append([{"text": key, "cls": "key", "title": ""}, cell(value, digits=digits),
                     unit, meaning])
    return table(["key", "value", "unit", "meaning"], rows, digits)


def scheme_params(config: Mapping[str, Any]) -> SchemeParams:
    """SchemeParams from the physics and numerics blocks (keys it does not know are left out)."""
    known = {f.name for f in dataclasses.fields(SchemeParams)}
    values = {**_block(config, "physics"), **_block(config, "numerics")}
    return SchemeParams(**{k: v for k, v in values.items() if k in known})


def timestep_section(config: Mapping[str, Any], resolutions: Sequence[int],
                     digits: int) -> dict[str, Any]:
    """Per resolution: each stability limit [s] and dt/limit (> 1 flagged)."""
    from .integrate import timestep_limits

    try:
        params = scheme_params(config)
    except (TypeError, ValueError) as exc:
        return {"table": None, "note": f"Time-step limits not computed: {exc}"}
    rows = []
    names: list[str] = []
    for n in resolutions:
        limits = timestep_limits(params, int(n))
        names = list(limits)
        row: list[Any] = [int(n), params.length / n, params.dt]
        for name in names:
            ratio = params.dt / limits[name] if limits[name] > 0 else math.inf
            row.append(limits[name])
            cls = "bad" if ratio > 1 else ("warn" if ratio > 0.5 else "")
            row.append(cell(ratio, cls, digits=3))
        rows.append(row)
    header = ["n", "Δ = L/n [m]", "dt [s]"]
    for name in names:
        header += [f"{name.replace('_', ' ')} limit [s]", f"dt / {name.replace('_', ' ')}"]
    return {"table": table(header, rows, digits), "note": ""}


def matrix_section(config: Mapping[str, Any], metrics: pd.DataFrame) -> dict[str, Any]:
    """Distribution × resolution grid; each cell lists the cases run and their status."""
    study = _block(config, "study")
    dists = list(study.get("distributions") or sorted(metrics.get("distribution", pd.Series())
                                                      .dropna().unique()))
    res = [int(n) for n in (study.get("resolutions") or sorted(metrics.get("n", pd.Series())
                                                                .dropna().unique()))]
    rows = []
    for d in dists:
        row: list[Any] = [{"text": d, "cls": "key", "title": ""}]
        for n in res:
            if {"distribution", "n"} <= set(metrics):
                sel = metrics[(metrics["distribution"] == d) & (metrics["n"] == n)]
            else:
                sel = metrics.iloc[0:0]
            if sel.empty:
                row.append({"text": "not run", "cls": "muted", "title": ""})
                continue
            ok = _status_ok(sel)
            parts = []
            for (_, r), good in zip(sel.iterrows(), ok, strict=True):
                parts.append(f"{r.get('case_id', '?')}" + ("" if good else f" ({r['status']})"))
            row.append({"text": ", ".join(parts), "cls": "" if ok.all() else "bad", "title": ""})
        rows.append(row)
    return {"table": table(["distribution"] + [f"{n}²" for n in res], rows), "resolutions": res}


def reference_section(summary_path: PathLike | None, digits: int,
                      notes: list[str]) -> dict[str, Any]:
    """Our Stokes reference next to the literature values, plus everything else it reports."""
    if summary_path is None or not Path(summary_path).exists():
        notes.append(f"Reference summary {summary_path} is missing.")
        return {"available": False, "table": None, "other": None, "mesh": "–", "seconds": "–"}
    data = json.loads(Path(summary_path).read_text())
    rows = []
    labels = {
        "psi_min": "ψ_min / (U L)",
        "vortex_x_over_L": "vortex centre x / L",
        "vortex_y_over_L": "vortex centre y / L",
    }
    for key, label in labels.items():
        ours = _num(data.get(key))
        lit = LITERATURE[key]
        diff = ours - lit if ours is not None else None
        rows.append([label, cell(ours, digits=5), cell(lit, digits=5), cell(diff, digits=3)])
    shown = set(labels) | {"mesh", "solve_seconds"}
    other = [[k, cell(v, digits=digits) if not isinstance(v, dict | list) else json.dumps(v)]
             for k, v in data.items() if k not in shown]
    return {
        "available": True,
        "table": table(["quantity", "this reference", "literature", "difference"], rows),
        "other": table(["quantity", "value"], other, digits) if other else None,
        "mesh": fmt(data.get("mesh")),
        "seconds": fmt(_num(data.get("solve_seconds")), 3),
    }


def figures_section(figures: Mapping[str, PathLike | None], captions: Mapping[str, str],
                    notes: list[str]) -> dict[str, Any]:
    """Embedded figures in report order; missing or unreadable ones listed, not fatal."""
    def one(name: str, number: str) -> dict[str, Any]:
        path = figures.get(name)
        entry = {"name": name, "number": number, "caption": captions.get(name, ""),
                 "src": None, "missing": "", "print_width": 100.0}
        if path is None or not Path(path).exists():
            entry["missing"] = f"{name}.png was not produced"
        else:
            try:
                entry["src"] = embed_png(path)
                entry["print_width"] = print_width(png_size(path))
            except (OSError, ValueError) as exc:
                entry["missing"] = str(exc)
        if entry["missing"]:
            notes.append(f"Figure {name}: {entry['missing']}.")
        return entry

    main = [one(name, f"Figure {k}") for k, name in enumerate(MAIN_FIGURES, start=1)]
    extras = [n for n in figures if n not in MAIN_FIGURES and n != REFERENCE_FIGURE]
    order = [n for n in EXTRA_FIGURES if n in extras] + [n for n in extras
                                                           if n not in EXTRA_FIGURES]
    if not extras:
        order = list(EXTRA_FIGURES)
    extra = [one(name, f"Figure S{k}") for k, name in enumerate(order, start=1)]
    ref = one(REFERENCE_FIGURE, "Figure R")
    return {"main": main, "extra": extra, "reference": ref}


def _parent_row(metrics: pd.DataFrame, case: str) -> pd.Series | None:
    if "case_id" not in metrics:
        return None
    ids = metrics["case_id"].astype(str)
    parent = case[: -len("_relaxed")] if case.endswith("_relaxed") else None
    if parent and (ids == parent).any():
        return metrics[ids == parent].iloc[0]
    row = metrics[ids == case]
    if row.empty or not {"distribution", "n"} <= set(metrics):
        return None
    r = row.iloc[0]
    sel = (metrics["distribution"] == r["distribution"]) & (metrics["n"] == r["n"])
    if "relaxed" in metrics:
        sel &= ~metrics["relaxed"].map(_as_bool)
    if "seed" in metrics:
        sel &= metrics["seed"] == r["seed"]
    return metrics[sel].iloc[0] if sel.any() else None


def relaxation_section(relax_files: Mapping[str, PathLike], metrics: pd.DataFrame,
                       config: Mapping[str, Any], rules: Mapping[str, str],
                       digits: int, notes: list[str]) -> dict[str, Any]:
    """What the relaxation did (steps, energy decay, stop reason) and its effect on metrics."""
    runs = []
    for case, path in relax_files.items():
        entry: dict[str, Any] = {"case": case, "path": str(path), "error": "", "table": None}
        try:
            run = read_run(path, snapshots=False)
        except (OSError, ValueError, KeyError) as exc:
            entry["error"] = f"could not read {path}: {exc}"
            notes.append(f"Relaxation file of {case}: {entry['error']}.")
            runs.append(entry)
            continue
        hist = run.history
        rows: list[list[Any]] = []
        ke = np.asarray(hist.get("kinetic_energy", []), dtype=float)
        t = np.asarray(hist.get("time", []), dtype=float)
        if ke.size:
            k_peak = int(np.nanargmax(ke))
            rows += [
                ["recorded steps", ke.size, ""],
                ["relaxation time", t[-1] if t.size else None, "s"],
                ["peak kinetic energy", ke[k_peak], "J/m"],
                ["time of peak", t[k_peak] if t.size > k_peak else None, "s"],
                ["final kinetic energy", ke[-1], "J/m"],
                ["final / peak", ke[-1] / ke[k_peak] if ke[k_peak] > 0 else None, ""],
            ]
        if "max_speed" in hist and len(hist["max_speed"]):
            rows.append(["final max speed", float(hist["max_speed"][-1]), "m/s"])
        skip = {"params", "format", "timestep_limits"}
        for key, value in sorted(run.attrs.items()):
            if key in skip:
                continue
            rows.append([key, value, ""])
        entry["table"] = table(["quantity", "value", "unit"], rows, digits)
        runs.append(entry)

    effect = None
    relaxed_ids = list(relax_files)
    if "relaxed" in metrics and "case_id" in metrics:
        relaxed_ids += [c for c in metrics.loc[metrics["relaxed"].map(_as_bool), "case_id"]
                        if c not in relaxed_ids]
    cols = [c for c in numeric_columns(metrics) if best_rule(c, rules)]
    rows = []
    for case in relaxed_ids:
        parent = _parent_row(metrics, case)
        mine = metrics[metrics["case_id"].astype(str) == case] if "case_id" in metrics else None
        if parent is None or mine is None or mine.empty:
            notes.append(f"Relaxation effect of {case}: no metrics row for it or its parent.")
            continue
        r = mine.iloc[0]
        for c in cols:
            a, b = _num(parent[c]), _num(r[c])
            ratio = b / a if a not in (None, 0) and b is not None else None
            better = best_index(pd.Series([a, b], index=["parent", "relaxed"]),
                                best_rule(c, rules) or "min")
            cls = "best" if better == ["relaxed"] else ""
            rows.append([case, parent.get("case_id", "?"), column_label(c), cell(a, digits=digits),
                         cell(b, cls, digits=digits), cell(ratio, digits=3)])
    if rows:
        effect = table(["relaxed case", "unrelaxed case", "metric", "unrelaxed", "relaxed",
                        "relaxed / unrelaxed"], rows, digits)
    return {
        "runs": runs,
        "effect": effect,
        "config": param_table(_block(config, "relaxation"), digits),
        "any": bool(runs or rows or _block(config, "relaxation")),
    }


def benchmark_totals(bench_dir: PathLike | None) -> dict[str, Any]:
    """Sum of the ``s`` column of every Snakemake benchmark file, in total and per stage
    (the first directory level under ``bench_dir``)."""
    if bench_dir is None or not Path(bench_dir).is_dir():
        return {"total": None, "files": 0, "table": None}
    per_stage: dict[str, list[float]] = {}
    for path in sorted(Path(bench_dir).rglob("*.tsv")):
        try:
            df = pd.read_csv(path, sep="\t")
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
            continue
        if "s" not in df:
            continue
        rel = path.relative_to(bench_dir)
        stage = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        secs = pd.to_numeric(df["s"], errors="coerce").dropna()
        # several rows = repeated benchmark runs; count their mean once
        per_stage.setdefault(stage, []).append(float(secs.mean()) if len(secs) else 0.0)
    if not per_stage:
        return {"total": None, "files": 0, "table": None}
    rows = [[stage, len(v), sum(v)] for stage, v in sorted(per_stage.items())]
    total = sum(r[2] for r in rows)
    return {"total": total, "files": sum(r[1] for r in rows), "total_text": fmt(total, 4),
            "hours_text": fmt(total / 3600, 3),
            "table": table(["stage", "jobs", "seconds"], rows, 4)}


def performance_section(metrics: pd.DataFrame, bench_dir: PathLike | None,
                        digits: int) -> dict[str, Any]:
    """Per-case wall time and throughput, and the workflow total from benchmark files."""
    cols = [c for c in ("wall_seconds", "particle_steps_per_second") if c in metrics]
    id_cols = [c for c in ("case_id", "n") if c in metrics]
    extra = [c for c in metrics.columns if c not in cols and c not in ID_COLUMNS
             and ("seconds" in c or "per_second" in c or c == "steps_done")]
    header = [column_label(c) for c in id_cols + cols + extra]
    rows = [[r[c] for c in id_cols + cols + extra] for _, r in metrics.iterrows()]
    run_total = float(pd.to_numeric(metrics["wall_seconds"], errors="coerce").sum()) \
        if "wall_seconds" in metrics else None
    return {
        "table": table(header, rows, digits) if cols else None,
        "run_total": run_total,
        "run_total_text": fmt(run_total, 4),
        "bench": benchmark_totals(bench_dir),
    }


def git_info(repo_dir: PathLike | None) -> dict[str, str]:
    """Commit of the project and whether tracked files differ from it ('unknown' without git)."""
    out = {"commit": "unknown", "dirty": "unknown"}
    if repo_dir is None:
        return out
    try:
        head = subprocess.run(["git", "-C", str(repo_dir), "rev-parse", "HEAD"],
                              capture_output=True, text=True, timeout=20, check=True)
        out["commit"] = head.stdout.strip()
        status = subprocess.run(
            # --no-optional-locks: reading the status must not rewrite the index
            ["git", "--no-optional-locks", "-C", str(repo_dir), "status", "--porcelain",
             "--untracked-files=no"],
            capture_output=True, text=True, timeout=20, check=True)
        out["dirty"] = "yes (uncommitted changes to tracked files)" if status.stdout.strip() \
            else "no"
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def package_versions(names: Sequence[str] = PACKAGES) -> dict[str, str]:
    """Installed version of each distribution ('not installed' when absent)."""
    out = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def config_yaml(config: Mapping[str, Any]) -> str:
    """The configuration as YAML text (JSON when PyYAML is unavailable)."""
    plain = json.loads(json.dumps(config, default=str))
    try:
        import yaml
    except ImportError:
        return json.dumps(plain, indent=2, sort_keys=False)
    return yaml.safe_dump(plain, sort_keys=False, allow_unicode=True, width=100)


def provenance_section(config: Mapping[str, Any], config_files: Sequence[PathLike],
                       repo_dir: PathLike | None) -> dict[str, Any]:
    """Everything needed to rerun this report's study exactly."""
    text = config_yaml(config)
    files = []
    for path in config_files:
        p = Path(path)
        files.append({"path": str(path),
                      "text": p.read_text() if p.exists() else "(file not found)"})
    git = git_info(repo_dir)
    versions = package_versions()
    machine = {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or "–",
        "cpu count": str(os.cpu_count()),
        "python": sys.version.split()[0],
    }
    rows = [
        ["sphcore version", __version__],
        ["sphcore source hash", source_hash()],
        ["git commit", git["commit"]],
        ["uncommitted changes", git["dirty"]],
    ] + [[f"machine: {k}", v] for k, v in machine.items()] + [
        [f"package: {k}", v] for k, v in versions.items()]
    return {
        "table": table(["item", "value"], [[{"text": a, "cls": "key", "title": ""},
                                             {"text": b, "cls": "mono", "title": ""}]
                                            for a, b in rows]),
        "config_text": text,
        "config_uri": "data:text/yaml;base64," + base64.b64encode(text.encode()).decode(),
        "config_files": files,
        "commit": git["commit"],
        "dirty": git["dirty"],
        "version": __version__,
        "source_hash": source_hash(),
    }


# --------------------------------------------------------------------------------------------
# the whole report


def report_options(config: Mapping[str, Any]) -> dict[str, Any]:
    """The ``report:`` block with defaults filled in."""
    block = _block(config, "report")
    return {
        "title": block.get("title", "Regular or random: SPH initial particle distribution "
                                    "in the lid-driven cavity"),
        "significant_digits": int(block.get("significant_digits", 4)),
        "best_rules": dict(block.get("best_rules", BEST_RULES)),
        "captions": {**CAPTIONS, **dict(block.get("captions", {}))},
        "benchmarks_dir": block.get("benchmarks_dir", "benchmarks"),
    }


def gather(
    metrics: PathLike,
    claims: PathLike | None,
    figures: Mapping[str, PathLike | None],
    reference_summary: PathLike | None,
    *,
    config: Mapping[str, Any] | None = None,
    metrics_summary: PathLike | None = None,
    relax_files: Mapping[str, PathLike] | Sequence[PathLike] = (),
    config_files: Sequence[PathLike] = (),
    benchmarks_dir: PathLike | None = None,
    repo_dir: PathLike | None = ROOT,
) -> dict[str, Any]:
    """Read every input and return the template context (plain data, already formatted).

    ``figures`` maps figure names (without extension) to PNG paths; ``relax_files`` maps a
    relaxed case id to its relaxation run file (a plain list takes the id from the parent
    directory name). ``benchmarks_dir`` defaults to the ``report.benchmarks_dir`` key,
    relative to ``repo_dir``."""
    config = dict(config or {})
    opts = report_options(config)
    digits = opts["significant_digits"]
    rules = opts["best_rules"]
    notes: list[str] = []

    metrics_df = _read_csv(metrics, "metrics table", notes)
    if metrics_df is None:
        raise FileNotFoundError(f"metrics table {metrics} is missing or unreadable; run the "
                                "tables step first")
    claims_df = _read_csv(claims, "claims table", notes) if claims is not None else None
    if claims is None:
        notes.append("No claims table was given.")
    summary_df = None
    if metrics_summary is not None and Path(metrics_summary).exists():
        summary_df = _read_csv(metrics_summary, "metrics summary", notes)

    if not isinstance(relax_files, Mapping):
        relax_files = {Path(p).parent.name: p for p in relax_files}
    if benchmarks_dir is None and repo_dir is not None:
        benchmarks_dir = Path(repo_dir) / opts["benchmarks_dir"]

    matrix = matrix_section(config, metrics_df)
    study = _block(config, "study")
    resolutions = matrix["resolutions"] or [int(n) for n in sorted(metrics_df["n"].unique())]
    physics = _block(config, "physics")
    try:
        p = scheme_params(config)
        derived = table(["quantity", "value", "meaning"], [
            ["ν = η/ρ0", p.nu, "kinematic viscosity [m²/s]"],
            ["Re = U L / ν", p.reynolds, "Reynolds number"],
            ["Ma = U / c", p.lid_speed / p.sound_speed, "Mach number of the lid"],
            ["t_end = steps × dt", p.steps * p.dt, "simulated time [s]"],
            ["ν t_end / L²", p.nu * p.steps * p.dt / p.length**2, "viscous diffusion times"],
        ], digits)
        scheme = p.to_dict()
    except (TypeError, ValueError) as exc:
        derived = None
        scheme = SchemeParams().to_dict()
        notes.append(f"Scheme parameters could not be built from the configuration ({exc}); "
                     "the scheme summary shows the defaults.")

    context = {
        "title": opts["title"],
        "date": _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "sections": SECTION_TITLES,
        "claims": claims_section(claims_df, digits),
        "matrix": matrix,
        "study": param_table(study, digits),
        "physics": param_table(physics, digits),
        "numerics": param_table(_block(config, "numerics"), digits),
        "resources": param_table(_block(config, "resources"), digits),
        "derived": derived,
        "scheme": {k: fmt(v, digits) for k, v in scheme.items()},
        "timestep": timestep_section(config, resolutions, digits),
        "reference": reference_section(reference_summary, digits, notes),
        "literature": LITERATURE,
        "figures": figures_section(figures, opts["captions"], notes),
        "metrics": metrics_section(metrics_df, rules, digits),
        "best_rules": rules,
        "seeds": seed_summary(metrics_df, summary_df, digits),
        "relaxation": relaxation_section(relax_files, metrics_df, config, rules, digits, notes),
        "performance": performance_section(metrics_df, benchmarks_dir, digits),
        "provenance": provenance_section(config, config_files, repo_dir),
        "n_cases": len(metrics_df),
        "notes": notes,
    }
    return context


def render_html(context: Mapping[str, Any], template: PathLike = DEFAULT_TEMPLATE,
                css: PathLike | None = None) -> str:
    """Fill the Jinja2 template with ``context``; the CSS file (default: summary.css next to
    the template) is inlined so the HTML is self-contained."""
    import jinja2

    template = Path(template)
    css_path = Path(css) if css is not None else template.with_name("summary.css")
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template.parent)),
        autoescape=jinja2.select_autoescape(default=True, default_for_string=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    css_text = css_path.read_text() if css_path.exists() else ""
    return env.get_template(template.name).render(**context, css=css_text)


def write_pdf(html_text: str, out_pdf: PathLike, base_url: PathLike | None = None) -> None:
    """Render ``html_text`` to an A4 PDF with WeasyPrint (atomically)."""
    # WeasyPrint logs its progress (already on import) and every unsupported CSS property;
    # keep the rule's log readable.
    for name in ("weasyprint", "weasyprint.progress", "fontTools"):
        logging.getLogger(name).setLevel(logging.ERROR)
    import weasyprint

    doc = weasyprint.HTML(string=html_text, base_url=str(base_url or ROOT))
    write_atomically(Path(out_pdf), lambda tmp: doc.write_pdf(str(tmp)))


def render_report(
    metrics: PathLike,
    claims: PathLike | None,
    figures: Mapping[str, PathLike | None],
    reference_summary: PathLike | None,
    out_html: PathLike,
    out_pdf: PathLike | None,
    *,
    config: Mapping[str, Any] | None = None,
    metrics_summary: PathLike | None = None,
    relax_files: Mapping[str, PathLike] | Sequence[PathLike] = (),
    config_files: Sequence[PathLike] = (),
    benchmarks_dir: PathLike | None = None,
    repo_dir: PathLike | None = ROOT,
    template: PathLike = DEFAULT_TEMPLATE,
) -> dict[str, Any]:
    """Gather the inputs, write the self-contained HTML and (unless ``out_pdf`` is None) the
    PDF rendered from the same HTML; both are written under a temporary name and renamed.
    Returns the context (its ``notes`` list what was missing)."""
    context = gather(
        metrics, claims, figures, reference_summary, config=config,
        metrics_summary=metrics_summary, relax_files=relax_files, config_files=config_files,
        benchmarks_dir=benchmarks_dir, repo_dir=repo_dir,
    )
    text = render_html(context, template)
    write_atomically(Path(out_html), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    for note in context["notes"]:
        log.info("report note: %s", note)
    if out_pdf is not None:
        write_pdf(text, out_pdf, base_url=Path(out_html).parent)
    return context


def figure_paths(names: Iterable[str], directory: PathLike) -> dict[str, Path]:
    """``{name: directory/name.png}`` for the figure names of the workflow."""
    return {name: Path(directory) / f"{name}.png" for name in names}

