"""The reference solve: Taylor-Hood weak forms, sparse LU in nested-dissection order, Stokes
and Picard/Newton Navier-Stokes iterations, stream function and vortices (docs/reference.md)."""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu, spsolve
from skfem import (
    Basis,
    BilinearForm,
    ElementTriP1,
    ElementTriP2,
    ElementTriP3,
    ElementVector,
    LinearForm,
    condense,
)
from skfem.helpers import ddot, div, dot, grad

from sphcore.reference.mesh import _cavity_mesh, _check_n_cells, graded_nodes
from sphcore.reference.sample import CavityField, Reference, _refine_extremum

# Differs from a 256^2 solve by 5e-6 U on the centrelines and 2e-5 U anywhere on a 201^2
# sample grid (corners included); a short solve on one core (docs/performance.md).
DEFAULT_N_CELLS = 128
DEFAULT_GRADING = 3.0


# Nonlinear iterations stop when the relative velocity change drops below this.
_NONLINEAR_TOL = 1e-10
_MAX_NONLINEAR_ITER = 60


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

    Sparse LU (SuperLU) in nested-dissection order with diagonal pivots, which is much faster
    than the default column ordering for these 2-D problems (docs/performance.md), plus one step of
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
