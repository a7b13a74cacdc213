"""Shared fixtures: the project's FMUs, built once per test session."""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from orchestrator import build, cache
from orchestrator.slave import Slave

PROJECT = Path(__file__).resolve().parent.parent
SCENARIOS = PROJECT / "scenarios"


_EXIT_STATUS = 0
#: The session's own build cache, when ``$TELEOP_COSIM_CACHE`` does not name one.
_OWN_CACHE: str | None = None


def pytest_configure(config) -> None:
    """Build into a cache of the session's own unless ``$TELEOP_COSIM_CACHE`` names one
    (set it to keep the builds from one session to the next): the suite writes nothing
    outside temporary folders, the user's cache included. The variable is inherited by
    every command the tests run."""
    global _OWN_CACHE
    if not os.environ.get(cache.VARIABLE):
        _OWN_CACHE = tempfile.mkdtemp(prefix="teleop-cosim-tests-")
        os.environ[cache.VARIABLE] = _OWN_CACHE


def pytest_sessionfinish(session, exitstatus) -> None:
    global _EXIT_STATUS
    _EXIT_STATUS = int(exitstatus)
    if _OWN_CACHE:
        shutil.rmtree(_OWN_CACHE, ignore_errors=True)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config) -> None:
    """Leave without finalizing the interpreter, with pytest's exit status. The suite
    loads pythonfmu FMUs into this process, and pythonfmu 0.7.0 can corrupt its heap at
    interpreter exit ("corrupted double-linked list", exit 134, after every test has
    passed; FMI-NOTES): the results are all reported by now, so nothing is lost."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS)


@pytest.fixture(scope="session")
def fmus() -> dict[str, Path]:
    build.ensure_built()
    return {m: build.fmu_path(m) for m in build.MODELS}


class Single:
    """One FMU stepped alone through fmpy (the master's Slave class), by variable name."""

    def __init__(self, fmu: Path, parameters: dict | None = None, start: float = 0.0, stop: float = 100.0):
        self.md = read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = Slave("under_test", self.md, Path(extract(str(fmu), tempfile.mkdtemp())))
        self.slave.instantiate(start, stop)
        params = {}
        for name, value in (parameters or {}).items():
            v = self.vars[name]
            params[name] = (v.type, v.valueReference, float(value) if v.type == "Real" else value)
        self.slave.set_parameters(params)
        self.slave.enter_initialization_mode()
        self.t = start

    def set_many(self, values: dict[str, float]) -> None:
        self.slave._fmu.setReal([self.vars[n].valueReference for n in values], list(values.values()))

    def get(self, *names: str) -> list[float]:
        return self.slave.get_real([self.vars[n].valueReference for n in names])

    def start(self) -> None:
        self.slave.exit_initialization_mode()

    def step_to(self, t_next: float) -> None:
        """One doStep from the current time to ``t_next`` (callers compute it from an integer)."""
        self.slave.do_step(self.t, t_next - self.t)
        self.t = t_next

    def close(self) -> None:
        self.slave.terminate()
        self.slave.free()


def recorded_run(file: Path, doc: dict, out: Path, figures_on: bool = False) -> tuple[dict, dict]:
    """Run the scenario document ``doc`` (read from ``file``) into ``out``: its metrics and
    its recorded time series, column name -> values."""
    import numpy as np

    from orchestrator.runner import run_scenario
    from orchestrator.scenario import from_document

    metrics, _ = run_scenario(from_document(file, doc, build.resolve_model), out, figures_on=figures_on, quiet=True)
    with open(out / "timeseries.csv") as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    return metrics, {n: data[:, i] for i, n in enumerate(names)}


def variant_documents(name: str) -> dict[str, tuple[Path, dict]]:
    """Per variant of the bundled study ``name`` (or the one bundled scenario), its base
    file and scenario document."""
    import json

    from orchestrator.study import read_study

    file = SCENARIOS / name
    if "base" not in json.loads(file.read_text()):
        return {file.stem: (file, json.loads(file.read_text()))}
    study = read_study(file)
    return {n: (v.base or study.base, v.document) for n, v in study.variants.items()}
