"""The thin FMI face shared by the project's pythonfmu FMUs.

An FMU class derives from :class:`FmuFace`, declares its variables with
:meth:`parameter`, :meth:`option`, :meth:`input` and :meth:`output` (FMI structured
names such as ``q[1]``, an SI unit, a description), and calls the plain functions of this package
from ``exit_initialization_mode`` and ``do_step``.

Conventions every FMU here follows (the master algorithm relies on them):

* ``initialize()`` computes the outputs at the start time from the parameters and
  the inputs as set. It runs on every ``getReal`` in initialization mode (so a
  master can propagate initial values through the connections) and on exit.
* Inputs set before ``doStep(t, h)`` are held over the step (zero-order hold).
* After ``doStep(t, h)`` the outputs are the values at ``t + h``. An FMU with
  ``FEEDTHROUGH = True`` computes them from its state at ``t + h`` and the inputs as
  set (so a master that sets the inputs to the values at ``t + h`` before the step,
  as Gauss-Seidel does, gets a consistent snapshot); otherwise they depend on the
  state alone, and ``ModelStructure`` says so (``dependencies=""``).
* An output named ``next_event_time`` announces the FMU's next time event (s,
  ``inf`` if none); a step that ends within :data:`EVENT_SNAP` of it ends exactly on it.
* ``fmi2GetFMUstate`` / ``fmi2SetFMUstate`` save and restore the whole instance:
  every variable and every internal state (integrators, sample histories, adaptive
  weights), and ``fmi2SerializeFMUstate`` turns such a state into bytes (pickle).
  ``fmi2DeSerializeFMUstate`` reads them back with :class:`StateUnpickler`, which
  builds only plain data and this package's own classes: a crafted byte string
  cannot name a function to call, so restoring a state never runs foreign code.
"""
from __future__ import annotations

import builtins
import copy
import io
import pickle
import random
import types
from operator import attrgetter
from typing import Any, ClassVar, Dict, List, Type

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real, String

from .kinds import Option

#: A step end within this many seconds of an announced event is taken to be on it:
#: ``t + h`` in floating point can miss a tick-exact event time by an ulp.
EVENT_SNAP = 1e-10

_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}

#: Instance attributes that are not the model's state: pythonfmu's own (the variable
#: table, whose getters and setters are closures over the instance, the log queue)
#: and the lookup caches, which the instance rebuilds on demand.
_NOT_STATE = frozenset({"vars", "instance_name", "resources", "visible", "log_queue", "guid", "logger",
                        "units", "options", "_name_cache", "_getter_cache"})


#: The built-in types a serialized state may contain (data only: no callables).
_STATE_BUILTINS = frozenset({"object", "list", "dict", "tuple", "set", "frozenset", "float", "int", "bool",
                             "str", "bytes", "bytearray", "complex", "slice", "range"})


class StateUnpickler(pickle.Unpickler):
    """Unpickles an FMU state: plain built-in data, ``random.Random`` (the packet
    network's stream) and the classes (types, not functions) of this package; any
    other global a byte string names is refused with :class:`pickle.UnpicklingError`."""

    def find_class(self, module: str, name: str):
        if module == "builtins" and name in _STATE_BUILTINS:
            return getattr(builtins, name)
        if module == "random" and name == "Random":
            return random.Random
        if module.split(".")[0] == __name__.split(".")[0]:
            found = super().find_class(module, name)
            if isinstance(found, type):
                return found
        raise pickle.UnpicklingError(f"an FMU state may not contain {module}.{name}")


def attribute_name(name: str) -> str:
    """Python attribute that stores the FMI variable ``name``: ``q[1]`` -> ``q_1``."""
    return name.replace("[", "_").replace("]", "").replace(".", "_")


def _typed_accessor(kind: type, accessor):
    """pythonfmu's ``accessor`` (``get_integer``, ``set_boolean``, ...) refusing first,
    naming it, a variable that is not of ``kind`` (see :meth:`FmuFace._typed`)."""
    def typed(self, vrs, *values):
        self._typed(vrs, kind)
        return accessor(self, vrs, *values)
    typed.__name__ = accessor.__name__
    return typed


class FmuFace(Fmi2Slave):
    """Base class: variable declaration with units, fast scalar get/set."""

    #: Whether outputs depend directly on the inputs set at the same communication point.
    FEEDTHROUGH: ClassVar[bool] = False

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.units: Dict[str, str] = {}
        self.options: Dict[str, Type[Option]] = {}
        self._name_cache: Dict[tuple, tuple] = {}
        self._getter_cache: Dict[tuple, object] = {}
        self._initializing = False
        self.start_time = 0.0

    def initialize(self) -> None:
        """Compute the outputs at ``start_time`` from the parameters and inputs."""
        raise NotImplementedError

    def setup_experiment(self, start_time, stop_time, tolerance) -> None:
        self.start_time = start_time

    def enter_initialization_mode(self) -> None:
        self._initializing = True

    def exit_initialization_mode(self) -> None:
        self.initialize()
        self._initializing = False

    def _declare(self, name: str, value, causality: Fmi2Causality, unit: str | None,
                 description: str, variability: Fmi2Variability, initial: Fmi2Initial | None) -> None:
        attr = attribute_name(name)
        setattr(self, attr, value)
        kind = _TYPES[type(value)]
        getter = lambda: getattr(self, attr)  # noqa: E731 - one closure per variable
        setter = lambda v: setattr(self, attr, v)  # noqa: E731
        var = kind(name, causality=causality, variability=variability, initial=initial,
                   description=description, getter=getter, setter=setter)
        self.register_variable(var, nested=False)
        if unit:
            self.units[name] = unit

    def parameter(self, name: str, value: float | int | bool | str, unit: str | None = None,
                  description: str = "", tunable: bool = False) -> None:
        """A parameter set before initialization; its type is that of ``value``.
        ``tunable``: it may also be set between steps, and the model takes the new
        value from the next step on (the model checks it there)."""
        self._declare(name, value, Fmi2Causality.parameter, unit, description,
                      Fmi2Variability.tunable if tunable else Fmi2Variability.fixed, Fmi2Initial.exact)

    def option(self, name: str, default: Option, description: str = "") -> None:
        """A fixed parameter of the enumeration type ``type(default)`` (default
        description: the type's own). pythonfmu declares it an Integer, as FMI 2.0
        sets an Enumeration; the build turns it into an Enumeration of that type
        (:func:`orchestrator.packaging.complete_model_description`)."""
        kind = type(default)
        self.parameter(name, int(default), None, description or kind.__doc__.strip())
        self.options[name] = kind

    def input(self, name: str, start: float | bool, unit: str | None = None, description: str = "") -> None:
        """An input with its start value: a continuous Real, or for a ``bool`` start
        a discrete Boolean."""
        if isinstance(start, bool):
            self._declare(name, start, Fmi2Causality.input, unit, description, Fmi2Variability.discrete, None)
            return
        self._declare(name, float(start), Fmi2Causality.input, unit, description,
                      Fmi2Variability.continuous, None)

    def output(self, name: str, unit: str | None = None, description: str = "",
               discrete: bool = False, constant: bool = False) -> None:
        """A Real output computed by the FMU (no start value); ``constant``: an output
        that is always 0, declared so (variability constant, start 0), for a state of
        the common interface that this model does not have."""
        if constant:
            self._declare(name, 0.0, Fmi2Causality.output, unit, description, Fmi2Variability.constant,
                          Fmi2Initial.exact)
            return
        self._declare(name, 0.0, Fmi2Causality.output, unit, description,
                      Fmi2Variability.discrete if discrete else Fmi2Variability.continuous,
                      Fmi2Initial.calculated)

    def require(self, name: str, ok: bool, what: str) -> None:
        """Refuse a parameter value at initialization: a ValueError naming the
        parameter, what it must be, and its value (the host logs it with fmi2Error)."""
        if not ok:
            raise ValueError(f"parameter {name} must be {what}, got {getattr(self, attribute_name(name))!r}")

    def vector(self, name: str, n: int) -> List[float]:
        """Current values of ``name[1]..name[n]``."""
        return [getattr(self, f"{name}_{i}") for i in range(1, n + 1)]

    def vector_reader(self, name: str, n: int):
        """A fast callable returning the tuple ``(name[1], .., name[n])`` (n >= 2)."""
        get = attrgetter(*(f"{name}_{i}" for i in range(1, n + 1)))
        return lambda: get(self)

    def vector_writer(self, name: str, n: int):
        """A fast callable storing n values into ``name[1]..name[n]``."""
        names, d = tuple(f"{name}_{i}" for i in range(1, n + 1)), self.__dict__
        return lambda values: d.update(zip(names, values))

    # pythonfmu's generic get/set look every variable up and check its type on every
    # call. A master asks for the same list of value references at every step, so
    # the attribute names are resolved once per list and read or written by C-level
    # attrgetter and dict update (the master calls these ~10^5 times per run).
    # Every accessor refuses a variable of another type, naming it (pythonfmu reports
    # the exception as fmi2Fatal); the Real ones check once per list, when it is cached.
    def _typed(self, vrs, kind: type) -> None:
        for vr in vrs:
            var = self.vars.get(vr)
            if var is None:
                raise ValueError(f"no variable has value reference {vr}")
            if not isinstance(var, kind):
                raise TypeError(f"{var.name} (value reference {vr}) is {type(var).__name__}, not {kind.__name__}: "
                                f"use fmi2Get/Set{type(var).__name__}")

    def _names(self, key: tuple) -> tuple:
        names = self._name_cache.get(key)
        if names is None:
            self._typed(key, Real)
            names = tuple(attribute_name(self.vars[vr].name) for vr in key)
            self._name_cache[key] = names
            self._getter_cache[key] = attrgetter(*names) if names else None
        return names

    def get_real(self, vrs):
        if self._initializing:
            self.initialize()
        key = tuple(vrs)
        get = self._getter_cache.get(key)
        if get is None:
            self._names(key)
            get = self._getter_cache[key]
            if get is None:
                return []
        return [get(self)] if len(key) == 1 else list(get(self))

    def set_real(self, vrs, values):
        self.__dict__.update(zip(self._names(tuple(vrs)), values))

    def get_integer(self, vrs):
        self._typed(vrs, Integer)
        return super().get_integer(vrs)

    def set_integer(self, vrs, values):
        self._typed(vrs, Integer)
        super().set_integer(vrs, values)

    def get_boolean(self, vrs):
        self._typed(vrs, Boolean)
        return super().get_boolean(vrs)

    def set_boolean(self, vrs, values):
        self._typed(vrs, Boolean)
        super().set_boolean(vrs, values)

    def get_string(self, vrs):
        self._typed(vrs, String)
        return super().get_string(vrs)

    def set_string(self, vrs, values):
        self._typed(vrs, String)
        super().set_string(vrs, values)


    # FMU state: a deep copy of every instance attribute but pythonfmu's bookkeeping
    # and the functions bound to this instance (fast accessors, which stay valid).
    # One deepcopy over the whole dict keeps objects shared between attributes shared.
    def _get_fmu_state(self) -> Dict[str, Any]:
        return copy.deepcopy({k: v for k, v in self.__dict__.items()
                              if k not in _NOT_STATE and not isinstance(v, types.FunctionType)})

    def _set_fmu_state(self, state: Dict[str, Any]) -> None:
        self.__dict__.update(copy.deepcopy(state))

    @staticmethod
    def _fmu_state_to_bytes(state: Dict[str, Any]) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> Dict[str, Any]:
        restored = StateUnpickler(io.BytesIO(state)).load()
        if not isinstance(restored, dict):
            raise pickle.UnpicklingError("an FMU state is a dict of attributes")
        return restored


def snap_to_event(t_end: float, event: float) -> float:
    """``event`` if ``t_end`` is within :data:`EVENT_SNAP` of it, else ``t_end``."""
    return event if abs(t_end - event) <= EVENT_SNAP else t_end
