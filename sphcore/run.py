"""One cavity run end to end: layout -> particles -> (checks) -> simulate -> run file."""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

import numpy as np

from .cavity import fluid_layout
from .integrate import (
    HISTORY_FIELDS,
    RunResult,
    SimulationDiverged,
    simulate,
    timestep_limits,
    timestep_warnings,
)
from .io import RunData, provenance, read_run, write_run
from .params import CaseSpec, SchemeParams
from .particles import Particles, cavity_particles

log = logging.getLogger("sphcore")


def case_id(case: CaseSpec, relaxed: bool = False, with_seed: bool = False) -> str:
    """``{distribution}_{n}``, ``_s{seed}`` with several seeds, ``_relaxed`` for relaxed starts."""
    out = f"{case.distribution}_{case.n}"
    if with_seed:
        out += f"_s{case.seed}"
    if relaxed:
        out += "_relaxed"
    return out


def initial_particles(case: CaseSpec, params: SchemeParams, fluid_x: np.ndarray | None = None,
                      lid_speed: float | None = None) -> Particles:
    """Particles of a case; ``fluid_x`` [m] replaces the generated layout (relaxed starts),
    ``lid_speed`` [m/s] the configured one (0 for pre-relaxation)."""
    if fluid_x is None:
        fluid_x = fluid_layout(case, params.length)
    if fluid_x.shape != (case.n * case.n, 2):
        raise ValueError(f"initial positions have shape {fluid_x.shape}, expected "
                         f"({case.n * case.n}, 2) for n = {case.n}")
    inside = (fluid_x > 0).all() and (fluid_x < params.length).all()
    if not inside:
        raise ValueError("initial fluid positions must lie strictly inside the cavity (0, L)^2")
    return cavity_particles(fluid_x, case.n, params, lid_speed=lid_speed)


def result_to_run_data(result: RunResult, initial: Particles, case: CaseSpec,
                       params: SchemeParams, cid: str,
                       extra_attrs: dict[str, Any] | None = None) -> RunData:
    """Package a simulation result with its metadata as a run file's content."""
    nf = initial.n_fluid
    st = result.particles
    attrs: dict[str, Any] = {
        "case_id": cid,
        "distribution": case.distribution,
        "n": case.n,
        "seed": case.seed,
        "jitter": case.jitter,
        "boundary": case.boundary,
        "scheme": params.scheme,
        "dt": params.dt,
        "steps": params.steps,
        "steps_done": result.steps_done,
        "params": params.to_dict(),
        "timestep_limits": timestep_limits(params, case.n),
        "wall_seconds": result.wall_seconds,
        "particle_steps_per_second": result.particle_steps_per_second,
        "n_fluid": nf,
        "n_wall": initial.n_wall,
        "spacing": initial.spacing,
        "h": initial.h,
        "particle_mass": float(initial.mass[0]),
        "status": result.status,
        "message": result.message,
    }
    attrs.update(provenance())
    attrs.update(extra_attrs or {})
    snaps = {step: dict(arrays, time=step * params.dt) for step, arrays in result.snapshots}
    return RunData(
        attrs=attrs,
        initial_x=initial.x[:nf].copy(),
        initial_v=initial.v[:nf].copy(),
        walls_x=initial.x[nf:].copy(),
        walls_v=initial.v[nf:].copy(),
        final={"x": st.x[:nf].copy(), "v": st.v[:nf].copy(), "rho": st.rho[:nf].copy(),
               "p": st.p[:nf].copy(), "e": st.e[:nf].copy()},
        history=result.history,
        snapshots=snaps,
    )


def write_initial(case: CaseSpec, params: SchemeParams, out: str | Path,
                  relaxed: bool = False, with_seed: bool = False) -> RunData:
    """Write a case's initial state as a run file with zero steps (status "complete"), so that
    ``run_case(initial_file=...)`` and plots read it like any other state."""
    particles = initial_particles(case, params)
    result = RunResult(particles, 0, "complete", "initial state, no steps", {
        name: np.empty(0) for name in HISTORY_FIELDS})
    cid = case_id(case, relaxed=relaxed, with_seed=with_seed)
    data = result_to_run_data(result, particles, case, params, cid, {"stage": "initial"})
    data.attrs["steps"] = 0
    write_run(out, data)
    return data


def start_positions(initial_file: str | Path) -> np.ndarray:
    """Final fluid positions [m] of a complete run file (an initial state or a relaxation)."""
    src = read_run(initial_file, snapshots=False)
    if not src.complete:
        raise ValueError(f"initial file {initial_file} has status {src.attrs.get('status')!r}; "
                         "rerun the step that made it")
    return src.final["x"]


def run_case(case: CaseSpec, params: SchemeParams, out: str | Path, *,
             snapshot_every: int = 0, history_every: int = 1, threads: int = 1,
             initial_file: str | Path | None = None, relaxed: bool = False,
             with_seed: bool = False, progress: bool = True) -> RunData:
    """Run one case and write its run file to ``out``.

    ``initial_file``: a run file (an initial state or a relaxation) whose final positions start
    this run, at rest. Raises SimulationDiverged after writing the file (status "diverged").
    """
    fluid_x = None
    extra: dict[str, Any] = {"relaxed": relaxed}
    if initial_file is not None:
        fluid_x = start_positions(initial_file)
        extra["initial_file"] = str(initial_file)
    particles = initial_particles(case, params, fluid_x)
    for warning in timestep_warnings(params, case.n):
        log.warning(warning)
    cid = case_id(case, relaxed=relaxed, with_seed=with_seed)
    t0 = time.perf_counter()
    result = simulate(particles, params, snapshot_every=snapshot_every,
                      history_every=history_every, threads=threads, progress=progress,
                      label=cid)
    log.info("%s: %s in %.1f s (%.3g particle-steps/s)", cid, result.message,
             time.perf_counter() - t0, result.particle_steps_per_second)
    data = result_to_run_data(result, particles, case, params, cid, extra)
    write_run(out, data)
    if result.status != "complete":
        raise SimulationDiverged(f"{cid}: {result.message}; the file {out} holds the last good "
                                 "state with status 'diverged'. Lower dt or check the parameters.")
    return data
