"""Dask distributed as the engine of a study: where its tasks run.

By default an embedded ``LocalCluster``: ``jobs`` worker processes, one thread each
(FMUs run inside their host's Python; a process per run keeps them apart), so one
machine needs no set-up; the workers' temporary files (FMUs unpacked, Dask's
scratch space, what a worker that crashed inside an FMU left) go to a folder of the
study's, removed when it ends. With ``scheduler="tcp://HOST:PORT"`` the same tasks go
to an existing cluster (``dask scheduler`` and ``dask worker``, or dask-jobqueue on
SLURM or PBS). Every task carries its scenario and FMUs (:mod:`.tasks`), so the workers need
this package installed, not this checkout; each distinct FMU is scattered once.

Before a study goes to ``scheduler``, :func:`check_scheduler` asks it who it is, within
Dask's connect timeout (``distributed.comm.timeouts.connect``, 30 s by default; the
``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT`` variable sets it): an address that is
malformed, refuses, never answers or answers as no Dask scheduler is one line of error
(:class:`SchedulerError`), not a hang or a traceback.

Many short variants go in batches (:func:`batch_size`): a Dask task of several
variants run one after the other, their results sent back in one message, so that the
scheduler's and the transfer's cost per task is paid once per batch; each worker
still gets :data:`BATCHES` batches or more, so the last ones end close together.

A worker lost in the middle of a task (killed, out of memory) has its tasks run again
elsewhere by the scheduler; a task that brings down ``distributed.scheduler.allowed-
failures`` + 1 workers (3 by default) comes back as :data:`DIED`, a batch of several
variants as each of them run again alone, one at a time (so that the one at fault is
the one said).
"""
from __future__ import annotations

import dataclasses
import logging
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Iterator, Mapping

from .tasks import Task, TaskResult, run_task

LOG = logging.getLogger("orchestrator")
#: The error of a variant whose run killed its workers.
DIED = "its worker process died (a signal or a crash inside an FMU), again on every retry"


#: What a local cluster changes in Dask's configuration (its workers get it from their
#: nannies): the statistical profiler walks a worker's stack every 10 ms, which in the
#: deep Python stacks of pythonfmu FMUs took a fifth of the workers' CPU time
#: (docs/studies.md); the event loop's tick and the system monitor wake every process
#: 50 and 2 times a second, for warnings and dashboard plots a study does not need.
LOCAL_CONFIG = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
                "distributed.admin.system-monitor.interval": "2s"}


#: The batches each worker gets at least, before variants are batched: the Dask
#: configuration's ``teleop-cosim.batches-per-worker`` (environment:
#: ``DASK_TELEOP_COSIM__BATCHES_PER_WORKER``) when set.
BATCHES = 16


def batch_size(tasks: int, workers: int) -> int:
    """How many variants go in one Dask task: one, until there are more than
    :data:`BATCHES` per worker; then as many as leave that many batches per worker (the
    batches the workers take last then hold a sixteenth of a worker's share or less)."""
    import dask.config

    per_worker = int(dask.config.get("teleop-cosim.batches-per-worker", BATCHES))
    return max(1, tasks // (max(1, per_worker) * max(1, workers)))


def run_batch(batch: list[Task], fmus: Mapping[str, bytes]) -> list[TaskResult]:
    """Run the tasks of ``batch`` one after the other (a Dask task's body), with the
    bytes of every FMU they name in ``fmus``."""
    return [run_task(task, fmus) for task in batch]


class SchedulerError(RuntimeError):
    """The scheduler address of a study is no Dask scheduler that answers."""


def check_scheduler(address: str) -> None:
    """Ask the Dask scheduler at ``address`` for its identity within the connect
    timeout; :class:`SchedulerError` saying why when it is not one that answers."""
    import asyncio

    import dask.config
    from dask.utils import parse_timedelta
    from distributed.comm import connect
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    timeout = parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"), default="seconds")
    try:
        scheme, location = parse_address(address, strict=True)
        get_backend(scheme)  # a scheme distributed knows
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except ValueError as exc:
        raise SchedulerError(f"scheduler address '{address}': {exc} (give it as tcp://HOST:PORT)") from None

    async def identity() -> object:
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()
    try:
        answer = asyncio.run(asyncio.wait_for(identity(), timeout))
    except (TimeoutError, asyncio.TimeoutError):
        raise SchedulerError(f"the scheduler at {address} did not answer within {timeout:g} s") from None
    except OSError as exc:
        raise SchedulerError(f"no scheduler at {address}: {' '.join(str(exc).split())}") from None
    except Exception:  # noqa: BLE001 - what a server that is no Dask scheduler makes distributed raise
        answer = None
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise SchedulerError(f"{address} answered, but not as a Dask scheduler")


@dataclass
class Progress:
    """A study's state: tasks done, running (being processed by a worker), failed, of
    total; the Dask dashboard's address when there is one."""

    done: int
    running: int
    failed: int
    total: int
    dashboard: str | None = None


class Engine:
    """A Dask client, on an embedded ``LocalCluster`` of ``jobs`` workers or on the
    cluster at ``scheduler``; a context manager that closes what it started. Entering it
    starts the cluster, or waits for the start :meth:`prestart` began."""

    def __init__(self, jobs: int, scheduler: str | None = None) -> None:
        self.jobs, self.scheduler = jobs, scheduler
        self.client = None
        self._cluster = None
        self._tmp = ""
        self._config = None
        self._starting: threading.Thread | None = None
        self._failed: BaseException | None = None

    def prestart(self) -> "Engine":
        """Begin starting the cluster in a background thread and return: a local
        cluster takes seconds to come up (its worker processes import this package),
        which a study spends packing its tasks meanwhile. Enter the engine to use it,
        or :meth:`close` it."""
        def start() -> None:
            try:
                self._start()
            except BaseException as exc:  # noqa: BLE001 - raised again where the engine is entered
                self._failed = exc
        self._starting = threading.Thread(target=start, name="teleop-dask-start", daemon=True)
        self._starting.start()
        return self

    def __enter__(self) -> "Engine":
        if self._starting is None:
            self._start()
        else:
            self._starting.join()
            if self._failed is not None:
                self.close()
                raise self._failed
        return self

    def _start(self) -> None:
        import dask.config
        from distributed import Client, LocalCluster

        if self.scheduler:
            check_scheduler(self.scheduler)
            self.client = Client(self.scheduler)
        else:
            # the workers' own errors stay quiet: when one dies (a crash in an FMU), its peers
            # log tracebacks of the transfers it broke, and the study reports the variant itself
            # the workers' temporary files (unpacked FMUs) in a folder removed at the end, also
            # what a worker that crashed in an FMU left there
            self._tmp = tempfile.mkdtemp(prefix="teleop_dask_")
            self._config = dask.config.set({"temporary-directory": self._tmp,  # the nannies' scratch space too
                                            **LOCAL_CONFIG})
            self._cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                         dashboard_address=":0", silence_logs=logging.CRITICAL,
                                         env={"TMPDIR": self._tmp})
            self.client = Client(self._cluster)

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close what the engine started (a cluster still starting: once it is up)."""
        if self._starting is not None:
            self._starting.join()
            self._starting = None
        client, cluster, config, self.client, self._cluster, self._config = \
            self.client, self._cluster, self._config, None, None, None
        try:
            if client is not None:
                client.close()
            if cluster is not None:
                nanny = logging.getLogger("distributed.nanny")
                level = nanny.level
                nanny.setLevel(logging.ERROR)  # a worker stopped in a run is killed: no warning of it
                try:
                    cluster.close()
                finally:
                    nanny.setLevel(level)
        finally:
            if config is not None:
                config.__exit__(None, None, None)
            if self._tmp:
                shutil.rmtree(self._tmp, ignore_errors=True)
                self._tmp = ""

    @property
    def dashboard(self) -> str | None:
        """The Dask dashboard's address, when there is one (it needs bokeh)."""
        try:
            import bokeh  # noqa: F401
        except ImportError:
            return None
        return self.client.dashboard_link

    def run(self, tasks: Iterable[Task], report: Callable[[Progress], None] | None = None,
            stop: Callable[[], bool] | None = None) -> Iterator[TaskResult]:
        """Run ``tasks``; yields each result as it completes (a variant that killed its
        workers: an error result saying :data:`DIED`), calling ``report`` at least
        twice a second; when ``stop()`` turns true, the tasks not finished are
        cancelled and it returns."""
        from distributed import wait
        from distributed.client import FuturesCancelledError

        tasks = list(tasks)
        blobs: dict[str, object] = {}
        batches: dict[object, list[Task]] = {}

        def submit(batch: list[Task]) -> object:
            for task in batch:  # each FMU's bytes go to the cluster once, beside the tasks
                for name, data in task.fmus.items():
                    if name not in blobs:  # a task, not scattered data: the scheduler can make it again on a lost worker
                        blobs[name] = self.client.submit(bytes, data, key=f"fmu-{name}", pure=False)
            fmus = {name: blobs[name] for task in batch for name in task.fmus}
            light = [dataclasses.replace(task, fmus={}) for task in batch]
            future = self.client.submit(run_batch, light, fmus, key=f"variant-{batch[0].name}-{time.time_ns()}",
                                        pure=False)
            batches[future] = batch
            return future

        size = batch_size(len(tasks), sum(self.client.nthreads().values()) if self.scheduler else self.jobs)
        for k in range(0, len(tasks), size):
            submit(tasks[k:k + size])
        pending, done, failed = set(batches), 0, 0
        # the variants of a batch that failed, run again one at a time: a variant waiting on a
        # worker counts as one it was running when it died, so two sent together could both be blamed
        alone: list[Task] = []
        solo = None
        while pending or alone:
            if alone and solo not in pending:
                solo = submit([alone.pop(0)])
                pending.add(solo)
            if stop and stop():
                self.client.cancel(list(pending))
                return
            try:
                finished = wait(pending, timeout=0.5, return_when="FIRST_COMPLETED").done
            except TimeoutError:  # distributed's wait raises when nothing finished in time
                finished = set()
            except FuturesCancelledError:  # given up by the scheduler: reported by result() below
                finished = {f for f in pending if f.status in ("cancelled", "error", "finished")}
            pending -= finished
            for future in finished:
                batch = batches.pop(future)
                try:
                    results = future.result()
                except Exception as exc:  # noqa: BLE001 - KilledWorker, or a task that could not run
                    LOG.debug("%s: %r", [task.name for task in batch], exc)
                    if len(batch) > 1:  # each variant again alone: the one at fault is the one reported
                        alone += batch
                        continue
                    results = [TaskResult(batch[0].name, error=DIED if type(exc).__name__ == "KilledWorker"
                                          else f"{type(exc).__name__}: {exc}")]
                for result in results:
                    done += 1
                    failed += result.error is not None
                    yield result
            if report:
                processing = {key for keys in self.client.processing().values() for key in keys}
                running = sum(len(batch) for future, batch in batches.items() if future.key in processing)
                report(Progress(done, running, failed, len(tasks), self.dashboard))


class Shared:
    """An engine entered by someone else (:func:`orchestrator.api.cluster`), used by one
    study: entering and closing it leave it running."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine

    def __enter__(self) -> Engine:
        return self.engine

    def __exit__(self, *exc) -> None:
        pass

    def close(self) -> None:
        pass
