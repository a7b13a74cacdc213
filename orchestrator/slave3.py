"""One FMI 3.0 co-simulation instance behind the interface of :class:`.slave.Slave`.

fmpy's ``FMU3Slave`` loads the library and runs the life cycle; the per-step calls go
to the library's ctypes functions on buffers built once, as for FMI 2.0. What FMI 3.0
changes, and what the master does with it:

* **Calls by type.** One ``fmi3Get<Type>`` / ``fmi3Set<Type>`` per run of one type
  (:func:`call_of`), with the number of values beside the number of value references,
  since an array moves whole under one value reference. A Real (Float64) reads and
  fills the value vector in place, a 64-bit integer too (its entries hold its bytes,
  :func:`.variables.storage`); the other types pass through a buffer of their own C
  type, copied to and from the float64 entries exactly.
* **Instantiation.** ``eventModeUsed`` is the FMU's ``hasEventMode``; early return is
  not allowed (``earlyReturnAllowed`` false, no intermediate-update callback), so a
  conforming FMU completes every step it is given. Structural parameters are set in
  Configuration Mode, then the other start values; the experiment's tolerance, start
  and stop time go to ``fmi3EnterInitializationMode``. With event mode, the FMU leaves
  initialization in Event Mode: its discrete states are updated, then it enters Step
  Mode.
* **A step's results** (:class:`StepFlags`, shared with the C loop, which does the same
  in ``native.c``): ``eventHandlingNeeded`` with event mode enters Event Mode, updates
  the discrete states until they need no more update, and enters Step Mode again, all
  before the outputs are read; ``terminateSimulation`` (of the step or of an update)
  ends the run normally, as FMI 2.0's Discard with fmi2Terminated does (the step
  function returns fmi3Discard and :meth:`Slave3.ended_itself` says when); an early
  return, which the master did not allow, fails the run naming the time.
"""
from __future__ import annotations

import ctypes
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np
from fmpy.fmi3 import FMU3Slave

from .slave import FMU_LOG, CheckedCalls, SlaveError, clipped, _LEVEL
from .variables import INTEGER_RANGES, RAW_TYPES

if TYPE_CHECKING:
    from .scenario import Instance

#: Longest run of discrete-state updates at one event before the run fails.
MAX_UPDATES = 100
#: The master's type -> (FMI 3.0 call type, numpy dtype of its buffer, ctypes type).
_CALLS = {
    "Real": ("Float64", np.float64, ctypes.c_double), "Float32": ("Float32", np.float32, ctypes.c_float),
    "Int8": ("Int8", np.int8, ctypes.c_int8), "UInt8": ("UInt8", np.uint8, ctypes.c_uint8),
    "Int16": ("Int16", np.int16, ctypes.c_int16), "UInt16": ("UInt16", np.uint16, ctypes.c_uint16),
    "Integer": ("Int32", np.int32, ctypes.c_int32), "UInt32": ("UInt32", np.uint32, ctypes.c_uint32),
    "Int64": ("Int64", np.int64, ctypes.c_int64), "UInt64": ("UInt64", np.uint64, ctypes.c_uint64),
    "Enumeration": ("Int64", np.int64, ctypes.c_int64), "Boolean": ("Boolean", np.bool_, ctypes.c_bool)}
#: Why a step failed besides its status (``StepFlags.why``).
TERMINATED, EARLY, EVENT_MODE, UPDATE, STEP_MODE = 1, 2, 3, 4, 5
_WHY_CALL = {EVENT_MODE: "fmi3EnterEventMode", UPDATE: "fmi3UpdateDiscreteStates", STEP_MODE: "fmi3EnterStepMode"}


def call_of(kind: str) -> str:
    """The FMI 3.0 call type (``Float64``, ``Int64``, ...) of the master's type ``kind``."""
    return _CALLS[kind][0]


class StepFlags(ctypes.Structure):
    """What the last ``fmi3DoStep`` (and the event handling after it) said: the C
    ``Step3`` of ``native.c``, the same layout. ``why`` (after a failed step):
    :data:`TERMINATED`, :data:`EARLY`, or the event call that failed (0: the step's own
    status)."""

    _fields_ = [("enter_event_mode", ctypes.c_void_p), ("update_discrete_states", ctypes.c_void_p),
                ("enter_step_mode", ctypes.c_void_p), ("event_mode", ctypes.c_int32), ("why", ctypes.c_int32),
                ("event", ctypes.c_bool), ("terminate", ctypes.c_bool), ("early", ctypes.c_bool),
                ("last", ctypes.c_double)]


def _forward_log(env, status, category, message) -> None:
    level = _LEVEL[status] if 0 <= status < len(_LEVEL) else logging.ERROR
    FMU_LOG.log(level, "[%s] %s: %s", "fmi3", clipped((category or b"").decode(errors="replace"), 200),
                clipped((message or b"").decode(errors="replace")))



def _function(dll, name: str, argtypes: list, restype=ctypes.c_int):
    fn = dll[name]
    fn.argtypes, fn.restype = argtypes, restype
    return fn


class Slave3(CheckedCalls):
    """The instance ``inst`` of an FMI 3.0 FMU unzipped in ``unzip_dir`` (see the module
    doc); the same methods as :class:`.slave.Slave`. Its variables, array elements and
    start values are the instance's (:class:`.scenario.Instance`, :mod:`.variables`)."""

    END_FLAG = "terminateSimulation"
    CALL_KEY = {kind: kind for kind in _CALLS}  # one call per type

    def __init__(self, inst: "Instance", unzip_dir: Path) -> None:
        self.name, self.md, self._inst = inst.name, inst.md, inst
        md, name = inst.md, inst.name
        self._elements = inst.elements
        self._array_elements: dict[str, list[str]] = {}
        for element_name, element in inst.elements.items():
            self._array_elements.setdefault(element.array, []).append(element_name)
        self._fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(unzip_dir),
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        dll, bool_p, double_p = self._fmu.dll, ctypes.POINTER(ctypes.c_bool), ctypes.POINTER(ctypes.c_double)
        self._do_step = _function(dll, "fmi3DoStep", [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                                                      bool_p, bool_p, bool_p, double_p])
        self._event_mode_fn = _function(dll, "fmi3EnterEventMode", [ctypes.c_void_p])
        self._update = _function(dll, "fmi3UpdateDiscreteStates", [ctypes.c_void_p] + [bool_p] * 5 + [double_p])
        self._step_mode = _function(dll, "fmi3EnterStepMode", [ctypes.c_void_p])
        self.flags = StepFlags(ctypes.cast(self._event_mode_fn, ctypes.c_void_p), ctypes.cast(self._update, ctypes.c_void_p),
                               ctypes.cast(self._step_mode, ctypes.c_void_p), int(bool(md.coSimulation.hasEventMode)))
        f = self.flags  # fmi3DoStep's outputs go straight into the flags
        self._outs = tuple(ctypes.pointer(c.from_buffer(f, field.offset)) for c, field in
                           ((ctypes.c_bool, StepFlags.event), (ctypes.c_bool, StepFlags.terminate),
                            (ctypes.c_bool, StepFlags.early), (ctypes.c_double, StepFlags.last)))
        self._sets: list[tuple] = []
        self._gets: list[tuple] = []
        self._component = None
        self._experiment: tuple[float, float, float | None] = (0.0, 0.0, None)
        self.time: float | None = None
        self.failed = False

    # -- life cycle -------------------------------------------------------------------
    def instantiate(self, start: float, stop: float, tolerance: float | None = None) -> None:
        """``fmi3InstantiateCoSimulation`` (logging on, event mode as the FMU has it,
        no early return); the experiment is kept for ``fmi3EnterInitializationMode``."""
        self._checked("fmi3InstantiateCoSimulation", self._fmu.instantiate, False, True, bool(self.flags.event_mode),
                      False, _forward_log)
        self._component = self._fmu.component
        self.time, self._experiment = start, (start, stop, tolerance)

    def set_parameters(self, values: Mapping[str, tuple[str, int, object]]) -> None:
        """Set start values ``{name: (type, value reference, value)}``: structural
        parameters first, in Configuration Mode; an array's elements in one call, those
        not given at the array's start values."""
        structural = {n: v for n, v in values.items() if self._inst.variables[n].causality == "structuralParameter"}
        if structural:
            self._checked("fmi3EnterConfigurationMode", self._fmu.enterConfigurationMode)
            self._set_all(structural)
            self._checked("fmi3ExitConfigurationMode", self._fmu.exitConfigurationMode)
        self._set_all({n: v for n, v in values.items() if n not in structural})

    def _set_all(self, values: Mapping[str, tuple[str, int, object]]) -> None:
        """Set ``values``; an array given by some elements is set whole, the others at
        the instance's start values."""
        arrays: dict[str, tuple[str, int]] = {}
        for name, (kind, vr, value) in values.items():
            element = self._elements.get(name)
            if element is None:
                self._write(name, kind, vr, [value])
            else:
                arrays[element.array] = (kind, vr)
        for array, (kind, vr) in arrays.items():
            self._write(array, kind, vr, [self._inst.value(n) for n in self._array_elements[array]])

    def _write(self, name: str, kind: str, vr: int, values: list) -> None:
        """Set one variable (an array: all its elements) by the typed fmpy call."""
        if kind == "String":
            self._checked(f"fmi3SetString({name})", self._fmu.setString, [vr], [str(values[0])])
        elif kind == "Binary":
            self._checked(f"fmi3SetBinary({name})", self._fmu.setBinary, [vr], [bytes.fromhex(values[0])])
        else:
            call = call_of(kind)
            setter = getattr(self._fmu, f"set{call}")
            self._checked(f"fmi3Set{call}({name})", setter, [vr], [_typed(kind, v) for v in values])

    def enter_initialization_mode(self) -> None:
        start, stop, tolerance = self._experiment
        self._checked("fmi3EnterInitializationMode", self._fmu.enterInitializationMode, tolerance, start, stop)

    def exit_initialization_mode(self) -> None:
        self._checked("fmi3ExitInitializationMode", self._fmu.exitInitializationMode)
        if self.flags.event_mode:  # the FMU is in Event Mode now
            status = self._handle_event(enter=False)
            if status > 1:
                self.fail("fmi3ExitInitializationMode", status, self.time or 0.0)

    def terminate(self) -> None:
        self._checked("fmi3Terminate", self._fmu.terminate)

    def ended_itself(self) -> float | None:
        """After a step returned fmi3Discard: the time the FMU ended its simulation at
        (``terminateSimulation``; its ``lastSuccessfulTime``), or ``None`` (the step was
        discarded)."""
        return self.flags.last if self.flags.why == TERMINATED else None

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        """Unbuffered read of scalar Float64 variables (initialization, analysis), checked."""
        return self._checked("fmi3GetFloat64", self._fmu.getFloat64, list(vrs))

    def read(self, var) -> float | int | bool:
        """The value of the variable ``var`` (an array element: of its array) now."""
        call = call_of(var.type)
        element = self._elements.get(var.name)
        got = self._checked(f"fmi3Get{call}({var.name})", getattr(self._fmu, f"get{call}"), [var.valueReference],
                            element.size if element else 1)
        return got[element.index if element else 0]

    def write(self, var, value) -> None:
        """Set the scalar variable ``var`` (between steps)."""
        self._write(var.name, var.type, var.valueReference, [value])

    # -- the stepping path --------------------------------------------------------------
    def _call(self, verb: str, vrs: Sequence[int], kind: str, values: np.ndarray) -> tuple:
        """``(function, arguments, FMI call name, cast)`` for one typed run; the
        arguments are ``(instance, value references, their number, buffer, values)``."""
        call, dtype, c_type = _CALLS[kind]
        name = f"fmi3{verb}{call}"
        fn = self._fmu.dll[name]
        unique = list(dict.fromkeys(vrs))  # an array's elements share its value reference
        vr = (ctypes.c_uint * len(unique))(*unique)
        if kind == "Real" or kind in RAW_TYPES:
            buf, cast = values.view(dtype), None
        else:
            buf = np.zeros(len(values), dtype=dtype)
            cast = (buf, values) if verb == "Set" else (values, buf)
        fn.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, ctypes.POINTER(c_type),
                       ctypes.c_size_t]
        fn.restype = ctypes.c_int
        return fn, (self._component, vr, len(unique), buf.ctypes.data_as(ctypes.POINTER(c_type)), len(values)), name, cast

    def _step(self, component, t: float, h: float, no_set_prior_state: int) -> int:
        """``fmi3DoStep`` and what its flags ask (the module doc); the status, or
        fmi3Discard for a model that ended itself, fmi3Error for an early return."""
        f = self.flags
        f.why = 0
        status = self._do_step(component, t, h, True, *self._outs)
        if status > 1:
            return status
        if f.early:
            f.why = EARLY
            return 3
        if f.terminate:
            f.why = TERMINATED
            return 2
        if f.event and f.event_mode:
            f.last = t + h
            return self._handle_event(enter=True)
        return status

    def _handle_event(self, enter: bool) -> int:
        """Event Mode (entered first when ``enter``): update the discrete states until
        they need no more update, then Step Mode; the status (see :meth:`_step`)."""
        f, comp = self.flags, self._component
        if enter:
            status = self._event_mode_fn(comp)
            if status > 1:
                f.why = EVENT_MODE
                return status
        flags = [ctypes.c_bool() for _ in range(5)]
        next_time = ctypes.c_double()
        for _ in range(MAX_UPDATES):
            status = self._update(comp, *(ctypes.byref(b) for b in flags), ctypes.byref(next_time))
            if status > 1:
                f.why = UPDATE
                return status
            if flags[1].value:
                f.why = TERMINATED
                return 2
            if not flags[0].value:
                break
        else:
            f.why = UPDATE
            return 3
        status = self._step_mode(comp)
        if status > 1:
            f.why = STEP_MODE
        return status

    def calls(self) -> tuple[list[tuple], tuple, list[tuple]]:
        """The per-step calls for the master's hot loop (see :meth:`.slave.Slave.calls`):
        the step is :meth:`_step`, with the FMU's ``fmi3DoStep`` and :attr:`flags`
        for the C loop."""
        return self._sets, (self._step, self._component), self._gets

    def step_function(self):
        """``(fmi3DoStep, flags)``: what the C loop calls instead of :meth:`_step`."""
        return self._do_step, self.flags

    def fail(self, call: str, status: int, time: float) -> None:
        """Raise the :class:`SlaveError` for a call of the hot loop that failed; an
        early return or a failed event call is named for what it was."""
        self.time, self.failed = time, True
        f = self.flags
        if f.why == EARLY:
            raise SlaveError(self.name, f"{call} returned early (lastSuccessfulTime = {f.last:.9g} s) though the "
                                        "master does not allow early return, and", status, time)
        raise SlaveError(self.name, _WHY_CALL.get(f.why, call), status, time)

    def step_call(self, h: float) -> str:
        return f"fmi3DoStep(h = {h:.9g} s)"

    def do_step(self, t: float, h: float) -> None:
        self.time = t
        status = self._step(self._component, t, h, 1)
        if status > 1:
            self.fail(self.step_call(h), status, t)


def _typed(kind: str, value):
    """``value`` as the Python type fmpy's setter of ``kind`` takes."""
    if kind in ("Real", "Float32"):
        return float(value)
    if kind == "Boolean":
        return bool(value)
    if kind in INTEGER_RANGES or kind == "Enumeration":
        return int(value)
    return value
