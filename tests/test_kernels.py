"""Cubic spline kernel: normalisation, symmetry, gradient, hot-loop form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphcore.solver.kernels import (
    cubic_grad_array,
    cubic_grad_factor,
    cubic_pair,
    cubic_sigma,
    cubic_w,
)


@pytest.mark.parametrize("h", [1.0, 2.5e-5, 0.37])
def test_kernel_integrates_to_one(h: float) -> None:
    # midpoint rule on a fine grid over the support square; W is C2, so 1e-6 is ample
    m = 1201
    s = np.linspace(-2 * h, 2 * h, m + 1)
    c = 0.5 * (s[1:] + s[:-1])
    xx, yy = np.meshgrid(c, c)
    r = np.hypot(xx, yy).ravel()
    w = np.array([cubic_w(v, h) for v in r])
    integral = w.sum() * (s[1] - s[0]) ** 2
    assert integral == pytest.approx(1.0, abs=1e-6)


def test_kernel_values_and_support() -> None:
    h = 1.0
    sigma = 15 / (7 * math.pi)
    assert cubic_w(0.0, h) == pytest.approx(sigma * 2 / 3)
    assert cubic_w(1.0, h) == pytest.approx(sigma / 6)
    assert cubic_w(2.0, h) == 0.0
    assert cubic_w(2.5, h) == 0.0
    # continuous at q = 1 (both branches give sigma/6)
    assert cubic_w(1.0 - 1e-12, h) == pytest.approx(cubic_w(1.0 + 1e-12, h), rel=1e-9)


def test_gradient_is_odd_and_matches_finite_difference() -> None:
    rng = np.random.default_rng(3)
    h = 0.8
    dx = rng.uniform(-2 * h, 2 * h, size=(400, 2))
    g = cubic_grad_array(dx, h)
    np.testing.assert_allclose(cubic_grad_array(-dx, h), -g, rtol=0, atol=1e-15)
    eps = 1e-6
    for k in range(dx.shape[0]):
        x = dx[k]
        r = np.hypot(*x)
        if abs(r / h - 1) < 1e-3 or abs(r / h - 2) < 1e-3:
            continue  # second derivative jumps there; central differences lose accuracy
        fd = []
        for d in range(2):
            e = np.zeros(2)
            e[d] = eps
            fd.append((cubic_w(np.hypot(*(x + e)), h) - cubic_w(np.hypot(*(x - e)), h)) / (2 * eps))
        np.testing.assert_allclose(g[k], fd, rtol=1e-5, atol=1e-8)


def test_hot_loop_form_equals_reference_form() -> None:
    h = 1.25e-5
    r = np.linspace(0, 2.2 * h, 2001)
    inv_h, sigma = 1 / h, cubic_sigma(h)
    # r/h and r*(1/h) differ by an ulp; near q = 2, (2 - q)^3 turns that into a small absolute
    # difference, so compare on the scale of W(0) and grad at q = 1
    w_scale, f_scale = cubic_w(0.0, h), abs(cubic_grad_factor(h, h))
    for v in r:
        w, f = cubic_pair(v, 2 * h, inv_h, sigma)
        if v < 2 * h:
            assert w == pytest.approx(cubic_w(v, h), rel=1e-13, abs=1e-14 * w_scale)
            assert f == pytest.approx(cubic_grad_factor(v, h), rel=1e-13, abs=1e-14 * f_scale)
        else:
            assert w == 0.0 and f == 0.0


def test_numpy_kernel_values_equal_the_compiled_ones() -> None:
    # postprocessing uses the NumPy formulas (no Numba import): the same numbers
    from sphcore.solver import kernel_arrays

    h = 0.013
    r = np.linspace(0.0, 2.5 * h, 1001)
    np.testing.assert_allclose(kernel_arrays.cubic_w(r, h), [cubic_w(v, h) for v in r],
                               rtol=1e-14, atol=1e-300)
