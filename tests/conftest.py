"""Shared fixtures: the project's FMUs, built once per test session."""
from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from orchestrator import build
from orchestrator.slave import Slave

PROJECT = Path(__file__).resolve().parent.parent
SCENARIOS = PROJECT / "scenarios"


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
