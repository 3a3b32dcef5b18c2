"""Per-case metrics, history curves, the metrics table (read, sorted, summarised over seeds)
and the convergence slope (definitions: docs/postprocessing.md, Metrics)."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sphcore.params import DISTRIBUTIONS
from sphcore.post.case_fields import CaseFields
from sphcore.post.config import ID_COLUMNS
from sphcore.post.point_pairs import min_pair_distance
from sphcore.schemes import SCHEME_NAMES

if TYPE_CHECKING:
    import pandas as pd



def _rms(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def _nanmax(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else math.nan


def history_curve(history: Mapping[str, np.ndarray], length: float, lid_speed: float,
                  rho0: float) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic-energy history for the figures: (t [s], E_k / (rho0 U^2 L^2 / 2)) from a run
    history (time [s], kinetic_energy [J/m]), time in seconds as every instant the report
    quotes; empty arrays when the history has no energy."""
    ke = np.asarray(history.get("kinetic_energy", []), dtype=float)
    t = np.asarray(history.get("time", np.arange(ke.size)), dtype=float)
    return t, ke / (0.5 * rho0 * lid_speed**2 * length**2)


def rms_speed_over_U(kinetic_energy: np.ndarray, particle_mass: float, n_fluid: int,
                     lid_speed: float) -> np.ndarray:
    """The fluid's RMS speed / U from its kinetic energy [J/m] (n_fluid particles of one mass
    [kg/m], E = m sum |v|^2 / 2, so v_rms = sqrt(2 E / (m n_fluid)))."""
    ke = np.asarray(kinetic_energy, dtype=float)
    return np.sqrt(2.0 * ke / (particle_mass * n_fluid)) / lid_speed


def case_history_curve(fields: CaseFields) -> tuple[np.ndarray, np.ndarray]:
    """``history_curve`` of a case."""
    m = fields.meta
    return history_curve(fields.history, m["length"], m["lid_speed"], m["rho0"])


def kinetic_energy_window(time: np.ndarray, energy: np.ndarray, fraction: float = 0.1
                          ) -> tuple[float, float]:
    """(drift, relative std) of the energy over the entries with t >= (1 - fraction) t_end:
    drift = (E_end - E_first) / E_end, relative std = std / mean (both dimensionless;
    docs/postprocessing.md, "Metrics")."""
    time = np.asarray(time, dtype=float)
    energy = np.asarray(energy, dtype=float)
    ok = np.isfinite(time) & np.isfinite(energy)
    time, energy = time[ok], energy[ok]
    if time.size < 2:
        return math.nan, math.nan
    window = energy[time >= (1.0 - fraction) * time[-1]]
    if window.size < 2 or window[-1] == 0:
        return math.nan, math.nan
    mean = float(window.mean())
    return float((window[-1] - window[0]) / window[-1]), \
        (float(window.std() / mean) if mean else math.nan)


def kinetic_energy_change(time: np.ndarray, energy: np.ndarray, fraction: float) -> float:
    """(KE(end) - KE(end - fraction * t_end)) / KE(end): how much the kinetic energy still
    changed over the last ``fraction`` of the run (NaN without a history;
    docs/postprocessing.md, "Steadiness")."""
    time, energy = np.asarray(time, dtype=float), np.asarray(energy, dtype=float)
    ok = np.isfinite(time) & np.isfinite(energy)
    if ok.sum() < 2 or energy[ok][-1] == 0:
        return math.nan
    t, e = time[ok], energy[ok]
    k = int(np.argmin(np.abs(t - (1.0 - fraction) * t[-1])))
    return float((e[-1] - e[k]) / e[-1])


def case_metrics(fields: CaseFields) -> dict[str, Any]:
    """The per-case metrics (docs/postprocessing.md defines each one: "Metrics", and the
    per-instant ones in "Every stored instant")."""
    m = fields.meta
    out: dict[str, Any] = {k: m[k] for k in ID_COLUMNS}
    e_abs = fields.e_abs
    out["rms_abs_error_over_U"] = _rms(e_abs)
    out["l1_abs_error_over_U"] = float(np.nanmean(np.abs(e_abs))) if np.isfinite(e_abs).any() \
        else math.nan
    out["max_abs_error_over_U"] = _nanmax(e_abs)
    out["rms_rel_error"] = _rms(fields.e_rel)
    vec = np.where(fields.valid, np.linalg.norm(fields.sph - fields.ref, axis=-1), np.nan)
    out["rms_vector_error_over_U"] = _rms(vec)
    out["masked_fraction"] = float(1.0 - fields.valid.mean())
    errors, noises, floors, biases = [], [], [], []
    for line, prof in fields.profiles.items():
        diff = (prof.interpolated - prof.reference)[1:-1]
        out[f"{line}_rms_error_over_U"] = _rms(diff)
        out[f"{line}_noise_over_U"] = prof.noise
        out[f"{line}_noise_floor_over_U"] = prof.noise_floor
        out[f"{line}_band_points"] = int(prof.band.value.size)
        out[f"{line}_noise_params"] = int(prof.band_params)
        out[f"{line}_bias_over_U"] = prof.bias
        errors.append(out[f"{line}_rms_error_over_U"])
        noises.append(prof.noise)
        floors.append(prof.noise_floor)
        biases.append(prof.bias)
    out["profile_rms_error_over_U"] = float(np.mean(errors))
    out["profile_noise_over_U"] = float(np.mean(noises))
    out["profile_noise_floor_over_U"] = float(np.mean(floors))
    out["profile_bias_over_U"] = float(np.mean(biases))
    hist = fields.history
    length, speed, rho0 = m["length"], m["lid_speed"], m["rho0"]
    ke = np.asarray(hist.get("kinetic_energy", []), dtype=float)
    t = np.asarray(hist.get("time", np.arange(ke.size)), dtype=float)
    ke_end = float(ke[-1]) if ke.size else math.nan
    out["final_kinetic_energy_J_per_m"] = ke_end
    out["final_kinetic_energy_over_KE_lid"] = ke_end / (0.5 * rho0 * speed**2 * length**2)
    out["kinetic_energy_change_last_third"] = kinetic_energy_change(t, ke, 1.0 / 3.0)
    drift, relstd = kinetic_energy_window(t, ke)
    out["kinetic_energy_drift_last10pct"] = drift
    out["kinetic_energy_relstd_last10pct"] = relstd
    out["max_speed_over_U"] = _nanmax(np.hypot(fields.final_v[:, 0], fields.final_v[:, 1]))
    spacing_over_L = m["spacing"] / length
    out["min_distance_over_spacing"] = min_pair_distance(fields.final_x) / spacing_over_L
    dmin = np.asarray(hist.get("min_distance", []), dtype=float)
    dmin = dmin[np.isfinite(dmin)]
    out["history_min_distance_over_spacing"] = float(dmin.min()) / m["spacing"] \
        if dmin.size else math.nan
    out["final_time_s"] = m["steps_done"] * m["dt"]
    out["averaged_states"] = len(m["averaged_steps"])
    out["steps_done"] = m["steps_done"]
    out["wall_seconds"] = m["wall_seconds"]
    out["particle_steps_per_second"] = m["particle_steps_per_second"]
    out["status"] = m["status"]
    return out


def read_metrics(paths: Iterable[str | Path]) -> pd.DataFrame:
    """metrics.json files -> one row per case (null -> NaN), sorted like the paper's grid."""
    import pandas as pd

    rows = []
    for p in paths:
        with open(p) as fh:
            rows.append({k: (math.nan if v is None else v) for k, v in json.load(fh).items()})
    return sort_cases(pd.DataFrame(rows))


def sort_cases(df: pd.DataFrame) -> pd.DataFrame:
    """Sort rows by scheme (as registered), distribution (regular, pseudorandom, random), n,
    relaxed, seed."""
    if df.empty:
        return df
    order = {d: i for i, d in enumerate(DISTRIBUTIONS)}
    key = df["distribution"].map(lambda d: order.get(d, len(order)))
    schemes = {s: i for i, s in enumerate(SCHEME_NAMES)}
    skey = df["scheme"].map(lambda s: schemes.get(s, len(schemes))) if "scheme" in df else 0
    df = df.assign(_k=key, _s=skey).sort_values(["_s", "_k", "n", "relaxed", "seed"],
                                                  kind="stable")
    df = df.drop(columns=["_k", "_s"])
    return df.reset_index(drop=True)


def loglog_slope(n: Sequence[float], error: Sequence[float]) -> float:
    """Least-squares slope of log(error) against log(n) over finite positive pairs (NaN if
    fewer than two)."""
    n = np.asarray(n, dtype=float)
    e = np.asarray(error, dtype=float)
    ok = np.isfinite(n) & np.isfinite(e) & (n > 0) & (e > 0)
    if np.unique(n[ok]).size < 2:
        return math.nan
    return float(np.polyfit(np.log(n[ok]), np.log(e[ok]), 1)[0])
