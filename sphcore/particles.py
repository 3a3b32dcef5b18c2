"""The particle container: one structure of arrays, fluid particles first, then walls."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cavity import particle_mass, spacing, wall_particles
from .params import SchemeParams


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


def cavity_particles(fluid_x: np.ndarray, n: int, params: SchemeParams,
                     lid_speed: float | None = None) -> Particles:
    """Fluid at rest at the given positions [m] plus the 8n walls; rho = rho0, p = 0, e = e0.

    ``lid_speed`` overrides params.lid_speed (0 for pre-relaxation with every wall still).
    """
    speed = params.lid_speed if lid_speed is None else lid_speed
    wx, wv = wall_particles(n, params.length, speed)
    nf = fluid_x.shape[0]
    x = np.ascontiguousarray(np.vstack([fluid_x, wx]), dtype=np.float64)
    v = np.vstack([np.zeros_like(fluid_x), wv]).astype(np.float64)
    nt = x.shape[0]
    rho = np.full(nt, params.rho0)
    p = np.zeros(nt)
    e = np.full(nt, params.e0)
    mass = np.full(nt, particle_mass(n, params.length, params.rho0))
    d = spacing(n, params.length)
    return Particles(x, v, rho, p, e, mass, nf, params.h_factor * d, d)
