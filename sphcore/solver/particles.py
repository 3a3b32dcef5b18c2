"""The particle container: one structure of arrays, fluid particles first, then walls.
Scheme- and case-agnostic: cavity/ fills it, the run loop and the schemes read it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Particles:
    """Positions x [m], velocities v [m/s], density rho [kg/m^3], pressure p [Pa],
    specific internal energy e [J/kg] and mass [kg/m] of fluid (indices < n_fluid) and wall
    particles. Wall entries of x and v are prescribed and never integrated."""

    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    e: np.ndarray
    mass: np.ndarray
    n_fluid: int
    h: float
    spacing: float

    @property
    def n_total(self) -> int:
        return self.x.shape[0]

    @property
    def n_wall(self) -> int:
        return self.n_total - self.n_fluid

    def take(self, order: np.ndarray) -> Particles:
        """A copy with the particles in ``order`` (a permutation that keeps walls last)."""
        return Particles(self.x[order], self.v[order], self.rho[order], self.p[order],
                         self.e[order], self.mass[order], self.n_fluid, self.h, self.spacing)

