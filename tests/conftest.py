"""Shared fixtures: small cavity configurations that run in well under a second."""

from __future__ import annotations

import pytest

from sphcore.runtime import configure
from sphcore.schemes.paper.params import PaperParams

# the test process runs compiled code as a job does: from Numba's keyed cache
configure()


@pytest.fixture
def paper_params() -> PaperParams:
    """The paper's parameters (L = 1 mm, V = 1 mm/s, rho0 = 1000, eta = 1e-3, dt = 2e-5)."""
    return PaperParams()
