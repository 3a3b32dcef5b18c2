"""Centreline points, the particle band along a centreline, its noise fit and the Profile of
one line (definitions: docs/postprocessing.md, Centreline profiles and Noise)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import legendre

from sphcore.post.config import LINES

# Inclusive band edge: lattice rows at exactly Delta/2 from the line must not fall out by
# round-off.
_BAND_TOL = 1e-9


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
    """Fluid particles within ``halfwidth`` * spacing of a centreline (inclusive;
    docs/postprocessing.md, "Centreline profiles").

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
    """Residual standard deviation of a band around its smooth fit (see docs/postprocessing.md)."""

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
    constant cannot be fitted so. (docs/postprocessing.md, "Noise of a particle band")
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
    bias: float = float("nan")  # RMS of (smooth fit - reference) over the band: the solver's
    # systematic error on the line, with the particle scatter taken out
