"""Shared fixtures: small cavity configurations that run in well under a second."""

from __future__ import annotations

import pytest

from sphcore.params import SchemeParams


@pytest.fixture
def paper_params() -> SchemeParams:
    """The paper's parameters (L = 1 mm, V = 1 mm/s, rho0 = 1000, eta = 1e-3, dt = 2e-5)."""
    return SchemeParams()
