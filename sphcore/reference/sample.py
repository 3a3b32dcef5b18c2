"""The solved reference and its evaluation at points (CavityField, Reference), centreline
samples, the scalar summary and the refinement of extrema (docs/reference.md)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from sphcore.reference.mesh import _as_points, _cavity_mesh, _locate
from sphcore.reference.p2_field import p2_velocity

if TYPE_CHECKING:  # pandas, scipy.optimize and scikit-fem load lazily: the fields step needs
    import pandas as pd  # none of them (it evaluates the velocity with p2_velocity)
    from skfem import Basis


class CavityField:
    """P2 velocity and P3 stream function on the graded cavity mesh, evaluated at points.

    Built from the grid lines ``xs`` and the degree-of-freedom vectors; everything else (mesh,
    numbering) follows deterministically, which is what makes the stored reference reloadable.
    The velocity is evaluated in NumPy (``p2_velocity``) from the mesh's triangles and the
    velocity dofs of each triangle (``cell_dofs``, taken from the solve or the reference file);
    the gradient and the stream function build scikit-fem bases on first use.
    """

    def __init__(
        self,
        xs: np.ndarray,
        u_dofs: np.ndarray,
        psi_dofs: np.ndarray,
        bases: tuple[Basis, Basis] | None = None,
        cell_dofs: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.xs = np.asarray(xs, dtype=float)
        self.u_dofs = np.asarray(u_dofs, dtype=float)
        self.psi_dofs = np.asarray(psi_dofs, dtype=float)
        self._bases = bases
        if cell_dofs is None:
            ubasis = self.ubasis
            cell_dofs = (ubasis.mesh.p, ubasis.mesh.t, ubasis.element_dofs)
        self.points, self.triangles, self.velocity_cell_dofs = (np.asarray(a) for a in cell_dofs)
        if self.u_dofs.shape != (int(self.velocity_cell_dofs.max()) + 1,):
            raise ValueError(
                "degree-of-freedom vectors do not match the mesh built from the grid lines: "
                f"velocity {self.u_dofs.shape} vs ({int(self.velocity_cell_dofs.max()) + 1},).")

    @property
    def ubasis(self) -> Basis:
        """The scikit-fem P2 vector basis (built on first use)."""
        return self._fem_bases()[0]

    @property
    def psibasis(self) -> Basis:
        """The scikit-fem P3 basis of the stream function (built on first use)."""
        return self._fem_bases()[1]

    @property
    def mesh(self) -> Any:
        """The scikit-fem mesh (built on first use)."""
        return self.ubasis.mesh

    def _fem_bases(self) -> tuple[Basis, Basis]:
        if self._bases is None:
            from skfem import Basis, ElementTriP2, ElementTriP3, ElementVector

            mesh = _cavity_mesh(self.xs)
            # Evaluation needs only the numbering and the mapping: a cheap quadrature will do.
            ubasis = Basis(mesh, ElementVector(ElementTriP2()), intorder=1)
            psibasis = ubasis.with_element(ElementTriP3())
            if self.u_dofs.shape != (ubasis.N,) or self.psi_dofs.shape != (psibasis.N,):
                raise ValueError(
                    "degree-of-freedom vectors do not match the mesh built from the grid "
                    f"lines: velocity {self.u_dofs.shape} vs ({ubasis.N},), "
                    f"stream function {self.psi_dofs.shape} vs ({psibasis.N},).")
            self._bases = (ubasis, psibasis)
        return self._bases

    def _scalar_basis(
        self, elem: Any, nbfun: int, pts: np.ndarray, cells: np.ndarray
    ) -> list[Any]:
        """Values and gradients of the ``nbfun`` local basis functions of ``elem`` at points."""
        mapping = self.ubasis.mapping
        local = mapping.invF(pts.T[:, :, None], tind=cells)
        return [elem.gbasis(mapping, local, k, tind=cells)[0] for k in range(nbfun)]

    def velocity_gradient(self, points: Any) -> np.ndarray:
        """(M, 2) points -> (M, 2, 2) velocity gradient, ``[m, a, b] = d u_a / d x_b`` (U/L)."""
        from skfem import ElementTriP2

        pts = _as_points(points)
        cells = _locate(self.xs, pts)
        phis = self._scalar_basis(ElementTriP2(), self.ubasis.Nbfun // 2, pts, cells)
        # ElementVector numbers the local dofs component-fastest: (phi_0 e_x, phi_0 e_y, ...).
        dofs = self.ubasis.element_dofs[:, cells]
        coef = self.u_dofs[dofs].reshape(len(phis), 2, -1)
        out = np.zeros((len(pts), 2, 2))
        for k, phi in enumerate(phis):
            out += coef[k].T[:, :, None] * phi.grad[:, :, 0].T[:, None, :]
        return out

    def velocity(self, points: Any) -> np.ndarray:
        """(M, 2) points in x/L, y/L -> (M, 2) velocity (u/U, v/U)."""
        pts = _as_points(points)
        return p2_velocity(self.points, self.triangles, self.velocity_cell_dofs, self.u_dofs,
                           pts, _locate(self.xs, pts))

    def stream_function(self, points: Any) -> np.ndarray:
        """(M, 2) points in x/L, y/L -> (M,) stream function psi/(U L)."""
        from skfem import ElementTriP3

        pts = _as_points(points)
        cells = _locate(self.xs, pts)
        phis = self._scalar_basis(ElementTriP3(), self.psibasis.Nbfun, pts, cells)
        coef = self.psi_dofs[self.psibasis.element_dofs[:, cells]]
        return sum(coef[k] * np.asarray(phi)[:, 0] for k, phi in enumerate(phis))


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


def _refine_extremum(
    f: Any, start: np.ndarray, lower: np.ndarray, upper: np.ndarray, sign: float, step: float
) -> tuple[np.ndarray, float]:
    """Minimise ``sign * f`` by Nelder-Mead from ``start`` (simplex size ``step``), in a box.

    The objective is scaled by its starting value so that the stopping rule (simplex edge
    below 1e-11, simplex values within 1e-15 relative) is independent of the magnitude.
    """
    from scipy.optimize import minimize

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


def _line_extremum(
    f: Any, s: np.ndarray, values: np.ndarray, sign: float
) -> tuple[float, float]:
    """Extremum (min for sign 1, max for -1) of a 1-D function sampled as ``values`` at ``s``.

    Refined by a bounded scalar search between the neighbours of the best sample.
    """
    from scipy.optimize import minimize_scalar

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
    import pandas as pd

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
