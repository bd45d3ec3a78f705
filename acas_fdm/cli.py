"""The ``acas-fdm`` command line. Heavy imports live inside each subcommand so that
``--help`` is instant. Bad input is one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from pathlib import Path


def _fly_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument(
        "--model", choices=["jsbsim", "pointmass"], help="dynamics (default: the scenario's)"
    )
    p.add_argument(
        "--resolver",
        choices=["sff", "repulsive", "mvp", "vo", "none"],
        help="avoidance logic (default: the scenario's)",
    )
    p.add_argument("--out", type=Path, help="report folder (default: reports/<scenario name>)")
    p.add_argument("--plot", action="store_true", help="also write tracks.png and separation.png")
    p.add_argument(
        "--format",
        choices=["csv", "parquet"],
        help="trajectory and events files (default: the scenario's [output] format, csv)",
    )
    p.add_argument("--workers", type=int, default=1, help="JSBSim worker processes (default 1)")
    p.add_argument("--quiet", action="store_true", help="no summary table, no progress bar")
    _replay_flags(p)
    p.add_argument(
        "--dump",
        type=Path,
        metavar="FILE",
        help="also write the scenario flown as a plain scenario file (generated aircraft listed)",
    )


def _replay_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--acmi", action="store_true", help="also write replay.acmi (Tacview)")
    p.add_argument("--kml", action="store_true", help="also write tracks.kml (Google Earth)")


def _replay_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run folder (as fly writes)")
    _replay_flags(p)
    p.add_argument("--out", type=Path, help="where to write them (default: RUN_DIR)")


def _replay(args: argparse.Namespace) -> int:
    from acas_fdm.io.replay import write_replays

    both = not (args.acmi or args.kml)  # neither flag: both files
    for path in write_replays(
        args.run_dir, acmi=args.acmi or both, kml=args.kml or both, out_dir=args.out
    ):
        print(f"written: {path}")
    return 0


def _fly(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from acas_fdm.errors import InputError
    from acas_fdm.io import load_scenario
    from acas_fdm.logic.params import Resolver
    from acas_fdm.scenario import Model
    from acas_fdm.simulation import Interrupted, run

    scenario = load_scenario(args.scenario)
    if args.workers < 1:
        raise InputError(None, "--workers", f"expected an integer >= 1, got {args.workers}")
    if args.resolver:
        scenario = replace(
            scenario, logic=replace(scenario.logic, resolver=Resolver(args.resolver))
        )
    model = Model(args.model) if args.model else scenario.model
    if args.format:
        from acas_fdm.scenario import ReportFormat

        scenario = replace(
            scenario, output=replace(scenario.output, format=ReportFormat(args.format))
        )
    if scenario.output.format.value == "parquet" and (args.acmi or args.kml):
        raise InputError(
            None, "--acmi/--kml", "replays read trajectory.csv; expected no --format parquet"
        )
    if args.dump is not None:
        from acas_fdm.io.scenario_file import dump_scenario

        dump_scenario(replace(scenario, model=model), args.dump)
    out = args.out if args.out is not None else Path("reports") / scenario.name
    from acas_fdm.io.progress import FlyProgress

    bar = FlyProgress(
        scenario.name,
        scenario.duration_s,
        sys.stderr,
        enabled=not args.quiet and sys.stderr.isatty(),
    )
    try:
        with bar:
            result = run(
                scenario,
                out_dir=out,
                model=model,
                workers=args.workers,
                progress=bar if bar.enabled else None,
            )
    except (KeyboardInterrupt, Interrupted) as exc:
        # As a shell reports a command killed by a signal: 128 + its number (130, 143).
        signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
        print(f"interrupted: reports in {out} are marked incomplete", file=sys.stderr)
        return 128 + int(signum)
    if args.plot:
        from acas_fdm.io.plots import plot_run

        plot_run(out, scenario.logic.h0_m, scenario.logic.v0_m, f"{scenario.name} ({model.value})")
    if args.acmi or args.kml:
        from acas_fdm.io.replay import write_replays

        write_replays(out, acmi=args.acmi, kml=args.kml)
    if not args.quiet:
        from acas_fdm.io.summary import print_summary

        print_summary(result, out)
    return 0 if result.status == "complete" else 1


def _validate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", type=Path, nargs="+", help="scenario TOML files")
    p.add_argument(
        "--dump",
        type=Path,
        metavar="FILE",
        help="write the (one) scenario as a plain scenario file, generated aircraft listed",
    )


def _validate(args: argparse.Namespace) -> int:
    from acas_fdm.errors import InputError
    from acas_fdm.io import load_scenario

    if args.dump is not None and len(args.files) != 1:
        raise InputError(None, "--dump", f"expected one scenario file, got {len(args.files)}")
    for f in args.files:
        s = load_scenario(f)
        print(
            f"{f}: ok: {s.name}, {s.n} aircraft, {s.duration_s:g} s in cycles of {s.cycle_s:g} s, "
            f"model {s.model.value}, resolver {s.logic.resolver.value}"
            + (f", wind {s.wind.describe()}" if s.wind is not None else "")
            + (f"; {s.notes}" if s.notes else "")
        )
        if args.dump is not None:
            from acas_fdm.io.scenario_file import dump_scenario

            print(f"written: {dump_scenario(s, args.dump)}")
    return 0


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser. The heavier subcommands (sweep, autopilot-margins) define their options
    in their own modules, imported only when that subcommand is on the command line, so
    ``acas-fdm --help`` and ``acas-fdm fly`` stay quick."""
    words = set(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="acas-fdm",
        description="Symmetrical-force-field collision avoidance flown on 6-DOF airliners.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    fly = sub.add_parser("fly", help="fly one scenario and write its reports")
    _fly_arguments(fly)
    fly.set_defaults(handler=_fly)
    val = sub.add_parser("validate", help="check scenario files without flying them")
    _validate_arguments(val)
    val.set_defaults(handler=_validate)
    rep = sub.add_parser(
        "replay", help="write replay.acmi (Tacview) and tracks.kml (Google Earth) of a run folder"
    )
    _replay_arguments(rep)
    rep.set_defaults(handler=_replay)
    for name, module, text in (
        ("sweep", "acas_fdm.sweep", "run an experiment grid (tables and plots)"),
        ("autopilot-margins", "acas_fdm.margins", "gain and phase margins of the autopilot loops"),
    ):
        p = sub.add_parser(name, help=text)
        p.set_defaults(handler=_lazy(module), module=module)
        if name in words:
            _lazy_arguments(module, p)
    return parser


def _lazy_arguments(module: str, p: argparse.ArgumentParser) -> None:
    import importlib

    try:
        mod = importlib.import_module(module)
    except ImportError:
        return
    mod.add_arguments(p)


def _lazy(module: str):  # type: ignore[no-untyped-def]
    def handler(args: argparse.Namespace) -> int:
        import importlib

        mod = importlib.import_module(module)
        return int(mod.run(args))

    return handler


def main(argv: Sequence[str] | None = None) -> int:
    from acas_fdm.errors import InputError

    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except InputError as exc:
        print(f"acas-fdm: error: {exc.line()}", file=sys.stderr)
        return 2
    except Exception as exc:
        from acas_fdm.dynamics.base import DynamicsError

        if isinstance(exc, DynamicsError):
            print(f"acas-fdm: error: {exc}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    sys.exit(main())
