"""Report sections on the results: claims, reference validation, figures, metrics (per case and
per seed), pre-relaxation and performance, each as plain template data."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..io import read_run
from .formatting import (
    ID_COLUMNS,
    PathLike,
    _as_bool,
    _block,
    _num,
    _status_ok,
    best_index,
    best_rule,
    cell,
    column_label,
    embed_png,
    fmt,
    numeric_columns,
    png_size,
    print_width,
    table,
)
from .names import EXTRA_FIGURES, MAIN_FIGURES, REFERENCE_FIGURE
from .sections_setup import param_table

# Literature values for Stokes flow in the unit cavity (psi in U L, lengths in L).
LITERATURE = {
    "psi_min": -0.10008,
    "vortex_x_over_L": 0.5,
    "vortex_y_over_L": 0.765,
}


VERDICT_CLASSES = {
    "reproduced": "ok",
    "not reproduced": "bad",
    "inconclusive": "warn",
}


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
    """mean ± std per (distribution, n, relaxed) from ``summary`` (metrics_summary.csv, columns
    ``<metric>_mean`` / ``<metric>_std``) when more than one seed ran, else None."""
    n_seeds = metrics["seed"].nunique() if "seed" in metrics else 1
    if n_seeds <= 1 or summary is None:
        return None
    df = summary
    keys = [k for k in ("distribution", "n", "relaxed") if k in df]
    metric_names = [c[: -len("_mean")] for c in df.columns if c.endswith("_mean")]
    count_col = next((c for c in ("n_seeds", "seeds", "count") if c in df), None)
    source = "metrics_summary.csv"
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
