"""Smoothing kernels (Numba): the cubic spline of Liu & Liu (support 2h, the `paper` scheme),
the quintic spline (support 3h, the `tvf` scheme) and the Wendland C2 (support 2h, the `delta`
scheme), value and gradient, 2-D normalisation.

W(q) = sigma (2/3 - q^2 + q^3/2) for q <= 1, sigma (2 - q)^3 / 6 for 1 < q <= 2, 0 beyond,
with q = r/h and sigma = 15 / (7 pi h^2) [1/m^2]. The gradient with respect to x_i is returned
as a scalar factor F with grad_i W_ij = F * (x_i - x_j).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SUPPORT = 2.0  # kernel support radius in units of h


@njit(cache=True, inline="always")
def cubic_sigma(h: float) -> float:
    """2-D normalisation 15/(7 pi h^2) [1/m^2]."""
    return 15.0 / (7.0 * math.pi * h * h)


@njit(cache=True, inline="always")
def cubic_w(r: float, h: float) -> float:
    """Kernel value W(r, h) [1/m^2]."""
    q = r / h
    s = cubic_sigma(h)
    if q <= 1.0:
        return s * (2.0 / 3.0 - q * q + 0.5 * q * q * q)
    if q <= 2.0:
        t = 2.0 - q
        return s * t * t * t / 6.0
    return 0.0


@njit(cache=True, inline="always")
def cubic_grad_factor(r: float, h: float) -> float:
    """F such that grad_i W = F * x_ij [1/m^4]; finite at r = 0."""
    q = r / h
    s = cubic_sigma(h)
    if q <= 1.0:
        return s * (-2.0 + 1.5 * q) / (h * h)
    if q < 2.0:
        t = 2.0 - q
        return -s * t * t / (2.0 * h * r)
    return 0.0


@njit(cache=True)
def cubic_w_array(r: np.ndarray, h: float) -> np.ndarray:
    """Vectorised kernel value for an array of distances [1/m^2]."""
    out = np.empty(r.shape[0])
    for k in range(r.shape[0]):
        out[k] = cubic_w(r[k], h)
    return out


@njit(cache=True)
def cubic_grad_array(dx: np.ndarray, h: float) -> np.ndarray:
    """Vectorised gradient grad_i W for separations dx = x_i - x_j of shape (M, 2) [1/m^3]."""
    out = np.empty_like(dx)
    for k in range(dx.shape[0]):
        r = math.sqrt(dx[k, 0] ** 2 + dx[k, 1] ** 2)
        f = cubic_grad_factor(r, h)
        out[k, 0] = f * dx[k, 0]
        out[k, 1] = f * dx[k, 1]
    return out


@njit(cache=True, inline="always")
def cubic_pair(r: float, radius: float, inv_h: float, sigma: float) -> tuple[float, float]:
    """(W, F) with grad_i W = F x_ij, exactly (0, 0) unless r < radius (radius = 2h).

    The hot-loop form of ``cubic_w`` and ``cubic_grad_factor``: constants hoisted (sigma =
    cubic_sigma(h), inv_h = 1/h) and both branches computed, so that the compiler selects
    instead of branching on every pair.
    """
    q = r * inv_h
    t = max(2.0 - q, 0.0)
    inner = q <= 1.0
    w = sigma * (2.0 / 3.0 - q * q + 0.5 * q * q * q) if inner else sigma * t * t * t / 6.0
    f = sigma * (-2.0 + 1.5 * q) * inv_h * inv_h if inner else \
        -sigma * t * t / (2.0 * max(r, 1e-300)) * inv_h
    keep = r < radius
    return (w if keep else 0.0), (f if keep else 0.0)


# --- quintic spline (docs/schemes/tvf.md "Kernel"): support 3h, sigma = 7 / (478 pi h^2) ------

QUINTIC_SUPPORT = 3.0  # kernel support radius in units of h


@njit(cache=True, inline="always")
def quintic_sigma(h: float) -> float:
    """2-D normalisation 7/(478 pi h^2) [1/m^2]."""
    return 7.0 / (478.0 * math.pi * h * h)


@njit(cache=True, inline="always")
def quintic_w(r: float, h: float) -> float:
    """W = sigma[(3 - q)^5 - 6(2 - q)^5 + 15(1 - q)^5], each bracket only while positive [1/m^2]."""
    q = r / h
    t3 = max(3.0 - q, 0.0)
    t2 = max(2.0 - q, 0.0)
    t1 = max(1.0 - q, 0.0)
    return quintic_sigma(h) * (t3**5 - 6.0 * t2**5 + 15.0 * t1**5)


@njit(cache=True, inline="always")
def quintic_dwdr(r: float, h: float) -> float:
    """dW/dr = -5 sigma/h [(3 - q)^4 - 6(2 - q)^4 + 15(1 - q)^4] (<= 0) [1/m^3]."""
    q = r / h
    t3 = max(3.0 - q, 0.0)
    t2 = max(2.0 - q, 0.0)
    t1 = max(1.0 - q, 0.0)
    return -5.0 * quintic_sigma(h) / h * (t3**4 - 6.0 * t2**4 + 15.0 * t1**4)


@njit(cache=True, inline="always")
def quintic_pair(r: float, radius: float, inv_h: float, sigma: float) -> tuple[float, float]:
    """(W, F) with grad_i W = F x_ij (F = W'(r)/r), exactly (0, 0) unless 0 < r < radius
    (radius = 3h; a pair at r = 0 has no direction and contributes nothing)."""
    q = r * inv_h
    t3 = max(3.0 - q, 0.0)
    t2 = max(2.0 - q, 0.0)
    t1 = max(1.0 - q, 0.0)
    t3s = t3 * t3
    t2s = t2 * t2
    t1s = t1 * t1
    w = sigma * (t3s * t3s * t3 - 6.0 * t2s * t2s * t2 + 15.0 * t1s * t1s * t1)
    dw = -5.0 * sigma * inv_h * (t3s * t3s - 6.0 * t2s * t2s + 15.0 * t1s * t1s)
    keep = (0.0 < r) & (r < radius)
    return (w if keep else 0.0), (dw / max(r, 1e-300) if keep else 0.0)


# --- Wendland C2 (docs/schemes/delta.md "Kernel"): support 2h, alpha = 7 / (4 pi h^2) ---------

WENDLAND_SUPPORT = 2.0  # kernel support radius in units of h


@njit(cache=True, inline="always")
def wendland_sigma(h: float) -> float:
    """2-D normalisation alpha = 7/(4 pi h^2) [1/m^2]."""
    return 7.0 / (4.0 * math.pi * h * h)


@njit(cache=True, inline="always")
def wendland_w(r: float, h: float) -> float:
    """W = alpha (1 - q/2)^4 (2q + 1) for q = r/h < 2, else 0 [1/m^2]."""
    q = r / h
    t = max(1.0 - 0.5 * q, 0.0)
    return wendland_sigma(h) * t * t * t * t * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def wendland_dwdr(r: float, h: float) -> float:
    """dW/dr = -5 alpha q (1 - q/2)^3 / h (<= 0) [1/m^3]."""
    q = r / h
    t = max(1.0 - 0.5 * q, 0.0)
    return -5.0 * wendland_sigma(h) * q * t * t * t / h


@njit(cache=True, inline="always")
def wendland_pair(r: float, radius: float, inv_h: float, sigma: float) -> tuple[float, float]:
    """(W, F) with grad_i W = F x_ij, exactly (0, 0) unless 0 < r < radius (radius = 2h; a
    pair at r = 0 contributes nothing). F = W'(r)/r = -5 alpha (1 - q/2)^3 / h^2: the q/r of
    W' is 1/h, so no division by r."""
    q = r * inv_h
    t = max(1.0 - 0.5 * q, 0.0)
    t2 = t * t
    w = sigma * t2 * t2 * (2.0 * q + 1.0)
    f = -5.0 * sigma * t2 * t * inv_h * inv_h
    keep = (0.0 < r) & (r < radius)
    return (w if keep else 0.0), (f if keep else 0.0)
