"""A supervised run: the command runs the simulation in a child process and watches it.

``teleop-cosim run`` (the console entry, :func:`orchestrator.cli.command`) starts the
same command again as a child, in a process group of its own, with a temporary folder
of its own (``TMPDIR``: where the FMUs are unpacked). The child does the run and writes
every result as an unsupervised run does (:func:`orchestrator.cli.main`). The parent:

* forwards the first SIGINT or SIGTERM to the child, which ends the run after the step
  in progress with every file complete; a second one, to a child that has not ended
  (an FMU hung inside ``fmi2DoStep``), kills it;
* when the child is gone, reads ``run.json``: a child that died (a signal: an FMU that
  segfaulted, or was killed) or left without ending its run (an FMU that called
  ``exit``) leaves ``status: running``; the parent then writes ``status: failed`` with
  the cause (the exit code or the signal) and the last time reached (the last whole row
  of ``timeseries.csv``), prints one line, and exits with 1 (or 130/143 for a run ended
  by the user's signals);
* when the child ended its run (``run.json`` says complete, failed or interrupted) and
  then died of a signal at its exit (pythonfmu 0.7.0 can corrupt its heap there), the
  run's own end stands: one warning line, and the exit status of that end;
* removes the child's temporary folder, whatever happened.

The child is in a process group of its own, so that a terminal's Ctrl-C reaches it
once, through the parent; on Linux it is killed if the parent is (``PR_SET_PDEATHSIG``).

The rows written before the end stay: the CSV is streamed and cut back to its last
whole row.
"""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import Callable, Iterator

from .files import write_atomically

#: Set in the child's environment: the command runs the simulation itself.
CHILD = "TELEOP_COSIM_SUPERVISED"


def die_with_parent() -> None:
    """In a child, before it runs: on Linux, be killed when the parent dies (a SIGKILL
    the parent cannot forward must not leave the run going on unwatched)."""
    if sys.platform.startswith("linux"):
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def _last_time(out: Path) -> float | None:
    """The time of the last whole row of ``timeseries.csv`` (None: no row)."""
    csv = out / "timeseries.csv"
    try:
        with csv.open("rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 65536))
            tail = f.read()
    except OSError:
        return None
    lines = tail.split(b"\n")[:-1]  # a last line without its newline is not whole
    for line in reversed(lines[1:]):  # the first is the header, or a line cut by the seek
        try:
            return float(line.split(b",", 1)[0])
        except ValueError:
            continue
    return None


def cause(code: int, killed: bool) -> str:
    """Why a process that ran a simulation ended with the status ``code`` (negative: the
    signal) before its run did; ``killed``: by a second interrupt."""
    if code < 0:
        name = signal.Signals(-code).name
        if killed:
            return f"killed ({name}) after a second interrupt: an FMU did not return from its call"
        return f"the run's process died of {name}" + (" (an FMU crashed)" if -code in (signal.SIGSEGV, signal.SIGBUS,
                                                                                      signal.SIGABRT) else "")
    return f"the run's process exited with code {code} before the run ended (an FMU ended its host process?)"


def record_unended(out: Path) -> dict | None:
    """``run.json`` of ``out`` when it says the run is still ``running`` (its process
    is gone: it never will end), else None."""
    try:
        record = json.loads((out / "run.json").read_text())
    except (OSError, ValueError):
        return None
    return record if record.get("status") == "running" else None


def mark_failed(out: Path, record: dict, why: str, code: int) -> None:
    """Write ``run.json`` of an unended run as ``failed`` with the cause ``why``, the
    exit status and the last time reached."""
    write_atomically(out / "run.json", json.dumps({**record, "status": "failed", "error": why,
                                                   "time_reached": _last_time(out), "exit": code}, indent=1) + "\n")


def _report(out: Path, code: int, killed: bool) -> str | None:
    """If the child left its run unended, mark it failed in ``run.json``; the cause, or
    None when the child ended its run itself."""
    record = record_unended(out)
    if record is None and ((out / "run.json").is_file() or code in (0, 1, 2, 130, 143)):
        return None  # it ended its run, or ended before one began (an error it printed, a command without a run)
    why = cause(code, killed)
    if record is not None:
        mark_failed(out, record, why, code)
    return why


#: The exit status of a run that ended so, by its run.json status (interrupted: by the
#: signal forwarded, else SIGINT's).
_ENDED = {"complete": 0, "failed": 1}


def _ended_then_died(out: Path, code: int, interrupts: list[int]) -> int:
    """The exit status of a child that ended its run and then died of signal ``-code``."""
    status = json.loads((out / "run.json").read_text()).get("status")
    name = signal.Signals(-code).name if -code in signal.valid_signals() else f"signal {-code}"
    print(f"warning: the run's process died of {name} at its exit, after the run ended ({status}); its results "
          "are complete (pythonfmu 0.7.0 can corrupt its heap at exit)", file=sys.stderr)
    return _ENDED.get(status, 128 + (interrupts[0] if interrupts else signal.SIGINT))


@contextlib.contextmanager
def forwarding(child: Callable[[], int | None]) -> Iterator[list[int]]:
    """While in the block, the first SIGINT or SIGTERM this process gets is sent on to
    the process ``child()`` (a pid, None: none running), a later one kills it; yields
    the signals got, in order. (Signals can be caught in the main thread only:
    elsewhere they keep their handlers.)"""
    interrupts: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield interrupts
        return

    def forward(signum, _frame) -> None:
        interrupts.append(signum)
        pid = child()
        if pid is not None:
            os.kill(pid, signum if len(interrupts) == 1 else signal.SIGKILL)

    previous = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield interrupts
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def supervise(argv: list[str], out: Path) -> int:
    """Run ``teleop-cosim *argv`` (a ``run``) in a watched child writing into ``out``;
    the exit status (see the module doc)."""
    tmp = tempfile.mkdtemp(prefix="teleop_run_")
    env = {**os.environ, CHILD: "1", "TMPDIR": tmp}
    child = subprocess.Popen([sys.executable, "-m", "orchestrator", *argv], env=env, process_group=0,
                             preexec_fn=die_with_parent)
    try:
        with forwarding(lambda: child.pid if child.returncode is None else None) as interrupts:
            code = child.wait()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    killed = len(interrupts) > 1 and code == -signal.SIGKILL
    why = _report(out, code, killed)
    if why is None:
        return code if code >= 0 else _ended_then_died(out, code, interrupts)
    print(f"error: {why}; the rows recorded so far are in {out}, run.json says how it ended", file=sys.stderr)
    return 128 + interrupts[0] if killed else 1
