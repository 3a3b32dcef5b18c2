"""One case's fields computed from its run file (the CaseFields of sphcore.post.case_fields),
the fields.h5 file, and the whole ``fields`` step (definitions: docs/postprocessing.md)."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from sphcore.files.runs import RunData, atomic_output, open_checked, provenance
from sphcore.post.case_fields import CaseFields
from sphcore.post.centrelines import (
    Band,
    Profile,
    _line_parts,
    band_noise,
    centreline_points,
    particle_band,
)
from sphcore.post.config import LINES, PostConfig
from sphcore.post.interpolation import (
    RefVelocity,
    cell_centred_grid,
    interpolate_velocity,
    particle_state,
    run_scales,
    select_states,
)
from sphcore.post.metrics import case_metrics
from sphcore.post.tables import profile_columns, rows_to_columns, write_columns_csv, write_json

log = logging.getLogger("sphcore")

FIELDS_FORMAT = "sphcore-fields/1"


def _case_meta(run: RunData) -> dict[str, Any]:
    a = run.attrs
    sc = run_scales(run)
    return {
        "scheme": str(a["scheme"]),
        "case_id": str(a.get("case_id", "")),
        "distribution": str(a.get("distribution", "")),
        "n": int(a["n"]),
        "seed": int(a.get("seed", 0)),
        "relaxed": bool(a.get("relaxed", False)),
        "start": str(a.get("start", "relaxed" if a.get("relaxed", False) else "layout")),
        "status": str(a.get("status", "unknown")),
        "steps": int(a.get("steps", 0)),
        "steps_done": int(a.get("steps_done", 0)),
        "dt": float(a.get("dt", math.nan)),
        "wall_seconds": float(a.get("wall_seconds", math.nan)),
        "particle_steps_per_second": float(a.get("particle_steps_per_second", math.nan)),
        "run_source_hash": str(a.get("source_hash", "")),
        **sc,
    }


def series_states(run: RunData) -> list[dict[str, Any]]:
    """Every stored state in time order, each with its ``instant`` k = 1, 2, ...: the k-th
    snapshot interval (so that runs with a different number of steps line up instant by
    instant), the final state taking the last instant; dicts as ``select_states`` gives them
    (x, v, rho [SI], time [s], step) plus ``instant``."""
    done = int(run.attrs.get("steps_done", run.attrs.get("steps", 0)))
    dt = float(run.attrs.get("dt", run.params.get("dt", math.nan)))
    snaps = [(step, s) for step, s in sorted(run.snapshots.items()) if 0 < step <= done]
    states = [{"x": s["x"], "v": s["v"], "rho": s["rho"], "time": float(s.get("time", step * dt)),
               "step": step} for step, s in snaps]
    if not states or states[-1]["step"] != done:
        states.append({"x": run.final["x"], "v": run.final["v"], "rho": run.final["rho"],
                       "time": done * dt, "step": done})
    interval = snaps[0][0] if snaps else done
    last = max(1, done // interval) if interval else 1
    by_instant: dict[int, dict[str, Any]] = {}
    for st in states:  # later states win: the final state replaces a snapshot just before it
        k = min(last, max(1, round(st["step"] / interval))) if interval else 1
        by_instant[k] = {**st, "instant": k}
    return [by_instant[k] for k in sorted(by_instant)]


def compute_case(run: RunData, ref_velocity: RefVelocity, config: PostConfig | None = None,
                 states: list[dict[str, Any]] | None = None) -> CaseFields:
    """Interpolate a run to the grid and the centrelines and compare with the reference;
    averaged over ``states`` (default: the last ``average_last`` stored states). The noise
    floor is the band's fit applied to the reference at the band's particles
    (docs/postprocessing.md, "Noise of a particle band"), the bias the RMS of the band's fit
    minus that reference (docs/postprocessing.md, "Every stored instant")."""
    cfg = config or PostConfig()
    meta = _case_meta(run)
    sc = run_scales(run)
    grid, points = cell_centred_grid(cfg.grid_n)
    if states is None:
        states = select_states(run, cfg.average_last)
    states = [particle_state(run, s) for s in states]
    line_pts = {line: centreline_points(line, cfg.profile_points) for line in LINES}
    all_pts = np.vstack([points, *line_pts.values()])
    vel = np.zeros((all_pts.shape[0], 2))
    ksum = np.zeros(all_pts.shape[0])
    for st in states:
        v_k, s_k = interpolate_velocity(st, all_pts)
        vel += v_k
        ksum += s_k
    vel /= len(states)
    ksum /= len(states)
    valid = ksum >= cfg.kernel_sum_min
    vel[~valid] = np.nan
    ref_all = np.asarray(ref_velocity(all_pts), dtype=float)
    g2 = cfg.grid_n * cfg.grid_n
    shape = (cfg.grid_n, cfg.grid_n)
    spacing = sc["spacing"] / sc["length"]

    profiles = {}
    start = g2
    for line in LINES:
        _, _, comp = _line_parts(line)
        sl = slice(start, start + cfg.profile_points)
        start += cfg.profile_points
        fx = np.vstack([st.x[: st.n_fluid] for st in states])
        fv = np.vstack([st.v[: st.n_fluid] for st in states])
        band = particle_band(fx, fv, line, spacing, cfg.band_halfwidth)
        fit = band_noise(band.coordinate, band.value, band.offset, cfg.noise_fit_degree,
                         cfg.noise_cross_degree)
        floor = bias = math.nan
        if band.coordinate.size:
            along, perp, _ = _line_parts(line)
            bpts = np.empty((band.coordinate.size, 2))
            bpts[:, along] = band.coordinate
            bpts[:, perp] = 0.5 + band.offset * spacing
            ref_band = np.asarray(ref_velocity(np.clip(bpts, 0.0, 1.0)), dtype=float)[:, comp]
            floor = band_noise(band.coordinate, ref_band, band.offset, cfg.noise_fit_degree,
                               cfg.noise_cross_degree).noise
            bias = float(np.sqrt(np.nanmean((fit.fitted - ref_band) ** 2)))
        profiles[line] = Profile(
            coordinate=line_pts[line][:, 0 if line == "v_horizontal" else 1].copy(),
            interpolated=vel[sl, comp].copy(),
            reference=ref_all[sl, comp].copy(),
            kernel_sum=ksum[sl].copy(),
            band=band,
            noise=fit.noise,
            noise_floor=floor,
            band_params=fit.n_params,
            bias=bias,
        )
    meta["averaged_steps"] = [st.step for st in states]
    meta["averaged_times_s"] = [st.time for st in states]
    return CaseFields(
        meta=meta,
        config=cfg,
        grid=grid,
        sph=vel[:g2].reshape(*shape, 2),
        ref=ref_all[:g2].reshape(*shape, 2),
        kernel_sum=ksum[:g2].reshape(shape),
        profiles=profiles,
        initial_x=run.initial_x / sc["length"],
        final_x=run.final["x"] / sc["length"],
        final_v=run.final["v"] / sc["lid_speed"],
        walls_x=run.walls_x / sc["length"],
        history={k: np.asarray(v) for k, v in run.history.items()},
    )


UNITS = {
    "grid/x_over_L": "x/L (cell centres)",
    "grid/y_over_L": "y/L (cell centres)",
    "sph/u_over_U": "u/U, SPH (Shepard) interpolation, [iy, ix], NaN where masked",
    "sph/v_over_U": "v/U, SPH interpolation",
    "sph/speed_over_U": "|u|/U, SPH interpolation",
    "sph/kernel_sum": "S = sum_j V_j W_j (dimensionless)",
    "reference/u_over_U": "u/U of the reference",
    "reference/v_over_U": "v/U of the reference",
    "reference/speed_over_U": "|u|/U of the reference",
    "error/e_abs": "| |u_SPH| - |u_ref| | / U, NaN where masked",
    "error/e_rel": "| |u_SPH| - |u_ref| | / |u_ref|, NaN where masked",
    "error/valid": "1 where S >= kernel_sum_min",
    "error/rel_valid": "1 where S >= kernel_sum_min and |u_ref| >= rel_floor U",
}


SERIES_FIELDS = ("e_abs", "e_vec", "valid")  # per stored state: series/<step:06d>/<name>


def series_grids(fields: CaseFields) -> dict[str, np.ndarray]:
    """The grid fields that the tables step needs at every instant: e_abs, the vector error
    |u_SPH - u_ref|/U (NaN where masked) and the Shepard-sum mask."""
    e_vec = np.where(fields.valid, np.linalg.norm(fields.sph - fields.ref, axis=-1), np.nan)
    return {"e_abs": fields.e_abs, "e_vec": e_vec, "valid": fields.valid.astype(np.uint8)}


def write_fields(path: str | Path, fields: CaseFields,
                 series: list[CaseFields] | None = None) -> None:
    """Write ``fields.h5`` atomically (layout: ``UNITS`` keys, profiles/<line>/..., particles/,
    history/, and per stored state series/<step:06d>/{e_abs, e_vec, valid} with attributes
    step, time_s; root attributes: format, case metadata, config JSON, provenance)."""
    with atomic_output(path) as tmp:
        with h5py.File(tmp, "w") as f:
            for state in series or []:
                g = f.create_group(f"series/{state.meta['averaged_steps'][-1]:06d}")
                g.attrs["step"] = int(state.meta["averaged_steps"][-1])
                g.attrs["time_s"] = float(state.meta["averaged_times_s"][-1])
                g.attrs["instant"] = int(state.meta["instant"])
                for name, arr in series_grids(state).items():
                    g[name] = arr
            f.attrs["format"] = FIELDS_FORMAT
            for k, v in fields.meta.items():
                f.attrs[k] = json.dumps(v) if isinstance(v, list | dict) else v
            f.attrs["meta_keys"] = json.dumps(list(fields.meta))
            f.attrs["config"] = json.dumps(fields.config.to_dict(), sort_keys=True)
            f.attrs["array_layout"] = "2-D fields are [iy, ix] on grid/x_over_L, grid/y_over_L"
            for k, v in provenance().items():
                f.attrs[k] = v
            data = {
                "grid/x_over_L": fields.grid, "grid/y_over_L": fields.grid,
                "sph/u_over_U": fields.sph[..., 0], "sph/v_over_U": fields.sph[..., 1],
                "sph/speed_over_U": fields.speed_sph, "sph/kernel_sum": fields.kernel_sum,
                "reference/u_over_U": fields.ref[..., 0],
                "reference/v_over_U": fields.ref[..., 1],
                "reference/speed_over_U": fields.speed_ref,
                "error/e_abs": fields.e_abs, "error/e_rel": fields.e_rel,
                "error/valid": fields.valid.astype(np.uint8),
                "error/rel_valid": fields.rel_valid.astype(np.uint8),
            }
            for key, arr in data.items():
                f[key] = arr
                f[key].attrs["unit"] = UNITS[key]
            for line, prof in fields.profiles.items():
                g = f.create_group(f"profiles/{line}")
                g.attrs["noise_over_U"] = prof.noise
                g.attrs["noise_floor_over_U"] = prof.noise_floor
                g.attrs["band_params"] = prof.band_params
                g.attrs["bias_over_U"] = prof.bias
                g["coordinate_over_L"] = prof.coordinate
                g["interpolated_over_U"] = prof.interpolated
                g["reference_over_U"] = prof.reference
                g["kernel_sum"] = prof.kernel_sum
                g["band/coordinate_over_L"] = prof.band.coordinate
                g["band/offset_over_spacing"] = prof.band.offset
                g["band/value_over_U"] = prof.band.value
            f["particles/initial_x_over_L"] = fields.initial_x
            f["particles/final_x_over_L"] = fields.final_x
            f["particles/final_v_over_U"] = fields.final_v
            f["particles/walls_x_over_L"] = fields.walls_x
            for k, v in fields.history.items():
                f[f"history/{k}"] = v


def read_series(path: str | Path) -> tuple[tuple[str, str], list[dict[str, Any]]]:
    """((scheme, case_id), the per-state grids of a fields.h5: [{step, time_s, instant,
    e_abs, e_vec, valid}])."""
    with open_checked(path, FIELDS_FORMAT, "fields", "fields") as (f, attrs):
        key = (str(attrs["scheme"]), str(attrs["case_id"]))
        if "series" not in f:
            return key, []
        return key, [{**{k: g.attrs[k].item() for k in ("step", "time_s", "instant")},
                      **{k: g[k][()] for k in SERIES_FIELDS}}
                     for _, g in sorted(f["series"].items())]


def read_fields(path: str | Path) -> CaseFields:
    """Read a ``fields.h5`` written by ``write_fields``."""
    with open_checked(path, FIELDS_FORMAT, "fields", "fields") as (f, attrs):
        cfg = PostConfig.from_dict(json.loads(attrs.pop("config")))
        meta = {k: attrs[k] for k in json.loads(attrs["meta_keys"])}
        for k in ("averaged_steps", "averaged_times_s"):
            if k in meta:
                meta[k] = json.loads(meta[k])
        meta["relaxed"] = bool(meta.get("relaxed", False))
        profiles = {}
        for line in f["profiles"]:
            g = f[f"profiles/{line}"]
            profiles[line] = Profile(
                coordinate=g["coordinate_over_L"][()],
                interpolated=g["interpolated_over_U"][()],
                reference=g["reference_over_U"][()],
                kernel_sum=g["kernel_sum"][()],
                band=Band(g["band/coordinate_over_L"][()], g["band/offset_over_spacing"][()],
                          g["band/value_over_U"][()]),
                noise=float(g.attrs["noise_over_U"]),
                noise_floor=float(g.attrs["noise_floor_over_U"]),
                band_params=int(g.attrs["band_params"]),
                bias=float(g.attrs.get("bias_over_U", math.nan)),
            )
        return CaseFields(
            meta=meta,
            config=cfg,
            grid=f["grid/x_over_L"][()],
            sph=np.stack([f["sph/u_over_U"][()], f["sph/v_over_U"][()]], axis=-1),
            ref=np.stack([f["reference/u_over_U"][()], f["reference/v_over_U"][()]], axis=-1),
            kernel_sum=f["sph/kernel_sum"][()],
            profiles=profiles,
            initial_x=f["particles/initial_x_over_L"][()],
            final_x=f["particles/final_x_over_L"][()],
            final_v=f["particles/final_v_over_U"][()],
            walls_x=f["particles/walls_x_over_L"][()],
            history={k: f[f"history/{k}"][()] for k in f["history"]},
        )


def process_case(run: RunData, ref_velocity: RefVelocity, config: PostConfig,
                 fields_path: str | Path, profiles_path: str | Path,
                 metrics_path: str | Path, series_path: str | Path | None = None
                 ) -> dict[str, Any]:
    """The ``fields`` step: compute, then write fields.h5, profiles.csv and metrics.json, and
    (``series_path``) the metrics of every stored state as metrics_over_time.csv. Returns the
    metrics."""
    if not run.complete:
        log.warning("%s has status %r: its metrics describe the last good state",
                    run.attrs.get("case_id"), run.attrs.get("status"))
    fields = compute_case(run, ref_velocity, config)
    metrics = case_metrics(fields)
    series = []
    states = series_states(run)
    for st in states:
        state = compute_case(run, ref_velocity, config, states=[st])
        state.meta["instant"] = st["instant"]
        series.append(state)
    if series_path is not None:
        rows = [{**case_metrics(state), "instant": state.meta["instant"],
                 "time_s": state.meta["averaged_times_s"][-1]} for state in series]
        write_columns_csv(rows_to_columns(rows), series_path)
    write_fields(fields_path, fields, series)
    write_columns_csv(profile_columns(fields), profiles_path)
    write_json(metrics, metrics_path)
    return metrics
