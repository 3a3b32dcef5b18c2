"""Pre-relaxation: let a layout settle with every wall still before the lid moves.

The scheme runs unchanged except that the lid speed is 0. The uniform background pressure
(p = c^2 rho0 everywhere) pushes a disordered layout toward uniform spacing and XSPH damps the
motion. The run stops once the kinetic energy has peaked and decayed below ``ke_fraction`` of
its peak (checked every ~1 % of ``max_steps``, after ``min_steps``), or at ``max_steps``.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from .integrate import SimulationDiverged, simulate
from .io import RunData, write_run
from .params import CaseSpec, SchemeParams
from .run import case_id, initial_particles, result_to_run_data, start_positions

log = logging.getLogger("sphcore")


def relax_case(case: CaseSpec, params: SchemeParams, out: str | Path, *,
               ke_fraction: float = 1e-3, max_steps: int = 20000, min_steps: int = 100,
               initial_file: str | Path | None = None, threads: int = 1,
               with_seed: bool = False, progress: bool = True) -> RunData:
    """Relax a case's initial layout and write the relaxation as a run file to ``out``.

    Its final positions start the sheared ``_relaxed`` run. Attributes say why it stopped
    (``relax_stop_reason``: "ke_fraction" or "max_steps"), the peak and final kinetic energy
    [J/m] and the criterion used.
    """
    if not 0 < ke_fraction < 1:
        raise ValueError(f"relaxation ke_fraction must be in (0, 1), got {ke_fraction!r}")
    if not 1 <= min_steps <= max_steps:
        raise ValueError(f"relaxation needs 1 <= min_steps <= max_steps, got {min_steps}, "
                         f"{max_steps}")
    fluid_x = None if initial_file is None else start_positions(initial_file)
    still = initial_particles(case, params, fluid_x, lid_speed=0.0)
    run_params = params.replace(steps=max_steps)

    def settled(step: int, history: dict[str, np.ndarray]) -> bool:
        ke = history["kinetic_energy"]
        if step < min_steps or len(ke) == 0:
            return False
        peak = float(np.nanmax(ke))
        return peak > 0 and ke[-1] < ke_fraction * peak and ke[-1] < peak

    cid = case_id(case, relaxed=True, with_seed=with_seed)
    result = simulate(still, run_params, threads=threads, progress=progress,
                      label=f"{cid} (relaxation)", stop=settled)
    ke = result.history["kinetic_energy"]
    peak = float(np.nanmax(ke)) if len(ke) else 0.0
    final = float(ke[-1]) if len(ke) else 0.0
    reason = "ke_fraction" if result.steps_done < max_steps and result.status == "complete" \
        else "max_steps"
    if result.status == "complete" and reason == "max_steps":
        log.warning("%s: kinetic energy still %.3g of its peak after %d steps (max_steps)",
                    cid, final / peak if peak else 0.0, max_steps)
    extra = {"relaxed": True, "stage": "relaxation", "relax_stop_reason": reason,
             "ke_peak": peak, "ke_final": final, "ke_fraction": ke_fraction,
             "relax_steps": result.steps_done, "max_steps": max_steps, "min_steps": min_steps,
             "lid_speed_during_relaxation": 0.0}
    data = result_to_run_data(result, still, case, run_params, cid, extra)
    write_run(out, data)
    if result.status != "complete":
        raise SimulationDiverged(f"{cid} relaxation: {result.message}")
    log.info("%s: relaxed in %d steps, kinetic energy %.3g -> %.3g J/m (%s)", cid,
             result.steps_done, peak, final, reason)
    return data
