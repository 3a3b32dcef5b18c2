"""Independent reference transcription of the `delta` scheme (delta-SPH; docs/schemes/delta.md
states the same formulation in this project's words).

This module was written from the formulation text alone (the quotes below are that text; the
`tvf` and `paper` formulations were read only for symbols and the wall layout), without
looking at the solver it is used to check. It is a plain, dense, O(N^2), vectorised NumPy
transcription in float64, meant for small states in tests: every fluid particle i is paired with
every fluid and wall particle j in
(N, N + M) matrices, and masks select the pairs and the kinds of j each sum runs over.

Units are SI throughout, in 2-D: positions and lengths in m, velocities in m/s, densities in
kg/m^3 (2-D, unit depth), pressures in Pa, mass m = rho0 * Delta^2 for every particle, times in
s, kinematic viscosity nu in m^2/s.

Neighbour rule (the formulation, "Rates of a fluid particle i (sums over j != i within 2h)" and
"A pair at r = 0 contributes nothing"): a pair (i, j) contributes when 0 < r < 2h, with the
cut-off read as strict (r < 2h; W vanishes at r = 2h anyway) and any pair at r = 0, the self
pair and two coincident distinct particles alike, contributing nothing to any sum (its
direction is undefined). The same rule selects the fluid neighbours of a wall particle.
"""

import numpy as np


def _alpha(h):
    """Normalisation alpha = 7 / (4 pi h^2) of the 2-D Wendland C2 kernel, in 1/m^2."""
    return 7.0 / (4.0 * np.pi * h * h)


def wendland_w(r, h):
    """Wendland C2 2-D kernel W(r), in 1/m^2, for distances r (m) and smoothing length h (m).

    the formulation: "q = r/h, alpha = 7/(4 pi h^2): W = alpha (1 - q/2)^4 (2q + 1) for q < 2,
    else 0".
    Array in, array out (float64).
    """
    r = np.asarray(r, dtype=np.float64)
    q = r / h
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    return np.where(q < 2.0, _alpha(h) * t**4 * (2.0 * q + 1.0), 0.0)


def wendland_dwdr(r, h):
    """Radial derivative dW/dr of the Wendland C2 2-D kernel, in 1/m^3.

    the formulation: "W'(r) = dW/dr = -5 alpha q (1 - q/2)^3 / h" (for q < 2, else 0).
    """
    r = np.asarray(r, dtype=np.float64)
    q = r / h
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    return np.where(q < 2.0, -5.0 * _alpha(h) * q * t**3 / h, 0.0)


def _pair_geometry(xa, xb, h):
    """Dense pair geometry between points xa (A, 2) and xb (B, 2), lengths in m.

    Returns (dx, r, mask, w, gradw, f):
      dx    (A, B, 2) x_ab = x_a - x_b (m)
      r     (A, B)    |x_ab| (m)
      mask  (A, B)    pair contributes: 0 < r < 2h (strict cut-off; r = 0 contributes nothing)
      w     (A, B)    W(r) on contributing pairs, else 0 (1/m^2)
      gradw (A, B, 2) grad_a W_ab = W'(r) x_ab / r on contributing pairs, else 0 (1/m^3)
      f     (A, B)    F_ab = x_ab . grad_a W_ab = r W'(r) on contributing pairs, else 0 (1/m^2)
    """
    dx = xa[:, None, :] - xb[None, :, :]
    r = np.sqrt(np.sum(dx * dx, axis=-1))
    mask = (r > 0.0) & (r < 2.0 * h)
    r_safe = np.where(mask, r, 1.0)
    w = np.where(mask, wendland_w(r_safe, h), 0.0)
    dwdr = np.where(mask, wendland_dwdr(r_safe, h), 0.0)
    # the formulation: "grad_i W_ij = W'(r) x_ij / r; F_ij = x_ij . grad_i W_ij = r W'(r) <= 0."
    gradw = (dwdr / r_safe)[:, :, None] * dx
    f = np.where(mask, r_safe * dwdr, 0.0)
    return dx, r, mask, w, gradw, f


def _as2(a):
    """A (K, 2) float64 array from positions or velocities (an empty input gives (0, 2))."""
    return np.asarray(a, dtype=np.float64).reshape(-1, 2)


def evaluate(xf, uf, rhof, xw, uw, *, spacing, h, c0, rho0, nu, delta=0.1) -> dict:
    """One evaluation of the `delta` scheme at the state given (the formulation).

    Arguments (SI, 2-D): xf (N, 2) fluid positions (m), uf (N, 2) fluid velocities (m/s),
    rhof (N,) fluid densities (kg/m^3), xw (M, 2) wall positions (m), uw (M, 2) prescribed wall
    velocities (m/s), spacing = Delta = L/n (m), h smoothing length (m), c0 sound speed (m/s),
    rho0 reference density (kg/m^3), nu kinematic viscosity (m^2/s), delta the dimensionless
    density-diffusion coefficient. Every particle has mass m = rho0 * spacing^2.

    Returns a dict of float64 arrays:
      'p'        (N,)   fluid pressure, linear EOS (Pa)
      'p_wall'   (M,)   wall pressure, Shepard mean of fluid neighbours' p (Pa), 0 without any
      'rho_wall' (M,)   rho0 + p_wall / c0^2 (kg/m^3)
      'u_ghost'  (M, 2) ghost velocity 2 u_w - Shepard mean of fluid neighbours' u (m/s),
                        2 u_w without fluid neighbours
      'drho'     (N,)   D rho_i (kg/m^3/s): continuity + density diffusion
      'a'        (N, 2) acceleration (m/s^2): pressure + laminar viscosity
    """
    xf = _as2(xf)
    uf = _as2(uf)
    rhof = np.asarray(rhof, dtype=np.float64).reshape(-1)
    xw = _as2(xw)
    uw = _as2(uw)
    h = float(h)
    c0 = float(c0)
    rho0 = float(rho0)
    nu = float(nu)
    delta = float(delta)
    n_fluid = xf.shape[0]
    n_wall = xw.shape[0]
    # the formulation: "m = rho0 Delta^2 for every particle."
    m = rho0 * float(spacing) ** 2

    # the formulation, Equation of state: "p = c0^2 (rho - rho0) (linear ...)".
    p = c0 * c0 * (rhof - rho0)

    # the formulation, Walls: "For each wall particle w, over its fluid neighbours f:
    # p_w = sum_f p_f W_wf / sum_f W_wf (0 without fluid neighbours), rho_w = rho0 + p_w/c0^2,
    # ghost velocity u_w^g = 2u_w - sum_f u_f W_wf / sum_f W_wf (u_w^g = 2u_w without fluid
    # neighbours). Evaluated at every evaluation, before the rates."
    # Fluid neighbours of w: fluid f with 0 < r_wf < 2h (wall-wall pairs never enter).
    _, _, mask_wf, w_wf, _, _ = _pair_geometry(xw, xf, h)
    has_fluid = np.any(mask_wf, axis=1)
    den = np.sum(w_wf, axis=1)
    ok = has_fluid & (den > 0.0)
    den_safe = np.where(ok, den, 1.0)
    p_wall = np.where(ok, (w_wf @ p) / den_safe, 0.0)
    u_mean = np.where(ok[:, None], (w_wf @ uf) / den_safe[:, None], 0.0)
    u_ghost = 2.0 * uw - u_mean
    rho_wall = rho0 + p_wall / (c0 * c0)

    # Columns j: the N fluid particles first, then the M wall particles.
    is_fluid_j = np.concatenate([np.ones(n_fluid, dtype=bool), np.zeros(n_wall, dtype=bool)])
    x_j = np.concatenate([xf, xw], axis=0)
    p_j = np.concatenate([p, p_wall])
    rho_j = np.concatenate([rhof, rho_wall])
    # Velocity of j in the continuity sum: fluid u_j; a wall j with its prescribed u_w.
    u_cont_j = np.concatenate([uf, uw], axis=0)
    # Velocity of j in the viscous sum: fluid u_j; a wall j with its ghost velocity u_w^g.
    u_visc_j = np.concatenate([uf, u_ghost], axis=0)

    # the formulation: "Rates of a fluid particle i (sums over j != i within 2h)"; "A pair at r = 0
    # contributes nothing" (mask = 0 < r < 2h, which also drops the self pair j = i).
    _, r, mask, _, gradw, f = _pair_geometry(xf, x_j, h)
    fluid_pair = mask & is_fluid_j[None, :]

    rho_i = rhof[:, None]
    p_i = p[:, None]

    # the formulation: "continuity, over fluid and wall j (a wall j with its prescribed velocity
    # u_w, not the ghost): D rho_i = sum_j m u_ij . grad_i W_ij"
    u_ij_cont = uf[:, None, :] - u_cont_j[None, :, :]
    drho_cont = np.sum(m * np.sum(u_ij_cont * gradw, axis=-1), axis=1)

    # the formulation: "density diffusion (Molteni & Colagrossi), over fluid j only, delta = 0.1:
    # D rho_i += delta h c0 sum_j (m/rho_j) 2(rho_i - rho_j) F_ij / r^2"
    r2_safe = np.where(fluid_pair, r * r, 1.0)
    diff_terms = np.where(
        fluid_pair,
        (m / rho_j[None, :]) * 2.0 * (rho_i - rho_j[None, :]) * f / r2_safe,
        0.0,
    )
    drho_diff = delta * h * c0 * np.sum(diff_terms, axis=1)
    drho = drho_cont + drho_diff

    # the formulation: "pressure, over fluid and wall j: a_i = -sum_j m (p_i + p_j)/(rho_i rho_j)
    # grad_i W_ij" (wall j with p_w and rho_w from the wall evaluation above).
    coef_p = np.where(mask, m * (p_i + p_j[None, :]) / (rho_i * rho_j[None, :]), 0.0)
    a_pres = -np.sum(coef_p[:, :, None] * gradw, axis=1)

    # the formulation: "laminar viscosity, over fluid j: a_i += sum_j m 4 nu F_ij u_ij /
    # ((rho_i + rho_j)(r^2 + 0.01h^2)); over wall j: the same with u_i - u_j^g in place of u_ij."
    # (wall j: rho_j = rho_w, u_j = u_w^g.)
    u_ij_visc = uf[:, None, :] - u_visc_j[None, :, :]
    coef_v = np.where(
        mask,
        m * 4.0 * nu * f / ((rho_i + rho_j[None, :]) * (r * r + 0.01 * h * h)),
        0.0,
    )
    a_visc = np.sum(coef_v[:, :, None] * u_ij_visc, axis=1)

    # the formulation: "No artificial viscosity, no XSPH, no wall force, no background pressure,
    # no energy equation."
    a = a_pres + a_visc

    return {
        "p": p,
        "p_wall": p_wall,
        "rho_wall": rho_wall,
        "u_ghost": u_ghost,
        "drho": drho,
        "a": a,
    }


def step(xf, uf, rhof, xw, uw, dt, *, spacing, h, c0, rho0, nu, delta=0.1) -> tuple:
    """One step of DualSPHysics's symplectic scheme (the formulation, "Time stepping").

    Two evaluations (walls re-evaluated at each, from the fluid state of that evaluation);
    wall particles never move and keep their prescribed velocities uw. dt in s, other
    arguments as in `evaluate`. Returns (x_new (N, 2) m, u_new (N, 2) m/s, rho_new (N,) kg/m^3).
    """
    params = {"spacing": spacing, "h": h, "c0": c0, "rho0": rho0, "nu": nu, "delta": delta}
    x = _as2(xf)
    u = _as2(uf)
    rho = np.asarray(rhof, dtype=np.float64).reshape(-1)
    dt = float(dt)
    # "1. at (x^n, u^n, rho^n): walls, then a^n, D rho^n;"
    ev_n = evaluate(x, u, rho, xw, uw, **params)
    # "2. half step: x^1/2 = x^n + (dt/2) u^n, u^1/2 = u^n + (dt/2) a^n,
    #     rho^1/2 = rho^n + (dt/2) D rho^n;"
    x_half = x + 0.5 * dt * u
    u_half = u + 0.5 * dt * ev_n["a"]
    rho_half = rho + 0.5 * dt * ev_n["drho"]
    # "3. at (x^1/2, u^1/2, rho^1/2): walls, then a^1/2, D rho^1/2;"
    ev_half = evaluate(x_half, u_half, rho_half, xw, uw, **params)
    # "4. u^{n+1} = u^n + dt a^1/2; x^{n+1} = x^n + dt (u^{n+1} + u^n)/2;
    #     rho^{n+1} = rho^n (2 - eps)/(2 + eps), eps = -(D rho^1/2 / rho^1/2) dt."
    u_new = u + dt * ev_half["a"]
    x_new = x + dt * (u_new + u) / 2.0
    eps = -(ev_half["drho"] / rho_half) * dt
    rho_new = rho * (2.0 - eps) / (2.0 + eps)
    return x_new, u_new, rho_new


def run(xf, uf, rhof, xw, uw, dt, steps, **same) -> tuple:
    """`steps` calls of `step` with time step dt (s); keyword arguments as in `step`.

    Returns the final (x (N, 2) m, u (N, 2) m/s, rho (N,) kg/m^3).
    """
    x = _as2(xf)
    u = _as2(uf)
    rho = np.asarray(rhof, dtype=np.float64).reshape(-1)
    for _ in range(int(steps)):
        x, u, rho = step(x, u, rho, xw, uw, dt, **same)
    return x, u, rho


def sound_speed_auto(U, n, Re) -> float:
    """The `auto` sound speed c0 = 10 U max(1, sqrt(n/Re)), in m/s (U in m/s, n the number of
    fluid particles per side, Re = U L / nu dimensionless)."""
    return float(10.0 * U * max(1.0, np.sqrt(n / Re)))


def timestep(h, c0, U, nu) -> float:
    """Default time step dt = min(0.25 h/(c0 + U), 0.125 h^2/nu), in s (h in m, c0 and U in
    m/s, nu in m^2/s)."""
    return float(min(0.25 * h / (c0 + U), 0.125 * h * h / nu))
