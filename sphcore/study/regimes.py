"""Regimes of a study: a Reynolds number and an end time each (study.regimes), and what they
make of each scheme's parameters.

With L, U and rho0 fixed by the physics block, a regime's Re sets the viscosity
eta = rho0 U L / Re, and its end time replaces each scheme's own (steps or t_end). A regime at
the physics block's Re is the paper's: there every scheme keeps its configured numerics, the
paper's dt = 2e-5 s included. Outside it, `paper` takes its time step from its own limits
(viscous, acoustic, wall force) unless the regime sets one (docs/schemes/paper.md, "Outside
the paper's regime"); `tvf` and `delta` take theirs from their limits as always. A regime may
set any scheme's numerics (study.regimes[i].numerics.<scheme>); a time step it sets must not
exceed the scheme's stability limits at any resolution of the study.

The default, one regime with neither key set, is the paper's study unchanged: same case ids,
paths and numbers. With several regimes, case ids start with the regime's name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from sphcore.schemes import get_record, params_from_dict


@dataclass(frozen=True)
class Regime:
    """One regime: ``name`` (in case ids and paths), ``reynolds`` Re = rho0 U L / eta and
    ``t_end`` [s] (None: each scheme's configured end), ``numerics`` per scheme."""

    name: str
    reynolds: float
    t_end: float | None
    paper_regime: bool
    numerics: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def navier_stokes(self) -> bool:
        """Whether the reference is the Navier-Stokes solve (Re > 1; Stokes at Re <= 1)."""
        return self.reynolds > 1.0


def physics_reynolds(physics: dict[str, Any]) -> float:
    """Re = rho0 U L / eta of the physics block."""
    return physics["rho0"] * physics["lid_speed"] * physics["length"] / physics["eta"]


def _same(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-9)


def default_name(reynolds: float, t_end: float | None) -> str:
    """``re{Re}`` and ``_t{t_end}`` when an end time is set, e.g. re100_t10."""
    return f"re{reynolds:g}" + ("" if t_end is None else f"_t{t_end:g}")


def regimes(config: dict[str, Any]) -> list[Regime]:
    """The study's regimes in config order (a validated config: defaults filled)."""
    base = physics_reynolds(config["physics"])
    out = []
    for entry in config["study"].get("regimes") or [{}]:
        re_ = base if entry.get("reynolds") is None else float(entry["reynolds"])
        t_end = entry.get("t_end")
        t_end = None if t_end is None else float(t_end)
        out.append(Regime(entry.get("name") or default_name(re_, t_end), re_, t_end,
                          _same(re_, base), dict(entry.get("numerics") or {})))
    return out


def several(config: dict[str, Any]) -> bool:
    """Whether the study has more than one regime (case ids and paths then carry it)."""
    return len(config["study"].get("regimes") or [{}]) > 1


def regime_values(config: dict[str, Any], scheme: str, regime: Regime) -> dict[str, Any]:
    """The parameter values of ``scheme`` in ``regime``: the physics block and
    numerics.<scheme>, then the regime's viscosity, end time and numerics; ``auto`` -> None."""
    block = dict(config.get("numerics", {}).get(scheme, {}))
    values = {**config["physics"], **block}
    if not regime.paper_regime:
        p = config["physics"]
        values["eta"] = p["rho0"] * p["lid_speed"] * p["length"] / regime.reynolds
        for key in get_record(scheme).regime_bound:  # e.g. the paper's dt: from the limits
            values[key] = None
    if regime.t_end is not None:
        values["t_end"] = regime.t_end
        values.pop("steps", None)  # the regime's end time, whichever a scheme lets win
    values.update(regime.numerics.get(scheme, {}))
    values = {k: (None if v == "auto" else v) for k, v in values.items()}
    values["scheme"] = scheme
    return values


def regime_params(config: dict[str, Any], scheme: str, regime: Regime) -> Any:
    """The parameters of ``scheme`` in ``regime`` (see ``regime_values``)."""
    return params_from_dict(regime_values(config, scheme, regime))


def check_regimes(config: dict[str, Any]) -> None:
    """One ValueError, naming the key, for the first regime that cannot run: a name used
    twice, parameters a scheme refuses, a time step it sets above a stability limit at a
    resolution of the study, or an end time that leaves no stored snapshot to judge (fewer
    steps than numerics.snapshots, or not past postprocessing.spin_up_s)."""
    found = regimes(config)
    names = [r.name for r in found]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise ValueError(f"config key study.regimes[{i}].name: {name!r} names two regimes; "
                             "give each regime its own name")
    study = config["study"]
    snapshots = int(config.get("numerics", {}).get("snapshots", 0))
    spin_up = float(config.get("postprocessing", {}).get("spin_up_s", 0.0))
    for i, regime in enumerate(found):
        where = f"study.regimes[{i}]"
        if regime.t_end is not None and regime.t_end <= spin_up:
            raise ValueError(f"config key {where}.t_end: {regime.t_end:g} s ends at or before "
                             f"the spin-up (postprocessing.spin_up_s = {spin_up:g} s): no stored "
                             "snapshot would be left to judge the claims on; give a later end")
        for scheme in study["schemes"]:
            try:
                params = regime_params(config, scheme, regime)
            except (TypeError, ValueError) as err:
                raise ValueError(f"config key {where}.numerics.{scheme}: {err}") from None
            _check_runs(config, scheme, regime, params, where, snapshots)


def _check_runs(config: dict[str, Any], scheme: str, regime: Regime, params: Any, where: str,
                snapshots: int) -> None:
    from sphcore.schemes import get_scheme

    module = get_scheme(scheme)
    own = regime.numerics.get(scheme, {})
    # a dt this regime sets, or outside the paper's Re one numerics.<scheme> sets, is checked;
    # in the paper's regime numerics.<scheme>.dt keeps today's warning (the paper's 2e-5 s
    # sits 2 % above the viscous limit at 80^2)
    set_here = own.get("dt") not in (None, "auto") or (
        not regime.paper_regime and getattr(params, "dt", None) is not None)
    key = f"{where}.numerics.{scheme}.dt" if "dt" in own else f"numerics.{scheme}.dt"
    for n in config["study"]["resolutions"]:
        dt = module.resolved_dt(params, n)
        if set_here:
            for name, limit in module.timestep_limits(params, n).items():
                if dt > limit * (1 + 1e-9):
                    raise ValueError(
                        f"config key {key}: dt = {dt:.3g} s exceeds {scheme}'s {name} limit "
                        f"{limit:.3g} s at n = {n} and Re = {regime.reynolds:g} (regime "
                        f"{regime.name}); lower it, or leave it unset to take the smallest "
                        "limit")
        steps = module.resolved_steps(params, n)
        if snapshots and steps < snapshots:
            what = f"{where}.t_end" if regime.t_end is not None else f"numerics.{scheme}"
            raise ValueError(f"config key {what}: {scheme} runs only {steps} steps at n = {n} "
                             f"(dt = {dt:.3g} s), fewer than the numerics.snapshots = "
                             f"{snapshots} it stores; give a later end time")


def viscous_ratios(config: dict[str, Any], regime: Regime, resolutions: list[int]
                   ) -> dict[str, dict[int, float]]:
    """scheme -> n -> dt / viscous limit 0.125 h^2/nu of the study's schemes in ``regime``
    (run health: above 1 a run's dt is not the one its formulation prescribes)."""
    from sphcore.schemes import get_scheme

    out: dict[str, dict[int, float]] = {}
    for scheme in config["study"]["schemes"]:
        params, module = regime_params(config, scheme, regime), get_scheme(scheme)
        out[scheme] = {}
        for n in resolutions:
            limit = module.timestep_limits(params, int(n)).get("viscous", math.nan)
            out[scheme][int(n)] = module.resolved_dt(params, int(n)) / limit
    return out
