"""The reference velocity at points in NumPy: the P2 (Taylor-Hood velocity) field of scikit-fem's
ElementVector(ElementTriP2()) on an affine triangle mesh, from the mesh and each triangle's
degrees of freedom. The ``fields`` step evaluates the reference this way without importing
scikit-fem, which took half of that step's time.
"""

from __future__ import annotations

import numpy as np


def p2_shape_functions(s: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The six P2 Lagrange shape functions at local coordinates (s, r) of the reference
    triangle (0, 0), (1, 0), (0, 1), in scikit-fem's ElementTriP2 order: the three vertices,
    then the edge midpoints of edges (0, 1), (1, 2), (0, 2). Returns (6, M)."""
    l0 = 1.0 - s - r  # barycentric coordinates
    return np.stack([l0 * (2.0 * l0 - 1.0), s * (2.0 * s - 1.0), r * (2.0 * r - 1.0),
                     4.0 * l0 * s, 4.0 * s * r, 4.0 * l0 * r])


def p2_velocity(points: np.ndarray, triangles: np.ndarray, cell_dofs: np.ndarray,
                dofs: np.ndarray, at: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Velocity (M, 2) at the points ``at`` (M, 2), each inside triangle ``cells[m]``.

    ``points`` (2, V) and ``triangles`` (3, T) are the mesh (scikit-fem's ``p`` and ``t``),
    ``cell_dofs`` (12, T) the global velocity dofs of each triangle, component-fastest
    (phi_0 e_x, phi_0 e_y, phi_1 e_x, ...), ``dofs`` the dof values. The local coordinates
    come from the affine map x = p_0 + [p_1 - p_0, p_2 - p_0] (s, r) of each triangle.
    """
    tri = triangles[:, cells]
    p0 = points[:, tri[0]]
    e1 = points[:, tri[1]] - p0
    e2 = points[:, tri[2]] - p0
    d = at.T - p0
    det = e1[0] * e2[1] - e1[1] * e2[0]
    s = (d[0] * e2[1] - d[1] * e2[0]) / det
    r = (e1[0] * d[1] - e1[1] * d[0]) / det
    phi = p2_shape_functions(s, r)
    coef = dofs[cell_dofs[:, cells]].reshape(6, 2, -1)
    return np.einsum("km,kcm->mc", phi, coef)
