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
* removes the child's temporary folder, whatever happened.

The child is in a process group of its own, so that a terminal's Ctrl-C reaches it
once, through the parent; on Linux it is killed if the parent is (``PR_SET_PDEATHSIG``).

The rows written before the end stay: the CSV is streamed and cut back to its last
whole row.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from .files import write_atomically

#: Set in the child's environment: the command runs the simulation itself.
CHILD = "TELEOP_COSIM_SUPERVISED"


def _die_with_parent() -> None:
    """In the child, before it runs: on Linux, be killed when the supervisor dies (a
    SIGKILL the supervisor cannot forward must not leave the run going on unwatched)."""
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


def _cause(code: int, killed: bool) -> str:
    if code < 0:
        name = signal.Signals(-code).name
        if killed:
            return f"killed ({name}) after a second interrupt: an FMU did not return from its call"
        return f"the run's process died of {name}" + (" (an FMU crashed)" if -code in (signal.SIGSEGV, signal.SIGBUS,
                                                                                      signal.SIGABRT) else "")
    return f"the run's process exited with code {code} before the run ended (an FMU ended its host process?)"


def _report(out: Path, code: int, killed: bool) -> str | None:
    """If the child left its run unended, mark it failed in ``run.json``; the cause, or
    None when the child ended its run itself."""
    record_file = out / "run.json"
    try:
        record = json.loads(record_file.read_text())
    except (OSError, ValueError):
        record = None
    if record is not None and record.get("status") != "running":
        return None
    if record is None and code in (0, 1, 2, 130, 143):
        return None  # it ended before a run began (an error it printed, or a command without a run)
    cause = _cause(code, killed)
    if record is not None:
        reached = _last_time(out)
        write_atomically(record_file, json.dumps({**record, "status": "failed", "error": cause,
                                                  "time_reached": reached, "exit": code}, indent=1) + "\n")
    return cause


def supervise(argv: list[str], out: Path) -> int:
    """Run ``teleop-cosim *argv`` (a ``run``) in a watched child writing into ``out``;
    the exit status (see the module doc)."""
    tmp = tempfile.mkdtemp(prefix="teleop_run_")
    env = {**os.environ, CHILD: "1", "TMPDIR": tmp}
    child = subprocess.Popen([sys.executable, "-m", "orchestrator", *argv], env=env, process_group=0,
                             preexec_fn=_die_with_parent)
    interrupts: list[int] = []

    def forward(signum, _frame) -> None:
        interrupts.append(signum)
        if child.poll() is None:
            child.send_signal(signum) if len(interrupts) == 1 else child.kill()

    previous = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        code = child.wait()
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        shutil.rmtree(tmp, ignore_errors=True)
    killed = len(interrupts) > 1 and code == -signal.SIGKILL
    cause = _report(out, code, killed)
    if cause is None:
        return code if code >= 0 else 128 - code
    print(f"error: {cause}; the rows recorded so far are in {out}, run.json says how it ended", file=sys.stderr)
    return 128 + interrupts[0] if killed else 1
