"""The ``sphcore`` command: ``sphcore run`` (one cavity run) and ``sphcore info`` (a run file)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from pathlib import Path
from typing import Any

import yaml

from .params import DISTRIBUTIONS, CaseSpec, SchemeParams

PARAM_HELP = {
    "length": "cavity side L [m]",
    "lid_speed": "lid velocity V [m/s]",
    "rho0": "reference density [kg/m^3]",
    "eta": "dynamic viscosity [Pa s]",
    "sound_speed": "c in the equation of state p = c^2 rho [m/s]",
    "dt": "time step [s]",
    "steps": "number of time steps",
    "h_factor": "smoothing length h in units of the lattice spacing L/n",
    "xsph_eps": "XSPH coefficient (added once per step, not times dt)",
    "wall_r0_factor": "wall-force cut-off r0 in units of the spacing",
    "wall_strength": "D of the Lennard-Jones wall force [m^2/s^2]",
    "wall_p1": "repulsive exponent of the wall force",
    "wall_p2": "attractive exponent of the wall force",
    "e0": "initial specific internal energy [J/kg]",
    "scheme": "SPH scheme ('paper' = the book's shear-cavity solver)",
    "kernel": "smoothing kernel",
}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sphcore", description="Lid-driven cavity SPH runs of the initial-distribution study.")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run one cavity case and write an HDF5 run file")
    run.add_argument("--distribution", choices=DISTRIBUTIONS, default="regular",
                     help="initial fluid layout (default regular)")
    run.add_argument("--n", type=int, default=40,
                     help="fluid particles per side, n x n in all (default 40)")
    run.add_argument("--seed", type=int, default=1, help="random seed of the layout (default 1)")
    run.add_argument("--jitter", type=float, default=0.3,
                     help="pseudo-random shift per coordinate, fraction of the spacing "
                          "(default 0.3)")
    run.add_argument("--boundary", choices=("reflect", "none"), default="reflect",
                     help="pseudo-random shifts beyond d/2 of a wall are mirrored back "
                          "(reflect, default) or kept (none: the boundary rows then sit inside "
                          "the wall force's range and the run explodes)")
    run.add_argument("--config", type=Path,
                     help="YAML/JSON file of scheme parameters (keys as the options below, "
                          "with underscores); options given on the command line win")
    for f in dataclasses.fields(SchemeParams):
        run.add_argument(f"--{f.name.replace('_', '-')}", dest=f.name, type=type(f.default),
                         default=None, help=f"{PARAM_HELP[f.name]} (default {f.default!r})")
    run.add_argument("--snapshot-every", type=int, default=0,
                     help="store a snapshot every this many steps (default 0: none)")
    run.add_argument("--history-every", type=int, default=1,
                     help="store the time history every this many steps (default 1)")
    run.add_argument("--threads", type=int, default=1,
                     help="Numba threads for this run (default 1)")
    run.add_argument("--initial", type=Path,
                     help="start from the final positions of this run file (at rest)")
    run.add_argument("--relaxed", action="store_true",
                     help="mark the run as a pre-relaxed start (case id gets '_relaxed')")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("-o", "--output", type=Path, required=True, help="run file to write (.h5)")

    info = sub.add_parser("info", help="print a run file's attributes and a summary")
    info.add_argument("file", type=Path)
    return parser


def _scheme_params(args: argparse.Namespace) -> SchemeParams:
    values: dict[str, Any] = {}
    if args.config is not None:
        if not args.config.exists():
            raise SystemExit(f"sphcore: --config file {args.config} does not exist")
        loaded = yaml.safe_load(args.config.read_text()) or {}
        if not isinstance(loaded, dict):
            raise SystemExit(f"sphcore: --config file {args.config} must hold a mapping")
        values.update(loaded)
    for f in dataclasses.fields(SchemeParams):
        given = getattr(args, f.name)
        if given is not None:
            values[f.name] = given
    try:
        return SchemeParams.from_dict(values)
    except (TypeError, ValueError) as err:
        raise SystemExit(f"sphcore: {err}") from None


def _run(args: argparse.Namespace) -> int:
    from .integrate import SimulationDiverged
    from .run import run_case

    params = _scheme_params(args)
    try:
        case = CaseSpec(args.distribution, args.n, args.seed, args.jitter, args.boundary)
    except ValueError as err:
        raise SystemExit(f"sphcore: {err}") from None
    try:
        data = run_case(case, params, args.output, snapshot_every=args.snapshot_every,
                        history_every=args.history_every, threads=args.threads,
                        initial_file=args.initial, relaxed=args.relaxed,
                        progress=not args.quiet)
    except SimulationDiverged as err:
        print(f"sphcore: {err}", file=sys.stderr)
        return 3
    except (ValueError, FileNotFoundError) as err:
        print(f"sphcore: {err}", file=sys.stderr)
        return 2
    print(f"{args.output}: {data.attrs['message']}, "
          f"{data.attrs['particle_steps_per_second']:.3g} particle-steps/s")
    return 0


def _info(args: argparse.Namespace) -> int:
    from .io import read_run

    try:
        data = read_run(args.file, snapshots=False)
    except (ValueError, FileNotFoundError, OSError) as err:
        print(f"sphcore: {err}", file=sys.stderr)
        return 2
    for key in sorted(data.attrs):
        value = data.attrs[key]
        if key == "params":
            value = json.dumps(json.loads(value), sort_keys=True)
        print(f"{key:28s} {value}")
    speed = data.params["lid_speed"]
    v = data.final["v"]
    print(f"{'fluid particles':28s} {v.shape[0]}  walls {data.walls_x.shape[0]}")
    print(f"{'final max |u|/U':28s} {float((v**2).sum(1).max() ** 0.5 / speed):.4f}")
    if data.history.get("kinetic_energy") is not None and len(data.history["kinetic_energy"]):
        print(f"{'final kinetic energy [J/m]':28s} {data.history['kinetic_energy'][-1]:.4e}")
    print(f"{'final rho range [kg/m^3]':28s} {data.final['rho'].min():.6f} .. "
          f"{data.final['rho'].max():.6f}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sphcore`` console script."""
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    if args.command == "run":
        return _run(args)
    return _info(args)


if __name__ == "__main__":
    sys.exit(main())
