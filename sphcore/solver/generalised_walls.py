"""The Shepard means of the generalised wall condition (Adami, Hu & Adams 2012) that the
schemes with dummy wall particles share: over a wall particle's fluid neighbours, the
kernel-weighted pressure and velocity (docs/schemes/tvf.md and docs/schemes/delta.md,
"Walls"). Each scheme turns them into its wall density and ghost velocity itself."""

from __future__ import annotations

from numba import njit

from sphcore.solver.row_blocks import entry


@njit(cache=True, inline="always")
def fluid_shepard_means(i, n_fluid, p, u, nbr, cnt, start, w) -> tuple[float, float, float]:
    """Wall particle i's sum_f p_f W / sum_f W [Pa] and sum_f u_f W / sum_f W [m/s] (x, y) over
    its fluid neighbours f (its pair row from ``start[i]``, W in ``w``), summed in the row's
    order; 0 without fluid neighbours."""
    sw = 0.0
    sp = 0.0
    sx = 0.0
    sy = 0.0
    o = start[i]
    for k in range(cnt[i]):
        q = entry(o, k)
        j = nbr[q]
        if j < n_fluid:
            wij = w[q]
            sw += wij
            sp += p[j] * wij
            sx += u[j, 0] * wij
            sy += u[j, 1] * wij
    pw = sp / sw if sw > 0.0 else 0.0
    ux = sx / sw if sw > 0.0 else 0.0
    uy = sy / sw if sw > 0.0 else 0.0
    return pw, ux, uy
