"""The cavity's fluid layouts (regular, pseudo-random, random), their random streams and the
particle mass; the walls are in cavity.walls.

Fluid layouts for n x n particles with spacing d = L/n (positions in m):
- regular: ((i - 1/2) d, (j - 1/2) d), i, j = 1..n;
- pseudorandom: the regular lattice, each coordinate shifted by U[-jitter d, +jitter d], then
  (boundary "reflect", the default) mirrored back inside [d/2, L - d/2]^2;
- random: n^2 points uniform in [d/2, L - d/2]^2.

Why the mirror: the paper keeps the fluid of every distribution half a spacing off the walls
("to prevent the simulation exploding due to the repulsive force"). A shift of up to 0.3 d
taken literally puts boundary-row particles 0.2 d from a wall, where the Lennard-Jones force
(r0 = d/2) gives ~1e7-1e8 m/s^2 and every run leaves the cavity in its first step. Mirroring at
the d/2 lines keeps each shift within the jitter and the layout pseudo-random; boundary
"none" keeps the literal reading for those who want to see it fail.
"""

from __future__ import annotations

import zlib

import numpy as np

from sphcore.params import CaseSpec


def spacing(n: int, length: float) -> float:
    """Regular-lattice spacing d = L/n [m]."""
    return length / n


def case_rng(case: CaseSpec) -> np.random.Generator:
    """Random stream fixed by (seed, distribution, n): reproducible per case, in any job order."""
    key = zlib.crc32(case.layout_key.encode("utf-8"))
    return np.random.default_rng(np.random.SeedSequence([int(case.seed), key]))


def regular_layout(n: int, length: float) -> np.ndarray:
    """Cell-centred n x n lattice, shape (n^2, 2) [m], x fastest."""
    d = spacing(n, length)
    c = (np.arange(1, n + 1) - 0.5) * d
    xx, yy = np.meshgrid(c, c, indexing="xy")
    return np.column_stack([xx.ravel(), yy.ravel()])


def pseudorandom_layout(n: int, length: float, jitter: float, rng: np.random.Generator,
                        boundary: str = "reflect") -> np.ndarray:
    """Regular lattice with each coordinate shifted uniformly within +-jitter*d [m]; with
    boundary "reflect", coordinates beyond [d/2, L - d/2] are mirrored back inside."""
    d = spacing(n, length)
    base = regular_layout(n, length)
    x = base + rng.uniform(-jitter * d, jitter * d, size=base.shape)
    if boundary == "reflect":
        lo, hi = 0.5 * d, length - 0.5 * d
        x = np.where(x < lo, 2 * lo - x, x)
        x = np.where(x > hi, 2 * hi - x, x)
    elif boundary != "none":
        raise ValueError(f"boundary must be 'reflect' or 'none', got {boundary!r}")
    return x


def random_layout(n: int, length: float, rng: np.random.Generator) -> np.ndarray:
    """n^2 points uniform in [d/2, L - d/2]^2 [m]."""
    d = spacing(n, length)
    return rng.uniform(0.5 * d, length - 0.5 * d, size=(n * n, 2))


def fluid_layout(case: CaseSpec, length: float) -> np.ndarray:
    """Initial fluid positions of a case, shape (n^2, 2) [m]."""
    if case.distribution == "regular":
        return regular_layout(case.n, length)
    rng = case_rng(case)
    if case.distribution == "pseudorandom":
        return pseudorandom_layout(case.n, length, case.jitter, rng, case.boundary)
    return random_layout(case.n, length, rng)


def particle_mass(n: int, length: float, rho0: float) -> float:
    """m = rho0 d^2 for every particle, fluid and wall [kg/m] (2-D, per unit depth)."""
    d = spacing(n, length)
    return rho0 * d * d
