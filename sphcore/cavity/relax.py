"""Pre-relaxation: let a layout settle with every wall still before the lid moves, and the
rule that decides when it has settled.

The scheme runs unchanged except that the lid speed is 0: under `paper` the uniform background
pressure (p = c^2 rho0 everywhere) pushes a disordered layout toward uniform spacing and XSPH
damps the motion. The run stops once the kinetic energy has peaked and decayed below
``ke_fraction`` of its peak (checked after every chunk of ~1 % of ``max_steps``, from
``min_steps`` on), or at ``max_steps``.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from sphcore.cavity.case import (
    check_on_divergence,
    diverged_path,
    finish,
    initial_particles,
    result_to_run_data,
    run_checkpoint,
    start_positions,
)
from sphcore.files.runs import RunData, prepare_output
from sphcore.params import CaseSpec
from sphcore.records import CHECKPOINT_EVERY, STATUS_COMPLETE
from sphcore.schemes import get_scheme
from sphcore.solver.loop import simulate

log = logging.getLogger("sphcore")


def settled(step: int, kinetic_energy: np.ndarray, ke_fraction: float, min_steps: int) -> bool:
    """True once ``step`` >= min_steps and the last kinetic energy [J/m] lies below
    ke_fraction of the peak so far (and below the peak itself), or when nothing has moved at
    all (a peak of exactly 0: the layout is an equilibrium of the scheme already, as any
    layout at rest is for a scheme whose density starts at rho0)."""
    if step < min_steps or len(kinetic_energy) == 0:
        return False
    peak = float(np.nanmax(kinetic_energy))
    last = float(kinetic_energy[-1])
    return peak == 0 or (last < ke_fraction * peak and last < peak)


def stop_summary(kinetic_energy: np.ndarray, steps_done: int, complete: bool, ke_fraction: float,
                 min_steps: int) -> dict[str, Any]:
    """Why a relaxation stopped ("ke_fraction" when the rule was met, "at_rest" when nothing
    moved in min_steps steps, "max_steps" when the cap came first, "diverged"), with the peak
    and final kinetic energy [J/m]."""
    peak = float(np.nanmax(kinetic_energy)) if len(kinetic_energy) else 0.0
    final = float(kinetic_energy[-1]) if len(kinetic_energy) else 0.0
    if not complete:
        reason = "diverged"
    elif settled(steps_done, kinetic_energy, ke_fraction, min_steps) and peak == 0:
        reason = "at_rest"
    elif settled(steps_done, kinetic_energy, ke_fraction, min_steps):
        reason = "ke_fraction"
    else:
        reason = "max_steps"
    return {"relax_stop_reason": reason, "ke_peak": peak, "ke_final": final,
            "relax_steps": steps_done}


def relax_case(case: CaseSpec, params: Any, out: str | Path, *, ke_fraction: float = 1e-3,
               max_steps: int = 20000, min_steps: int = 100,
               initial_file: str | Path | None = None, threads: int = 1,
               on_divergence: str = "fail", progress: bool = True,
               checkpoint_every: int = CHECKPOINT_EVERY, resume: bool = False) -> RunData:
    """Relax a case's initial layout and write the relaxation as a run file to ``out``.

    Its final positions start the sheared ``_relaxed`` run. Attributes say why it stopped
    (``relax_stop_reason``), the peak and final kinetic energy [J/m] and the criterion used. A
    diverged relaxation follows ``on_divergence`` exactly like a run (cavity.case.finish).
    Checkpoints and ``resume`` as for a run (cavity.case.run_case).
    """
    if not 0 < ke_fraction < 1:
        raise ValueError(f"relaxation ke_fraction must be in (0, 1), got {ke_fraction!r}")
    if not 1 <= min_steps <= max_steps:
        raise ValueError(f"relaxation needs 1 <= min_steps <= max_steps, got {min_steps}, "
                         f"{max_steps}")
    check_on_divergence(on_divergence)
    out = prepare_output(out, also_remove=[diverged_path(out)])
    fluid_x = None if initial_file is None else start_positions(initial_file)
    still = initial_particles(case, params, fluid_x, lid_speed=0.0)
    scheme = get_scheme(params.scheme)
    saves = run_checkpoint(out, "relaxation", case, params, still, checkpoint_every, resume,
                           steps=max_steps, ke_fraction=ke_fraction, min_steps=min_steps)
    result = simulate(still, scheme, params, steps=max_steps, threads=threads,
                      progress=progress, label=f"{case.case_id} (relaxation)",
                      stop=lambda step, hist: settled(step, hist["kinetic_energy"], ke_fraction,
                                                      min_steps), checkpoint=saves)
    summary = stop_summary(result.history["kinetic_energy"], result.steps_done,
                           result.status == STATUS_COMPLETE, ke_fraction, min_steps)
    if summary["relax_stop_reason"] == "max_steps":
        log.warning("%s: kinetic energy still %.3g of its peak after %d steps (max_steps)",
                    case.case_id, summary["ke_final"] / summary["ke_peak"]
                    if summary["ke_peak"] else 0.0, max_steps)
    extra = {"stage": "relaxation", **summary, "ke_fraction": ke_fraction,
             "max_steps": max_steps, "min_steps": min_steps, "lid_speed_during_relaxation": 0.0}
    data = result_to_run_data(result, still, case, params, extra)
    data.attrs["steps"] = max_steps
    finish(data, out, on_divergence, f"{case.case_id} relaxation")
    log.info("%s: relaxed in %d steps, kinetic energy %.3g -> %.3g J/m (%s)", case.case_id,
             result.steps_done, summary["ke_peak"], summary["ke_final"],
             summary["relax_stop_reason"])
    return data
