"""The commands of ``teleop-cosim`` (also ``python -m orchestrator``): run, compare,
export-ssp, export-container, make-trace, build, bench."""
from __future__ import annotations

import argparse
import contextlib
import io
import logging
import os
import signal
import sys
from pathlib import Path

from rich.console import Console
from rich.markup import escape

from . import build, cache, container, coupling, engine, loops, provenance, ssp, supervisor, writers
from .algorithm import RunInterrupted
from .analysis import comparison
from .analysis.summary import console_for_output
from .bench import BenchError, bench, loops_to_time
from .build import BuildError
from .files import FolderInUse, write_atomically
from .loops.pacing import FellBehind, Pace
from .runner import load_system, results_folder, run_scenario
from .scenario import ScenarioError, with_overrides
from .slave import SlaveError
from .study import load_study, run_study, variant_system, write_tables


def _scenario_path(text: str) -> Path:
    """An argparse type: a file, or the bundled scenario or study it names (:mod:`.bundled`)."""
    from .bundled import resolve
    return resolve(Path(text))


def _experiment_args(p: argparse.ArgumentParser, stop: bool = True, scheme: bool = True) -> None:
    p.add_argument("scenario", type=_scenario_path,
                   help="scenario JSON file, an SSP archive (.ssp) or folder, or a bundled scenario's name")
    if stop:
        p.add_argument("--stop", type=float, help="override the stop time (s)")
    p.add_argument("--step", type=float, help="override the nominal communication step (s)")
    if scheme:
        p.add_argument("--coupling", choices=list(coupling.SCHEMES), help="override the coupling scheme")


def _loop_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--loop", choices=loops.LOOPS, default="auto",
                   help="the stepping loop: native (C) or python (the reference); the same bytes either way "
                        "(default auto: native where a C compiler can build it)")


def _positive(kind, most: float | None = None):
    """An argparse type: a number of ``kind`` greater than zero (and at most ``most``)."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not value > 0 or value != value or value == float("inf"):
            raise argparse.ArgumentTypeError(f"must be positive and finite, got {text}")
        if most is not None and value > most:
            raise argparse.ArgumentTypeError(f"at most {most:g}, got {text}")
        return value
    return parse


def _formats(text: str) -> list[str]:
    """``csv,parquet`` -> ``["csv", "parquet"]``, every name a known format."""
    names = [f.strip() for f in text.split(",") if f.strip()]
    unknown = [f for f in names if f not in writers.FORMATS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"unknown format '{(unknown or [text])[0]}' (known: {', '.join(writers.FORMATS)})")
    return names


def _recording_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--record-interval", type=float, metavar="SECONDS",
                   help="record every SECONDS instead of every communication point (metrics stay at full rate)")
    p.add_argument("--format", type=_formats, metavar="LIST",
                   help=f"result formats, comma-separated, from {', '.join(writers.FORMATS)} (default: the scenario's, else csv)")


#: The lag (s) a ``--strict`` paced run may have when ``--strict`` gives none: three frames
#: of a 30 Hz display.
STRICT_LAG = 0.1
#: The most local worker processes a study starts (four per core), and the most timed
#: runs a bench takes.
MOST_JOBS = 4 * (os.cpu_count() or 1)
MOST_RUNS = 1000


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="teleop-cosim", description="Co-simulation of bilateral teleoperation over a delayed network: FMI 2.0 "
        "FMUs stepped by an fmpy master algorithm. 'teleop-cosim COMMAND --help' says more of each command.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {provenance.project_version()}")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="say more on stderr: -v info, -vv debug (run.log has everything)")
    parser.add_argument("-q", "--quiet-log", dest="quiet_log", action="store_true", help="errors only on stderr")
    parser.add_argument("--log-level", choices=("debug", "info", "warning", "error"),
                        help="the level of the messages on stderr (default warning)")
    parser.add_argument("--cache", type=Path, metavar="DIR",
                        help="where built FMUs and the native loop go (default $TELEOP_COSIM_CACHE, else the "
                             "user's cache folder)")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario and write results/<scenario>/")
    _experiment_args(run)
    _recording_args(run)
    run.add_argument("--out", type=Path, help="results folder (default results/<scenario name>)")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--quiet", action="store_true", help="no progress bar, no summary table")
    _loop_arg(run)
    paced = run.add_argument_group("real-time pacing (simulated time never ahead of the wall clock times the factor)")
    paced.add_argument("--realtime", action="store_true", help="pace the run to the wall clock")
    paced.add_argument("--rtf", type=_positive(float), metavar="X",
                       help="the real-time factor: simulated seconds per wall second (default 1; implies --realtime)")
    paced.add_argument("--strict", type=_positive(float), nargs="?", const=STRICT_LAG, metavar="LAG",
                       help=f"end the run as failed when it lags the clock by more than LAG s (default {STRICT_LAG}; "
                            "implies --realtime)")
    lv = sub.add_parser("live", help="drive the master from a browser: serve a console on 127.0.0.1 and run the "
                                     "scenario paced to the wall clock when the page presses Start")
    lv.add_argument("scenario", type=_scenario_path, help="scenario JSON file (with an analysis section), or a "
                                                          "bundled scenario's name")
    lv.add_argument("--stop", type=float, help="override the stop time (s)")
    lv.add_argument("--step", type=float, help="override the nominal communication step (s)")
    lv.add_argument("--rtf", type=_positive(float), default=1.0, metavar="X",
                    help="the real-time factor (default 1)")
    lv.add_argument("--out", type=Path, help="results folder (default results/<scenario name>)")
    lv.add_argument("--host", default="127.0.0.1",
                    help="the address to listen on (default 127.0.0.1; any other is reachable by others: a warning)")
    lv.add_argument("--port", type=int, default=0, help="the port (default: a free one)")
    _loop_arg(lv)
    cmp = sub.add_parser("compare", help="run a comparison study and write results/<study>/")
    cmp.add_argument("study", type=_scenario_path,
                     help="study JSON file (a base scenario and its variants), or a bundled study's name")
    cmp.add_argument("--stop", type=float, help="override the stop time of every variant (s)")
    cmp.add_argument("--step", type=float, help="override the nominal communication step of every variant (s)")
    _recording_args(cmp)
    cmp.add_argument("--jobs", type=_positive(int, MOST_JOBS), default=os.cpu_count() or 1,
                     help="Dask worker processes on this machine (default: the number of cores, at most "
                          f"{MOST_JOBS}; 1 runs the variants one after the other in one watched process)")
    cmp.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                     help="run on this Dask scheduler's workers instead (each needs this package installed)")
    cmp.add_argument("--out", type=Path, help="results folder (default results/<study name>)")
    cmp.add_argument("--c-twins", action=argparse.BooleanOptionalAction, default=None,
                     help="run every model that has a C twin on the twin (the same results, faster), or not; "
                          "default: the study's c_twins entry")
    _loop_arg(cmp)
    exp = sub.add_parser("export-ssp", help="write a scenario's system as an SSP 1.0 package")
    exp.add_argument("scenario", type=_scenario_path, help="scenario JSON file, or a bundled scenario's name")
    exp.add_argument("out", type=Path, help="an .ssp archive, or a folder for any other name")
    ctr = sub.add_parser("export-container", help="pack a scenario's system into one FMU with fmucontainer")
    _experiment_args(ctr, stop=False, scheme=False)  # the container steps Jacobi-like at one step size
    ctr.add_argument("out", type=Path, help="the container .fmu to write")
    tr = sub.add_parser("make-trace", help="write the synthetic delay trace (teleopmodels.network.synthetic_trace)")
    tr.add_argument("out", type=Path, help="CSV to write (send_time,delay)")
    tr.add_argument("--seed", type=int, default=2026, help="random seed (default 2026, the bundled trace's)")
    tr.add_argument("--duration", type=_positive(float), default=30.0, help="length (s, default 30)")
    tr.add_argument("--period", type=_positive(float), default=0.001, help="time between packets (s, default 0.001)")
    sc = sub.add_parser("scenarios", help="list the bundled scenarios and studies, or copy them into a folder")
    sc.add_argument("names", nargs="*", metavar="NAME", help="with --copy: the files to copy (default all)")
    sc.add_argument("--copy", type=Path, metavar="DIR", help="copy them into DIR (existing files there are kept)")
    b = sub.add_parser("build", help="build the project's FMUs and the native loop into the per-user cache "
                                     "(only stale ones unless --force)")
    b.add_argument("models", nargs="*", choices=[[]] + list(build.MODELS), help="models to build (default all)")
    b.add_argument("--force", action="store_true", help="rebuild even if up to date")
    bench = sub.add_parser("bench", help="time repeated runs of a scenario (nothing written), or a study's overhead "
                                         "and scaling on 1 and 2 local Dask workers")
    _experiment_args(bench)
    bench.add_argument("--runs", type=_positive(int, MOST_RUNS),
                       help=f"timed runs per loop (default 5), or rounds for a study (default 2); at most {MOST_RUNS}")
    bench.add_argument("--loop", choices=("both", "python", "native"), default="both",
                       help="the loops to time (default both, side by side; native where it can be built)")
    bench.add_argument("--realtime", action="store_true",
                       help="pace the runs to the wall clock and give their lag and overruns instead (default 3 runs)")
    bench.add_argument("--rtf", type=_positive(float), metavar="X", help="the factor of --realtime (default 1)")
    bench.add_argument("--libcosim", action="store_true",
                       help="time libcosim on the system exported as SSP too (needs libcosimpy; compare with --coupling jacobi)")
    bench.add_argument("--c-twins", action="store_true",
                       help="time the scenario with every model that has a C twin on it too, side by side")
    return parser


def _bench(args, console: Console) -> None:
    if {"variants", "sweep"} & _json_keys(args.scenario):  # a study
        from .bench import bench_study
        study = load_study(args.scenario)
        table, notes = bench_study(study, {"stop": args.stop, "step": args.step}, [1, 2], args.runs or 2)
        console.print(table)
        for line in notes:
            console.print(line)
        return
    system = load_system(args.scenario, args.stop, args.step, args.coupling)
    if args.realtime or args.rtf:
        from .bench import bench_realtime
        table, notes = bench_realtime(system, args.runs or 3, loops_to_time(args.loop), args.rtf or 1.0)
    else:
        twins = load_system(args.scenario, args.stop, args.step, args.coupling, c_twins=True) if args.c_twins else None
        table, notes = bench(system, args.runs or 5, loops_to_time(args.loop), args.libcosim, twins)
    console.print(table)
    for line in notes:
        console.print(line)


def _scenarios(args, console: Console) -> None:
    from rich.table import Table

    from . import bundled

    if args.copy is not None:
        try:
            written = bundled.copy(args.copy, args.names or None)
        except KeyError as exc:
            raise ScenarioError(args.copy, "NAME", exc.args[0]) from None
        console.print(f"{len(written)} files copied into {escape(str(args.copy))} (files already there are kept)")
        return
    table = Table(title=f"bundled in {bundled.folder()} (run one by name: teleop-cosim run paper)")
    for column in ("file", "kind", "description"):
        table.add_column(column, overflow="fold")
    for name, (kind, description) in bundled.catalogue().items():
        table.add_row(name, kind, description)
    console_for_output().print(table)


def _build_native_loop(force: bool, console: Console) -> None:
    from .loops import native
    from .packaging import CompileError

    try:
        console.print(f"native loop: {escape(str(native.ensure_built(force)))}")
    except CompileError as exc:  # not an error: runs step in Python
        console.print(f"native loop not built (runs will step in Python): {escape(str(exc).splitlines()[0])}")


def _json_keys(path: Path) -> set[str]:
    """The top-level keys of a JSON file (none for anything else)."""
    import json
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return set()
    return set(doc) if isinstance(doc, dict) else set()


class StudyFailed(RuntimeError):
    """Some variants of a study did not run to the end."""


#: Variants up to which ``compare`` prints the comparison table on the terminal.
TERMINAL_ROWS = 30


def _compare(args, console: Console) -> Path:
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    study = load_study(args.study, args.c_twins)
    overrides = {"stop": args.stop, "step": args.step, "record_interval": args.record_interval, "formats": args.format}
    first = next(iter(study.variants.values()))
    with_overrides(variant_system(study, first), **overrides)  # a bad option fails here, not in every worker
    out = _out_folder(args.out, args.study)
    with Progress(TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(), TimeElapsedColumn(),
                  TimeRemainingColumn(), console=console, disable=not console.is_terminal) as bar:
        task = bar.add_task("", total=len(study.variants))

        def report(p) -> None:
            where = f" (dashboard {p.dashboard})" if p.dashboard else ""
            bar.update(task, completed=p.done, description=f"{p.done} done, {p.running} running, {p.failed} failed, "
                                                           f"of {p.total}{where}")
        results = run_study(study, out, max(1, args.jobs), overrides, report=report, loop=args.loop,
                            scheduler=args.scheduler)
    rows, skipped = write_tables(study, out, results)
    if 0 < len(rows) <= TERMINAL_ROWS:
        console_for_output().print(comparison.terminal_table(rows, study.file.name))
    elif rows:
        console.print(f"{len(rows)} variants: the table is in {escape(str(out / 'comparison.md'))}")
    failed = {name: r.error for name, r in results.items() if r.error}
    if not failed:
        return out
    lines = [f"{name}: {error}" for name, error in failed.items()]
    if skipped:
        lines.append(f"figures not written: {', '.join(skipped)}")
    raise StudyFailed("\n".join(lines))


def _out_folder(given: Path | None, file: Path) -> Path:
    """The results folder: ``--out``, else ``results/<file name>``; an existing file
    that is no folder is refused before anything runs."""
    out = given or results_folder(file)
    if out.exists() and not out.is_dir():
        raise ScenarioError(out, "--out", "exists and is not a folder")
    return out


def _log_level(args: argparse.Namespace) -> int:
    """The stderr level: ``--log-level``, else ``-q`` (error) or ``-v`` (info, -vv
    debug), else warning."""
    if args.log_level:
        return getattr(logging, args.log_level.upper())
    if args.quiet_log:
        return logging.ERROR
    return {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)


def command(argv: list[str] | None = None) -> int:
    """The console entry point (``teleop-cosim``, ``python -m orchestrator``): ``run`` is
    supervised, run in a watched child process (:mod:`.supervisor`) so that a run whose
    process crashes, hangs or exits is still reported; every other command, and the
    child itself, is :func:`main`."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if os.environ.get(supervisor.CHILD) or build.unsupported_platform():
        return main(argv)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            args = _parser().parse_args(argv)  # what main will parse (its errors are main's to print)
        if args.command != "run":
            return main(argv)
        out = _out_folder(args.out, args.scenario)
    except (SystemExit, ScenarioError, OSError):
        return main(argv)
    return supervisor.supervise(argv, out)


def main(argv: list[str] | None = None) -> int:
    """Run the command ``argv`` here, in this process; its exit status."""
    why = build.unsupported_platform()
    if why:
        print(f"error: {why}", file=sys.stderr)
        return 2
    args = _parser().parse_args(argv)
    if args.cache is not None:  # before anything builds; Dask workers started here inherit it
        os.environ[cache.VARIABLE] = str(args.cache.expanduser().resolve())
    console = Console(stderr=True, soft_wrap=True)  # a message stays one line: grep finds a path whole
    stderr = logging.StreamHandler()
    stderr.setLevel(_log_level(args))  # details go to results/<scenario>/run.log
    stderr.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    stderr.addFilter(lambda record: getattr(record, "console", True))  # the error line is printed below, once
    logging.getLogger().addHandler(stderr)
    try:
        return _command(args, console)
    finally:
        logging.getLogger().removeHandler(stderr)  # main() may run many times in one process (tests)


def _command(args: argparse.Namespace, console: Console) -> int:
    """Run the command ``args`` names; its exit status."""
    try:
        if args.command == "build":
            built = build.ensure_built(args.models or None, force=args.force)
            console.print(f"built: {', '.join(built)}" if built else "all FMUs up to date")
            if not args.models:  # everything: the native stepping loop too
                _build_native_loop(args.force, console)
        elif args.command == "run":
            system = load_system(args.scenario, args.stop, args.step, args.coupling, args.record_interval, args.format)
            out = _out_folder(args.out, args.scenario)
            pace = Pace.of(args.rtf or 1.0, args.strict) if args.realtime or args.rtf or args.strict else None
            _, stats = run_scenario(system, out, figures_on=not args.no_figures, quiet=args.quiet, loop=args.loop,
                                    pace=pace)
            if stats.ended_by:
                console.print(escape(str(stats.ended_by)), highlight=False)
            console.print(f"results written to {escape(str(out))}")
        elif args.command == "live":
            from .console import live
            system = load_system(args.scenario, args.stop, args.step)
            out = _out_folder(args.out, args.scenario)
            live(system, out, args.host, args.port, args.rtf, args.loop, lambda line: print(line, flush=True))
            console.print(f"results written to {escape(str(out))}")
        elif args.command == "export-ssp":
            console.print(f"SSP written to {escape(str(ssp.export(load_system(args.scenario), args.out)))}")
        elif args.command == "export-container":
            system = load_system(args.scenario, step=args.step)
            console.print(f"container written to {escape(str(container.build(system, args.out)))}")
        elif args.command == "make-trace":
            from teleopmodels.network import synthetic_trace
            try:
                trace = synthetic_trace(args.seed, args.duration, args.period)
            except ValueError as exc:  # too many packets, or none
                console.print(f"[red]error:[/red] make-trace: {escape(str(exc))}", highlight=False)
                return 2
            write_atomically(args.out, trace)
            console.print(f"trace written to {escape(str(args.out))}")
        elif args.command == "compare":
            console.print(f"results written to {escape(str(_compare(args, console)))}")
        elif args.command == "bench":
            _bench(args, Console())
        elif args.command == "scenarios":
            _scenarios(args, console)
    except ScenarioError as exc:
        console.print(f"[red]scenario error:[/red] {escape(str(exc))}", highlight=False)
        return 2
    except KeyboardInterrupt:  # before or after a run (a build, a load): nothing of a run to keep
        console.print("[red]interrupted[/red]", highlight=False)
        return 128 + signal.SIGINT
    except RunInterrupted as exc:
        console.print(f"[red]{escape(str(exc))}[/red]; the results of the steps so far are in the results folder", highlight=False)
        return 128 + (exc.signal or signal.SIGINT)  # the shell's convention: 130 for SIGINT, 143 for SIGTERM
    except (FolderInUse, cache.CacheError, engine.SchedulerError) as exc:
        console.print(f"[red]error:[/red] {escape(str(exc))}", highlight=False)
        return 1
    except (SlaveError, BuildError, BenchError, StudyFailed, FellBehind) as exc:
        console.print(f"[red]error:[/red] {escape(str(exc))}", highlight=False)
        if args.command in ("run", "compare"):
            console.print("what was computed so far (time series included) is in the results folder")
        return 1
    except OSError as exc:  # a full disk, a folder that cannot be written: one line naming the path
        where = exc.filename or "a result file"
        console.print(f"[red]error:[/red] {escape(f'{where}: {exc.strerror or exc}')}", highlight=False)
        if args.command in ("run", "compare"):
            console.print("whatever was written before the error is kept in the results folder")
        return 1
    return 0
