"""One FMU instance behind checked FMI calls on preallocated buffers.

fmpy's ``FMU2Slave`` loads the library, instantiates and handles the life cycle;
the per-step calls (``fmi2SetReal``, ``fmi2DoStep``, ``fmi2GetReal``) go straight to
the library's ctypes functions with value-reference and value arrays built once,
because fmpy's convenience wrappers rebuild both arrays on every call and those
conversions, not the models, would dominate the run time (FMI-NOTES).

Every call's status is checked: ``fmi2Error``, ``fmi2Fatal``, ``fmi2Discard`` or
``fmi2Pending`` raises :class:`SlaveError` naming the instance, the call and the
simulation time. Messages the FMU logs are forwarded to the ``orchestrator.fmu``
logger.
"""
from __future__ import annotations

import ctypes
import logging
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.model_description import ModelDescription

FMU_LOG = logging.getLogger("orchestrator.fmu")
_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
_LEVEL = (logging.DEBUG, logging.WARNING, logging.WARNING, logging.ERROR, logging.CRITICAL, logging.INFO)
_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_libc.free.argtypes = [ctypes.c_void_p]


class SlaveError(RuntimeError):
    """An FMI call returned an error status."""

    def __init__(self, instance: str, call: str, status: int, time: float | None) -> None:
        when = "" if time is None else f" at t = {time:.9g} s"
        name = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        super().__init__(f"{instance}: {call} returned fmi2{name}{when}")
        self.instance, self.call, self.status, self.time = instance, call, status, time


#: Characters of an FMU's message kept in the log; the rest is counted, not written.
MESSAGE_LIMIT = 2000


def clipped(text: str, limit: int = MESSAGE_LIMIT) -> str:
    """``text`` cut to ``limit`` characters, saying how many were left out."""
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text) - limit} more characters)"


def _forward_log(env, instance, status, category, message) -> None:
    level = _LEVEL[status] if 0 <= status < len(_LEVEL) else logging.ERROR
    FMU_LOG.log(level, "[%s] %s: %s", clipped((instance or b"?").decode(errors="replace"), 200),
                clipped((category or b"").decode(errors="replace"), 200),
                clipped((message or b"").decode(errors="replace")))


_CALLBACKS = fmi2CallbackFunctions()
_CALLBACKS.logger = fmi2CallbackLoggerTYPE(_forward_log)
_CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_libc.calloc)
_CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(_libc.free)


class Slave:
    """An instantiated FMU: typed parameter setting, bound input/output buffers."""

    def __init__(self, name: str, md: ModelDescription, unzip_dir: Path) -> None:
        self.name = name
        self.md = md
        self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzip_dir),
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        dll = self._fmu.dll
        self._set_real = dll["fmi2SetReal"]
        self._get_real = dll["fmi2GetReal"]
        self._do_step = dll["fmi2DoStep"]
        vr_p, real_p = ctypes.POINTER(ctypes.c_uint), ctypes.POINTER(ctypes.c_double)
        for f in (self._set_real, self._get_real):
            f.argtypes = [ctypes.c_void_p, vr_p, ctypes.c_size_t, real_p]
            f.restype = ctypes.c_int
        self._do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        self._do_step.restype = ctypes.c_int
        self._component = None
        self.time: float | None = None
        #: set once a call failed: the instance is then left alone, not even freed,
        #: since pythonfmu releases its Python object on a fatal error and a later
        #: fmi2FreeInstance crashes the process.
        self.failed = False

    def _check(self, call: str, status: int) -> None:
        if status > 1:
            self.failed = True
            raise SlaveError(self.name, call, status, self.time)

    def _checked(self, call: str, fn, *args):
        """``fn(*args)`` (an fmpy call), its exception turned into a SlaveError."""
        try:
            return fn(*args)
        except Exception as exc:  # fmpy raises FMICallException with the status
            status = getattr(exc, "status", 3)
            self.failed = True
            raise SlaveError(self.name, call, status, self.time) from exc

    # -- life cycle ---------------------------------------------------------------
    def instantiate(self, start: float, stop: float) -> None:
        self._checked("fmi2Instantiate", self._fmu.instantiate, False, _CALLBACKS, True)
        self._component = self._fmu.component
        self.time = start
        self._checked("fmi2SetupExperiment", self._fmu.setupExperiment, None, start, stop)

    def set_parameters(self, values: Mapping[str, tuple[str, int, object]]) -> None:
        """Set start values: ``{name: (type, value reference, value)}``."""
        for name, (kind, vr, value) in values.items():
            setter = {"Real": self._fmu.setReal, "Integer": self._fmu.setInteger,
                      "Boolean": self._fmu.setBoolean, "String": self._fmu.setString}[kind]
            self._checked(f"fmi2Set{kind}({name})", setter, [vr], [value])

    def enter_initialization_mode(self) -> None:
        self._checked("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)

    def exit_initialization_mode(self) -> None:
        self._checked("fmi2ExitInitializationMode", self._fmu.exitInitializationMode)

    def terminate(self) -> None:
        self._checked("fmi2Terminate", self._fmu.terminate)

    def free(self) -> None:
        if self._component is not None and not self.failed:
            self._fmu.freeInstance()
            self._component = None

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        """Unbuffered read (initialization, analysis), checked."""
        return self._checked("fmi2GetReal", self._fmu.getReal, list(vrs))

    # -- the stepping path --------------------------------------------------------
    def bind(self, input_vrs: Sequence[int], inputs: np.ndarray,
             output_vrs: Sequence[int], outputs: np.ndarray) -> None:
        """Bind the connected inputs and the read outputs to float64 buffers.

        ``outputs`` may be a contiguous view into the master's value vector, so
        that ``get_outputs`` writes the values where the connections read them.
        """
        for buf in (inputs, outputs):
            if buf.dtype != np.float64 or not buf.flags.c_contiguous:
                raise ValueError("buffers must be contiguous float64 arrays")
        self._in_vr = (ctypes.c_uint * len(input_vrs))(*input_vrs)
        self._in_n, self._in_buf = len(input_vrs), inputs
        self._in_p = inputs.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._out_vr = (ctypes.c_uint * len(output_vrs))(*output_vrs)
        self._out_n, self._out_buf = len(output_vrs), outputs
        self._out_p = outputs.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def calls(self) -> tuple[tuple | None, tuple, tuple | None]:
        """The per-step calls as ``(function, arguments)`` for the master's hot loop:
        set the bound inputs, do a step (arguments after the time and step size), get
        the bound outputs. Set/get are ``None`` when nothing is bound. Each function
        returns the FMI status, which the caller must check (see :meth:`fail`)."""
        set_call = (self._set_real, (self._component, self._in_vr, self._in_n, self._in_p)) if self._in_n else None
        get_call = (self._get_real, (self._component, self._out_vr, self._out_n, self._out_p)) if self._out_n else None
        return set_call, (self._do_step, self._component), get_call

    def fail(self, call: str, status: int, time: float) -> None:
        """Raise the :class:`SlaveError` for a call of the hot loop that failed."""
        self.time, self.failed = time, True
        raise SlaveError(self.name, call, status, time)

    def set_inputs(self) -> None:
        """Set the bound inputs (checked)."""
        if self._in_n:
            self._check("fmi2SetReal", self._set_real(self._component, self._in_vr, self._in_n, self._in_p))

    def get_outputs(self) -> None:
        """Read the bound outputs into their buffer (checked)."""
        if self._out_n:
            self._check("fmi2GetReal", self._get_real(self._component, self._out_vr, self._out_n, self._out_p))

    def do_step(self, t: float, h: float) -> None:
        """One checked ``fmi2DoStep`` from t over h seconds."""
        self.time = t  # errors name the communication point the step started at
        self._check(f"fmi2DoStep(h = {h:.9g} s)", self._do_step(self._component, t, h, 1))
