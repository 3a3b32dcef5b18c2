"""Report section 2, the setup: the study matrix, the configuration blocks with units and
meanings, the scheme parameters and the time-step limits per resolution."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from ..params import SchemeParams
from .formatting import _block, _status_ok, cell, table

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
    from ..schemes.paper import timestep_limits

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
