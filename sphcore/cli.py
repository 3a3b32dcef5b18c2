"""The ``sphcore`` command: ``run`` (one cavity run of any registered scheme), ``info`` (a run
file's summary) and ``export`` (the ParaView view of a run file). Each scheme's options
and their help come from the registry and the config schema."""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from pathlib import Path
from typing import Any

from sphcore.params import BOUNDARIES, DISTRIBUTIONS, CaseSpec
from sphcore.records import CHECKPOINT_EVERY
from sphcore.schemes import PARAMS_BY_SCHEME, REGISTRY, SCHEME_NAMES, params_from_dict

PHYSICS = ("length", "lid_speed", "rho0", "eta")
# options that are not scheme parameters (the run, not the physics)
NOT_PARAMS = {"scheme", "kernel"}


def _int_at_least(lowest: int):
    """An argparse type: an integer >= lowest (argparse names the option in its message)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < lowest:
            raise argparse.ArgumentTypeError(f"must be an integer >= {lowest}, got {value}")
        return value
    return parse


def _descriptions() -> dict[str, dict[str, str]]:
    """Parameter descriptions from the config schema (the one place they are written):
    {"physics" | <scheme name>: {name: description}}."""
    from sphcore.study.config import parameter_descriptions

    return parameter_descriptions()


def _scheme_options() -> dict[str, set[str]]:
    """Which parameter options each scheme takes."""
    return {name: {f.name for f in dataclasses.fields(cls)} - NOT_PARAMS
            for name, cls in PARAMS_BY_SCHEME.items()}


EXIT_CODES = {
    0: "done",
    1: "an unexpected error (a bug: the traceback says where)",
    2: "bad input (an option, a parameter or a file), said in one sentence before any run",
    3: "the run diverged (its last good state kept as RUN.diverged.h5)",
    130: "interrupted (Ctrl-C): the checkpoint beside -o stays, continue with --resume",
}
BAD_INPUT = 2


class _BadInput(SystemExit):
    """A one-sentence error about the input: exit code 2 (EXIT_CODES)."""

    def __init__(self, message: str) -> None:
        print(message, file=sys.stderr)
        super().__init__(BAD_INPUT)


def _parser() -> argparse.ArgumentParser:
    from sphcore import __version__

    parser = argparse.ArgumentParser(
        prog="sphcore", description="Lid-driven cavity SPH runs of the initial-distribution study.",
        epilog="exit codes: " + "; ".join(f"{k} {v}" for k, v in EXIT_CODES.items()))
    parser.add_argument("--version", action="version", version=f"sphcore {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run", help="run one cavity case and write an HDF5 run file",
        description="Run one cavity case. Scheme parameters not given keep the scheme's "
                    "defaults (the values of config.yaml); an option of another scheme is an "
                    "error. 'auto' resolves per resolution, as the scheme's document states.")
    run.add_argument("--scheme", choices=list(REGISTRY), default=SCHEME_NAMES[0],
                     help="; ".join(f"{s.name}: {s.summary} ({s.spec})"
                                    for s in REGISTRY.values())
                          + f" (default {SCHEME_NAMES[0]})")
    run.add_argument("--distribution", choices=DISTRIBUTIONS, default="regular",
                     help="initial fluid layout (default regular)")
    run.add_argument("--n", type=_int_at_least(2), default=40,
                     help="fluid particles per side, n x n in all (default 40)")
    run.add_argument("--seed", type=_int_at_least(0), default=1,
                     help="random seed of the layout (default 1)")
    run.add_argument("--jitter", type=float, default=0.3,
                     help="pseudo-random shift per coordinate, fraction of the spacing "
                          "(default 0.3)")
    run.add_argument("--boundary", choices=BOUNDARIES, default="reflect",
                     help="pseudo-random shifts beyond d/2 of a wall are mirrored back "
                          "(reflect, default) or kept (none: the paper scheme then explodes)")
    run.add_argument("--config", type=Path,
                     help="YAML/JSON file of scheme parameters (keys as the options below, "
                          "with underscores); options given on the command line win")
    docs = _descriptions()
    owners = _scheme_options()
    groups: dict[tuple[str, ...], argparse._ArgumentGroup] = {}
    for name in sorted(set().union(*owners.values()), key=_option_order):
        users = tuple(s for s in owners if name in owners[s])
        if users not in groups:
            title = ("parameters of every scheme (SI units)" if len(users) == len(owners) else
                     f"parameters of --scheme {' or '.join(users)} only")
            groups[users] = run.add_argument_group(title)
        text = docs["physics"].get(name) or "; ".join(
            f"{s}: {docs[s][name]}" for s in users if name in docs.get(s, {}))
        groups[users].add_argument(f"--{name.replace('_', '-')}", dest=name, default=None,
                                   help=text or name)
    opts = run.add_argument_group("run options")
    opts.add_argument("--snapshot-every", type=_int_at_least(0), default=0,
                      help="store a snapshot every this many steps (default 0: none)")
    opts.add_argument("--history-every", type=_int_at_least(1), default=1,
                      help="store the time history every this many steps (default 1)")
    opts.add_argument("--threads", type=_int_at_least(1), default=1,
                      help="Numba threads for this run (default 1)")
    opts.add_argument("--checkpoint-every", type=_int_at_least(1), default=None,
                      help="save the run's state beside -o as RUN.checkpoint.h5 every this "
                           f"many steps (default {CHECKPOINT_EVERY}); removed when the run "
                           "file is written")
    opts.add_argument("--resume", action="store_true",
                      help="continue from the checkpoint beside -o when it belongs to this run "
                           "(same scheme, parameters, layout and solver sources); otherwise "
                           "start afresh and say why")
    opts.add_argument("--initial", type=Path,
                      help="start from the final positions of this run file (at rest)")
    opts.add_argument("--relaxed", action="store_true",
                      help="mark the run as a pre-relaxed start (case id gets '_relaxed')")
    opts.add_argument("--quiet", action="store_true", help="no progress bar")
    opts.add_argument("-o", "--output", type=Path, required=True, help="run file to write (.h5)")

    info = sub.add_parser("info", help="print a run file's attributes and a summary")
    info.add_argument("file", type=Path)
    export = sub.add_parser("export", help="write the ParaView (XDMF) view of a run file")
    export.add_argument("--xdmf", type=Path, required=True, metavar="RUN.h5",
                        help="run file; writes RUN.xdmf (fluid and walls, every snapshot) "
                             "and its companion RUN.xdmf.h5 beside it")
    return parser


def _option_order(name: str) -> tuple[int, str]:
    return (PHYSICS.index(name) if name in PHYSICS else len(PHYSICS), name)


def _convert(cls: type, name: str, text: Any) -> Any:
    """A command-line or --config value as the parameter's type; 'auto' is None (a parameter
    that the scheme resolves per resolution)."""
    field = {f.name: f for f in dataclasses.fields(cls)}[name]
    if not isinstance(text, str):
        return text
    if text == "auto" and "None" in str(field.type):
        return None
    kind = str(field.type)
    try:
        if kind.startswith("int"):
            return int(text)
        return float(text)
    except ValueError:
        raise _BadInput(f"sphcore: --{name.replace('_', '-')} must be a number"
                         f"{' or auto' if 'None' in kind else ''}, got {text!r}") from None


def _scheme_params(args: argparse.Namespace) -> Any:
    import yaml

    scheme = args.scheme
    cls = PARAMS_BY_SCHEME[scheme]
    owners = _scheme_options()
    values: dict[str, Any] = {}
    if args.config is not None:
        if not args.config.is_file():
            raise _BadInput(f"sphcore: --config file {args.config} does not exist (or is not "
                             "a file)")
        loaded = yaml.safe_load(args.config.read_text()) or {}
        if not isinstance(loaded, dict):
            raise _BadInput(f"sphcore: --config file {args.config} must hold a mapping")
        values.update(loaded)
    for name in set().union(*owners.values()):
        given = getattr(args, name)
        if given is None:
            continue
        if name not in owners[scheme]:
            users = " or ".join(s for s in owners if name in owners[s])
            raise _BadInput(f"sphcore: --{name.replace('_', '-')} belongs to --scheme {users}; "
                             f"the {scheme} scheme does not use it")
        values[name] = given
    if args.t_end is not None and args.steps is not None:
        raise _BadInput("sphcore: give --t-end or --steps, not both")
    values = {k: _convert(cls, k, v) if k in owners[scheme] else v for k, v in values.items()}
    values["scheme"] = scheme
    try:
        return params_from_dict(values)
    except (TypeError, ValueError) as err:
        raise _BadInput(f"sphcore: {err}") from None


def _run(args: argparse.Namespace) -> int:
    from sphcore.cavity.case import run_case
    from sphcore.records import SimulationDiverged
    from sphcore.runtime.threading_layer import slow_layer_warning

    params = _scheme_params(args)
    try:
        case = CaseSpec(args.distribution, args.n, args.seed, args.jitter, args.boundary,
                        start="relaxed" if args.relaxed else "layout")
    except ValueError as err:
        raise _BadInput(f"sphcore: {err}") from None
    try:
        data = run_case(case, params, args.output, snapshot_every=args.snapshot_every,
                        history_every=args.history_every, threads=args.threads,
                        initial_file=args.initial, progress=not args.quiet,
                        checkpoint_every=args.checkpoint_every or CHECKPOINT_EVERY,
                        resume=args.resume)
    except SimulationDiverged as err:
        print(f"sphcore: {err}", file=sys.stderr)
        return 3
    except (ValueError, FileNotFoundError) as err:
        print(f"sphcore: {err}", file=sys.stderr)
        return 2
    print(f"{args.output}: {data.attrs['message']}, "
          f"{data.attrs['particle_steps_per_second']:.3g} particle-steps/s")
    if (slow := slow_layer_warning()) is not None:
        print(f"sphcore: warning: {slow}", file=sys.stderr)
    return 0


def _info(args: argparse.Namespace) -> int:
    from sphcore.files.runs import read_run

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


def _export(args: argparse.Namespace) -> int:
    from sphcore.files.xdmf import companion_path, write_xdmf

    try:
        out = write_xdmf(args.xdmf)
    except (ValueError, FileNotFoundError, OSError) as err:
        print(f"sphcore: {err}", file=sys.stderr)
        return 2
    print(f"wrote {out} and {companion_path(out)}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sphcore`` console script."""
    from sphcore.runtime import configure

    configure()
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        return {"run": _run, "info": _info, "export": _export}[args.command](args)
    except KeyboardInterrupt:
        print(f"sphcore: {EXIT_CODES[130]}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
