"""The smoothing kernels' values on arrays of distances, in plain NumPy, for postprocessing
that must not import Numba (the same formulas as solver.kernels; a test holds them equal)."""

from __future__ import annotations

import numpy as np

CUBIC_SUPPORT = 2.0  # in units of h


def cubic_w(r: np.ndarray, h: float) -> np.ndarray:
    """Cubic spline W(r, h) [1/m^2] (Liu & Liu, support 2h): sigma (2/3 - q^2 + q^3/2) for
    q <= 1, sigma (2 - q)^3 / 6 for 1 < q <= 2, 0 beyond; sigma = 15 / (7 pi h^2)."""
    q = np.asarray(r, dtype=float) / h
    sigma = 15.0 / (7.0 * np.pi * h * h)
    t = np.maximum(2.0 - q, 0.0)
    return np.where(q <= 1.0, sigma * (2.0 / 3.0 - q * q + 0.5 * q * q * q),
                    sigma * t * t * t / 6.0)


QUINTIC_SUPPORT = 3.0  # in units of h


def quintic_w(r: np.ndarray, h: float) -> np.ndarray:
    """Quintic spline W(r, h) [1/m^2] (support 3h): sigma [(3 - q)^5 - 6 (2 - q)^5 +
    15 (1 - q)^5], each bracket only while positive; sigma = 7 / (478 pi h^2)."""
    q = np.asarray(r, dtype=float) / h
    sigma = 7.0 / (478.0 * np.pi * h * h)
    t3, t2, t1 = (np.maximum(a - q, 0.0) for a in (3.0, 2.0, 1.0))
    return sigma * (t3**5 - 6.0 * t2**5 + 15.0 * t1**5)


WENDLAND_SUPPORT = 2.0  # in units of h


def wendland_w(r: np.ndarray, h: float) -> np.ndarray:
    """Wendland C2 W(r, h) [1/m^2] (support 2h): alpha (1 - q/2)^4 (2q + 1) for q < 2, 0
    beyond; alpha = 7 / (4 pi h^2)."""
    q = np.asarray(r, dtype=float) / h
    alpha = 7.0 / (4.0 * np.pi * h * h)
    t = np.maximum(1.0 - 0.5 * q, 0.0)
    return alpha * t**4 * (2.0 * q + 1.0)
