"""One cavity case end to end: layout -> particles -> checks -> simulate -> run file, with the
study's divergence policy (fail or record) applied here, for runs and relaxations alike."""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

import numpy as np

from sphcore.cavity.layouts import fluid_layout, particle_mass, spacing
from sphcore.cavity.walls import wall_particles
from sphcore.files.checkpoints import CheckpointFile, checkpoint_path, initial_hash
from sphcore.files.runs import (
    RunData,
    prepare_output,
    provenance,
    read_run,
    read_run_or_quarantine,
    write_run,
)
from sphcore.params import CaseSpec
from sphcore.records import CHECKPOINT_EVERY, STATUS_COMPLETE, SimulationDiverged
from sphcore.schemes import get_scheme, timestep_warnings
from sphcore.solver.loop import RunResult, simulate
from sphcore.solver.particles import Particles

log = logging.getLogger("sphcore")

ON_DIVERGENCE = ("fail", "record")


def cavity_particles(fluid_x: np.ndarray, n: int, params: Any,
                     lid_speed: float | None = None) -> Particles:
    """Fluid at rest at the given positions [m] plus the scheme's walls; rho = rho0, p = 0,
    e = e0 (0 for a scheme without energy). ``lid_speed`` [m/s] overrides params.lid_speed (0
    for pre-relaxation with every wall still)."""
    scheme = get_scheme(params.scheme)
    speed = params.lid_speed if lid_speed is None else lid_speed
    wx, wv = wall_particles(scheme.WALLS, n, params.length, speed)
    nf = fluid_x.shape[0]
    x = np.ascontiguousarray(np.vstack([fluid_x, wx]), dtype=np.float64)
    v = np.vstack([np.zeros_like(fluid_x), wv]).astype(np.float64)
    nt = x.shape[0]
    rho = np.full(nt, params.rho0)
    p = np.zeros(nt)
    e = np.full(nt, float(getattr(params, "e0", 0.0)))
    mass = np.full(nt, particle_mass(n, params.length, params.rho0))
    d = spacing(n, params.length)
    return Particles(x, v, rho, p, e, mass, nf, params.h_factor * d, d)


def initial_particles(case: CaseSpec, params: Any, fluid_x: np.ndarray | None = None,
                      lid_speed: float | None = None) -> Particles:
    """Particles of a case; ``fluid_x`` [m] replaces the generated layout (prepared starts),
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


def result_to_run_data(result: RunResult, initial: Particles, case: CaseSpec, params: Any,
                       extra_attrs: dict[str, Any] | None = None) -> RunData:
    """Package a simulation result with its metadata as a run file's content."""
    scheme = get_scheme(params.scheme)
    nf = initial.n_fluid
    st = result.particles
    attrs: dict[str, Any] = {
        "case_id": case.case_id,
        "distribution": case.distribution,
        "n": case.n,
        "seed": case.seed,
        "jitter": case.jitter,
        "boundary": case.boundary,
        "start": case.start,
        "relaxed": case.relaxed,
        "scheme": params.scheme,
        "dt": scheme.resolved_dt(params, case.n),
        "steps": scheme.resolved_steps(params, case.n),
        "steps_done": result.steps_done,
        "params": params.to_dict(),
        "timestep_limits": scheme.timestep_limits(params, case.n),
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
    dt = attrs["dt"]
    snaps = {step: dict(arrays, time=step * dt) for step, arrays in result.snapshots}
    final = {"x": st.x[:nf].copy(), "v": st.v[:nf].copy(), "rho": st.rho[:nf].copy(),
             "p": st.p[:nf].copy()}
    if "e0" in params.to_dict():
        final["e"] = st.e[:nf].copy()
    return RunData(attrs=attrs, initial_x=initial.x[:nf].copy(), initial_v=initial.v[:nf].copy(),
                   walls_x=initial.x[nf:].copy(), walls_v=initial.v[nf:].copy(), final=final,
                   history=result.history, snapshots=snaps)


def write_initial(case: CaseSpec, params: Any, out: str | Path) -> RunData:
    """Write a case's initial state as a run file with zero steps (status "complete"), so that
    ``run_case(initial_file=...)`` and plots read it like any other state."""
    prepare_output(out)
    particles = initial_particles(case, params)
    result = RunResult(particles, 0, STATUS_COMPLETE, "initial state, no steps",
                       {name: np.empty(0) for name in get_scheme(params.scheme).HISTORY})
    data = result_to_run_data(result, particles, case, params, {"stage": "initial"})
    data.attrs["steps"] = 0
    write_run(out, data)
    return data


def read_start(initial_file: str | Path) -> RunData:
    """The run file a case starts from; a damaged one is moved aside (so that the step that
    makes it is planned again) and the error says so."""
    return read_run_or_quarantine(initial_file, snapshots=False)


def start_positions(initial_file: str | Path) -> np.ndarray:
    """Final fluid positions [m] of a complete run file (an initial state or a relaxation)."""
    src = read_start(initial_file)
    if not src.complete:
        raise ValueError(f"start file {initial_file} has status {src.attrs.get('status')!r}; "
                         "it cannot start a run. Rerun the step that made it (snakemake -R).")
    return src.final["x"]


def not_run(case: CaseSpec, initial_file: Path, out: Path) -> RunData:
    """The run file of a case whose start diverged (a relaxation under on_divergence: record):
    zero steps from the start's last state, status diverged, the reason in its message."""
    src = read_run(initial_file, snapshots=False)
    attrs = dict(src.attrs, case_id=case.case_id, start=case.start, relaxed=case.relaxed,
                 stage="run", steps_done=0, status=src.attrs["status"],
                 message=f"not run: its start {initial_file} (relaxation) ended "
                         f"{src.attrs['status']}: {src.attrs.get('message', '')}",
                 initial_file=str(initial_file), **provenance())
    data = RunData(attrs=attrs, initial_x=src.final["x"], initial_v=np.zeros_like(src.final["x"]),
                   walls_x=src.walls_x, walls_v=src.walls_v, final=src.final,
                   history={k: v[:0] for k, v in src.history.items()})
    write_run(out, data)
    log.warning("%s: %s; recorded as %s (on_divergence: record)", case.case_id,
                attrs["message"], out)
    return data


def diverged_path(out: str | Path) -> Path:
    """Where a diverged run keeps its last state under on_divergence = fail (run.diverged.h5)."""
    out = Path(out)
    return out.with_name(f"{out.stem}.diverged{out.suffix}")


def check_on_divergence(on_divergence: str) -> None:
    """One error when the divergence policy is not one of ON_DIVERGENCE."""
    if on_divergence not in ON_DIVERGENCE:
        raise ValueError(f"on_divergence must be one of {ON_DIVERGENCE}, got {on_divergence!r}")


def run_checkpoint(out: Path, stage: str, case: CaseSpec, params: Any, particles: Particles,
                   every: int, resume: bool, **identity: Any) -> CheckpointFile:
    """The checkpoint beside ``out`` of one stage of a case: used on ``resume`` only when it
    was made by the same stage, case, scheme, parameters, initial particles and solver
    sources (and the ``identity`` given: step counts, spacing, stopping rule)."""
    return CheckpointFile(checkpoint_path(out), every, {
        "stage": stage, "case": case.case_id, "scheme": params.scheme,
        "params": params.to_dict(),
        "initial": initial_hash(particles.x, particles.v, particles.rho, particles.p,
                                particles.e, particles.mass),
        **identity}, resume=resume, label=f"{case.case_id} ({stage})")


def finish(data: RunData, out: Path, on_divergence: str, what: str) -> RunData:
    """Write ``data`` to ``out``, applying the divergence policy: a diverged ``fail`` run is
    kept as run.diverged.h5 (never at ``out``) and raises; ``record`` keeps it at ``out``.
    The run's checkpoint goes once its file is written (the run has ended either way)."""
    check_on_divergence(on_divergence)
    if data.attrs["status"] == STATUS_COMPLETE or on_divergence == "record":
        write_run(out, data)
        checkpoint_path(out).unlink(missing_ok=True)
        if data.attrs["status"] != STATUS_COMPLETE:
            log.warning("%s: %s; recorded as %s with status 'diverged' (on_divergence: record)",
                        what, data.attrs["message"], out)
        return data
    kept = diverged_path(out)
    write_run(kept, data)
    checkpoint_path(out).unlink(missing_ok=True)
    raise SimulationDiverged(
        f"{what}: {data.attrs['message']}. Its last good state is in {kept} (status "
        "'diverged'). Lower dt or check the parameters, or set study.on_divergence: record to "
        "keep going and report it as diverged.")


def run_case(case: CaseSpec, params: Any, out: str | Path, *, snapshot_every: int = 0,
             snapshots: int = 0, history_every: int = 1, threads: int = 1,
             initial_file: str | Path | None = None, on_divergence: str = "fail",
             progress: bool = True, checkpoint_every: int = CHECKPOINT_EVERY,
             resume: bool = False) -> RunData:
    """Run one case and write its run file to ``out`` (see ``finish`` for a diverged run).

    Snapshots every ``snapshot_every`` steps, or ``snapshots`` of them equally spaced (every
    steps // snapshots steps, the last at the end).

    ``initial_file``: a run file (an initial state or a relaxation) whose final positions start
    this run, at rest. Leftovers of an earlier attempt (run.diverged.h5, temporary files) go
    first; the output is checked to be writable before the first step.

    The state is saved beside ``out`` every ``checkpoint_every`` steps (files.checkpoints);
    ``resume`` continues from that checkpoint when it belongs to this run.
    """
    check_on_divergence(on_divergence)
    out = prepare_output(out, also_remove=[diverged_path(out)])
    fluid_x = None
    extra: dict[str, Any] = {}
    if initial_file is not None:
        status = read_start(initial_file).attrs.get("status")
        if status != STATUS_COMPLETE and on_divergence == "record":
            return not_run(case, Path(initial_file), out)
        fluid_x = start_positions(initial_file)
        extra["initial_file"] = str(initial_file)
    particles = initial_particles(case, params, fluid_x)
    scheme = get_scheme(params.scheme)
    if not snapshot_every and snapshots:
        snapshot_every = max(1, scheme.resolved_steps(params, case.n) // snapshots)
    for warning in timestep_warnings(scheme, params, case.n):
        log.warning(warning)
    t0 = time.perf_counter()
    saves = run_checkpoint(out, "run", case, params, particles, checkpoint_every, resume,
                           snapshot_every=snapshot_every, history_every=history_every,
                           steps=scheme.resolved_steps(params, case.n))
    result = simulate(particles, scheme, params, snapshot_every=snapshot_every,
                      history_every=history_every, threads=threads, progress=progress,
                      label=case.case_id, checkpoint=saves)
    log.info("%s: %s in %.1f s (%.3g particle-steps/s)", case.case_id, result.message,
             time.perf_counter() - t0, result.particle_steps_per_second)
    data = result_to_run_data(result, particles, case, params, extra)
    return finish(data, out, on_divergence, case.case_id)

