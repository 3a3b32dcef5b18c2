"""The report's pre-relaxation section: what each relaxation run did (read from its run file)
and the effect of each prepared start (relaxed, packed) on the error and noise metrics against
the same layout started directly."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from sphcore.files.runs import read_run
from sphcore.present.report.formatting import PathLike, _num, column_formatter


def _relax_row(path: PathLike, notes: list[str], label: str) -> dict[str, Any] | None:
    try:
        run = read_run(path, snapshots=False)
    except (OSError, ValueError, KeyError) as exc:
        notes.append(f"Relaxation file {label} ({path}) could not be read: {exc}.")
        return None
    hist, attrs = run.history, run.attrs
    ke = np.asarray(hist.get("kinetic_energy", []), dtype=float)
    t = np.asarray(hist.get("time", []), dtype=float)
    out: dict[str, Any] = {"attrs": attrs}
    params = {}
    try:
        params = json.loads(attrs.get("params", "{}"))
    except (TypeError, ValueError):
        pass
    lid = _num(params.get("lid_speed")) or 1e-3
    spacing = _num(attrs.get("spacing"))
    if ke.size:
        k = int(np.nanargmax(ke))
        out.update({"time": t[-1] if t.size else None, "peak": ke[k],
                    "t_peak": t[k] if t.size > k else None, "final": ke[-1],
                    "ratio": ke[-1] / ke[k] if ke[k] > 0 else None})
    if "max_speed" in hist and len(hist["max_speed"]):
        out["speed"] = float(hist["max_speed"][-1]) / lid
    if "min_distance" in hist and len(hist["min_distance"]) and spacing:
        out["dmin"] = float(hist["min_distance"][-1]) / spacing
    out["steps"] = attrs.get("relax_steps", attrs.get("steps_done"))
    out["reason"] = attrs.get("relax_stop_reason", "–")
    out["target"] = attrs.get("ke_fraction")
    out["wall"] = attrs.get("wall_seconds")
    return out


RELAX_ROWS = (
    ("steps", "relaxation steps"),
    ("reason", "stop reason"),
    ("target", "target: final / peak kinetic energy below"),
    ("time", "relaxation time [s]"),
    ("t_peak", "time of the kinetic-energy peak [s]"),
    ("peak", "peak kinetic energy [J/m]"),
    ("final", "final kinetic energy [J/m]"),
    ("ratio", "final / peak kinetic energy"),
    ("speed", "final max speed /U"),
    ("dmin", "final min distance /Δ"),
    ("wall", "wall time [s]"),
)
EFFECT_METRICS = (
    ("common_rms_error_over_U", "field RMS error, common mask /U"),
    ("max_abs_error_over_U", "max error /U"),
    ("profile_rms_error_over_U", "centreline RMS error /U"),
    ("profile_noise_over_U", "centreline noise /U"),
    ("profile_bias_over_U", "centreline bias /U"),
)


def relaxation_section(relax_files: Mapping[str, PathLike], groups: pd.DataFrame,
                       config: Mapping[str, Any], digits: int,
                       notes: list[str]) -> dict[str, Any]:
    """What each relaxation did (one column per relaxed run, quantities as rows) and its
    effect: per scheme the relaxed and unrelaxed values of the error and noise metrics."""
    runs = {}
    for key, path in relax_files.items():
        row = _relax_row(path, notes, key)
        if row is not None:
            runs[key] = row
    run_table = None
    if runs:
        keys = list(runs)
        body = []
        for field, label in RELAX_ROWS:
            vals = [runs[k].get(field) for k in keys]
            if all(v is None for v in vals):
                continue
            f = column_formatter([v for v in vals if not isinstance(v, str)], digits)
            body.append([{"text": label, "cls": "", "title": ""}] + [
                {"text": v if isinstance(v, str) else f(v), "cls": "" if isinstance(v, str)
                 else "num", "title": ""} for v in vals])
        run_table = {"header": ["quantity"] + keys, "rows": body, "cls": "relax"}
    effect = None
    prepared = groups[groups["start"] != "layout"] if len(groups) else groups
    pairs = []
    for _, r in prepared.iterrows():
        twin = groups[(groups["scheme"] == r["scheme"])
                      & (groups["distribution"] == r["distribution"])
                      & (groups["n"] == r["n"]) & (groups["start"] == "layout")]
        if len(twin):
            pairs.append((r, twin.iloc[0]))
    if pairs:
        starts = list(dict.fromkeys(str(r["start"]) for r, _ in pairs))
        header = ["metric", "from the layout"]
        for st in starts:
            header += [st, f"{st} / layout"]
        body: list[Any] = []
        schemes = list(dict.fromkeys(str(r["scheme"]) for r, _ in pairs))
        for scheme in schemes:
            mine = [(r, t) for r, t in pairs if r["scheme"] == scheme]
            body.append({"group": f"{scheme} scheme: {mine[0][0]['distribution']}_"
                                  f"{int(mine[0][0]['n'])}"})
            for m, label in EFFECT_METRICS:
                if m not in groups:
                    continue
                base = float(mine[0][1][m])
                vals = [base] + [float(r[m]) for r, _ in mine]
                f = column_formatter(vals, digits)
                row: list[Any] = [{"text": label, "cls": "", "title": ""},
                                  {"text": f(base), "cls": "num", "title": ""}]
                for st in starts:
                    r = next((r for r, _ in mine if r["start"] == st), None)
                    if r is None:
                        row += [{"text": "–", "cls": "num", "title": ""}] * 2
                        continue
                    b = float(r[m])
                    ratio = b / base if base and math.isfinite(base) and math.isfinite(b) \
                        else math.nan
                    cls = "num" + (" best" if math.isfinite(ratio) and ratio < 1 else "")
                    row += [{"text": f(b), "cls": cls, "title": ""},
                            {"text": "", "cls": "num", "title": "", "ratio": ratio}]
                body.append(row)
        # the ratio columns: one notation per column
        rows = [r for r in body if isinstance(r, list)]
        for j in range(3, len(header), 2):
            f = column_formatter([r[j]["ratio"] for r in rows if "ratio" in r[j]], 2)
            for r in rows:
                if "ratio" in r[j]:
                    r[j]["text"] = f(r[j].pop("ratio"))
        subject = ", ".join(sorted({f"{r['distribution']}_{int(r['n'])}" for r, _ in pairs}))
        effect = {"table": {"header": header, "rows": body, "cls": "relax"},
                  "subject": subject, "starts": starts}
    block = dict(config.get("relaxation") or {})
    return {"runs": run_table, "effect": effect, "settings": block,
            "any": bool(runs or pairs), "attrs": {k: v["attrs"] for k, v in runs.items()}}
