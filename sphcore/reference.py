"""Reference lid-driven cavity: steady Stokes (or Navier-Stokes) flow by scikit-fem.

The reference is solved once in the unit square and is non-dimensional throughout: lengths
in units of the cavity side L (x/L, y/L in [0, 1]), velocities in units of the lid speed U,
the stream function in units of U L.  Stokes flow is linear, so one solve serves every L and
U; a Navier-Stokes solve holds for its Reynolds number Re = U L / nu only.

Discretisation
--------------
* Mesh: a tensor grid of ``n_cells`` x ``n_cells`` rectangles whose lines are graded toward
  all four walls by tanh stretching, ``x = (1 + tanh(g (2 xi - 1)) / tanh(g)) / 2``, each
  rectangle split into four triangles by its diagonals.  The mesh is mirror-symmetric about
  x = 1/2 (and y = 1/2), so the discrete solution keeps the symmetry of the Stokes problem.
* Taylor-Hood P2/P1 elements; the pressure is fixed by pinning it to zero at the bottom-wall
  midpoint (0.5, 0) (the pressure is not part of the reference output).
* Boundary conditions: u = (1, 0) on the lid y = 1, u = 0 on the other walls.  The two lid
  corners (0, 1) and (1, 1) belong to the still side walls (velocity 0): a corner node that
  carries the lid speed lets fluid leak through the side walls in the first element.  The SPH
  wall layout puts both top corners into the lid row instead.  ``lid_corners="lid"`` gives
  that choice; on the default mesh the two differ by 2.5e-4 U for y < 0.9 L (more near the
  lid), a difference that shrinks with the corner cell size.
* Navier-Stokes (``re`` not None): Picard iterations from the Stokes solution, then Newton
  iterations, until the relative change of the velocity is below 1e-10.  At Re = 1 inertia
  changes the velocity by about 2e-3 U, more than the 1e-3 U accuracy target, so a run at
  Re = 1 is best compared with ``re=1.0`` rather than with Stokes flow.
* Stream function: P3 solution of -Lap(psi) = omega = dv/dx - du/dy with psi = 0 on the
  walls, so that u = dpsi/dy, v = -dpsi/dx; the primary vortex turns clockwise and psi < 0.
* Primary vortex: the minimum of psi, from the nodal values refined by Nelder-Mead on the
  finite-element interpolant.  Corner eddy: the maximum of psi > 0 in the bottom-left corner
  square [0, 0.2]^2 (the bottom-right one is its mirror image), refined the same way.

Evaluation at points locates the cell directly from the tensor grid lines, so a call with
many points is one vectorised pass.  ``load_reference`` rebuilds the same mesh from the stored
grid lines and evaluates the stored degrees of freedom, so a loaded reference reproduces the
solved one to round-off.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pandas as pd
import scipy.sparse as sp
from scipy.optimize import minimize, minimize_scalar
from scipy.sparse.linalg import splu, spsolve
from skfem import (
    Basis,
    BilinearForm,
    ElementTriP1,
    ElementTriP2,
    ElementTriP3,
    ElementVector,
    LinearForm,
    MeshTri,
    condense,
)
from skfem.helpers import ddot, div, dot, grad

from .io import write_atomically

__all__ = [
    "CavityField",
    "Reference",
    "centrelines",
    "graded_nodes",
    "load_reference",
    "solve_reference",
    "summary",
    "write_reference",
]

# Differs from a 256^2 solve by 5e-6 U on the centrelines and 2e-5 U anywhere on a 201^2
# sample grid (corners included); 6-9 s on one core.
DEFAULT_N_CELLS = 128
DEFAULT_GRADING = 3.0
FORMAT_VERSION = 1
# Points this far outside the unit square are treated as round-off and clipped onto it.
_OUTSIDE_TOL = 1e-10
# Nonlinear iterations stop when the relative velocity change drops below this.
_NONLINEAR_TOL = 1e-10
_MAX_NONLINEAR_ITER = 60


# --------------------------------------------------------------------------------------------
# mesh


def graded_nodes(n_cells: int, grading: float) -> np.ndarray:
    """Return ``n_cells + 1`` grid lines in [0, 1], graded toward both ends (non-dimensional).

    ``grading`` is the tanh stretching parameter g >= 0: g = 0 gives a uniform grid, the ratio
    of the central to the end cell width is about cosh(g)^2.  The result is exactly
    symmetric, ``x == 1 - x[::-1]``.
    """
    n_cells = _check_n_cells(n_cells)
    try:
        grading = float(grading)
    except (TypeError, ValueError):
        grading = float("nan")
    if not np.isfinite(grading) or grading < 0:
        raise ValueError(f"grading must be a finite number >= 0, got {grading!r}.")
    xi = np.linspace(-1.0, 1.0, n_cells + 1)
    x = 0.5 * (1.0 + xi) if grading == 0 else 0.5 * (1.0 + np.tanh(grading * xi) / np.tanh(grading))
    # Symmetrise exactly so that the mesh is a mirror image of itself to the last bit.
    x = 0.5 * (x + 1.0 - x[::-1])
    x[0], x[-1] = 0.0, 1.0
    return x


def _check_n_cells(n_cells: Any) -> int:
    if isinstance(n_cells, bool) or not isinstance(n_cells, int | np.integer):
        raise ValueError(f"n_cells must be a positive integer, got {n_cells!r}.")
    if n_cells <= 0:
        raise ValueError(f"n_cells must be a positive integer, got {n_cells!r}.")
    return int(n_cells)


def _cavity_mesh(xs: np.ndarray) -> MeshTri:
    """Tensor grid on lines ``xs`` (both directions), each rectangle cut into four triangles.

    Triangle number ``sub * n**2 + i * n + j`` is the bottom (sub 0), right (1), top (2) or
    left (3) triangle of rectangle (i, j), i counting in x and j in y; ``_locate`` relies on it.
    """
    n = len(xs) - 1
    gx, gy = np.meshgrid(xs, xs, indexing="ij")
    cx, cy = np.meshgrid(0.5 * (xs[:-1] + xs[1:]), 0.5 * (xs[:-1] + xs[1:]), indexing="ij")
    p = np.vstack((np.concatenate((gx.ravel(), cx.ravel())),
                   np.concatenate((gy.ravel(), cy.ravel()))))
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    i, j = i.ravel(), j.ravel()

    def v(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return a * (n + 1) + b

    c = (n + 1) ** 2 + i * n + j
    sw, se, ne, nw = v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)
    t = np.hstack((
        np.vstack((sw, se, c)),
        np.vstack((se, ne, c)),
        np.vstack((ne, nw, c)),
        np.vstack((nw, sw, c)),
    ))
    return MeshTri(p, t)


def _locate(xs: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Triangle index containing each point of ``points`` (M, 2), already inside [0, 1]^2."""
    n = len(xs) - 1
    x, y = points[:, 0], points[:, 1]
    i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, n - 1)
    j = np.clip(np.searchsorted(xs, y, side="right") - 1, 0, n - 1)
    s = (x - xs[i]) / (xs[i + 1] - xs[i])
    r = (y - xs[j]) / (xs[j + 1] - xs[j])
    # In the rectangle's own coordinates (s, r) the diagonals are r = s and r = 1 - s.
    sub = np.where(s >= 0.5, 1, 3)
    sub = np.where((r <= s) & (r <= 1.0 - s), 0, sub)
    sub = np.where((r >= s) & (r >= 1.0 - s), 2, sub)
    return sub * n * n + i * n + j


def _as_points(points: Any) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must have shape (M, 2) in x/L, y/L; got shape {pts.shape}.")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points must be finite.")
    if np.any(pts < -_OUTSIDE_TOL) or np.any(pts > 1.0 + _OUTSIDE_TOL):
        bad = pts[np.any((pts < -_OUTSIDE_TOL) | (pts > 1.0 + _OUTSIDE_TOL), axis=1)][0]
        raise ValueError(
            f"points must lie in the unit square [0, 1]^2 (x/L, y/L); got e.g. {bad.tolist()}."
        )
    return np.clip(pts, 0.0, 1.0)


# --------------------------------------------------------------------------------------------
# finite-element field


class CavityField:
    """P2 velocity and P3 stream function on the graded cavity mesh, evaluated at points.

    Built from the grid lines ``xs`` and the degree-of-freedom vectors; everything else (mesh,
    numbering) follows deterministically, which is what makes the stored reference reloadable.
    """

    def __init__(
        self,
        xs: np.ndarray,
        u_dofs: np.ndarray,
        psi_dofs: np.ndarray,
        bases: tuple[Basis, Basis] | None = None,
    ) -> None:
        self.xs = np.asarray(xs, dtype=float)
        if bases is None:
            mesh = _cavity_mesh(self.xs)
            # Evaluation needs only the numbering and the mapping: a cheap quadrature will do.
            ubasis = Basis(mesh, ElementVector(ElementTriP2()), intorder=1)
            bases = (ubasis, ubasis.with_element(ElementTriP3()))
        self.ubasis, self.psibasis = bases
        self.mesh = self.ubasis.mesh
        self.u_dofs = np.asarray(u_dofs, dtype=float)
        self.psi_dofs = np.asarray(psi_dofs, dtype=float)
        if self.u_dofs.shape != (self.ubasis.N,) or self.psi_dofs.shape != (self.psibasis.N,):
            raise ValueError(
                "degree-of-freedom vectors do not match the mesh built from the grid lines: "
                f"velocity {self.u_dofs.shape} vs ({self.ubasis.N},), "
                f"stream function {self.psi_dofs.shape} vs ({self.psibasis.N},)."
            )

    def _scalar_basis(
        self, elem: Any, nbfun: int, pts: np.ndarray, cells: np.ndarray
    ) -> list[Any]:
        """Values and gradients of the ``nbfun`` local basis functions of ``elem`` at points."""
        mapping = self.ubasis.mapping
        local = mapping.invF(pts.T[:, :, None], tind=cells)
        return [elem.gbasis(mapping, local, k, tind=cells)[0] for k in range(nbfun)]

    def _velocity_parts(self, points: Any, gradient: bool) -> np.ndarray:
        pts = _as_points(points)
        cells = _locate(self.xs, pts)
        phis = self._scalar_basis(ElementTriP2(), self.ubasis.Nbfun // 2, pts, cells)
        # ElementVector numbers the local dofs component-fastest: (phi_0 e_x, phi_0 e_y, ...).
        dofs = self.ubasis.element_dofs[:, cells]
        coef = self.u_dofs[dofs].reshape(len(phis), 2, -1)
        if gradient:
            out = np.zeros((len(pts), 2, 2))
            for k, phi in enumerate(phis):
                out += coef[k].T[:, :, None] * phi.grad[:, :, 0].T[:, None, :]
            return out
        out = np.zeros((len(pts), 2))
        for k, phi in enumerate(phis):
            out += coef[k].T * np.asarray(phi)[:, 0, None]
        return out

    def velocity(self, points: Any) -> np.ndarray:
        """(M, 2) points in x/L, y/L -> (M, 2) velocity (u/U, v/U)."""
        return self._velocity_parts(points, gradient=False)

    def velocity_gradient(self, points: Any) -> np.ndarray:
        """(M, 2) points -> (M, 2, 2) velocity gradient, ``[m, a, b] = d u_a / d x_b`` (U/L)."""
        return self._velocity_parts(points, gradient=True)

    def stream_function(self, points: Any) -> np.ndarray:
        """(M, 2) points in x/L, y/L -> (M,) stream function psi/(U L)."""
        pts = _as_points(points)
        cells = _locate(self.xs, pts)
        phis = self._scalar_basis(ElementTriP3(), self.psibasis.Nbfun, pts, cells)
        coef = self.psi_dofs[self.psibasis.element_dofs[:, cells]]
        return sum(coef[k] * np.asarray(phi)[:, 0] for k, phi in enumerate(phis))


# --------------------------------------------------------------------------------------------
# the reference


@dataclass
class Reference:
    """Solved reference cavity, non-dimensional (x/L, y/L in [0, 1], velocity in U, psi in U L).

    ``psi_min`` and (``vortex_x``, ``vortex_y``) are the primary vortex strength and centre,
    ``corner_eddy_*`` the bottom-left Moffatt eddy (psi > 0; the bottom-right one is its mirror
    image), ``solve_seconds`` the wall time of the whole solve (assembly, linear solves, stream
    function, vortex search), ``residual`` the relative residual of the last linear solve.
    """

    fem: CavityField = field(repr=False)
    psi_min: float
    vortex_x: float
    vortex_y: float
    mesh: str
    solve_seconds: float
    residual: float
    corner_eddy_psi: float = float("nan")
    corner_eddy_x: float = float("nan")
    corner_eddy_y: float = float("nan")
    re: float | None = None
    n_cells: int = 0
    grading: float = float("nan")
    lid_corners: str = "wall"
    nonlinear_iterations: int = 0

    def velocity(self, points: np.ndarray) -> np.ndarray:
        """(M, 2) points in x/L, y/L -> (M, 2) velocity u/U, v/U; outside [0,1]^2 -> ValueError."""
        return self.fem.velocity(points)

    def velocity_gradient(self, points: np.ndarray) -> np.ndarray:
        """(M, 2) points -> (M, 2, 2) gradient ``[m, a, b] = d u_a / d x_b`` in units of U/L."""
        return self.fem.velocity_gradient(points)

    def stream_function(self, points: np.ndarray) -> np.ndarray:
        """(M, 2) points in x/L, y/L -> (M,) stream function psi/(U L)."""
        return self.fem.stream_function(points)


@BilinearForm
def _viscous(u, v, w):
    return ddot(grad(u), grad(v))


@BilinearForm
def _divergence(u, q, w):
    return div(u) * q


@BilinearForm
def _picard(u, v, w):
    # (a . grad) u . v with the previous iterate a
    return dot(np.einsum("ij...,j...->i...", grad(u), w["a"]), v)


@BilinearForm
def _newton(u, v, w):
    # Linearisation of (u . grad) u about a: (a . grad) u + (u . grad) a
    a = w["a"]
    conv = np.einsum("ij...,j...->i...", grad(u), a) + np.einsum("ij...,j...->i...", grad(a), u)
    return dot(conv, v)


@LinearForm
def _newton_rhs(v, w):
    a = w["a"]
    return dot(np.einsum("ij...,j...->i...", grad(a), a), v)


@BilinearForm
def _laplace(u, v, w):
    return dot(grad(u), grad(v))


@LinearForm
def _vorticity(v, w):
    g = w["u"].grad
    return (g[1][0] - g[0][1]) * v


@LinearForm
def _unit(v, w):
    return v


def _grid_position(xs: np.ndarray, c: np.ndarray) -> np.ndarray:
    """2k for a coordinate on grid line k, 2k - 1 for one strictly inside cell k - 1."""
    k = np.minimum(np.searchsorted(xs, c), len(xs) - 1)
    return np.where(xs[k] == c, 2 * k, 2 * np.searchsorted(xs, c, side="right") - 1)


def _nested_dissection(
    xs: np.ndarray, locs: np.ndarray, last: np.ndarray, leaf: int = 2
) -> np.ndarray:
    """Fill-reducing order of dofs at ``locs`` (2, N) on the tensor mesh with grid lines ``xs``.

    No element straddles a grid line, so the dofs on a line separate the two sides: the box is
    cut recursively at its middle line and each separator is numbered after both halves.  Dofs
    with ``last`` True (the pressure) come after the others of their block, so that their pivot
    is a nonzero Schur complement and SuperLU can keep the diagonal pivots.
    """
    gx, gy = _grid_position(xs, locs[0]), _grid_position(xs, locs[1])
    blocks: list[np.ndarray] = []

    def block(idx: np.ndarray) -> None:
        blocks.append(idx[np.argsort(last[idx], kind="stable")])

    def cut(idx: np.ndarray, i0: int, i1: int, j0: int, j1: int) -> None:
        if len(idx) == 0:
            return
        if i1 - i0 <= leaf and j1 - j0 <= leaf:
            block(idx)
            return
        if i1 - i0 >= j1 - j0:
            m, g = (i0 + i1) // 2, gx[idx]
            cut(idx[g < 2 * m], i0, m, j0, j1)
            cut(idx[g > 2 * m], m, i1, j0, j1)
        else:
            m, g = (j0 + j1) // 2, gy[idx]
            cut(idx[g < 2 * m], i0, i1, j0, m)
            cut(idx[g > 2 * m], i0, i1, m, j1)
        block(idx[g == 2 * m])

    n = len(xs) - 1
    cut(np.arange(locs.shape[1]), 0, n, 0, n)
    return np.concatenate(blocks)


def _solve_linear(
    matrix: sp.spmatrix,
    rhs: np.ndarray,
    x_bc: np.ndarray,
    fixed: np.ndarray,
    xs: np.ndarray,
    locs: np.ndarray,
    last: np.ndarray,
) -> tuple[np.ndarray, float]:
    """Solve ``matrix x = rhs`` with ``x[fixed] = x_bc[fixed]``; return x and relative residual.

    Sparse LU (SuperLU) in nested-dissection order with diagonal pivots, which is an order of
    magnitude faster than the default column ordering for these 2-D problems, plus one step of
    iterative refinement; the default ``spsolve`` is the fallback should that LU fail.
    """
    a, b, _, interior = condense(matrix, rhs, x=x_bc, D=fixed)
    perm = _nested_dissection(xs, locs[:, interior], last[interior])
    a = sp.csc_matrix(a[perm][:, perm])
    b = b[perm]
    bnorm = max(float(np.linalg.norm(b)), np.finfo(float).tiny)
    try:
        lu = splu(a, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
        xi = lu.solve(b)
        xi += lu.solve(b - a @ xi)
        ok = np.all(np.isfinite(xi)) and np.linalg.norm(a @ xi - b) <= 1e-10 * bnorm
    except RuntimeError:
        ok = False
    if not ok:
        xi = spsolve(a, b)
    res = float(np.linalg.norm(a @ xi - b) / bnorm)
    x = x_bc.copy()
    x[interior[perm]] = xi
    return x, res


def _refine_extremum(
    f: Any, start: np.ndarray, lower: np.ndarray, upper: np.ndarray, sign: float, step: float
) -> tuple[np.ndarray, float]:
    """Minimise ``sign * f`` by Nelder-Mead from ``start`` (simplex size ``step``), in a box.

    The objective is scaled by its starting value so that the stopping rule (simplex edge
    below 1e-11, simplex values within 1e-15 relative) is independent of the magnitude.
    """
    scale = abs(float(f(start[None, :])[0])) or 1.0

    def objective(z: np.ndarray) -> float:
        return sign * float(f(np.clip(z, lower, upper)[None, :])[0]) / scale

    simplex = np.array([start, start + [step, 0.0], start + [0.0, step]])
    opt = minimize(
        objective,
        start,
        method="Nelder-Mead",
        options={"xatol": 1e-11, "fatol": 1e-15, "maxiter": 2000, "initial_simplex": simplex},
    )
    z = np.clip(opt.x, lower, upper)
    return z, float(f(z[None, :])[0])


def solve_reference(
    n_cells: int = DEFAULT_N_CELLS,
    grading: float = DEFAULT_GRADING,
    re: float | None = None,
    *,
    lid_corners: str = "wall",
) -> Reference:
    """Solve the unit lid-driven cavity (non-dimensional) on a graded ``n_cells``^2 grid.

    ``re`` None solves Stokes flow; a float solves steady Navier-Stokes at Reynolds number
    ``re`` = U L / nu.  ``lid_corners`` "wall" (default) gives the two lid corner nodes zero
    velocity, "lid" gives them the lid speed.  Returns a :class:`Reference`.
    """
    t0 = time.perf_counter()
    n_cells = _check_n_cells(n_cells)
    if n_cells < 2:
        raise ValueError(f"n_cells must be at least 2 for a cavity mesh, got {n_cells}.")
    if re is not None and (not np.isfinite(re) or re < 0):
        raise ValueError(f"re must be None (Stokes) or a finite number >= 0, got {re!r}.")
    if lid_corners not in ("wall", "lid"):
        raise ValueError(f"lid_corners must be 'wall' or 'lid', got {lid_corners!r}.")
    xs = graded_nodes(n_cells, grading)
    mesh = _cavity_mesh(xs)
    # Degree 5 integrates the convection term P1 x P2 x P2 exactly on straight triangles.
    ubasis = Basis(mesh, ElementVector(ElementTriP2()), intorder=5)
    pbasis = ubasis.with_element(ElementTriP1())
    nu, npr = ubasis.N, pbasis.N

    a = _viscous.assemble(ubasis)
    b = _divergence.assemble(ubasis, pbasis)
    stokes = sp.bmat([[a, -b.T], [-b, None]], format="csr")

    # Dirichlet data: every boundary velocity dof, plus one pressure dof.
    u_bnd = ubasis.get_dofs().all()
    iu, _ = ubasis.split_indices()
    locs = ubasis.doflocs
    on_lid = locs[1] == 1.0
    if lid_corners == "wall":
        on_lid &= (locs[0] > 0.0) & (locs[0] < 1.0)
    x_bc = np.zeros(nu + npr)
    lid_u = np.intersect1d(u_bnd, iu[on_lid[iu]])
    x_bc[lid_u] = 1.0
    p_pin = int(np.argmin((pbasis.doflocs[0] - 0.5) ** 2 + pbasis.doflocs[1] ** 2))
    fixed = np.concatenate((u_bnd, [nu + p_pin]))

    locs_up = np.hstack((ubasis.doflocs, pbasis.doflocs))
    last = np.arange(nu + npr) >= nu

    def solve(matrix: sp.spmatrix, rhs: np.ndarray) -> tuple[np.ndarray, float]:
        return _solve_linear(matrix, rhs, x_bc, fixed, xs, locs_up, last)

    x, residual = solve(stokes, np.zeros(nu + npr))
    iterations = 0
    if re is not None and re > 0:
        newton, change = False, np.inf
        while change >= _NONLINEAR_TOL:
            if iterations == _MAX_NONLINEAR_ITER:
                raise RuntimeError(
                    f"Navier-Stokes iterations at re={re} did not converge in "
                    f"{_MAX_NONLINEAR_ITER} steps (last relative change {change:.2e}); "
                    "use a finer mesh or continue from a lower Reynolds number."
                )
            iterations += 1
            wind = {"a": ubasis.interpolate(x[:nu])}
            if newton:
                jac = re * _newton.assemble(ubasis, **wind)
                rhs = np.concatenate((re * _newton_rhs.assemble(ubasis, **wind), np.zeros(npr)))
            else:
                jac = re * _picard.assemble(ubasis, **wind)
                rhs = np.zeros(nu + npr)
            matrix = stokes + sp.block_diag((jac, sp.csr_matrix((npr, npr))), format="csr")
            x_new, residual = solve(matrix, rhs)
            change = np.linalg.norm(x_new[:nu] - x[:nu]) / np.linalg.norm(x_new[:nu])
            x = x_new
            # Picard is robust from far away, Newton converges fast once close.
            newton = newton or change < 1e-2
    u_dofs = x[:nu]

    # Stream function: -Lap(psi) = omega, psi = 0 on the walls (P3).
    psibasis = ubasis.with_element(ElementTriP3())
    lap = _laplace.assemble(psibasis)
    rhs = _vorticity.assemble(psibasis, u=ubasis.interpolate(u_dofs))
    psi_bnd = psibasis.get_dofs().all()
    psi_dofs, _ = _solve_linear(
        lap, rhs, np.zeros(psibasis.N), psi_bnd, xs, psibasis.doflocs, np.zeros(psibasis.N, bool)
    )

    fld = CavityField(xs, u_dofs, psi_dofs, bases=(ubasis, psibasis))

    # Primary vortex: minimum of psi, from the nodal values then refined.
    plocs = psibasis.doflocs
    k = int(np.argmin(psi_dofs))
    centre, psi_min = _refine_extremum(
        fld.stream_function, plocs[:, k], np.zeros(2), np.ones(2), sign=1.0, step=5e-3
    )
    # Bottom-left corner eddy: maximum of psi > 0 within [0, 0.2]^2.
    box = (plocs[0] <= 0.2) & (plocs[1] <= 0.2)
    k = np.flatnonzero(box)[np.argmax(psi_dofs[box])]
    if psi_dofs[k] > 0:
        eddy, eddy_psi = _refine_extremum(
            fld.stream_function, plocs[:, k], np.zeros(2), np.full(2, 0.2), sign=-1.0, step=2e-3
        )
    else:
        eddy, eddy_psi = np.full(2, np.nan), float("nan")

    ntri = mesh.t.shape[1]
    desc = (
        f"graded {n_cells}x{n_cells} rectangles (tanh grading {grading:g}, "
        f"smallest/largest cell {np.diff(xs).min():.3g}/{np.diff(xs).max():.3g} L) "
        f"-> {ntri} P2/P1 triangles, {nu + npr} dofs"
    )
    return Reference(
        fem=fld,
        psi_min=psi_min,
        vortex_x=float(centre[0]),
        vortex_y=float(centre[1]),
        mesh=desc,
        solve_seconds=time.perf_counter() - t0,
        residual=residual,
        corner_eddy_psi=eddy_psi,
        corner_eddy_x=float(eddy[0]),
        corner_eddy_y=float(eddy[1]),
        re=None if re is None else float(re),
        n_cells=n_cells,
        grading=float(grading),
        lid_corners=lid_corners,
        nonlinear_iterations=iterations,
    )


# --------------------------------------------------------------------------------------------
# output


def _line_extremum(
    f: Any, s: np.ndarray, values: np.ndarray, sign: float
) -> tuple[float, float]:
    """Extremum (min for sign 1, max for -1) of a 1-D function sampled as ``values`` at ``s``.

    Refined by a bounded scalar search between the neighbours of the best sample.
    """
    k = int(np.argmin(sign * values))
    lo, hi = s[max(k - 1, 0)], s[min(k + 1, len(s) - 1)]
    opt = minimize_scalar(lambda z: sign * f(z), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12})
    if opt.fun <= sign * values[k]:
        return float(opt.x), float(f(opt.x))
    return float(s[k]), float(values[k])


def centrelines(ref: Reference, line_n: int = 101) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Velocity on both centrelines at ``line_n`` equally spaced points, ends included.

    Returns ``(u along x = 1/2 with columns y_over_L, u_over_U;
    v along y = 1/2 with columns x_over_L, v_over_U)``, non-dimensional.
    """
    s = np.linspace(0.0, 1.0, line_n)
    half = np.full_like(s, 0.5)
    u = ref.velocity(np.column_stack((half, s)))[:, 0]
    v = ref.velocity(np.column_stack((s, half)))[:, 1]
    return (pd.DataFrame({"y_over_L": s, "u_over_U": u}),
            pd.DataFrame({"x_over_L": s, "v_over_U": v}))


def summary(ref: Reference, line_n: int = 101) -> dict[str, Any]:
    """Scalar results, non-dimensional (psi in U L, velocities in U, positions in L).

    Centreline extrema are located on ``line_n`` samples and refined on the interpolant.
    """
    cu, cv = centrelines(ref, line_n)

    def u_of_y(y: float) -> float:
        return float(ref.velocity(np.array([[0.5, y]]))[0, 0])

    def v_of_x(x: float) -> float:
        return float(ref.velocity(np.array([[x, 0.5]]))[0, 1])

    u_min_y, u_min = _line_extremum(u_of_y, cu["y_over_L"].to_numpy(), cu["u_over_U"].to_numpy(), 1)
    x_v = cv["x_over_L"].to_numpy()
    v_max_x, v_max = _line_extremum(v_of_x, x_v, cv["v_over_U"].to_numpy(), -1)
    v_min_x, v_min = _line_extremum(v_of_x, x_v, cv["v_over_U"].to_numpy(), 1)
    return {
        "psi_min": ref.psi_min,
        "vortex_x_over_L": ref.vortex_x,
        "vortex_y_over_L": ref.vortex_y,
        "u_min": u_min,
        "u_min_y_over_L": u_min_y,
        "v_max": v_max,
        "v_max_x_over_L": v_max_x,
        "v_min": v_min,
        "v_min_x_over_L": v_min_x,
        "corner_eddy_psi": ref.corner_eddy_psi,
        "corner_eddy_x_over_L": ref.corner_eddy_x,
        "corner_eddy_y_over_L": ref.corner_eddy_y,
        "mesh": ref.mesh,
        "n_cells": ref.n_cells,
        "grading": ref.grading,
        "lid_corners": ref.lid_corners,
        "re": ref.re,
        "solve_seconds": ref.solve_seconds,
        "residual": ref.residual,
    }


_SCALARS = ("psi_min", "vortex_x", "vortex_y", "corner_eddy_psi", "corner_eddy_x",
            "corner_eddy_y", "solve_seconds", "residual", "grading")


def write_reference(
    ref: Reference,
    out_dir: Path,
    grid_n: int = 201,
    line_n: int = 101,
    length: float = 1e-3,
    speed: float = 1e-3,
    config: dict | None = None,
) -> None:
    """Write ``stokes.h5``, ``centreline_u.csv``, ``centreline_v.csv`` and ``summary.json``.

    All data are non-dimensional (x/L, y/L, u/U, psi/(U L)); ``length`` L [m] and ``speed``
    U [m/s] are stored as attributes for scaling to SI.  ``stokes.h5`` holds a uniform
    ``grid_n`` x ``grid_n`` sample grid (walls included; arrays indexed [j, i] = value at
    (x_i, y_j)), both centrelines at ``line_n`` points, the scalar results, the mesh
    description, ``config`` as a JSON attribute, and in group ``fem`` the grid lines and
    degree-of-freedom vectors from which :func:`load_reference` rebuilds the solution.
    Each file is written to a temporary name and renamed.
    """
    for name, val in (("grid_n", grid_n), ("line_n", line_n)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or val < 2:
            raise ValueError(f"{name} must be an integer >= 2, got {val!r}.")
    for name, val in (("length", length), ("speed", speed)):
        if not np.isfinite(val) or val <= 0:
            raise ValueError(f"{name} must be a positive number in SI units, got {val!r}.")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)

    s = np.linspace(0.0, 1.0, grid_n)
    gx, gy = np.meshgrid(s, s)  # [j, i] = (x_i, y_j)
    pts = np.column_stack((gx.ravel(), gy.ravel()))
    vel = ref.velocity(pts).reshape(grid_n, grid_n, 2)
    psi = ref.stream_function(pts).reshape(grid_n, grid_n)
    cu, cv = centrelines(ref, line_n)
    summ = summary(ref, line_n)
    summ.update(length_m=float(length), speed_m_per_s=float(speed))
    config_json = json.dumps(config or {}, sort_keys=True, default=str)

    def write_h5(tmp: Path) -> None:
        with h5py.File(tmp, "w") as f:
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["description"] = (
                "Steady lid-driven cavity reference (scikit-fem Taylor-Hood P2/P1), "
                "non-dimensional: x/L, y/L in [0, 1], velocity in U, psi in U L."
            )
            f.attrs["equations"] = "Stokes" if ref.re is None else "Navier-Stokes"
            f.attrs["re"] = np.nan if ref.re is None else ref.re
            f.attrs["length_m"] = float(length)
            f.attrs["speed_m_per_s"] = float(speed)
            f.attrs["mesh"] = ref.mesh
            f.attrs["n_cells"] = ref.n_cells
            f.attrs["lid_corners"] = ref.lid_corners
            f.attrs["nonlinear_iterations"] = ref.nonlinear_iterations
            for key in _SCALARS:
                f.attrs[key] = getattr(ref, key)
            f.attrs["summary"] = json.dumps(summ, sort_keys=True)
            f.attrs["config"] = config_json
            g = f.create_group("grid")
            g.attrs["indexing"] = "[j, i] = value at (x_over_L[i], y_over_L[j])"
            for name, data, unit in (
                ("x_over_L", s, "L"), ("y_over_L", s, "L"),
                ("u_over_U", vel[..., 0], "U"), ("v_over_U", vel[..., 1], "U"),
                ("speed_over_U", np.hypot(vel[..., 0], vel[..., 1]), "U"),
                ("psi_over_UL", psi, "U L"),
            ):
                g.create_dataset(name, data=data).attrs["units"] = unit
            for group, frame in (("centreline_u", cu), ("centreline_v", cv)):
                g = f.create_group(group)
                g.attrs["line"] = "x = L/2" if group == "centreline_u" else "y = L/2"
                for col in frame.columns:
                    ds = g.create_dataset(col, data=frame[col].to_numpy())
                    ds.attrs["units"] = "L" if col.endswith("_over_L") else "U"
            g = f.create_group("fem")
            g.attrs["velocity_element"] = "ElementVector(ElementTriP2()), component-interleaved"
            g.attrs["stream_function_element"] = "ElementTriP3()"
            g.attrs["mesh_rule"] = "graded tensor grid on grid_lines, rectangles cut into 4"
            g.create_dataset("grid_lines", data=ref.fem.xs).attrs["units"] = "L"
            g.create_dataset("velocity_dofs", data=ref.fem.u_dofs).attrs["units"] = "U"
            g.create_dataset("psi_dofs", data=ref.fem.psi_dofs).attrs["units"] = "U L"
            g.create_dataset("points", data=ref.fem.mesh.p).attrs["units"] = "L"
            g.create_dataset("triangles", data=ref.fem.mesh.t)

    write_atomically(out_dir / "stokes.h5", write_h5)
    write_atomically(out_dir / "centreline_u.csv", lambda p: cu.to_csv(p, index=False))
    write_atomically(out_dir / "centreline_v.csv", lambda p: cv.to_csv(p, index=False))
    write_atomically(
        out_dir / "summary.json",
        lambda p: p.write_text(json.dumps(summ, indent=2, sort_keys=False) + "\n"),
    )


def load_reference(path: Path) -> Reference:
    """Rebuild the :class:`Reference` stored in ``stokes.h5`` (non-dimensional units).

    The mesh is rebuilt from the stored grid lines and the stored P2 velocity and P3 stream
    function degrees of freedom are evaluated on it, so ``velocity`` and ``stream_function``
    reproduce the solved reference to round-off (not an interpolant of the sample grid).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"Reference file {path} does not exist; run the reference step.")
    try:
        with h5py.File(path, "r") as f:
            if int(f.attrs.get("format_version", -1)) != FORMAT_VERSION:
                raise ValueError("format version differs")
            g = f["fem"]
            xs, u_dofs, psi_dofs = g["grid_lines"][()], g["velocity_dofs"][()], g["psi_dofs"][()]
            attrs = dict(f.attrs)
    except (OSError, KeyError, ValueError) as err:
        raise ValueError(
            f"Reference file {path} is not a readable reference (format {FORMAT_VERSION}): "
            f"{err}; rerun the reference step to rewrite it."
        ) from None
    re = float(attrs["re"])
    return Reference(
        fem=CavityField(xs, u_dofs, psi_dofs),
        mesh=str(attrs["mesh"]),
        re=None if np.isnan(re) else re,
        n_cells=int(attrs["n_cells"]),
        lid_corners=str(attrs["lid_corners"]),
        nonlinear_iterations=int(attrs["nonlinear_iterations"]),
        **{key: float(attrs[key]) for key in _SCALARS},
    )
