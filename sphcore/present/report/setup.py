"""Report setup: the study in one paragraph, each scheme described in a few lines with its
parameter values, the per-scheme time-step table, and the annotated configuration (appendix)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from sphcore.present.report.formatting import _block, _status_ok, column_formatter, fmt


def scheme_params(config: Mapping[str, Any], scheme: str):
    """The parameter set of ``scheme`` from the configuration (physics + numerics.<scheme>),
    its defaults when the configuration does not give the blocks."""
    from sphcore.schemes import PARAMS_BY_SCHEME
    from sphcore.study.config import scheme_params as study_params

    try:
        return study_params(dict(config), scheme)
    except (KeyError, TypeError, ValueError):
        block = {**_block(config, "physics"),
                 **{k: (None if v == "auto" else v)
                    for k, v in _block(_block(config, "numerics"), scheme).items()}}
        cls = PARAMS_BY_SCHEME[scheme]
        known = set(cls.__dataclass_fields__)
        return cls(**{k: v for k, v in block.items() if k in known})


def _source(scheme: str) -> str:
    from sphcore.schemes import REGISTRY

    return REGISTRY[scheme].source if scheme in REGISTRY else ""


def _scheme_module(scheme: str):
    from sphcore.schemes import get_scheme

    return get_scheme(scheme)


def scheme_descriptions(config: Mapping[str, Any], schemes: Sequence[str],
                        digits: int = 4) -> list[dict[str, Any]]:
    """Per scheme: its title, where it is defined, and a few lines with the values used."""
    out = []
    for s in schemes:
        try:
            p = scheme_params(config, s)
        except (KeyError, TypeError, ValueError) as exc:
            out.append({"scheme": s, "source": _source(s),
                        "lines": [f"parameters not available ({exc})"]})
            continue
        lines = _scheme_module(s).describe(p, lambda v: fmt(v, digits))
        out.append({"scheme": s, "source": _source(s),
                    "lines": [{"key": k, "text": t} for k, t in lines]})
    return out


def timestep_section(config: Mapping[str, Any], schemes: Sequence[str],
                     resolutions: Sequence[int], digits: int = 3) -> dict[str, Any]:
    """Per scheme and resolution: c, dt, steps, each stability limit's dt/limit (> 1 red,
    > 0.5 amber), and ``viscous_ratio`` {scheme: {n: dt/viscous limit}} for the text; one
    number notation per column."""
    raw: list[Any] = []
    ratios: dict[str, dict[int, float]] = {}
    notes = []
    limit_names = ["viscous", "acoustic", "wall_force"]
    for s in schemes:
        try:
            p = scheme_params(config, s)
            mod = _scheme_module(s)
        except (KeyError, TypeError, ValueError) as exc:
            notes.append(f"time-step limits of {s} not computed: {exc}")
            continue
        raw.append({"group": f"{s} scheme"})
        ratios[s] = {}
        for n in resolutions:
            limits = mod.timestep_limits(p, int(n))
            dt = mod.resolved_dt(p, int(n))
            steps = mod.resolved_steps(p, int(n))
            c = mod.sound_speed(p, int(n))
            row = [int(n), c / p.lid_speed, dt, int(steps), dt * steps,
                   limits.get("viscous", math.nan)]
            for name in limit_names:
                lim = limits.get(name)
                row.append(None if lim is None else (dt / lim if lim > 0 else math.inf))
            ratios[s][int(n)] = row[6] if row[6] is not None else math.nan
            raw.append(row)
    body = [r for r in raw if isinstance(r, list)]
    fmts = [column_formatter([r[j] for r in body if r[j] is not None],
                             2 if j >= 6 else digits)
            for j in range(len(body[0]))] if body else []
    rows: list[Any] = []
    for r in raw:
        if not isinstance(r, list):
            rows.append(r)
            continue
        out = [{"text": f"{r[0]}²", "cls": "num", "title": ""}]
        for j in range(1, len(r)):
            if r[j] is None:
                out.append({"text": "–", "cls": "num muted", "title": "no such limit"})
                continue
            cls = "num"
            if j >= 6:
                cls += " bad" if r[j] > 1 + 1e-9 else (" warn" if r[j] > 0.5 else "")
            out.append({"text": fmts[j](r[j]), "cls": cls, "title": ""})
        rows.append(out)
    header = ["n", "sound speed c /U", "dt [s]", "steps", "t_end [s]",
              "viscous limit 0.125h²/ν [s]", "dt / viscous limit", "dt / acoustic limit",
              "dt / wall-force limit"]
    return {"table": {"header": header, "rows": rows, "cls": "timestep"} if body else None,
            "note": "; ".join(notes), "viscous_ratio": ratios}


def study_summary(config: Mapping[str, Any], metrics: pd.DataFrame,
                  schemes: Sequence[str]) -> dict[str, Any]:
    """The study in numbers: runs per scheme, layouts, resolutions, seeds, relaxed twins and
    which runs did not complete."""
    study = _block(config, "study")
    dists = list(study.get("distributions") or
                 list(dict.fromkeys(metrics.get("distribution", pd.Series()).dropna())))
    res = [int(n) for n in (study.get("resolutions") or
                            sorted(metrics.get("n", pd.Series()).dropna().unique()))]
    seeds = list(study.get("seeds") or sorted(metrics.get("seed", pd.Series([1])).unique()))
    ok = _status_ok(metrics)
    failed = [f"{r.get('scheme', '')}/{r['case_id']} ({r['status']})"
              for (_, r), good in zip(metrics.iterrows(), ok, strict=True) if not good]
    relaxed = metrics[metrics["relaxed"].map(lambda v: str(v).lower() in ("true", "1"))] \
        if "relaxed" in metrics else metrics.iloc[0:0]
    per_scheme = {s: int((metrics["scheme"] == s).sum()) for s in schemes}
    twins = sorted({str(c) for c in metrics.get("case_id", pd.Series(dtype=str))
                    if str(c).endswith(("_relaxed", "_packed"))})
    phys = _block(config, "physics")
    units = {"length": "m", "lid_speed": "m/s", "rho0": "kg/m³", "eta": "Pa s"}
    physics_text = {k: f"{fmt(phys[k])} {u}" if k in phys else "–" for k, u in units.items()}
    try:
        physics_text["re"] = fmt(phys["rho0"] * phys["lid_speed"] * phys["length"]
                                 / phys["eta"], 3)
    except (KeyError, TypeError, ZeroDivisionError):
        physics_text["re"] = "–"
    names = {"regular": "regular", "pseudorandom": "pseudo-random", "random": "random"}
    return {
        "distributions": dists, "layouts": [names.get(d, d) for d in dists],
        "resolutions": res, "seeds": seeds,
        "n_runs": len(metrics), "per_scheme": per_scheme,
        "relaxed_ids": sorted(set(relaxed["case_id"].astype(str))) if len(relaxed) else [],
        "twin_ids": twins,
        "failed": failed,
        "physics": phys, "physics_text": physics_text,
    }


def _schema_descriptions(schema: Mapping[str, Any] | None) -> dict[tuple[str, ...], str]:
    out: dict[tuple[str, ...], str] = {}

    def walk(node: Mapping[str, Any], path: tuple[str, ...]) -> None:
        for key, sub in (node.get("properties") or {}).items():
            if not isinstance(sub, Mapping):
                continue
            if sub.get("description"):
                out[(*path, key)] = " ".join(str(sub["description"]).split())
            walk(sub, (*path, key))
    if schema:
        walk(schema, ())
    return out


def annotated_yaml(config: Mapping[str, Any], schema: Mapping[str, Any] | None) -> str:
    """The configuration as YAML, each key followed by its schema description as a comment:
    the configuration printed once, with the meaning of every value."""
    import yaml

    desc = _schema_descriptions(schema)
    lines: list[str] = []

    def scalar(v: Any) -> str:
        text = yaml.safe_dump(json.loads(json.dumps(v, default=str)), default_flow_style=True,
                              width=10_000).strip()
        return text.removesuffix("...").strip()

    def emit(node: Mapping[str, Any], path: tuple[str, ...], indent: int) -> None:
        for key, value in node.items():
            p = (*path, str(key))
            comment = f"  # {desc[p]}" if p in desc else ""
            pad = "  " * indent
            if isinstance(value, Mapping) and value:
                lines.append(f"{pad}{key}:{comment}")
                emit(value, p, indent + 1)
            else:
                lines.append(f"{pad}{key}: {scalar(value)}{comment}")
    emit(config, (), 0)
    return "\n".join(lines) + "\n"
