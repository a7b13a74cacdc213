"""``bench``: how fast a scenario runs, per loop, per FMU, and beside libcosim.

Every figure is a wall time measured here, never a timed test. The runs of the
loops compared (and libcosim's, when asked) are interleaved, so that each sees the
same machine; the table gives medians and the ratios come from the same invocation.
Nothing is written: the recording goes to memory.

* ``stepping`` is the loop alone (the FMI calls, the loop, the observers' blocks), the
  rest of a run's wall time is set-up (unzipping, instantiation, initialization) and
  the end;
* ``inside <instance>`` comes from one more, profiled run per loop (every FMI call
  timed, which slows it: the Python loop by a timer around each call, the C loop by
  ``clock_gettime``);
* ``loop and observers per step`` comes from one *dry* run per loop: the same plan
  with every FMI call replaced by a C function that does nothing (the FMUs are
  instantiated and initialized, never stepped), so it is what the loop costs per
  communication step with the recording into memory, the ctypes calls of the Python
  loop included; its share is that time over the real run's stepping.
* libcosim (``libcosimpy``, C++) runs the system exported as an SSP folder, in a
  fresh process each time, fixed-step at the scenario's step; its time is that of
  ``simulate_until`` (its set-up apart). libcosim steps Jacobi-like: compare it with
  ``--coupling jacobi``.
"""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rich.table import Table

from teleopmodels.timebase import to_seconds

from . import loops, ssp
from .runner import simulate
from .scenario import System

_LIBCOSIM = """
import sys, time
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.ERROR)
t0 = time.perf_counter()
ex = CosimExecution.from_ssp_file(sys.argv[1], step_size=int(sys.argv[2]))
t1 = time.perf_counter()
ok = ex.simulate_until(target_time=int(sys.argv[3]))
t2 = time.perf_counter()
print(t2 - t0, t2 - t1, ok)
"""


class BenchError(RuntimeError):
    """A benchmark could not run (libcosim asked for and not importable, or failing)."""


def _libcosim(folder: Path, system: System) -> tuple[float, float]:
    """One libcosim run of the exported ``folder``: (wall time, stepping time) in s."""
    ex = system.experiment
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM, str(folder), str(ex.step), str(ex.stop)],
                          capture_output=True, text=True)
    words = proc.stdout.split()
    if proc.returncode != 0 or len(words) != 3 or words[2] != "True":
        raise BenchError(f"libcosim failed on {folder}:\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}")
    return float(words[0]), float(words[1])


def bench(system: System, runs: int, names: list[str], libcosim: bool = False,
          twins: System | None = None) -> tuple[Table, list[str]]:
    """Time ``runs`` runs of ``system`` with each loop of ``names`` (and libcosim; and
    ``twins``, the same system on the C twins, with each loop): the table, and the
    lines of ratios to print under it."""
    ex = system.experiment
    span = to_seconds(ex.stop - ex.start)
    if libcosim:
        try:
            import libcosimpy  # noqa: F401
        except ImportError as exc:
            raise BenchError(f"--libcosim needs libcosimpy (pip install libcosimpy): {exc}") from None
    # a column: (its label, the system, the loop)
    columns = [(f"{n} loop", system, n) for n in names]
    if twins is not None:
        columns += [(f"{n} loop, C twins", twins, n) for n in names]
    timed: dict[str, list] = {label: [] for label, _, _ in columns}
    cosim: list[tuple[float, float]] = []
    with tempfile.TemporaryDirectory(prefix="teleop_bench_") as tmp:
        folder = ssp.export(system, Path(tmp) / "ssp") if libcosim else None
        for _ in range(runs):
            for label, sys_, loop in columns:
                timed[label].append(simulate(sys_, loop=loop)[0])
            if folder is not None:
                cosim.append(_libcosim(folder, system))
    profiled = {label: simulate(sys_, profile=True, loop=loop)[0] for label, sys_, loop in columns}
    dry = {label: simulate(sys_, loop=loop, dry=True)[0].loop_time for label, sys_, loop in columns}
    labels = [label for label, _, _ in columns]
    steps = timed[labels[0]][0].steps
    table = Table(title=f"{system.file.name}: {span:g} s simulated, {steps} steps of "
                        f"{to_seconds(ex.step) * 1e3:g} ms ({ex.coupling}), {runs} runs each")
    table.add_column("figure")
    for label in labels:
        table.add_column(label, justify="right")
    if cosim:
        table.add_column("libcosim", justify="right")
    wall = {n: statistics.median(r.wall_time for r in timed[n]) for n in labels}
    stepping = {n: statistics.median(r.loop_time for r in timed[n]) for n in labels}
    inside = {n: sum(profiled[n].fmu_time.values()) for n in labels}
    peer = (statistics.median(w for w, _ in cosim), statistics.median(s for _, s in cosim)) if cosim else None

    def row(label: str, ours, theirs: str = "") -> None:
        table.add_row(label, *(ours(n) for n in labels), *((theirs or "-",) if cosim else ()))

    row("wall time, median (s)", lambda n: f"{wall[n]:.3f}", peer and f"{peer[0]:.3f}")
    row("wall time, min / max (s)",
        lambda n: f"{min(r.wall_time for r in timed[n]):.3f} / {max(r.wall_time for r in timed[n]):.3f}",
        peer and f"{min(w for w, _ in cosim):.3f} / {max(w for w, _ in cosim):.3f}")
    row("real-time factor (simulated / wall)", lambda n: f"{span / wall[n]:.2f}", peer and f"{span / peer[0]:.2f}")
    row("stepping, median (s)", lambda n: f"{stepping[n]:.3f}", peer and f"{peer[1]:.3f}")
    row("real-time factor of stepping", lambda n: f"{span / stepping[n]:.2f}", peer and f"{span / peer[1]:.2f}")
    row("set-up and end, median (s)", lambda n: f"{wall[n] - stepping[n]:.3f}", peer and f"{peer[0] - peer[1]:.3f}")
    for instance in profiled[labels[0]].fmu_time:
        row(f"inside {instance} (s, profiled)", lambda n: f"{profiled[n].fmu_time[instance]:.3f}")
    row("inside all FMU calls (s, profiled)", lambda n: f"{inside[n]:.3f}")
    row("loop and observers per step (us, dry run)", lambda n: f"{dry[n] / steps * 1e6:.2f}")
    row("loop and observers, share of stepping", lambda n: f"{dry[n] / stepping[n]:.0%}")
    notes = []
    for suffix in ("", ", C twins") if twins is not None else ("",):
        if len(names) == 2:
            py, nat = f"python loop{suffix}", f"native loop{suffix}"
            notes.append(f"native / python loop{suffix}: {wall[py] / wall[nat]:.2f} times faster in wall time, "
                         f"{stepping[py] / stepping[nat]:.2f} in stepping")
    if twins is not None:
        for n in names:
            notes.append(f"C twins / pythonfmu FMUs, {n} loop: {wall[f'{n} loop'] / wall[f'{n} loop, C twins']:.2f} "
                         f"times faster in wall time, "
                         f"{stepping[f'{n} loop'] / stepping[f'{n} loop, C twins']:.2f} in stepping")
    if peer:
        best = min(labels, key=lambda n: stepping[n])
        notes.append(f"{best} / libcosim: {peer[1] / stepping[best]:.2f} times faster in stepping, "
                     f"{peer[0] / wall[best]:.2f} in wall time")
    return table, notes


def bench_realtime(system: System, runs: int, names: list[str], rtf: float = 1.0) -> tuple[Table, list[str]]:
    """``runs`` paced runs of ``system`` at ``rtf`` with each loop of ``names``,
    interleaved: the medians of their lag statistics (:mod:`.loops.pacing`)."""
    paced: dict[str, list[dict]] = {name: [] for name in names}
    for _ in range(runs):
        for name in names:
            paced[name].append(simulate(system, loop=name, pace=loops.Pace.of(rtf))[0].realtime)
    ex = system.experiment
    table = Table(title=f"{system.file.name} paced at {rtf:g} times real time: {to_seconds(ex.stop - ex.start):g} s "
                        f"simulated, steps of {to_seconds(ex.step) * 1e3:g} ms, {runs} runs each (medians)")
    table.add_column("figure")
    for name in names:
        table.add_column(f"{name} loop", justify="right")
    for label, key, scale, form in (("achieved real-time factor", "achieved_rtf", 1, "{:.4f}"),
                                    ("lag, mean (ms)", "lag_mean_s", 1e3, "{:.3f}"),
                                    ("lag, 99th percentile (ms)", "lag_p99_s", 1e3, "{:.3f}"),
                                    ("lag, max (ms)", "lag_max_s", 1e3, "{:.3f}"),
                                    ("late points", "late_points", 1, "{:.0f}"),
                                    ("overruns", "overruns", 1, "{:.0f}"),
                                    ("longest overrun (ms)", "longest_overrun_s", 1e3, "{:.3f}")):
        table.add_row(label, *(form.format(scale * statistics.median(r[key] for r in paced[n])) for n in names))
    points = paced[names[0]][0]["points"]
    return table, [f"{points} points per run; a point is late when its step ended past its wall time"]


def loops_to_time(choice: str) -> list[str]:
    """The loops ``--loop`` names: ``both`` is python and native (native only where it
    can be built; the log says why not)."""
    if choice != "both":
        return [choice]
    return ["python", "native"] if loops.choose("auto") == "native" else ["python"]


def _bare_pool(todo: list, n: int) -> tuple[float, list]:
    """The wall time of running the tasks ``todo`` on a plain pool of ``n`` spawned
    processes (no Dask, nothing written; each process unzips an FMU once, as a study's
    worker does), and their results: what this machine gives ``n`` processes."""
    import dataclasses
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from .tasks import run_task

    t0 = time.perf_counter()
    with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn")) as pool:
        results = list(pool.map(run_task, [dataclasses.replace(t, fmus={}) for t in todo], [t.fmus for t in todo]))
    return time.perf_counter() - t0, results


def _cpu() -> tuple[float, float]:
    """CPU time (user and system, s) of this process, all its threads, and of its child
    processes that have ended (a study's workers and a pool's, once closed)."""
    import resource

    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time(), children.ru_utime + children.ru_stime


def bench_study(study, overrides: dict, workers: list[int], rounds: int = 2) -> tuple[Table, list[str]]:
    """A study's overhead and scaling, in ``rounds`` rounds (medians given): each round
    runs the variants one by one in this process (the sum of the wall times of their
    ``run_scenario`` calls, which write their results as a study does; and of their
    runs alone, instantiation to termination), then the
    whole study as ``compare --jobs N`` runs it for each number of ``workers`` (1: one
    watched worker process, more: a local Dask cluster of that many), everything
    included (packing, the worker's or cluster's start, writing the results; fresh
    results folders: nothing cached), then, when more than one worker is asked for, the
    same tasks on a bare process pool (:func:`_bare_pool`) of each number of ``workers``:
    the scaling the machine itself allows, against which the study's is set.
    The machine's speed drifts over minutes, so the configurations alternate within
    each round. Each configuration's CPU time is split between this process (the study's
    client, the Dask scheduler and nannies, the thread writing results back) and the
    worker processes. Under the table: the throughputs, and where the study's own time
    goes (packing its tasks, starting the cluster, writing the results back), each timed
    apart once."""
    from . import engine, loops, study_folder, tasks
    from .runner import run_scenario
    from .scenario import with_overrides
    from .study import pack, run_study, variant_system

    names = list(study.variants)
    single: list[float] = []  # each variant's run_scenario call: its run and writing its results
    alone: list[float] = []  # their runs alone (instantiation to termination)
    walls: dict[int, list[float]] = {n: [] for n in workers}
    pools: dict[int, list[float]] = {n: [] for n in workers} if max(workers) > 1 else {}
    cpu: dict[str, list[tuple[float, float]]] = {}  # each configuration's: (this process, its workers), s

    def spent(key: str, before: tuple[float, float]) -> None:
        cpu.setdefault(key, []).append(tuple(b - a for a, b in zip(before, _cpu())))
    loop, code = loops.choose("auto"), tasks.code_digest()
    t0 = time.perf_counter()
    todo = [pack(study, v, overrides, loop, code, {}) for v in study.variants.values()]
    packing = time.perf_counter() - t0
    results: list = []  # the bare pool's last, written back once to time the writing
    with tempfile.TemporaryDirectory(prefix="teleop_bench_study_") as tmp:
        for k in range(rounds):
            total = inner = 0.0
            before = _cpu()
            for name in names:
                system = with_overrides(variant_system(study, study.variants[name]), **overrides)
                t0 = time.perf_counter()
                inner += run_scenario(system, Path(tmp) / f"single{k}" / name, figures_on=False, quiet=True)[1].wall_time
                total += time.perf_counter() - t0
            single.append(total)
            alone.append(inner)
            spent("single", before)
            for n in workers:
                before, t0 = _cpu(), time.perf_counter()
                run_study(study, Path(tmp) / f"study{n}_{k}", n, overrides)
                walls[n].append(time.perf_counter() - t0)
                spent(f"study{n}", before)
            for n, times in pools.items():
                before = _cpu()
                wall, results = _bare_pool(todo, n)
                times.append(wall)
                spent(f"pool{n}", before)
        t0 = time.perf_counter()
        for r in results:
            study_folder.write_back(Path(tmp) / "written", r)
        writing = time.perf_counter() - t0
        starts = {}
        for n in (n for n in pools if n > 1):
            t0 = time.perf_counter()
            with engine.Engine(n):
                starts[n] = time.perf_counter() - t0
    base = statistics.median(single)
    med = {n: statistics.median(w) for n, w in walls.items()}
    bare = {n: statistics.median(w) for n, w in pools.items()}
    table = Table(title=f"{study.file.name}: {len(names)} variants, {rounds} rounds (medians)")
    table.add_column("how")
    table.add_column("wall time (s)", justify="right")
    table.add_column("against the runs one by one", justify="right")
    table.add_column("CPU: this process / workers (s)", justify="right")

    def row(how: str, w: float, ws: list[float], key: str = "") -> None:
        split = (f"{statistics.median(c[0] for c in cpu[key]):.2f} / {statistics.median(c[1] for c in cpu[key]):.2f}"
                 if key else "")
        table.add_row(how, f"{w:.2f} ({', '.join(f'{x:.1f}' for x in ws)})", f"{w / base:.3f}", split)

    row("each variant's run, one after the other in this process, its results written", base, single, "single")
    row("  of which the runs alone (instantiation to termination)", statistics.median(alone), alone)
    for n, w in med.items():
        row(f"the study with --jobs {n} ({'one watched worker process' if n == 1 else f'{n} local Dask workers'})",
            w, walls[n], f"study{n}")
    for n, w in bare.items():
        row(f"its tasks on a bare pool of {n} process{'es' if n > 1 else ''} (no Dask, nothing written)", w, pools[n],
            f"pool{n}")

    def ratios(over: list[float], under: list[float]) -> str:
        """The median of the rounds' ratios (each from configurations run side by
        side), and each round's."""
        each = [a / b for a, b in zip(over, under)]
        return f"{statistics.median(each):.2f} (rounds: {', '.join(f'{x:.2f}' for x in each)})"

    notes = [f"the study with --jobs {workers[0]}: {ratios(walls[workers[0]], single)} times the wall time of the "
             "runs one by one"]
    notes += [f"{n} workers: {ratios(walls[workers[0]], walls[n])} times the throughput of {workers[0]}"
              for n in workers[1:]]
    notes += [f"bare pool of {n}: {ratios(pools[workers[0]], pools[n])} times the throughput of a bare pool of "
              f"{workers[0]} (this machine's own scaling)" for n in bare if n != workers[0]]
    notes += [f"the study with --jobs {n} gets {ratios(pools[n], walls[n])} of the throughput of a bare pool of {n}"
              for n in bare]
    where = [f"packing the {len(todo)} tasks {packing:.2f} s"]
    where += [f"starting {n} Dask workers {t:.2f} s" for n, t in starts.items()]
    if pools:
        where.append(f"writing the results back {writing:.2f} s")
    notes.append("the study's own work, timed apart: " + ", ".join(where))
    notes.append("the machine's speed drifts from round to round: the ratios within a round, run side by side, "
                 "say more than the medians of the table")
    return table, notes
