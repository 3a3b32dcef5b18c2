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
  wall layout puts both top corners into the lid row instead; the difference is confined to
  the corner elements (``lid_corners="lid"`` gives the other choice, and the tests show that
  the two agree far below the accuracy target away from the corners).
* Navier-Stokes (``re`` not None): Picard iterations from the Stokes solution, then Newton
  iterations, until the relative change of the velocity is below 1e-10.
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
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pandas as pd
import scipy.sparse as sp
from scipy.optimize import minimize, minimize_scalar
from scipy.sparse.linalg import spsolve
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

__all__ = [
    "Reference",
    "graded_nodes",
    "load_reference",
    "solve_reference",
    "write_reference",
]

DEFAULT_N_CELLS = 48
DEFAULT_GRADING = 1.5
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
    of the central to the end cell width grows like cosh(g)^2.  The result is exactly
    symmetric, ``x == 1 - x[::-1]``.
    """
    n_cells = _check_n_cells(n_cells)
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

    def __init__(self, xs: np.ndarray, u_dofs: np.ndarray, psi_dofs: np.ndarray) -> None:
        self.xs = np.asarray(xs, dtype=float)
        self.mesh = _cavity_mesh(self.xs)
        # Evaluation only needs the numbering and the mapping, so a cheap quadrature will do.
        self.ubasis = Basis(self.mesh, ElementVector(ElementTriP2()), intorder=1)
        self.psibasis = self.ubasis.with_element(ElementTriP3())
        self.u_dofs = np.asarray(u_dofs, dtype=float)
        self.psi_dofs = np.asarray(psi_dofs, dtype=float)
        if self.u_dofs.shape != (self.ubasis.N,) or self.psi_dofs.shape != (self.psibasis.N,):
            raise ValueError(
                "degree-of-freedom vectors do not match the mesh built from the grid lines: "
                f"velocity {self.u_dofs.shape} vs ({self.ubasis.N},), "
                f"stream function {self.psi_dofs.shape} vs ({self.psibasis.N},)."
            )

    def _scalar_basis(self, elem: Any, pts: np.ndarray, cells: np.ndarray) -> list[Any]:
        mapping = self.ubasis.mapping
        local = mapping.invF(pts.T[:, :, None], tind=cells)
        nbfun = elem.refdom.nnodes * elem.nodal_dofs + 3 * elem.facet_dofs + elem.interior_dofs
        return [elem.gbasis(mapping, local, k, tind=cells)[0] for k in range(nbfun)]

    def _velocity_parts(self, points: Any, gradient: bool) -> np.ndarray:
        pts = _as_points(points)
        cells = _locate(self.xs, pts)
        phis = self._scalar_basis(ElementTriP2(), pts, cells)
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
            out += coef[k].T * phi.value[:, 0, None]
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
        phis = self._scalar_basis(ElementTriP3(), pts, cells)
        coef = self.psi_dofs[self.psibasis.element_dofs[:, cells]]
        return sum(coef[k] * phi.value[:, 0] for k, phi in enumerate(phis))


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


def _solve_linear(
    matrix: sp.spmatrix, rhs: np.ndarray, x_bc: np.ndarray, fixed: np.ndarray
) -> tuple[np.ndarray, float]:
    """Solve ``matrix x = rhs`` with ``x[fixed] = x_bc[fixed]``; return x and the relative residual."""
    a, b, _, interior = condense(matrix, rhs, x=x_bc, D=fixed)
    a = sp.csc_matrix(a)
    xi = spsolve(a, b)
    res = float(np.linalg.norm(a @ xi - b) / max(np.linalg.norm(b), np.finfo(float).tiny))
    x = x_bc.copy()
    x[interior] = xi
    return x, res


def _refine_extremum(
    f: Any, start: np.ndarray, lower: np.ndarray, upper: np.ndarray, sign: float
) -> tuple[np.ndarray, float]:
    """Local optimisation of ``sign * f`` (minimised) from ``start``, kept inside a box."""

    def objective(z: np.ndarray) -> float:
        z = np.clip(z, lower, upper)
        return sign * float(f(z[None, :])[0])

    scale = float(np.max(np.abs(f(start[None, :]))))
    opt = minimize(
        objective,
        start,
        method="Nelder-Mead",
        options={"xatol": 1e-10, "fatol": 1e-14 * max(scale, 1e-300), "maxiter": 4000},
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
    on_lid = np.isclose(locs[1], 1.0)
    if lid_corners == "wall":
        on_lid &= (locs[0] > 0.0) & (locs[0] < 1.0)
    x_bc = np.zeros(nu + npr)
    lid_u = np.intersect1d(u_bnd, iu[on_lid[iu]])
    x_bc[lid_u] = 1.0
    p_pin = int(np.argmin((pbasis.doflocs[0] - 0.5) ** 2 + pbasis.doflocs[1] ** 2))
    fixed = np.concatenate((u_bnd, [nu + p_pin]))

    x, residual = _solve_linear(stokes, np.zeros(nu + npr), x_bc, fixed)
    iterations = 0
    if re is not None and re > 0:
        newton = False
        for iterations in range(1, _MAX_NONLINEAR_ITER + 1):
            wind = {"a": ubasis.interpolate(x[:nu])}
            if newton:
                jac = re * _newton.assemble(ubasis, **wind)
                rhs = np.concatenate((re * _newton_rhs.assemble(ubasis, **wind), np.zeros(npr)))
            else:
                jac = re * _picard.assemble(ubasis, **wind)
                rhs = np.zeros(nu + npr)
            matrix = stokes + sp.block_diag((jac, sp.csr_matrix((npr, npr))), format="csr")
            x_new, residual = _solve_linear(matrix, rhs, x_bc, fixed)
            change = np.linalg.norm(x_new[:nu] - x[:nu]) / np.linalg.norm(x_new[:nu])
            x = x_new
            if change < _NONLINEAR_TOL:
                break
            # Picard is robust from far away, Newton converges fast once close.
            newton = newton or change < 1e-2
        else:
            raise RuntimeError(
                f"Navier-Stokes iterations at re={re} did not converge in "
                f"{_MAX_NONLINEAR_ITER} steps (last relative change {change:.2e}); "
                "use a finer mesh or continue from a lower Reynolds number."
            )
    u_dofs = x[:nu]

    # Stream function: -Lap(psi) = omega, psi = 0 on the walls (P3).
    psibasis = ubasis.with_element(ElementTriP3())
    lap = _laplace.assemble(psibasis)
    rhs = _vorticity.assemble(psibasis, u=ubasis.interpolate(u_dofs))
    psi_bnd = psibasis.get_dofs().all()
    psi_dofs, _ = _solve_linear(lap, rhs, np.zeros(psibasis.N), psi_bnd)

    fld = CavityField.__new__(CavityField)
    fld.xs, fld.mesh, fld.ubasis, fld.psibasis = xs, mesh, ubasis, psibasis
    fld.u_dofs, fld.psi_dofs = u_dofs, psi_dofs

    # Primary vortex: minimum of psi, from the nodal values then refined.
    plocs = psibasis.doflocs
    k = int(np.argmin(psi_dofs))
    centre, psi_min = _refine_extremum(
        fld.stream_function, plocs[:, k], np.zeros(2), np.ones(2), sign=1.0
    )
    # Bottom-left corner eddy: maximum of psi > 0 within [0, 0.2]^2.
    box = (plocs[0] <= 0.2) & (plocs[1] <= 0.2)
    k = np.flatnonzero(box)[np.argmax(psi_dofs[box])]
    if psi_dofs[k] > 0:
        eddy, eddy_psi = _refine_extremum(
            fld.stream_function, plocs[:, k], np.zeros(2), np.full(2, 0.2), sign=-1.0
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
