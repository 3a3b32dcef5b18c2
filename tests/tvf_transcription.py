"""An O(N^2) NumPy transcription of docs/schemes/tvf.md (transport-velocity SPH), written from its
formulas.

Used as a test oracle for the Numba `tvf` scheme; it does not import or read sphcore.
"""

from __future__ import annotations

import numpy as np

# Reading of docs/schemes/tvf.md's "A pair at r = 0 contributes nothing (its direction is
# undefined)":
# a pair of distinct particles i != j at exactly r = 0 is dropped from every sum (volume,
# wall boundary condition, all accelerations); only the self term W_ii = W(0) of the volume
# sum is kept. A pair interacts when 0 < r < 3h (strict, as "r < 3h" in docs/schemes/tvf.md).


def _sigma(h: float) -> float:
    return 7.0 / (478.0 * np.pi * h * h)


def quintic_w(r: np.ndarray, h: float) -> np.ndarray:
    """Quintic spline W(r) [1/m^2], support 3h, sigma = 7/(478 pi h^2).

    r [m] (any shape), h [m]. Each bracket (3-q)^5, (2-q)^5, (1-q)^5 counts only while positive.
    """
    q = np.asarray(r, dtype=float) / h
    t3 = np.where(q < 3.0, 3.0 - q, 0.0)
    t2 = np.where(q < 2.0, 2.0 - q, 0.0)
    t1 = np.where(q < 1.0, 1.0 - q, 0.0)
    return _sigma(h) * (t3**5 - 6.0 * t2**5 + 15.0 * t1**5)


def quintic_dwdr(r: np.ndarray, h: float) -> np.ndarray:
    """dW/dr [1/m^3] (<= 0), r [m], h [m]; zero at and beyond r = 3h."""
    q = np.asarray(r, dtype=float) / h
    t3 = np.where(q < 3.0, 3.0 - q, 0.0)
    t2 = np.where(q < 2.0, 2.0 - q, 0.0)
    t1 = np.where(q < 1.0, 1.0 - q, 0.0)
    return _sigma(h) / h * (-5.0 * t3**4 + 30.0 * t2**4 - 75.0 * t1**4)


def wall_lattice(n: int, length: float) -> np.ndarray:
    """The 16n + 64 wall dummy particles [m], shape (16n + 64, 2).

    Positions ((i+1/2)d, (j+1/2)d), d = length/n, for i, j = -4..n+3 minus the n x n fluid cells
    (0 <= i, j < n). Order: i (x index) outer loop ascending, j (y index) inner loop ascending.
    """
    d = length / n
    pts = []
    for i in range(-4, n + 4):
        for j in range(-4, n + 4):
            if 0 <= i < n and 0 <= j < n:
                continue
            pts.append(((i + 0.5) * d, (j + 0.5) * d))
    out = np.array(pts, dtype=float)
    assert out.shape == (16 * n + 64, 2)
    return out


def lid_mask(wall_x: np.ndarray, length: float) -> np.ndarray:
    """True for wall particles with y > L [m] (the lid, corner blocks included)."""
    return np.asarray(wall_x)[:, 1] > length


def _pairs(x: np.ndarray, h: float):
    """Pair geometry over all particles: dx = x_i - x_j, r, W, grad_i W, F = r W', mask."""
    dx = x[:, None, :] - x[None, :, :]
    r = np.sqrt((dx**2).sum(-1))
    pair = (r < 3.0 * h) & (r > 0.0)  # excludes self and coincident distinct particles
    w = np.where(pair, quintic_w(r, h), 0.0)
    dw = np.where(pair, quintic_dwdr(r, h), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        grad = np.where(pair[..., None], (dw / np.where(pair, r, 1.0))[..., None] * dx, 0.0)
    f = np.where(pair, r * dw, 0.0)
    return dx, r, w, grad, f, pair


def evaluate(
    fluid_x: np.ndarray,
    fluid_u: np.ndarray,
    fluid_ut: np.ndarray,
    wall_x: np.ndarray,
    wall_u: np.ndarray,
    *,
    h: float,
    mass: float,
    rho0: float,
    nu: float,
    c0: float,
    pb: float,
) -> dict[str, np.ndarray]:
    """One evaluation of docs/schemes/tvf.md at the given state.

    fluid_x [m], fluid_u (momentum velocity u) [m/s], fluid_ut (transport velocity u~) [m/s]:
    (N, 2); wall_x [m] (W, 2); wall_u [m/s] (W, 2) prescribed wall velocity. h [m], mass [kg]
    (rho0 Delta^2, the same for every particle), rho0 [kg/m^3], nu [m^2/s], c0 [m/s], pb [Pa].
    Returns a dict with:
      'V'        (N+W,) volumes 1/sum_j W_ij (fluid first, then walls) [m^2]
      'rho'      (N,)  fluid density m/V [kg/m^3]
      'p'        (N,)  fluid pressure c0^2 (rho - rho0) [Pa]
      'p_wall'   (W,)  wall pressure [Pa], 'rho_wall' (W,) [kg/m^3], 'u_ghost' (W, 2) [m/s]
      'a'        (N, 2) momentum acceleration (pressure + viscosity + no-slip + artificial
                 stress) [m/s^2]
      'ab'       (N, 2) background-pressure acceleration a^b [m/s^2]
      'a_pressure', 'a_viscous', 'a_wall_viscous', 'a_stress' (N, 2) each [m/s^2].
    """
    fx = np.asarray(fluid_x, dtype=float)
    fu = np.asarray(fluid_u, dtype=float)
    fut = np.asarray(fluid_ut, dtype=float)
    wx = np.asarray(wall_x, dtype=float).reshape(-1, 2)
    wu = np.asarray(wall_u, dtype=float).reshape(-1, 2)
    nf = fx.shape[0]
    x = np.concatenate([fx, wx])
    dx, r, w, grad, f, pair = _pairs(x, h)

    # Density and volume: all j, self included (W_ii = W(0)).
    vol = 1.0 / (quintic_w(np.zeros(1), h)[0] + w.sum(1))
    rho = mass / vol[:nf]
    p0 = rho0 * c0**2
    p = c0**2 * (rho - rho0)

    # Wall boundary condition over fluid neighbours only (Shepard with W).
    w_wf = w[nf:, :nf]
    sw = w_wf.sum(1)
    has = sw > 0.0
    safe = np.where(has, sw, 1.0)
    p_wall = np.where(has, (w_wf @ p) / safe, 0.0)
    u_hat = np.where(has[:, None], (w_wf @ fu) / safe[:, None], 0.0)
    rho_wall = rho0 * (p_wall / p0 + 1.0)
    u_ghost = 2.0 * wu - u_hat

    rho_all = np.concatenate([rho, rho_wall])
    p_all = np.concatenate([p, p_wall])
    u_all = np.concatenate([fu, u_ghost])  # walls carry the ghost velocity
    eta = rho_all * nu

    # Rows: fluid i; columns: all j.
    g = grad[:nf]  # (N, N+W, 2)
    fij = f[:nf]
    rr = r[:nf]
    vi2 = vol[:nf, None] ** 2
    vv = vi2 + vol[None, :] ** 2  # V_i^2 + V_j^2, (N, N+W)
    ri, rj = rho_all[:nf, None], rho_all[None, :]
    pt = (rj * p_all[:nf, None] + ri * p_all[None, :]) / (ri + rj)
    eta_ij = 2.0 * eta[:nf, None] * eta[None, :] / (eta[:nf, None] + eta[None, :])
    is_fluid_j = np.zeros(x.shape[0], dtype=bool)
    is_fluid_j[:nf] = True

    # Pressure, over all j.
    a_pressure = -(1.0 / mass) * ((vv * pt)[..., None] * g).sum(1)

    # Viscosity (fluid j) and no-slip (wall j, ghost velocity): same expression.
    coef = (1.0 / mass) * vv * eta_ij * fij / (rr**2 + 0.01 * h * h)
    du = fu[:, None, :] - u_all[None, :, :]
    term = coef[..., None] * du
    a_viscous = (term * is_fluid_j[None, :, None]).sum(1)
    a_wall_viscous = (term * ~is_fluid_j[None, :, None]).sum(1)

    # Artificial stress over fluid j: (A.gradW)_alpha = rho u_alpha ((u~ - u) . gradW).
    gf = g[:, :nf, :]  # (N, N, 2)
    diff = fut - fu
    ai_g = rho[:, None, None] * fu[:, None, :] * (diff[:, None, :] * gf).sum(-1)[..., None]
    aj_g = rho[None, :, None] * fu[None, :, :] * (diff[None, :, :] * gf).sum(-1)[..., None]
    a_stress = (1.0 / mass) * (vv[:, :nf, None] * 0.5 * (ai_g + aj_g)).sum(1)

    # Background pressure, over all j.
    ab = -(pb / mass) * (vv[..., None] * g).sum(1)

    a = a_pressure + a_viscous + a_wall_viscous + a_stress
    return {
        "V": vol,
        "rho": rho,
        "p": p,
        "p_wall": p_wall,
        "rho_wall": rho_wall,
        "u_ghost": u_ghost,
        "a": a,
        "ab": ab,
        "a_pressure": a_pressure,
        "a_viscous": a_viscous,
        "a_wall_viscous": a_wall_viscous,
        "a_stress": a_stress,
    }


def kdk_steps(
    fluid_x: np.ndarray,
    wall_x: np.ndarray,
    wall_u: np.ndarray,
    *,
    steps: int,
    dt: float,
    h: float,
    mass: float,
    rho0: float,
    nu: float,
    c0: float,
    pb: float,
) -> dict[str, np.ndarray]:
    """`steps` kick-drift-kick steps of docs/schemes/tvf.md from rest (u = u~ = 0), dt [s], walls
    fixed.

    Evaluates a and a^b at the initial positions, then per step: 1. u += dt/2 a;
    2. u~ = u + dt/2 a^b; 3. x += dt u~; 4. evaluate at the new x (with u, u~ of 1, 2);
    5. u += dt/2 a. Returns {'x' [m], 'u' [m/s] (after step 5), 'ut' [m/s] (of the last step 2),
    'rho' [kg/m^3], 'p' [Pa]} of the final state, shapes (N, 2) or (N,).
    """
    kw = dict(h=h, mass=mass, rho0=rho0, nu=nu, c0=c0, pb=pb)
    x = np.array(fluid_x, dtype=float)
    u = np.zeros_like(x)
    ut = np.zeros_like(x)
    ev = evaluate(x, u, ut, wall_x, wall_u, **kw)
    for _ in range(steps):
        u = u + 0.5 * dt * ev["a"]
        ut = u + 0.5 * dt * ev["ab"]
        x = x + dt * ut
        ev = evaluate(x, u, ut, wall_x, wall_u, **kw)
        u = u + 0.5 * dt * ev["a"]
    return {"x": x, "u": u, "ut": ut, "rho": ev["rho"], "p": ev["p"]}
