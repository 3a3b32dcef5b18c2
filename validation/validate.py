"""Validation of a scheme (`tvf`, `delta`, or any registered one) against the literature and
our own reference solves.

    python validation/validate.py --scheme tvf [--out results/validation/tvf.json]
    make validate        (tvf and delta)

1. Re = 100 (L = U = rho0 = 1, nu = 0.01), 50^2, regular, t = 10, velocities averaged over
   t = 9.6-10: u on x = 0.5 and v on y = 0.5 against Ghia, Ghia & Shin (1982; the 15 interior
   points of each table, validation/ghia1982_re100.csv) and against our steady Navier-Stokes
   reference at Re = 100 (sphcore.reference, 101 points per line, ends excluded).
2. Re = 1, the study's physics: 80^2, regular, t = 0.15 s, against the Stokes reference.
SPH velocities on a line are Shepard interpolations over fluid and wall particles (cubic
spline, support 2h, as the study's postprocessing). Errors are max and RMS over the points, /U.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sphcore.cavity.case import cavity_particles
from sphcore.cavity.layouts import regular_layout
from sphcore.post.interpolation import shepard_interpolate
from sphcore.reference import solve_reference
from sphcore.schemes import REGISTRY, get_scheme
from sphcore.solver.loop import simulate

HERE = Path(__file__).resolve().parent
LINES = {"u_vs_y": (0, "x"), "v_vs_x": (1, "y")}  # velocity component, the fixed coordinate


def line_points(line: str, coords: np.ndarray) -> np.ndarray:
    """Points (k, 2) of a centreline: u on x = 0.5 (varying y) or v on y = 0.5 (varying x)."""
    half = np.full_like(coords, 0.5)
    return np.column_stack([half, coords] if line == "u_vs_y" else [coords, half])


def sph_on_lines(params: Any, n: int, t_average: float, coords: dict[str, np.ndarray]
                 ) -> tuple[dict[str, np.ndarray], dict]:
    """Run the scheme of ``params`` on the n^2 regular lattice to params.t_end; mean
    Shepard-interpolated
    velocity / U on each line over the snapshots with t >= t_end - t_average (the final state
    alone when t_average is 0), and the run's facts."""
    scheme = get_scheme(params.scheme)
    parts = cavity_particles(regular_layout(n, params.length), n, params)
    dt = scheme.resolved_dt(params, n)
    every = max(1, round(max(t_average, dt) / 10 / dt))
    t0 = time.perf_counter()
    res = simulate(parts, scheme, params, snapshot_every=every, progress=False)
    seconds = time.perf_counter() - t0
    t_end = res.steps_done * dt
    states = [(s * dt, snap) for s, snap in res.snapshots if s * dt >= t_end - t_average - 1e-12]
    nf = parts.n_fluid
    wall_x, wall_v = parts.x[nf:], parts.v[nf:]
    d = params.length / n
    sums = {line: np.zeros(len(c)) for line, c in coords.items()}
    for _, snap in states:
        x = np.vstack([snap["x"], wall_x]) / params.length
        v = np.vstack([snap["v"], wall_v]) / params.lid_speed
        vol = np.concatenate([d * d * params.rho0 / snap["rho"], np.full(len(wall_x), d * d)])
        for line, c in coords.items():
            comp = LINES[line][0]
            vals, _ = shepard_interpolate(x, v[:, comp], vol / params.length**2, d / params.length,
                                          line_points(line, c))
            sums[line] += vals
    facts = {"n": n, "dt": dt, "steps": res.steps_done, "status": res.status,
             "states_averaged": len(states), "t_end": t_end, "wall_seconds": seconds,
             "particle_steps_per_second": res.particle_steps_per_second,
             "rho_min_over_rho0": float(np.nanmin(res.history["rho_min"][-10:])) / params.rho0,
             "rho_max_over_rho0": float(np.nanmax(res.history["rho_max"][-10:])) / params.rho0,
             "fluid_in_walls_max": float(np.nanmax(res.history["fluid_in_walls"]))}
    return {line: s / len(states) for line, s in sums.items()}, facts


def errors(got: np.ndarray, want: np.ndarray) -> dict[str, float]:
    """Max and RMS of |got - want| (both already / U)."""
    e = np.abs(got - want)
    return {"max": float(np.max(e)), "rms": float(np.sqrt(np.mean(e**2)))}


def reference_on_lines(re: float | None, coords: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Our scikit-fem reference (Stokes for None, else Navier-Stokes at re) on the lines, /U."""
    ref = solve_reference(128, 3.0, re=re)
    return {line: ref.velocity(line_points(line, c))[:, LINES[line][0]]
            for line, c in coords.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheme", choices=list(REGISTRY), default="tvf")
    parser.add_argument("--out", type=Path, default=None,
                        help="JSON file (default results/validation/SCHEME.json)")
    args = parser.parse_args()
    out = args.out or Path(f"results/validation/{args.scheme}.json")
    params_of = REGISTRY[args.scheme].params
    rows = []
    ghia = pd.read_csv(HERE / "ghia1982_re100.csv")
    ghia = ghia[(ghia["coord"] > 0) & (ghia["coord"] < 1)]  # the wall end points are boundary data
    fine = np.linspace(0.0, 1.0, 101)[1:-1]

    # 1. Re = 100, 50^2, t = 10, averaged over 9.6-10
    p100 = params_of(length=1.0, lid_speed=1.0, rho0=1.0, eta=0.01, t_end=10.0)
    coords = {line: ghia.loc[ghia["line"] == line, "coord"].to_numpy() for line in LINES}
    coords_fine = {line: fine for line in LINES}
    sph, facts100 = sph_on_lines(p100, 50, 0.4, coords)
    ns = reference_on_lines(100.0, coords)
    for line in LINES:
        want = ghia.loc[ghia["line"] == line, "value"].to_numpy()
        rows.append({"case": "Re = 100, 50², t = 10", "line": line, "against": "Ghia et al. 1982",
                     **errors(sph[line], want)})
        rows.append({"case": "Re = 100, 50², t = 10", "line": line,
                     "against": "scikit-fem Navier-Stokes", **errors(sph[line], ns[line])})
        rows.append({"case": "(reference check)", "line": line,
                     "against": "Navier-Stokes vs Ghia", **errors(ns[line], want)})

    # 2. Re = 1, the study's physics: 80^2 regular at t = 0.15 s, final state
    p1 = params_of()
    sph1, facts1 = sph_on_lines(p1, 80, 0.0, coords_fine)
    stokes = reference_on_lines(None, coords_fine)
    for line in LINES:
        rows.append({"case": "Re = 1, 80², t = 0.15 s", "line": line,
                     "against": "scikit-fem Stokes", **errors(sph1[line], stokes[line])})

    table = pd.DataFrame(rows)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    print(json.dumps({"re100": facts100, "re1": facts1}, indent=1))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"scheme": args.scheme, "errors": rows, "re100": facts100,
                               "re1": facts1}, indent=1))


if __name__ == "__main__":
    from sphcore.runtime import configure

    configure()
    main()
