"""A watched worker: the tasks of a one-process study, run in a child process it watches.

``compare --jobs 1`` (and :func:`orchestrator.api.compare` with ``jobs=1``) runs its
variants one after the other in one worker process (started once, with ``spawn``:
nothing of the study's process is shared with the FMUs), so that a variant whose FMU
crashes, hangs or exits its host is reported like any failed variant and the study
goes on with the next one in a fresh worker. As for a supervised run
(:mod:`.supervisor`):

* the worker is in a process group of its own, with a temporary folder of its own
  (where the task's FMUs are unpacked, removed when the worker is done or gone), and on
  Linux it dies with the study's process;
* the first SIGINT or SIGTERM the study gets is sent on to the worker, whose run ends
  after the step in progress (before its first, if it comes as the run sets up: it is
  held for it, never lost); a second one kills it (an FMU hung inside
  ``fmi2DoStep``); either way the study stops after that variant
  (:attr:`Worker.interrupts`);
* a variant whose worker died or exited comes back as an error naming the cause (the
  signal or the exit code), with the files its run had written, ``run.json`` marked
  ``failed`` with the last time reached.
"""
from __future__ import annotations

import multiprocessing
import os
import shutil
import signal
import tempfile
from multiprocessing.connection import Connection, wait
from pathlib import Path

from . import supervisor
from .tasks import Task, TaskResult, files_of, run_task


def _serve(connection: Connection, tmp: str) -> None:
    """The worker's loop: run each task received, send its result back, until None."""
    from .execution import keep_unpacked
    from .runner import hold_signals  # here: the worker imports what it runs

    supervisor.die_with_parent()
    os.setpgid(0, 0)  # a terminal's Ctrl-C reaches the worker once, through the study
    hold_signals()  # one that comes between runs or as a run sets up stops that run
    os.environ["TMPDIR"] = tempfile.tempdir = tmp  # FMUs unpack here: removed whatever happens
    keep_unpacked()  # once for all the study's variants
    while (task := connection.recv()) is not None:
        connection.send(run_task(task))


class Worker:
    """A context manager: :meth:`run` runs a task in the watched worker process (started
    when first needed, again after one is gone), and closing it ends the worker."""

    def __init__(self) -> None:
        self._process: multiprocessing.process.BaseProcess | None = None
        self._connection: Connection | None = None
        self._tmp: str | None = None
        self._signals = None
        #: The SIGINT and SIGTERM the study got, in order: it stops when there is one.
        self.interrupts: list[int] = []

    def __enter__(self) -> "Worker":
        self._signals = supervisor.forwarding(self._pid)
        self.interrupts = self._signals.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        try:
            self.close()
        finally:
            self._signals.__exit__(*exc)

    def prestart(self) -> "Worker":
        """Start the worker process now, without waiting for it: it imports what it runs
        (about a second) while the study packs its tasks. Enter the worker to use it, or
        :meth:`close` it."""
        self._start()
        return self

    def close(self) -> None:
        """End the worker process (asked to, then killed after 10 s)."""
        if self._connection is not None:
            try:
                self._connection.send(None)
            except OSError:
                pass
            self._process.join(10)
        self._stop()

    def _pid(self) -> int | None:
        process = self._process
        return process.pid if process is not None and process.exitcode is None else None

    def _start(self) -> None:
        context = multiprocessing.get_context("spawn")
        self._tmp = tempfile.mkdtemp(prefix="teleop_worker_")
        self._connection, theirs = context.Pipe()
        self._process = context.Process(target=_serve, args=(theirs, self._tmp), name="teleop-worker", daemon=True)
        self._process.start()
        theirs.close()

    def _stop(self) -> None:
        if self._process is not None and self._process.is_alive():
            self._process.kill()
            self._process.join()
        if self._connection is not None:
            self._connection.close()
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
        self._process = self._connection = self._tmp = None

    def run(self, task: Task) -> TaskResult:
        """Run ``task`` in the worker; an error result if the worker died or exited."""
        if self._process is None:
            self._start()
        self._connection.send(task)
        wait([self._connection, self._process.sentinel])
        try:
            if self._connection.poll():
                return self._connection.recv()
        except (EOFError, OSError):
            pass  # the worker is gone: its result never came
        self._process.join()
        code = self._process.exitcode
        killed = len(self.interrupts) > 1 and code == -signal.SIGKILL
        why = supervisor.cause(code, killed)
        files = {}
        for work in Path(self._tmp).glob("teleop_task_*"):  # the run's folder (one task at a time)
            out = work / "out"
            record = supervisor.record_unended(out)
            if record is not None:
                supervisor.mark_failed(out, record, why, code)
            files = files_of(out)
        self._stop()
        return TaskResult(task.name, files, error=f"WorkerDied: {why}", signal=self.interrupts[0] if killed else 0)
