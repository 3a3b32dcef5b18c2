"""The ceiling benchmark's minimal WCSPH kernel (benchmarks/ceiling.py) is a real SPH step: a
lattice at rest stays at rest, a disturbed periodic box keeps its momentum and stays near rho0."""

from __future__ import annotations

import numpy as np


def load():
    from benchmarks import ceiling

    return ceiling


def test_ceiling_kernel_keeps_rest_and_momentum_and_moves_the_fluid() -> None:
    ceiling = load()
    run = ceiling.compiled(False)
    ceiling.check(run)  # rest stays rest, momentum to round-off (asserts inside)
    x, v, rho, d, mass = ceiling.box_state(16, 0.2)
    x1, v1, rho1 = run(x.copy(), v.copy(), rho.copy(), 20, 1.0, d, mass, 0.1 * d / ceiling.SOUND)
    assert np.all((x1 >= 0.0) & (x1 < 1.0))  # periodic wrap
    assert not np.array_equal(np.sort(x1, 0), np.sort(x, 0))  # the particles moved
    assert np.abs(rho1 / ceiling.RHO0 - 1.0).max() < 0.05  # weakly compressible: |drho| small


def test_tuned_ceiling_kernel_is_the_same_sph_step() -> None:
    """The tuned form (Verlet rows, blocked pass) computes the same equations as the cell-search
    form: the same particles after 40 steps of a disturbed box, to round-off (the two sum a
    particle's neighbours in different orders), and it keeps rest and momentum too."""
    ceiling = load()
    plain = ceiling.compiled(False)
    tuned = ceiling.compiled_rows(False)
    ceiling.check(tuned)
    x, v, rho, d, mass = ceiling.box_state(16, 0.2)
    dt = 0.1 * d / ceiling.SOUND
    xa, va, ra = plain(x.copy(), v.copy(), rho.copy(), 40, 1.0, d, mass, dt)
    xb, vb, rb = tuned(x.copy(), v.copy(), rho.copy(), 40, 1.0, d, mass, dt)
    # both return their particles in cell order of their own last sort: match them by position
    ia = np.lexsort((xa[:, 1], xa[:, 0]))
    ib = np.lexsort((xb[:, 1], xb[:, 0]))
    assert np.abs(xa[ia] - xb[ib]).max() < 1e-14  # [m], box of 1 m
    assert np.abs(va[ia] - vb[ib]).max() < 1e-12 * np.abs(va).max()
    assert np.abs(ra[ia] - rb[ib]).max() < 1e-12  # rho0 = 1
    assert np.abs(va[ia] - v[np.lexsort((x[:, 1], x[:, 0]))]).max() > 1e-6  # the flow evolved
