"""An execution: a system's FMU instances alive, bound to the value layout.

Entering an :class:`Execution` unzips each FMU file once into a private temporary
folder (in a process that called :func:`keep_unpacked`, once per process: a study's
worker runs the same FMUs in every variant), claims the Python code it bundles
(:func:`orchestrator.isolation.claim`), instantiates every instance
(``fmi2Instantiate``, ``fmi2SetupExperiment`` with the experiment's start and stop
time), sets its start values, and binds its
connected inputs and read outputs to preallocated buffers: the outputs to the
instance's slice of the value vector. Leaving it frees every instance that did not
fail (see :class:`~orchestrator.slave.Slave`) and removes the folder, also after an
error or an interrupt. Between steps, :meth:`Execution.set` writes an unconnected
input or a tunable parameter (:func:`settable`).
"""
from __future__ import annotations

import atexit
import logging
import shutil
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract
from fmpy.model_description import ScalarVariable

from teleopmodels.timebase import to_seconds

from . import archives, isolation
from .layout import ValueLayout
from .scenario import System
from .slave import Slave
from .slave3 import Slave3
from .variables import is_fmi3

LOG = logging.getLogger("orchestrator")

#: FMU file (:func:`.archives.identity`) -> the folder it is unzipped in, kept across the
#: executions of this process once :func:`keep_unpacked` is called (None: not kept);
#: those folders are under ``_unpacked_root``.
_unpacked: dict[tuple, Path] | None = None
_unpacked_root: Path | None = None


def keep_unpacked() -> None:
    """From now on, unzip each FMU file once in this process and keep it unzipped for the
    executions that follow (in a private temporary folder, removed when the process
    exits): a study's worker saves unzipping every FMU of every variant again. A file
    rewritten is another file, unzipped again; the Python code it bundles is claimed at
    every execution as before (:func:`.isolation.claim`)."""
    global _unpacked, _unpacked_root
    if _unpacked is None:
        _unpacked_root = Path(tempfile.mkdtemp(prefix="teleop_unpacked_"))
        atexit.register(shutil.rmtree, _unpacked_root, True)
        _unpacked = {}


def settable(system: System, name: str) -> tuple[str, ScalarVariable]:
    """The instance and variable of ``instance.variable`` when it can be set between
    steps: an unconnected input or a tunable parameter, a Real, Integer, Enumeration or
    Boolean (:class:`KeyError`, :class:`ValueError` or :class:`TypeError` saying why
    not)."""
    instance, dot, variable = name.partition(".")
    inst = system.instances.get(instance)
    if not dot or inst is None or variable not in inst.variables:
        raise KeyError(f"'{name}' names no instance.variable of the system")
    var = inst.variables[variable]
    if any(c.destination == instance and c.input == variable for c in system.connections):
        raise ValueError(f"'{name}' is a connected input: the master sets it from its connection at every step")
    if not (var.causality == "input" or (var.causality == "parameter" and var.variability == "tunable")):
        raise ValueError(f"'{name}' is a {var.variability} {var.causality}: only an unconnected input or a "
                         "tunable parameter can be set between steps")
    if var.type not in ("Real", "Integer", "Enumeration", "Boolean"):
        raise TypeError(f"'{name}' is a {var.type}: Real, Integer, Enumeration and Boolean variables can be set "
                        "between steps")
    if variable in inst.elements:
        raise TypeError(f"'{name}' is an element of the FMI 3.0 array '{inst.elements[variable].array}', which is "
                        "set whole: it cannot be set between steps")
    return instance, var


class Execution:
    """The live instances of ``system`` (``slaves``, by instance name), ``values`` (the
    value vector of ``layout``) and each instance's input buffer with its source
    indices (``fills``)."""

    def __init__(self, system: System, layout: ValueLayout) -> None:
        self.system, self.layout = system, layout
        self.values = np.zeros(len(layout.columns))
        self.slaves: dict[str, Slave] = {}
        self.fills: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._workdir: Path | None = None

    def __enter__(self) -> "Execution":
        self._workdir = Path(tempfile.mkdtemp(prefix="teleop_run_"))
        try:
            self._instantiate()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _instantiate(self) -> None:
        ex, layout = self.system.experiment, self.layout
        unzipped: dict[Path, Path] = {}
        for name, inst in self.system.instances.items():
            if inst.fmu not in unzipped:
                unzipped[inst.fmu] = self._unzip(inst.fmu, len(unzipped))
                isolation.claim(name, inst.fmu, unzipped[inst.fmu])
            slave = Slave3(inst, unzipped[inst.fmu]) if is_fmi3(inst.md) else Slave(name, inst.md, unzipped[inst.fmu])
            self.slaves[name] = slave
            slave.instantiate(to_seconds(ex.start), to_seconds(ex.stop), ex.tolerance)
            slave.set_parameters(inst.parameters)
            input_names, sources = layout.fills[name]
            inputs = np.zeros(len(input_names))
            out_names, offset = layout.reads[name], layout.offsets[name]
            slave.bind([inst.variables[v].valueReference for v in input_names],
                       [inst.variables[v].type for v in input_names], inputs,
                       [inst.variables[v].valueReference for v in out_names],
                       [inst.variables[v].type for v in out_names], self.values[offset:offset + len(out_names)])
            self.fills[name] = (inputs, sources)

    def _unzip(self, fmu: Path, k: int) -> Path:
        """The folder ``fmu`` (the ``k``-th FMU file of the system) is unzipped in."""
        if _unpacked is None:
            return Path(extract(str(fmu), str(self._workdir / f"{k}_{fmu.stem}")))
        key = archives.identity(fmu)
        if key not in _unpacked:
            _unpacked[key] = Path(extract(str(fmu), str(_unpacked_root / f"{len(_unpacked)}_{fmu.stem}")))
        return _unpacked[key]

    def set(self, name: str, value: float | int | bool) -> None:
        """Write ``name`` (:func:`settable`; an Enumeration by its value) before the next step."""
        instance, var = settable(self.system, name)
        self.slaves[instance].write(var, value)

    def __exit__(self, *exc) -> None:
        for s in self.slaves.values():
            try:
                s.free()
            except Exception:  # noqa: BLE001 - freeing after a failure must not mask it
                LOG.debug("could not free %s", s.name, exc_info=True)
        self.slaves = {}
        if self._workdir is not None:
            shutil.rmtree(self._workdir, ignore_errors=True)
            self._workdir = None
