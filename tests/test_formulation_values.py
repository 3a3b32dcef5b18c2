"""The paper's and TVF's parameter values, written here as literals quoted from the shared
specifications (docs/schemes/paper.md for `paper`, docs/schemes/tvf.md for `tvf`; they mirror the
first), and compared with the code's defaults (sphcore.params) and with the study's
config.yaml. A default drifting in either place fails here; the transcription tests take their
numbers from PaperParams() and would not notice.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from sphcore.schemes.paper import scheme as paper
from sphcore.schemes.paper.params import PaperParams
from sphcore.schemes.tvf import scheme as tvf
from sphcore.schemes.tvf.params import TVFParams
from sphcore.solver import kernels

CONFIG = Path(__file__).resolve().parents[1] / "config.yaml"

# docs/schemes/paper.md, "Symbols": "L = 1e-3 m cavity side, V = 1e-3 m/s lid speed,
# rho0 = 1000 kg/m^3, eta = 1e-3 Pa s (nu = 1e-6 m^2/s, Re = VL/nu = 1)" (docs/schemes/tvf.md,
# "Symbols": the same physics)
PHYSICS = {"length": 1e-3, "lid_speed": 1e-3, "rho0": 1000.0, "eta": 1e-3}
NU = 1e-6
RE = 1.0

PAPER = {
    # "Equation of state: p = c^2 rho with c = 0.01 m/s and no reference pressure subtracted."
    "sound_speed": 0.01,
    # "Time stepping (leapfrog as the book codes it), dt = 2e-5 s, 7500 steps"
    "dt": 2e-5,
    "steps": 7500,
    # "Symbols: ... Delta = L/n, h = Delta for every particle"
    "h_factor": 1.0,
    # "XSPH velocity smoothing: ... with eps_X = 0.3 (walls included, so the lid drags)"
    "xsph_eps": 0.3,
    # "Wall repulsion: ... a_wall,i += D [(r0/r)^12 - (r0/r)^4] x_ij / r^2, with r0 = Delta/2
    #  ... and D = 1e-2 m^2/s^2."
    "wall_r0_factor": 0.5,
    "wall_strength": 1e-2,
    "wall_p1": 12,
    "wall_p2": 4,
    # "Energy: e0 = 357.1 J/kg for every particle (the book's value)"
    "e0": 357.1,
    # "Kernel and neighbours: Cubic spline, support 2h"
    "kernel": "cubic_spline",
}
# "After `steps` steps the state is x^{steps} ... (t = steps dt = 0.15 s)"
PAPER_T_END = 0.15

TVF = {
    # docs/schemes/tvf.md, "Kernel": "Quintic spline, h = Delta (`h_factor` 1.0), support 3h"
    "h_factor": 1.0,
    "kernel": "quintic_spline",
    # "viscosity, over fluid j: ... eta_ij F_ij / (r^2 + 0.01h^2) (u_i - u_j)"
    "viscous_eps": 0.01,
    # "Sound speed (a parameter; default `auto`)"; "Time step: dt = min(...) unless the user sets
    # one"; "steps = ceil(t_end/dt)"
    "sound_speed": None,
    "dt": None,
    "steps": None,
    # "background pressure, over all j: a^b_i = -(p_b/m)(...), p_b = p0" (auto)
    "background_pressure": None,
}
# config.yaml numerics.tvf: "t_end: 0.15  # end time [s], the paper's 7500 x 2e-5 s";
# docs/schemes/tvf.md integrates to the paper's t = 0.15 s ("At Re = 1, 80^2, regular, t = 0.15 s").
TVF_T_END = 0.15
# docs/schemes/tvf.md, "Equation of state": "The `auto` rule ... (... 45U / 63U / 77U / 89U at
# Re = 1 for 20^2 / 40^2 / 60^2 / 80^2)", from "c0 = 10U max(1, sqrt(n/Re))"
TVF_C0_OVER_U = {20: 45, 40: 63, 60: 77, 80: 89}
# "With the `auto` sound speed at Re = 1: 20^2 -> 2.7e-4 s (acoustic), 40^2 -> 7.8e-5 s,
#  60^2 -> 3.5e-5 s, 80^2 -> 1.95e-5 s."
TVF_DT = {20: 2.7e-4, 40: 7.8e-5, 60: 3.5e-5, 80: 1.95e-5}


@pytest.fixture(scope="module")
def config() -> dict:
    return yaml.safe_load(CONFIG.read_text())


def test_physics_defaults_are_the_papers() -> None:
    for params in (PaperParams(), TVFParams()):
        for key, value in PHYSICS.items():
            assert getattr(params, key) == value, f"{type(params).__name__}.{key}"
        assert params.nu == pytest.approx(NU, rel=1e-12)
        assert params.reynolds == pytest.approx(RE, rel=1e-12)


def test_config_physics_block_is_the_papers(config) -> None:
    for key, value in PHYSICS.items():
        assert config["physics"][key] == value, f"physics.{key}"


def test_paper_scheme_defaults_are_formulation_values() -> None:
    p = PaperParams()
    for key, value in PAPER.items():
        assert getattr(p, key) == value, f"PaperParams.{key}"
    assert p.t_end is None
    assert p.run_steps * p.dt == pytest.approx(PAPER_T_END, rel=1e-12)
    assert paper.KERNEL_SUPPORT == 2.0 == kernels.SUPPORT  # the cubic the passes use


def test_config_paper_block_is_formulation_values(config) -> None:
    block = config["numerics"]["paper"]
    for key, value in PAPER.items():
        assert block[key] == value, f"numerics.paper.{key}"
        assert type(block[key]) is type(value), f"numerics.paper.{key}: {block[key]!r}"
    assert block["t_end"] is None
    # the whole block is a valid PaperParams equal to the defaults
    assert PaperParams(**PHYSICS, **block) == PaperParams()


def test_paper_derived_quantities_follow_from_the_formulation() -> None:
    """r0 = Delta/2, h = Delta, and the wall-force stiffness omega^2 = (12 - 4) D / r0^2."""
    p = PaperParams()
    n = 40
    d = PHYSICS["length"] / n
    limits = paper.timestep_limits(p, n)
    assert limits["viscous"] == pytest.approx(0.125 * d * d / NU, rel=1e-12)
    assert limits["acoustic"] == pytest.approx(0.25 * d / 0.01, rel=1e-12)
    assert limits["wall_force"] == pytest.approx(1 / math.sqrt(8 * 1e-2 / (d / 2) ** 2),
                                                 rel=1e-12)
    # README: "at 80^2 the paper's dt is 1.02 x the viscous limit"
    assert PAPER["dt"] / paper.timestep_limits(p, 80)["viscous"] == pytest.approx(1.02, abs=0.01)


def test_tvf_defaults_are_tvf_md_values() -> None:
    p = TVFParams()
    for key, value in TVF.items():
        assert getattr(p, key) == value, f"TVFParams.{key}"
    assert p.t_end == TVF_T_END
    assert tvf.KERNEL_SUPPORT == 3.0 == kernels.QUINTIC_SUPPORT  # the quintic the passes use


def test_config_tvf_block_is_tvf_md_values(config) -> None:
    block = config["numerics"]["tvf"]
    assert block["t_end"] == TVF_T_END
    for key in ("h_factor", "viscous_eps", "kernel", "steps"):
        assert block[key] == TVF[key], f"numerics.tvf.{key}"
    for key in ("sound_speed", "background_pressure", "dt"):
        assert block[key] == "auto", f"numerics.tvf.{key}"


@pytest.mark.parametrize("n", sorted(TVF_C0_OVER_U))
def test_tvf_auto_sound_speed_and_time_step(n: int) -> None:
    p = TVFParams()
    u = PHYSICS["lid_speed"]
    c0 = p.c0(n)
    assert c0 / u == pytest.approx(10 * max(1.0, math.sqrt(n / RE)), rel=1e-12)
    assert round(c0 / u) == TVF_C0_OVER_U[n]  # docs/schemes/tvf.md quotes them to the nearest U
    assert p.p_background(n) == pytest.approx(PHYSICS["rho0"] * c0**2, rel=1e-12)
    dt = tvf.resolved_dt(p, n)
    h = PHYSICS["length"] / n
    assert dt == pytest.approx(min(0.25 * h / (c0 + u), 0.125 * h * h / NU), rel=1e-12)
    # docs/schemes/tvf.md quotes 2 or 3 significant digits
    assert dt == pytest.approx(TVF_DT[n], rel=0.02)
    assert tvf.resolved_steps(p, n) == math.ceil(TVF_T_END / dt - 1e-9)


def test_tvf_auto_sound_speed_at_re_100_is_10u() -> None:
    """docs/schemes/tvf.md: "The `auto` rule holds it to 1 % (10U at Re = 100, 50^2 ...)"."""
    p = TVFParams(length=1.0, lid_speed=1.0, rho0=1.0, eta=0.01)
    assert p.reynolds == pytest.approx(100.0)
    assert p.c0(50) == pytest.approx(10.0, rel=1e-12)
