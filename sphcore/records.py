"""The run-record vocabulary every layer shares: history columns, run statuses, the
divergence error and the default checkpoint spacing. A leaf: imports nothing from sphcore."""

from __future__ import annotations

STATUS_COMPLETE = "complete"
STATUS_DIVERGED = "diverged"
STATUSES = (STATUS_COMPLETE, STATUS_DIVERGED)

# Steps (packing: iterations) between checkpoints by default: under 2 % of a run's time here
# and a few seconds of work at 80^2 (docs/performance.md, "Checkpoints").
CHECKPOINT_EVERY = 2000

# History columns, in storage order: name -> (unit, description). A scheme fills the columns it
# names in its HISTORY (the others stay NaN and are not written); column k of the loop's history
# array is HISTORY_FIELDS' k-th entry, addressed through the H_* indices below.
HISTORY_FIELDS = {
    "time": ("s", "t = s dt of the state after step s"),
    "kinetic_energy": ("J/m", "sum over fluid of m |v|^2 / 2 with the reported v (per unit depth)"),
    "max_speed": ("m/s", "max fluid |v| of the reported velocity"),
    "rho_min": ("kg/m^3", "min fluid density of the evaluation of step s"),
    "rho_max": ("kg/m^3", "max fluid density of the evaluation of step s"),
    "min_distance": ("m", "min fluid-fluid distance (within the kernel support) at step s"),
    "fluid_in_walls": ("1", "fluid particles outside [0, L]^2 (inside the wall layers)"),
}
H_TIME, H_KE, H_VMAX, H_RHO_MIN, H_RHO_MAX, H_DMIN, H_IN_WALLS = range(len(HISTORY_FIELDS))

# Why a run stopped early (codes returned by a scheme's compiled step loop).
FAIL_NONE, FAIL_NONFINITE, FAIL_LEFT = 0, 1, 2
FAIL_REASONS = {
    FAIL_NONFINITE: "a non-finite velocity or position",
    FAIL_LEFT: "a fluid particle leaving the cavity",
}


class SimulationDiverged(RuntimeError):
    """A run produced NaN/inf or a particle left the domain; the message names step and file."""
