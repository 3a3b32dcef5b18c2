"""Postprocessing of cavity runs: SPH interpolation, error fields, centreline profiles, metrics,
and the check of the paper's conclusions ("claims") against the metrics.

Everything this module returns is non-dimensional: lengths in units of the cavity side L
(x/L, y/L in [0, 1]), velocities in units of the lid speed U. The reference is any callable
``ref_velocity(points) -> (M, 2)`` taking (M, 2) points in x/L, y/L and returning u/U, v/U
(e.g. ``sphcore.reference.load_reference(path).velocity``).

Interpolation (reproduce a number by hand)
------------------------------------------
A velocity at a point x is the Shepard-normalised kernel sum over fluid AND wall particles

    u(x) = sum_j V_j u_j W(|x - x_j|, h) / S(x),     S(x) = sum_j V_j W(|x - x_j|, h),

with the run's cubic spline W (``sphcore.kernels.cubic_w``, support 2h, h = the run's
``h`` attribute), V_j = m_j / rho_j for fluid particles (m = the run's ``particle_mass``,
rho_j the particle's density of the state) and V_j = m / rho0 for wall particles, which carry
their prescribed velocities (lid row at U, the other walls at rest). S is dimensionless (about 1
inside a regular lattice). Points with S < ``kernel_sum_min`` (default 0.5) are masked
(NaN): too few particles to support an estimate there. Neighbours come from a k-d tree
(``scipy.spatial.cKDTree``), all pairs closer than 2h.

* Field grid: ``grid_n`` x ``grid_n`` cell-centred points x/L = (i + 1/2)/grid_n,
  i = 0..grid_n-1 (likewise y). 2-D arrays are indexed ``[iy, ix]`` (rows = y).
* Time averaging: with ``average_last`` = k > 1 the velocity fields and kernel sums
  interpolated from the last k stored states (snapshots, the final state always being the
  last) are averaged on the grid, and the particle bands below pool the particles of all k
  states. k = 1 uses the final state only.

Errors on the grid
------------------
e_abs = | |u_SPH| - |u_ref| | / U, e_rel = | |u_SPH| - |u_ref| | / |u_ref|, the latter masked
where |u_ref| < ``rel_floor`` U (default 0.01, near the vortex centre and in the corner eddies).
Both are NaN where S < ``kernel_sum_min``. Shepard interpolation is only zeroth-order
consistent, so a disordered layout adds an interpolation error of order Delta |grad u| even when
every particle carries the exact velocity (measured: rms e_abs 4e-4 U for a regular 40^2
lattice, 5e-3 U for a random one; see tests/test_analysis.py).

Centreline profiles
-------------------
``v_horizontal``: v/U along y = L/2 as a function of x/L; ``u_vertical``: u/U along x = L/2 as
a function of y/L. Each is (a) interpolated at ``profile_points`` equally spaced points including
both walls, and (b) the raw values of the fluid particles whose perpendicular distance from the
line is at most ``band_halfwidth`` * Delta, Delta = L/n (inclusive, with a 1e-9 Delta tolerance:
for even n the two lattice rows next to the centre line sit exactly at Delta/2 from it).

Noise of a particle band (the scatter the paper's Figures 4-5 show)
-------------------------------------------------------------------
The band values are fitted by least squares with a smooth model in the along-line coordinate s
(mapped to [-1, 1]) and the perpendicular offset t = (distance from the line) / Delta:

    value ~ sum_{k<=D} a_k P_k(s) + t * sum_{k<=C} b_k P_k(s),

P_k the Legendre polynomials, D = ``noise_fit_degree`` (8), C = ``noise_cross_degree`` (4; the
t-term absorbs the real variation of the velocity across the band, so that two lattice rows
either side of the line do not count as noise). The noise is the residual standard deviation
sqrt(SSR / (N - p)), N band particles, p = D + 1 + C + 1 fitted coefficients. A band with
N - p < 3 (coarse or tiny runs) is fitted with a smaller model (C lowered first, then D) and
``{line}_noise_params`` records p. The same fit applied to the reference velocity sampled at
the same particle positions gives ``*_noise_floor_over_U``, the part of the number due to the
model alone (below 2e-3 U for n >= 20 with the Stokes reference).

Metrics (``case_metrics``; all dimensionless unless the name carries a unit)
----------------------------------------------------------------------------
``rms_abs_error_over_U`` / ``max_abs_error_over_U``: RMS / max of e_abs over unmasked grid
points; ``rms_rel_error``: RMS of e_rel over its unmasked points; ``rms_vector_error_over_U``:
RMS of |u_SPH - u_ref| / U; ``{line}_rms_error_over_U``: RMS of (interpolated - reference)
over the unmasked interior profile points (the two wall points, where the value is prescribed,
are excluded); ``{line}_noise_over_U``, ``{line}_noise_floor_over_U``, ``{line}_band_points``,
``{line}_noise_params``;
``profile_noise_over_U`` / ``profile_rms_error_over_U``: the mean over the two lines;
``final_kinetic_energy_J_per_m`` (history, per unit depth) and
``final_kinetic_energy_over_KE_lid`` (divided by rho0 U^2 L^2 / 2);
``kinetic_energy_drift_last10pct``: (E_end - E_start) / E_end over the history entries with
t >= 0.9 t_end; ``kinetic_energy_relstd_last10pct``: their std / mean; ``max_speed_over_U``:
max fluid |v| / U of the final state; ``min_distance_over_spacing``: smallest fluid-fluid
distance of the final state / Delta; ``history_min_distance_over_spacing``: the smallest over
the history; ``masked_fraction`` of grid points; ``final_time_s``; ``averaged_states``;
``steps_done``, ``wall_seconds``, ``particle_steps_per_second`` (the run's own timing),
``status``.

Claims (``evaluate_claims``)
----------------------------
Each of the paper's conclusions is a set of comparisons between group means over seeds
(groups: distribution, n, relaxed). "a exceeds r b" is decided by d = mean_a - r mean_b and the
spread s = sqrt(std_a^2 + (r std_b)^2) (0 with one seed): yes if d > s, no if d < -s (or d <= 0
when s = 0), otherwise undecided. A claim is "reproduced" when all its comparisons say yes,
"not reproduced" when any says no, "inconclusive" otherwise or when a needed case is missing
or did not complete. Thresholds are configuration keys (``claim_*``); see ``PostConfig``.
Error = ``rms_abs_error_over_U``, noise = ``profile_noise_over_U``; claims 1, 2 and 6 use the
resolutions n >= ``claim_min_n`` (the paper discards 20^2 when drawing conclusions):
1. noise(pseudorandom), noise(random) > order_ratio * noise(regular) at each such n;
2. noise(random) > order_ratio * noise(regular), noise(pseudorandom) at each such n;
3. error(d, 20) > clear_ratio * error(d, 40) for every distribution d;
4. error(d, 80) > worse_ratio * error(d, 60) for every d, and the ratio of random the largest;
5. relaxed random_60 > (1 - improvement) * unrelaxed random_60, for error and for noise;
6. the lowest error and the lowest noise both belong to regular with n >= ``claim_fine_n``
   (compared with the best other case, margin beyond the spread).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pandas as pd
from numpy.polynomial import legendre
from scipy.spatial import cKDTree

from .io import RunData, atomic_output, open_checked, provenance
from .kernels import SUPPORT, cubic_w_array

log = logging.getLogger("sphcore")

RefVelocity = Callable[[np.ndarray], np.ndarray]

FIELDS_FORMAT = "sphcore-fields/1"
LINES = ("v_horizontal", "u_vertical")
DISTRIBUTIONS = ("regular", "pseudorandom", "random")
ID_COLUMNS = ("case_id", "distribution", "n", "seed", "relaxed")
PROFILE_COLUMNS = (*ID_COLUMNS, "line", "coordinate_over_L", "value_over_U", "source")
# Inclusive band edge: lattice rows at exactly Delta/2 from the line must not fall out by
# round-off.
_BAND_TOL = 1e-9


# --------------------------------------------------------------------------------------------
# configuration


@dataclass(frozen=True)
class PostConfig:
    """The ``postprocessing`` block of the study configuration (all dimensionless)."""

    grid_n: int = 50  # interpolation grid points per side (cell-centred)
    average_last: int = 1  # average the last k stored states (1 = final state only)
    rel_floor: float = 0.01  # e_rel masked where |u_ref| < rel_floor U
    kernel_sum_min: float = 0.5  # mask points whose Shepard denominator S is below this
    band_halfwidth: float = 0.5  # particle band half-width around a centreline, units L/n
    profile_points: int = 101  # interpolated centreline points, walls included
    noise_fit_degree: int = 8  # D: Legendre degree along the line of the noise fit
    noise_cross_degree: int = 4  # C: degree of the across-band (offset) term of the fit
    dpi: int = 200  # PNG resolution of the figures
    claim_min_n: int = 40  # resolutions below are "too coarse" and left out of claims 1, 2, 6
    claim_fine_n: int = 60  # "fine" in claim 6 means n >= this
    claim_order_ratio: float = 1.0  # "noisier" (claims 1, 2): noise ratio must exceed this
    claim_clear_ratio: float = 1.2  # "clearly larger" (claim 3): error ratio must exceed this
    claim_worse_ratio: float = 1.05  # "lowers quality" (claim 4): error ratio must exceed this
    claim_improvement: float = 0.10  # "no improvement" (claim 5): not lower by more than this

    def __post_init__(self) -> None:
        ints = {"grid_n": 2, "average_last": 1, "profile_points": 3, "noise_fit_degree": 0,
                "noise_cross_degree": -1, "dpi": 50, "claim_min_n": 1, "claim_fine_n": 1}
        for name, low in ints.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ValueError(f"postprocessing key '{name}' must be an integer >= {low}, "
                                 f"got {value!r}")
        positive = ("rel_floor", "kernel_sum_min", "band_halfwidth", "claim_order_ratio",
                    "claim_clear_ratio", "claim_worse_ratio")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"postprocessing key '{name}' must be a positive number, "
                                 f"got {value!r}")
        if not 0 <= self.claim_improvement < 1:
            raise ValueError("postprocessing key 'claim_improvement' must be in [0, 1), got "
                             f"{self.claim_improvement!r}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any] | None) -> PostConfig:
        """Build from a mapping (e.g. ``config["postprocessing"]``); unknown keys are errors."""
        values = dict(values or {})
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown postprocessing key(s) {unknown}; known keys: "
                             f"{sorted(known)}")
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


# Keys each workflow step depends on (so that e.g. changing dpi does not redo the fields).
FIELDS_KEYS = ("grid_n", "average_last", "rel_floor", "kernel_sum_min", "band_halfwidth",
               "profile_points", "noise_fit_degree", "noise_cross_degree")
CLAIM_KEYS = ("claim_min_n", "claim_fine_n", "claim_order_ratio", "claim_clear_ratio",
              "claim_worse_ratio", "claim_improvement")
FIGURE_KEYS = ("dpi",)


def config_subset(values: Mapping[str, Any] | None, keys: Iterable[str]) -> dict[str, Any]:
    """The entries of a postprocessing block that one step uses (unknown keys are kept, so
    that ``PostConfig.from_dict`` still reports them)."""
    keys = set(keys)
    known = {f.name for f in dataclasses.fields(PostConfig)}
    return {k: v for k, v in dict(values or {}).items() if k in keys or k not in known}


# --------------------------------------------------------------------------------------------
# interpolation


def cell_centred_grid(grid_n: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centred coordinates c = (i + 1/2)/grid_n (grid_n,) and the (grid_n^2, 2) points
    (x/L, y/L), x fastest, so ``values.reshape(grid_n, grid_n)`` is indexed [iy, ix]."""
    c = (np.arange(grid_n) + 0.5) / grid_n
    xx, yy = np.meshgrid(c, c, indexing="xy")
    return c, np.column_stack([xx.ravel(), yy.ravel()])


def shepard_interpolate(x: np.ndarray, values: np.ndarray, volume: np.ndarray, h: float,
                        points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shepard-normalised SPH interpolation.

    x (M, 2) particle positions and points (P, 2) in the same length unit as h; values (M,) or
    (M, k); volume (M,) in that unit squared. Returns the interpolated values (P,) or (P, k)
    (NaN where no particle lies within 2h) and the kernel sum S (P,) = sum_j V_j W_j
    (dimensionless).
    """
    x = np.asarray(x, dtype=float)
    points = np.atleast_2d(np.asarray(points, dtype=float))
    vals = np.asarray(values, dtype=float)
    flat = vals.ndim == 1
    vals2 = vals[:, None] if flat else vals
    if x.shape[0] != vals2.shape[0] or x.shape[0] != np.shape(volume)[0]:
        raise ValueError("x, values and volume must have the same number of particles")
    tree_points = cKDTree(points)
    tree_particles = cKDTree(x)
    pairs = tree_points.sparse_distance_matrix(tree_particles, SUPPORT * h,
                                               output_type="ndarray")
    rows, cols = pairs["i"].astype(np.intp), pairs["j"].astype(np.intp)
    w = cubic_w_array(np.ascontiguousarray(pairs["v"], dtype=np.float64), float(h))
    vw = np.asarray(volume, dtype=float)[cols] * w
    npts = points.shape[0]
    ksum = np.bincount(rows, weights=vw, minlength=npts)
    out = np.empty((npts, vals2.shape[1]))
    for k in range(vals2.shape[1]):
        out[:, k] = np.bincount(rows, weights=vw * vals2[cols, k], minlength=npts)
    with np.errstate(invalid="ignore", divide="ignore"):
        out /= ksum[:, None]
    out[ksum <= 0] = np.nan
    return (out[:, 0] if flat else out), ksum


@dataclass
class ParticleState:
    """Fluid and wall particles of one stored state, non-dimensional: positions x/L (M, 2),
    velocities u/U (M, 2), volumes V/L^2 (M,), smoothing length h/L; fluid first."""

    x: np.ndarray
    v: np.ndarray
    volume: np.ndarray
    h: float
    n_fluid: int
    time: float  # [s]
    step: int


def run_scales(run: RunData) -> dict[str, float]:
    """L [m], U [m/s], rho0 [kg/m^3], Delta = L/n [m], h [m] and particle mass [kg/m] of a run."""
    params = run.params
    length = float(params["length"])
    n = int(run.attrs["n"])
    spacing = float(run.attrs.get("spacing", length / n))
    return {
        "length": length,
        "lid_speed": float(params["lid_speed"]),
        "rho0": float(params["rho0"]),
        "spacing": spacing,
        "h": float(run.attrs.get("h", params.get("h_factor", 1.0) * spacing)),
        "mass": float(run.attrs.get("particle_mass", params["rho0"] * spacing**2)),
    }


def select_states(run: RunData, average_last: int = 1) -> list[dict[str, Any]]:
    """The last ``average_last`` stored states, oldest first, each a dict with x, v, rho [SI],
    time [s] and step. The final state is always the last one (a snapshot at the final step is
    the same state and is not counted twice)."""
    done = int(run.attrs.get("steps_done", run.attrs.get("steps", 0)))
    dt = float(run.attrs.get("dt", run.params.get("dt", math.nan)))
    final = {"x": run.final["x"], "v": run.final["v"], "rho": run.final["rho"],
             "time": done * dt, "step": done}
    earlier = [(step, snap) for step, snap in sorted(run.snapshots.items()) if step < done]
    keep = earlier[len(earlier) - (average_last - 1):] if average_last > 1 else []
    states = [{"x": s["x"], "v": s["v"], "rho": s["rho"],
               "time": float(s.get("time", step * dt)), "step": step} for step, s in keep]
    if len(states) + 1 < average_last:
        log.warning("%s: %d states requested for averaging, only %d stored",
                    run.attrs.get("case_id", "?"), average_last, len(states) + 1)
    return [*states, final]


def particle_state(run: RunData, state: Mapping[str, Any]) -> ParticleState:
    """Fluid particles of ``state`` plus the run's walls, scaled by L and U (see the module
    docstring: fluid V = m/rho, wall V = m/rho0)."""
    sc = run_scales(run)
    length, speed = sc["length"], sc["lid_speed"]
    fluid_vol = sc["mass"] / np.asarray(state["rho"], dtype=float)
    wall_vol = np.full(run.walls_x.shape[0], sc["mass"] / sc["rho0"])
    return ParticleState(
        x=np.vstack([state["x"], run.walls_x]) / length,
        v=np.vstack([state["v"], run.walls_v]) / speed,
        volume=np.concatenate([fluid_vol, wall_vol]) / length**2,
        h=sc["h"] / length,
        n_fluid=int(np.shape(state["x"])[0]),
        time=float(state["time"]),
        step=int(state["step"]),
    )


def interpolate_velocity(state: ParticleState, points: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Velocity u/U, v/U (P, 2) at points (P, 2) in x/L, y/L, and the kernel sum S (P,)."""
    ok = np.isfinite(state.x).all(axis=1) & np.isfinite(state.v).all(axis=1) \
        & np.isfinite(state.volume)
    # A non-finite particle (only possible in a diverged run) would poison its neighbours.
    return shepard_interpolate(state.x[ok], state.v[ok], state.volume[ok], state.h, points)


def reference_grid(ref_velocity: RefVelocity, grid_n: int = 100
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reference on a cell-centred grid: (grid (G,), u/U (G, G), v/U (G, G)) [iy, ix]."""
    grid, points = cell_centred_grid(grid_n)
    vel = np.asarray(ref_velocity(points), dtype=float)
    return grid, vel[:, 0].reshape(grid_n, grid_n), vel[:, 1].reshape(grid_n, grid_n)


def centreline_points(line: str, n_points: int) -> np.ndarray:
    """(n_points, 2) points x/L, y/L along a centreline, walls included (coordinate 0..1)."""
    s = np.linspace(0.0, 1.0, n_points)
    half = np.full_like(s, 0.5)
    if line == "v_horizontal":
        return np.column_stack([s, half])
    if line == "u_vertical":
        return np.column_stack([half, s])
    raise ValueError(f"unknown centreline {line!r}; expected one of {LINES}")


def _line_parts(line: str) -> tuple[int, int, int]:
    """(along-line axis, perpendicular axis, velocity component) of a centreline."""
    if line == "v_horizontal":
        return 0, 1, 1
    if line == "u_vertical":
        return 1, 0, 0
    raise ValueError(f"unknown centreline {line!r}; expected one of {LINES}")


@dataclass
class Band:
    """Raw fluid-particle values near a centreline: coordinate along it (x/L or y/L), offset
    from it in units of Delta, value (v/U or u/U)."""

    coordinate: np.ndarray
    offset: np.ndarray
    value: np.ndarray


def particle_band(x: np.ndarray, v: np.ndarray, line: str, spacing: float,
                  halfwidth: float = 0.5) -> Band:
    """Fluid particles within ``halfwidth`` * spacing of a centreline (inclusive).

    x (N, 2) in x/L, y/L; v (N, 2) in u/U, v/U; spacing = Delta/L = 1/n.
    """
    along, perp, comp = _line_parts(line)
    offset = (x[:, perp] - 0.5) / spacing
    keep = (np.abs(offset) <= halfwidth * (1.0 + _BAND_TOL)) & np.isfinite(v[:, comp])
    order = np.argsort(x[keep, along], kind="stable")
    return Band(coordinate=x[keep, along][order], offset=offset[keep][order],
                value=v[keep, comp][order])


@dataclass
class NoiseFit:
    """Residual standard deviation of a band around its smooth fit (see the module docstring)."""

    noise: float
    n_points: int
    n_params: int
    fitted: np.ndarray = field(repr=False)


def band_noise(coordinate: np.ndarray, value: np.ndarray, offset: np.ndarray | None = None,
               degree: int = 8, cross_degree: int = 4) -> NoiseFit:
    """Noise of a particle band: sqrt(SSR / (N - p)) of the least-squares fit
    sum_k a_k P_k(s) + t sum_k b_k P_k(s) (s = 2 coordinate - 1, t = offset; no t-term when
    ``offset`` is None or ``cross_degree`` < 0). Same unit as ``value``.

    With too few points (N - p < 3) the model shrinks, first lowering the cross degree, then
    the along-line degree, until N - p >= 3; ``n_params`` says what was used. NaN if even a
    constant cannot be fitted so.
    """
    coordinate = np.asarray(coordinate, dtype=float)
    value = np.asarray(value, dtype=float)
    n = value.size
    cross = cross_degree if offset is not None else -1
    while n - (degree + 1) - (cross + 1) < 3 and (cross >= 0 or degree > 0):
        if cross >= 0:
            cross -= 1
        else:
            degree -= 1
    p = degree + 1 + cross + 1
    if n - p < 3:
        return NoiseFit(math.nan, n, p, np.full(n, np.nan))
    s = 2.0 * coordinate - 1.0
    blocks = [legendre.legvander(s, degree)]
    if cross >= 0:
        blocks.append(np.asarray(offset, dtype=float)[:, None] * legendre.legvander(s, cross))
    design = np.hstack(blocks)
    coef, *_ = np.linalg.lstsq(design, value, rcond=None)
    fitted = design @ coef
    ssr = float(np.sum((value - fitted) ** 2))
    return NoiseFit(math.sqrt(ssr / (n - p)), n, p, fitted)


# --------------------------------------------------------------------------------------------
# one case


@dataclass
class Profile:
    """One centreline: interpolated and reference values at the profile points, the raw
    particle band and its noise."""

    coordinate: np.ndarray  # x/L or y/L, walls included
    interpolated: np.ndarray  # v/U or u/U, NaN where masked
    reference: np.ndarray
    kernel_sum: np.ndarray
    band: Band
    noise: float
    noise_floor: float
    band_params: int


@dataclass
class CaseFields:
    """Everything the ``fields`` step computes for one case (non-dimensional)."""

    meta: dict[str, Any]  # case id, distribution, n, seed, relaxed, status, scales, states
    config: PostConfig
    grid: np.ndarray  # (G,) cell-centred x/L = y/L
    sph: np.ndarray  # (G, G, 2) u/U, v/U [iy, ix]
    ref: np.ndarray  # (G, G, 2)
    kernel_sum: np.ndarray  # (G, G)
    profiles: dict[str, Profile]
    initial_x: np.ndarray  # (N, 2) x/L
    final_x: np.ndarray  # (N, 2) x/L
    final_v: np.ndarray  # (N, 2) u/U
    walls_x: np.ndarray  # (W, 2) x/L
    history: dict[str, np.ndarray]  # run history (SI, see sphcore.integrate.HISTORY_FIELDS)

    @property
    def valid(self) -> np.ndarray:
        """Grid points with kernel sum >= kernel_sum_min."""
        return self.kernel_sum >= self.config.kernel_sum_min

    @property
    def speed_sph(self) -> np.ndarray:
        return np.hypot(self.sph[..., 0], self.sph[..., 1])

    @property
    def speed_ref(self) -> np.ndarray:
        return np.hypot(self.ref[..., 0], self.ref[..., 1])

    @property
    def rel_valid(self) -> np.ndarray:
        """Grid points where e_rel is defined: valid and |u_ref| >= rel_floor U."""
        return self.valid & (self.speed_ref >= self.config.rel_floor)

    @property
    def e_abs(self) -> np.ndarray:
        """| |u_SPH| - |u_ref| | / U, NaN where masked."""
        return np.where(self.valid, np.abs(self.speed_sph - self.speed_ref), np.nan)

    @property
    def e_rel(self) -> np.ndarray:
        """| |u_SPH| - |u_ref| | / |u_ref|, NaN where masked."""
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.abs(self.speed_sph - self.speed_ref) / self.speed_ref
        return np.where(self.rel_valid, rel, np.nan)


def _case_meta(run: RunData) -> dict[str, Any]:
    a = run.attrs
    sc = run_scales(run)
    return {
        "case_id": str(a.get("case_id", "")),
        "distribution": str(a.get("distribution", "")),
        "n": int(a["n"]),
        "seed": int(a.get("seed", 0)),
        "relaxed": bool(a.get("relaxed", False)),
        "status": str(a.get("status", "unknown")),
        "steps": int(a.get("steps", 0)),
        "steps_done": int(a.get("steps_done", 0)),
        "dt": float(a.get("dt", math.nan)),
        "wall_seconds": float(a.get("wall_seconds", math.nan)),
        "particle_steps_per_second": float(a.get("particle_steps_per_second", math.nan)),
        "run_source_hash": str(a.get("source_hash", "")),
        **sc,
    }


def compute_case(run: RunData, ref_velocity: RefVelocity,
                 config: PostConfig | None = None) -> CaseFields:
    """Interpolate a run to the grid and the centrelines and compare with the reference."""
    cfg = config or PostConfig()
    meta = _case_meta(run)
    sc = run_scales(run)
    grid, points = cell_centred_grid(cfg.grid_n)
    states = [particle_state(run, s) for s in select_states(run, cfg.average_last)]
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
        floor = math.nan
        if band.coordinate.size:
            along, perp, _ = _line_parts(line)
            bpts = np.empty((band.coordinate.size, 2))
            bpts[:, along] = band.coordinate
            bpts[:, perp] = 0.5 + band.offset * spacing
            ref_band = np.asarray(ref_velocity(np.clip(bpts, 0.0, 1.0)), dtype=float)[:, comp]
            floor = band_noise(band.coordinate, ref_band, band.offset, cfg.noise_fit_degree,
                               cfg.noise_cross_degree).noise
        profiles[line] = Profile(
            coordinate=line_pts[line][:, 0 if line == "v_horizontal" else 1].copy(),
            interpolated=vel[sl, comp].copy(),
            reference=ref_all[sl, comp].copy(),
            kernel_sum=ksum[sl].copy(),
            band=band,
            noise=fit.noise,
            noise_floor=floor,
            band_params=fit.n_params,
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
    """Kinetic-energy history non-dimensional: (t U / L, E_k / (rho0 U^2 L^2 / 2)) from a run
    history (time [s], kinetic_energy [J/m]); empty arrays when the history has no energy."""
    ke = np.asarray(history.get("kinetic_energy", []), dtype=float)
    t = np.asarray(history.get("time", np.arange(ke.size)), dtype=float)
    return t * lid_speed / length, ke / (0.5 * rho0 * lid_speed**2 * length**2)


def case_history_curve(fields: CaseFields) -> tuple[np.ndarray, np.ndarray]:
    """``history_curve`` of a case."""
    m = fields.meta
    return history_curve(fields.history, m["length"], m["lid_speed"], m["rho0"])


def min_pair_distance(x: np.ndarray) -> float:
    """Smallest distance between two of the points x (N, 2) (same unit as x)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x).all(axis=1)]
    if x.shape[0] < 2:
        return math.nan
    dist, _ = cKDTree(x).query(x, k=2)
    return float(dist[:, 1].min())


def kinetic_energy_window(time: np.ndarray, energy: np.ndarray, fraction: float = 0.1
                          ) -> tuple[float, float]:
    """(drift, relative std) of the energy over the entries with t >= (1 - fraction) t_end:
    drift = (E_end - E_first) / E_end, relative std = std / mean (both dimensionless)."""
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


def case_metrics(fields: CaseFields) -> dict[str, Any]:
    """The per-case metrics (see the module docstring for each definition)."""
    m = fields.meta
    out: dict[str, Any] = {k: m[k] for k in ID_COLUMNS}
    e_abs = fields.e_abs
    out["rms_abs_error_over_U"] = _rms(e_abs)
    out["max_abs_error_over_U"] = _nanmax(e_abs)
    out["rms_rel_error"] = _rms(fields.e_rel)
    vec = np.where(fields.valid, np.linalg.norm(fields.sph - fields.ref, axis=-1), np.nan)
    out["rms_vector_error_over_U"] = _rms(vec)
    out["masked_fraction"] = float(1.0 - fields.valid.mean())
    errors, noises = [], []
    for line, prof in fields.profiles.items():
        diff = (prof.interpolated - prof.reference)[1:-1]
        out[f"{line}_rms_error_over_U"] = _rms(diff)
        out[f"{line}_noise_over_U"] = prof.noise
        out[f"{line}_noise_floor_over_U"] = prof.noise_floor
        out[f"{line}_band_points"] = int(prof.band.value.size)
        out[f"{line}_noise_params"] = int(prof.band_params)
        errors.append(out[f"{line}_rms_error_over_U"])
        noises.append(prof.noise)
    out["profile_rms_error_over_U"] = float(np.mean(errors))
    out["profile_noise_over_U"] = float(np.mean(noises))
    hist = fields.history
    length, speed, rho0 = m["length"], m["lid_speed"], m["rho0"]
    ke = np.asarray(hist.get("kinetic_energy", []), dtype=float)
    t = np.asarray(hist.get("time", np.arange(ke.size)), dtype=float)
    ke_end = float(ke[-1]) if ke.size else math.nan
    out["final_kinetic_energy_J_per_m"] = ke_end
    out["final_kinetic_energy_over_KE_lid"] = ke_end / (0.5 * rho0 * speed**2 * length**2)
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


def profile_frame(fields: CaseFields) -> pd.DataFrame:
    """Tidy centreline table of one case (columns ``PROFILE_COLUMNS``)."""
    ids = {k: fields.meta[k] for k in ID_COLUMNS}
    parts = []
    for line, prof in fields.profiles.items():
        for source, coord, value in (
            ("interpolated", prof.coordinate, prof.interpolated),
            ("particle", prof.band.coordinate, prof.band.value),
            ("reference", prof.coordinate, prof.reference),
        ):
            parts.append(pd.DataFrame({"line": line, "coordinate_over_L": coord,
                                       "value_over_U": value, "source": source}))
    df = pd.concat(parts, ignore_index=True)
    for k, v in reversed(ids.items()):
        df.insert(0, k, v)
    return df[list(PROFILE_COLUMNS)]


# --------------------------------------------------------------------------------------------
# files


def write_csv(df: pd.DataFrame, path: str | Path) -> None:
    """Write a CSV atomically (temporary name, then rename)."""
    with atomic_output(path) as tmp:
        df.to_csv(tmp, index=False)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN; read back as NaN by read_metrics
    return value


def write_json(obj: Mapping[str, Any], path: str | Path) -> None:
    """Write a JSON file atomically; non-finite floats become null."""
    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(_jsonable(dict(obj)), indent=2, sort_keys=False) + "\n")


def read_metrics(paths: Iterable[str | Path]) -> pd.DataFrame:
    """metrics.json files -> one row per case (null -> NaN), sorted like the paper's grid."""
    rows = []
    for p in paths:
        with open(p) as fh:
            rows.append({k: (math.nan if v is None else v) for k, v in json.load(fh).items()})
    return sort_cases(pd.DataFrame(rows))


def sort_cases(df: pd.DataFrame) -> pd.DataFrame:
    """Sort rows by distribution (regular, pseudorandom, random), n, relaxed, seed."""
    if df.empty:
        return df
    order = {d: i for i, d in enumerate(DISTRIBUTIONS)}
    key = df["distribution"].map(lambda d: order.get(d, len(order)))
    df = df.assign(_k=key).sort_values(["_k", "n", "relaxed", "seed"], kind="stable")
    return df.drop(columns="_k").reset_index(drop=True)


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


def write_fields(path: str | Path, fields: CaseFields) -> None:
    """Write ``fields.h5`` atomically (layout: ``UNITS`` keys, profiles/<line>/..., particles/,
    history/; root attributes: format, case metadata, config JSON, provenance)."""
    with atomic_output(path) as tmp:
        with h5py.File(tmp, "w") as f:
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
                 metrics_path: str | Path) -> dict[str, Any]:
    """The ``fields`` step: compute, then write fields.h5, profiles.csv and metrics.json.
    Returns the metrics."""
    if not run.complete:
        log.warning("%s has status %r: its metrics describe the last good state",
                    run.attrs.get("case_id"), run.attrs.get("status"))
    fields = compute_case(run, ref_velocity, config)
    metrics = case_metrics(fields)
    write_fields(fields_path, fields)
    write_csv(profile_frame(fields), profiles_path)
    write_json(metrics, metrics_path)
    return metrics


# --------------------------------------------------------------------------------------------
# aggregate tables


def metrics_summary(metrics: pd.DataFrame) -> pd.DataFrame:
    """Mean and sample std (ddof = 1; NaN with a single seed) of every numeric metric per
    (distribution, n, relaxed) over the complete runs, with ``n_seeds`` (all runs) and
    ``n_complete``. Columns ``{m}_mean``, ``{m}_std``."""
    keys = ["distribution", "n", "relaxed"]
    if metrics.empty:
        return pd.DataFrame(columns=[*keys, "n_seeds", "n_complete"])
    skip = set(ID_COLUMNS) | {"status"}
    numeric = [c for c in metrics.columns
               if c not in skip and pd.api.types.is_numeric_dtype(metrics[c])]
    g = metrics.groupby(keys, sort=False)
    out = g.size().rename("n_seeds").to_frame()
    status = metrics["status"] if "status" in metrics else pd.Series("complete",
                                                                     index=metrics.index)
    out["n_complete"] = (status == "complete").groupby([metrics[k] for k in keys],
                                                       sort=False).sum()
    # a diverged run's last state says nothing about the flow: statistics over complete runs
    done = metrics[status == "complete"].groupby(keys, sort=False)
    mean = done[numeric].mean().add_suffix("_mean")
    std = done[numeric].std(ddof=1).add_suffix("_std")
    cols = [c for m in numeric for c in (f"{m}_mean", f"{m}_std")]
    out = pd.concat([out, mean, std], axis=1)[["n_seeds", "n_complete", *cols]]
    return sort_cases(out.reset_index().assign(seed=0)).drop(columns="seed")


def loglog_slope(n: Sequence[float], error: Sequence[float]) -> float:
    """Least-squares slope of log(error) against log(n) over finite positive pairs (NaN if
    fewer than two)."""
    n = np.asarray(n, dtype=float)
    e = np.asarray(error, dtype=float)
    ok = np.isfinite(n) & np.isfinite(e) & (n > 0) & (e > 0)
    if np.unique(n[ok]).size < 2:
        return math.nan
    return float(np.polyfit(np.log(n[ok]), np.log(e[ok]), 1)[0])


# --------------------------------------------------------------------------------------------
# claims

CLAIMS = {
    1: "A regular distribution gives the least noisy results.",
    2: "A random distribution gives the noisiest results.",
    3: "20x20 is too coarse: clearly larger error than 40x40 for every distribution.",
    4: "Going from 60x60 to 80x80 lowers the quality, especially for the random distribution.",
    5: "Pre-relaxing the 60x60 random case brings no improvement.",
    6: "A regular, fine distribution gives the best overall result.",
}

ERROR_METRIC = "rms_abs_error_over_U"
NOISE_METRIC = "profile_noise_over_U"


@dataclass(frozen=True)
class _Stat:
    mean: float
    std: float

    @property
    def spread(self) -> float:
        return 0.0 if not math.isfinite(self.std) else self.std


def _compare(a: _Stat, b: _Stat, ratio: float) -> str:
    """'yes' if a exceeds ratio * b beyond the seed spread, 'no' if it falls short beyond it,
    otherwise 'undecided' (see the module docstring)."""
    if not (math.isfinite(a.mean) and math.isfinite(b.mean)):
        return "undecided"
    d = a.mean - ratio * b.mean
    s = math.hypot(a.spread, ratio * b.spread)
    if d > s:
        return "yes"
    if d < -s or (s == 0 and d <= 0):
        return "no"
    return "undecided"


def _verdict(answers: Sequence[str]) -> str:
    if answers and all(a == "yes" for a in answers):
        return "reproduced"
    if any(a == "no" for a in answers):
        return "not reproduced"
    return "inconclusive"


class _Groups:
    """Group means/stds over seeds of complete cases, keyed by (distribution, n, relaxed)."""

    def __init__(self, metrics: pd.DataFrame) -> None:
        df = metrics
        if not df.empty and "status" in df:
            self.incomplete = sorted(df.loc[df["status"] != "complete", "case_id"].astype(str))
            df = df[df["status"] == "complete"]
        else:
            self.incomplete = []
        self.df = df
        self.resolutions = sorted({int(n) for n in metrics["n"]}) if not metrics.empty else []

    def has(self, dist: str, n: int, relaxed: bool = False) -> bool:
        df = self.df
        return bool(((df["distribution"] == dist) & (df["n"] == n)
                     & (df["relaxed"] == relaxed)).any()) if not df.empty else False

    def stat(self, metric: str, dist: str, n: int, relaxed: bool = False) -> _Stat:
        df = self.df
        sel = df.loc[(df["distribution"] == dist) & (df["n"] == n) & (df["relaxed"] == relaxed),
                     metric].astype(float) if not df.empty and metric in df else pd.Series([])
        sel = sel[np.isfinite(sel)]
        if sel.empty:
            return _Stat(math.nan, math.nan)
        return _Stat(float(sel.mean()), float(sel.std(ddof=1)) if sel.size > 1 else math.nan)

    def missing(self, needed: Iterable[tuple[str, int, bool]]) -> list[str]:
        return [f"{d}_{n}" + ("_relaxed" if r else "") for d, n, r in needed
                if not self.has(d, n, r)]


def _fmt(label: str, s: _Stat) -> str:
    if not math.isfinite(s.mean):
        return f"{label}=nan"
    return f"{label}={s.mean:.3g}" + (f"±{s.std:.2g}" if math.isfinite(s.std) else "")


def _row(cid: int, metric: str, values: list[str], threshold: str, verdict: str,
         note: str = "") -> dict[str, Any]:
    return {"claim_id": cid, "claim": CLAIMS[cid], "metric": metric, "values": "; ".join(values),
            "threshold": threshold, "verdict": verdict, "note": note}


def _missing_note(groups: _Groups, missing: list[str]) -> str:
    note = "missing or incomplete cases: " + ", ".join(missing)
    if groups.incomplete:
        note += f" (not complete: {', '.join(groups.incomplete)})"
    return note


def _claim_order(groups: _Groups, cfg: PostConfig, cid: int) -> dict[str, Any]:
    """Claims 1 (regular least noisy) and 2 (random noisiest)."""
    target = "regular" if cid == 1 else "random"
    others = [d for d in DISTRIBUTIONS if d != target]
    res = [n for n in groups.resolutions if n >= cfg.claim_min_n]
    rel = "lower than" if cid == 1 else "higher than"
    threshold = (f"noise of {target} {rel} that of each other distribution (ratio > "
                 f"{cfg.claim_order_ratio:g}, beyond the seed spread) at every n >= "
                 f"{cfg.claim_min_n}")
    needed = [(d, n, False) for n in res for d in DISTRIBUTIONS]
    missing = groups.missing(needed)
    if not res or missing:
        note = _missing_note(groups, missing) if missing else \
            f"no resolution n >= {cfg.claim_min_n} in the table"
        return _row(cid, NOISE_METRIC, [], threshold, "inconclusive", note)
    values, answers = [], []
    for n in res:
        t = groups.stat(NOISE_METRIC, target, n)
        values.append(_fmt(f"{target}_{n}", t))
        for d in others:
            o = groups.stat(NOISE_METRIC, d, n)
            values.append(_fmt(f"{d}_{n}", o))
            answers.append(_compare(o, t, cfg.claim_order_ratio) if cid == 1
                           else _compare(t, o, cfg.claim_order_ratio))
    return _row(cid, NOISE_METRIC, values, threshold, _verdict(answers))


def _error_ratios(groups: _Groups, cid: int, n_lo: int, n_hi: int, worse: str,
                  ratio: float, threshold: str):
    """Error of the ``worse`` resolution over the other one, per distribution: (values,
    answers, ratios), or an inconclusive row when a case is missing."""
    missing = groups.missing([(d, n, False) for d in DISTRIBUTIONS for n in (n_lo, n_hi)])
    if missing:
        return _row(cid, ERROR_METRIC, [], threshold, "inconclusive",
                    _missing_note(groups, missing))
    values, answers, ratios = [], [], {}
    for d in DISTRIBUTIONS:
        lo, hi = groups.stat(ERROR_METRIC, d, n_lo), groups.stat(ERROR_METRIC, d, n_hi)
        a, b = (lo, hi) if worse == n_lo else (hi, lo)
        ratios[d] = a.mean / b.mean
        values.append(f"{_fmt(f'{d}_{n_lo}', lo)}, {_fmt(f'{d}_{n_hi}', hi)} "
                      f"(ratio {ratios[d]:.3g})")
        answers.append(_compare(a, b, ratio))
    return values, answers, ratios


def _claim_coarse(groups: _Groups, cfg: PostConfig) -> dict[str, Any]:
    threshold = (f"error(20)/error(40) > {cfg.claim_clear_ratio:g} for every distribution "
                 "(beyond the seed spread)")
    out = _error_ratios(groups, 3, 20, 40, 20, cfg.claim_clear_ratio, threshold)
    if isinstance(out, dict):
        return out
    values, answers, _ = out
    return _row(3, ERROR_METRIC, values, threshold, _verdict(answers))


def _claim_fine(groups: _Groups, cfg: PostConfig) -> dict[str, Any]:
    threshold = (f"error(80)/error(60) > {cfg.claim_worse_ratio:g} for every distribution "
                 "(beyond the seed spread), and the ratio of random the largest")
    out = _error_ratios(groups, 4, 60, 80, 80, cfg.claim_worse_ratio, threshold)
    if isinstance(out, dict):
        return out
    values, answers, ratios = out
    especially = all(ratios["random"] >= r for r in ratios.values())
    answers.append("yes" if especially else "no")
    note = "" if especially else "the ratio of random is not the largest"
    return _row(4, ERROR_METRIC, values, threshold, _verdict(answers), note)


def _claim_relaxed(groups: _Groups, cfg: PostConfig) -> dict[str, Any]:
    keep = 1.0 - cfg.claim_improvement
    threshold = (f"relaxed / unrelaxed > {keep:g} for both error and noise (i.e. not lower by "
                 f"more than {cfg.claim_improvement:.0%}, beyond the seed spread)")
    metric = f"{ERROR_METRIC}, {NOISE_METRIC}"
    missing = groups.missing([("random", 60, False), ("random", 60, True)])
    if missing:
        return _row(5, metric, [], threshold, "inconclusive", _missing_note(groups, missing))
    values, answers = [], []
    for m in (ERROR_METRIC, NOISE_METRIC):
        a, b = groups.stat(m, "random", 60, True), groups.stat(m, "random", 60)
        values.append(f"{m}: {_fmt('random_60', b)}, {_fmt('random_60_relaxed', a)}")
        answers.append(_compare(a, b, keep))
    return _row(5, metric, values, threshold, _verdict(answers))


def _claim_best(groups: _Groups, cfg: PostConfig) -> dict[str, Any]:
    threshold = (f"the lowest error and the lowest noise both belong to regular with n >= "
                 f"{cfg.claim_fine_n} (among unrelaxed cases with n >= {cfg.claim_min_n}; "
                 "margin beyond the seed spread)")
    metric = f"{ERROR_METRIC}, {NOISE_METRIC}"
    res = [n for n in groups.resolutions if n >= cfg.claim_min_n]
    needed = [(d, n, False) for n in res for d in DISTRIBUTIONS]
    missing = groups.missing(needed)
    if missing or not any(n >= cfg.claim_fine_n for n in res):
        note = _missing_note(groups, missing) if missing else \
            f"no resolution n >= {cfg.claim_fine_n} in the table"
        return _row(6, metric, [], threshold, "inconclusive", note)
    values, answers = [], []
    for m in (ERROR_METRIC, NOISE_METRIC):
        cand = [(groups.stat(m, "regular", n), f"regular_{n}") for n in res
                if n >= cfg.claim_fine_n]
        rest = [(groups.stat(m, d, n), f"{d}_{n}") for d, n, _ in needed
                if not (d == "regular" and n >= cfg.claim_fine_n)]
        best_c = min(cand, key=lambda s: s[0].mean if math.isfinite(s[0].mean) else math.inf)
        best_r = min(rest, key=lambda s: s[0].mean if math.isfinite(s[0].mean) else math.inf)
        values.append(f"{m}: best regular fine {_fmt(best_c[1], best_c[0])}, best other "
                      f"{_fmt(best_r[1], best_r[0])}")
        answers.append(_compare(best_r[0], best_c[0], 1.0))
    return _row(6, metric, values, threshold, _verdict(answers))


def evaluate_claims(metrics: pd.DataFrame, config: PostConfig | None = None) -> pd.DataFrame:
    """Check the paper's six conclusions against a metrics table (one row per case, columns as
    written by ``case_metrics``). Columns: claim_id, claim, metric, values, threshold, verdict
    (reproduced | not reproduced | inconclusive), note. Never raises on missing cases."""
    cfg = config or PostConfig()
    needed_cols = {"case_id", "distribution", "n", "relaxed"}
    if metrics.empty or not needed_cols <= set(metrics.columns):
        groups = _Groups(pd.DataFrame(columns=[*ID_COLUMNS, "status", ERROR_METRIC,
                                               NOISE_METRIC]))
    else:
        metrics = metrics.assign(relaxed=metrics["relaxed"].astype(bool),
                                 n=metrics["n"].astype(int))
        groups = _Groups(metrics)
    rows = [
        _claim_order(groups, cfg, 1),
        _claim_order(groups, cfg, 2),
        _claim_coarse(groups, cfg),
        _claim_fine(groups, cfg),
        _claim_relaxed(groups, cfg),
        _claim_best(groups, cfg),
    ]
    return pd.DataFrame(rows, columns=["claim_id", "claim", "metric", "values", "threshold",
                                       "verdict", "note"])


def read_profiles(paths: Iterable[str | Path]) -> pd.DataFrame:
    """Concatenate per-case profiles.csv files into one tidy table."""
    frames = [pd.read_csv(p) for p in paths]
    if not frames:
        return pd.DataFrame(columns=list(PROFILE_COLUMNS))
    df = pd.concat(frames, ignore_index=True)
    df["relaxed"] = df["relaxed"].astype(bool)
    return df
