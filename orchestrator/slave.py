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
from fmpy.fmi2 import (FMU2Slave, fmi2LastSuccessfulTime, fmi2Terminated, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.model_description import ModelDescription

FMU_LOG = logging.getLogger("orchestrator.fmu")
LOG = logging.getLogger("orchestrator")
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
        version = "fmi3" if call.startswith("fmi3") else "fmi2"  # the statuses have the same values
        super().__init__(f"{instance}: {call} returned {version}{name}{when}")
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


#: The FMI 2.0 call family of each variable type (an Enumeration is got and set as an Integer).
CALL_KIND = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean"}


def runs(vrs: Sequence[int], kinds: Sequence[str], key: Mapping[str, str]):
    """``(call kind, value references, start, stop)`` for each run of one call kind
    (``key``: a variable type's call kind)."""
    out, start = [], 0
    for i in range(1, len(vrs) + 1):
        if i == len(vrs) or key[kinds[i]] != key[kinds[start]]:
            out.append((key[kinds[start]], list(vrs[start:i]), start, i))
            start = i
    return out


class CheckedCalls:
    """The checked calls an FMI 2.0 and an FMI 3.0 instance share: a status worse than
    Warning, or an fmpy call that raises, becomes a :class:`SlaveError` (and marks the
    instance failed); the bound inputs are set and the outputs read run by run."""

    name: str
    time: float | None
    failed: bool
    _sets: list[tuple]
    _gets: list[tuple]
    #: A variable type's call kind: the runs of one call each that :meth:`bind` makes.
    CALL_KEY: Mapping[str, str]

    def bind(self, input_vrs: Sequence[int], input_kinds: Sequence[str], inputs: np.ndarray,
             output_vrs: Sequence[int], output_kinds: Sequence[str], outputs: np.ndarray) -> None:
        """Bind the connected inputs and the read outputs to float64 buffers.

        ``outputs`` may be a contiguous view into the master's value vector, so that
        ``get_outputs`` writes the values where the connections read them. The kinds
        (the variables' types) come in runs of one call each (:attr:`CALL_KEY`);
        ``_call`` makes each run's call and its buffer.
        """
        for buf in (inputs, outputs):
            if buf.dtype != np.float64 or not buf.flags.c_contiguous:
                raise ValueError("buffers must be contiguous float64 arrays")
        key = self.CALL_KEY
        self._sets = [self._call("Set", vrs, kind, inputs[a:b]) for kind, vrs, a, b in runs(input_vrs, input_kinds, key)]
        self._gets = [self._call("Get", vrs, kind, outputs[a:b])
                      for kind, vrs, a, b in runs(output_vrs, output_kinds, key)]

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

    def free(self) -> None:
        """Free the instance, unless a call of it failed (see :class:`Slave`)."""
        if self._component is not None and not self.failed:
            self._fmu.freeInstance()
            self._component = None

    def set_inputs(self) -> None:
        """Set the bound inputs (checked)."""
        for fn, args, name, cast in self._sets:
            if cast is not None:
                np.copyto(*cast, casting="unsafe")
            self._check(name, fn(*args))

    def get_outputs(self) -> None:
        """Read the bound outputs into their buffer (checked)."""
        for fn, args, name, cast in self._gets:
            self._check(name, fn(*args))
            if cast is not None:
                np.copyto(*cast, casting="unsafe")


class Slave(CheckedCalls):
    """An instantiated FMU: typed parameter setting, bound input/output buffers."""

    #: What the FMU says when it ends its own simulation.
    END_FLAG = "fmi2Terminated"
    CALL_KEY = CALL_KIND

    def __init__(self, name: str, md: ModelDescription, unzip_dir: Path) -> None:
        self.name = name
        self.md = md
        self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzip_dir),
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self._do_step = self._fmu.dll["fmi2DoStep"]
        self._sets: list[tuple] = []
        self._gets: list[tuple] = []
        self._do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        self._do_step.restype = ctypes.c_int
        self._component = None
        self.time: float | None = None
        #: set once a call failed: the instance is then left alone, not even freed,
        #: since pythonfmu releases its Python object on a fatal error and a later
        #: fmi2FreeInstance crashes the process.
        self.failed = False

    # -- life cycle ---------------------------------------------------------------
    def instantiate(self, start: float, stop: float, tolerance: float | None = None) -> None:
        """``fmi2Instantiate`` (logging on, messages to the ``orchestrator.fmu`` logger)
        and ``fmi2SetupExperiment`` with the start and stop time (s) and the relative
        ``tolerance`` (none given when ``None``)."""
        self._checked("fmi2Instantiate", self._fmu.instantiate, False, _CALLBACKS, True)
        self._component = self._fmu.component
        self.time = start
        self._checked("fmi2SetupExperiment", self._fmu.setupExperiment, tolerance, start, stop)

    def set_parameters(self, values: Mapping[str, tuple[str, int, object]]) -> None:
        """Set start values: ``{name: (type, value reference, value)}``."""
        for name, (kind, vr, value) in values.items():
            call = "Integer" if kind == "Enumeration" else kind  # FMI 2.0 sets an Enumeration as an Integer
            setter = {"Real": self._fmu.setReal, "Integer": self._fmu.setInteger,
                      "Boolean": self._fmu.setBoolean, "String": self._fmu.setString}[call]
            self._checked(f"fmi2Set{call}({name})", setter, [vr], [value])

    def enter_initialization_mode(self) -> None:
        self._checked("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)

    def exit_initialization_mode(self) -> None:
        self._checked("fmi2ExitInitializationMode", self._fmu.exitInitializationMode)

    def terminate(self) -> None:
        self._checked("fmi2Terminate", self._fmu.terminate)

    def ended_itself(self) -> float | None:
        """After a step returned fmi2Discard: the FMU's ``fmi2LastSuccessfulTime`` (s)
        if it reports ``fmi2Terminated`` (it ended its own simulation, a normal end in
        FMI 2.0), else ``None`` (the step was refused)."""
        try:
            if self._fmu.getBooleanStatus(fmi2Terminated):
                return self._fmu.getRealStatus(fmi2LastSuccessfulTime)
        except Exception:  # noqa: BLE001 - an FMU that cannot say did not end itself
            LOG.debug("%s: no fmi2Terminated status", self.name, exc_info=True)
        return None

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        """Unbuffered read (initialization, analysis), checked."""
        return self._checked("fmi2GetReal", self._fmu.getReal, list(vrs))

    def read(self, var) -> float | int | bool:
        """The value of the variable ``var`` (Real, Integer, Enumeration, Boolean) now."""
        call = CALL_KIND[var.type]
        return self._checked(f"fmi2Get{call}({var.name})", getattr(self._fmu, f"get{call}"), [var.valueReference])[0]

    def write(self, var, value) -> None:
        """Set the variable ``var`` (Real, Integer, Enumeration, Boolean) between steps."""
        call = CALL_KIND[var.type]
        kind = {"Real": float, "Integer": int, "Boolean": bool}[call]
        self._checked(f"fmi2Set{call}({var.name})", getattr(self._fmu, f"set{call}"), [var.valueReference], [kind(value)])

    def step_call(self, h: float) -> str:
        """The name of a step over ``h`` seconds, for its errors."""
        return f"fmi2DoStep(h = {h:.9g} s)"

    # -- the stepping path (bind: the base's) ---------------------------------------
    def _call(self, verb: str, vrs: Sequence[int], kind: str, values: np.ndarray) -> tuple:
        """``(function, arguments, FMI call name, cast)`` for one typed run: the cast
        ``(destination, source)`` copies between ``values`` and the int32 buffer the
        call reads or fills (``None`` for Real, which reads and fills ``values``)."""
        name = f"fmi2{verb}{kind}"
        fn = self._fmu.dll[name]
        vr = (ctypes.c_uint * len(vrs))(*vrs)
        if kind == "Real":
            buf, cast, c_type = values, None, ctypes.c_double
        else:
            buf = np.zeros(len(vrs), dtype=np.int32)
            cast, c_type = ((buf, values) if verb == "Set" else (values, buf)), ctypes.c_int
        fn.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, ctypes.POINTER(c_type)]
        fn.restype = ctypes.c_int
        return fn, (self._component, vr, len(vrs), buf.ctypes.data_as(ctypes.POINTER(c_type))), name, cast

    def calls(self) -> tuple[list[tuple], tuple, list[tuple]]:
        """The per-step calls for the master's hot loop: the typed input sets, the step
        (function and component), the typed output gets, each set or get as
        ``(function, arguments, FMI call name, cast)`` (see :meth:`_call`): a set's cast
        comes before its call, a get's after. Each function returns the FMI status,
        which the caller must check (see :meth:`fail`)."""
        return self._sets, (self._do_step, self._component), self._gets

    def fail(self, call: str, status: int, time: float) -> None:
        """Raise the :class:`SlaveError` for a call of the hot loop that failed."""
        self.time, self.failed = time, True
        raise SlaveError(self.name, call, status, time)

    def do_step(self, t: float, h: float) -> None:
        """One checked ``fmi2DoStep`` from t over h seconds."""
        self.time = t  # errors name the communication point the step started at
        self._check(self.step_call(h), self._do_step(self._component, t, h, 1))
