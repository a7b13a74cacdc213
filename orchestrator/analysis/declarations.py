"""What a scenario's ``analysis`` section declares, checked against the system's
variables: the signals the metrics read, with any number of elements.

A *signal* is ``"instance.variable"``; ``"instance.name[*]"`` stands for
``name[1]``, ``name[2]``, ... as far as the instance has them (a vector of any length),
``"instance.name[a:b]"`` for ``name[a]`` to ``name[b]``; a list of such strings is their
concatenation. A *value* (a link length, a gravity
coefficient) is a number or the start value of ``"instance.variable"``.

The declarations, each a JSON object keyed by the name ``metrics.json`` uses for it
(docs/analysis.md has every entry):

* ``tracking``: a follower against its leader. The error is the declared ``error``
  signal (a controller's own), else ``follower - received`` (the delayed leader the
  follower gets), else ``follower - leader``; ``rate`` (the follower's velocity) adds
  the quiet-window motion.
* ``efforts``: torques or forces (RMS, peak, total variation per element).
* ``states``: monitored scalars (final value, late slope).
* ``ports``: an effort and the position it acts on, a signal or the tip of a planar
  chain (``{"planar_tip": {"angles": signal, "lengths": [values]}}``): the exact held
  work through it, the mean ``|effort|`` and travel per window.
* ``blocks``: ports whose efforts act from a block on what it drives (the arms),
  each with an optional conservative field counted with what it drives
  (``{"planar_gravity": {"coefficients": [values], "g": value}}``): the time-domain
  passivity observer ``E_obs = - sum of the ports' work`` of the block.
* ``contacts``: a wall ``normal . x >= offset`` met by a port's position under the
  port's effort (the environment's force), with an optional ``operator`` port.

Errors are :class:`DeclarationError` at the JSON path at fault.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

#: ``name[*]``: every element of a vector.
_VECTOR = re.compile(r"^(?P<instance>[^.]+)\.(?P<name>.+)\[\*\]$")
#: ``name[a:b]``: the elements ``a`` to ``b``, as in a connection.
_SLICE = re.compile(r"^(?P<instance>[^.]+)\.(?P<name>.+)\[(?P<a>\d+):(?P<b>\d+)\]$")


class DeclarationError(Exception):
    """A declaration that the system cannot satisfy, at a JSON path of the scenario."""

    def __init__(self, path: str, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path, self.message = path, message


def planar_tip(lengths: tuple[float, ...], q: np.ndarray) -> np.ndarray:
    """Tip positions (m), rows of ``(x, y)``, of a planar serial chain with link lengths
    ``lengths`` (m) at the joint angles ``q`` (rad; rows, joint 1 first, each angle
    relative to the link before)."""
    absolute = np.cumsum(q, axis=1)
    x = lengths[0] * np.cos(absolute[:, 0])
    y = lengths[0] * np.sin(absolute[:, 0])
    for k in range(1, len(lengths)):
        x = x + lengths[k] * np.cos(absolute[:, k])
        y = y + lengths[k] * np.sin(absolute[:, k])
    return np.column_stack((x, y))


def planar_gravity(coefficients: tuple[float, ...], g: float, q: np.ndarray) -> np.ndarray:
    """The gravity torques ``G(q)`` (N m), rows, of a planar chain in a vertical plane:
    ``G_i = sum over k >= i of c_k g cos(q_1 + ... + q_k)``, ``c_k`` (kg m) the first
    moment about joint ``k`` of link ``k`` and everything beyond it that its angle moves
    alone (the gradient of the potential ``sum c_k g sin(q_1 + ... + q_k)``)."""
    absolute = np.cumsum(q, axis=1)
    terms = [coefficients[k] * g * np.cos(absolute[:, k]) for k in range(len(coefficients))]
    out = [terms[-1]]
    for term in reversed(terms[:-1]):
        out.append(term + out[-1])
    return np.column_stack(out[::-1])


@dataclass(frozen=True)
class Position:
    """Where an effort acts: signals read as they are, or the tip of a planar chain
    (``lengths`` given: ``signals`` are its joint angles)."""

    signals: tuple[str, ...]
    lengths: tuple[float, ...] | None = None

    def of(self, values: np.ndarray) -> np.ndarray:
        """The positions from rows of :attr:`signals`."""
        return values if self.lengths is None else planar_tip(self.lengths, values)

    @property
    def size(self) -> int:
        return len(self.signals) if self.lengths is None else 2


@dataclass(frozen=True)
class Field:
    """A conservative field counted with what a block drives: the gradient of a planar
    chain's gravity potential (:func:`planar_gravity`)."""

    coefficients: tuple[float, ...]
    g: float

    def gradient(self, q: np.ndarray) -> np.ndarray:
        return planar_gravity(self.coefficients, self.g, q)


@dataclass(frozen=True)
class Tracking:
    error: tuple[str, ...] | None
    follower: tuple[str, ...]
    reference: tuple[str, ...] | None
    rate: tuple[str, ...] | None


@dataclass(frozen=True)
class Port:
    effort: tuple[str, ...]
    position: Position


@dataclass(frozen=True)
class BlockPort:
    port: str
    field: Field | None


@dataclass(frozen=True)
class Contact:
    port: str
    normal: tuple[float, ...]
    offset: float
    operator: str | None
    #: Where the wall sees the contact point (None: the port's own position).
    position: Position | None = None


@dataclass(frozen=True)
class Declarations:
    """Everything a run's metrics read (windows in s)."""

    windows: tuple[tuple[float, float], ...] = ()
    #: Windows of excitation (an operator's force pulses): peaks and settling before the first.
    events: tuple[tuple[float, float], ...] = ()
    #: Windows of absolute motion; None: from the events (:func:`.metrics.quiet_windows`).
    quiet: tuple[tuple[float, float], ...] | None = None
    settle_threshold: float = 0.01
    late: float = 5.0
    tracking: Mapping[str, Tracking] = field(default_factory=dict)
    efforts: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    states: Mapping[str, str] = field(default_factory=dict)
    ports: Mapping[str, Port] = field(default_factory=dict)
    blocks: Mapping[str, tuple[BlockPort, ...]] = field(default_factory=dict)
    contacts: Mapping[str, Contact] = field(default_factory=dict)
    #: How the metrics are reported (:class:`.report.Report`: metrics.json's layout, the figures).
    report: Any = None

    def needs(self) -> tuple[str, ...]:
        """Every signal read, once, in the order of the declarations."""
        names: list[str] = []
        for t in self.tracking.values():
            names += [*(t.error or ()), *t.follower, *(t.reference or ()), *(t.rate or ())]
        for signals in self.efforts.values():
            names += signals
        names += self.states.values()
        for p in self.ports.values():
            names += [*p.effort, *p.position.signals]
        for c in self.contacts.values():
            names += c.position.signals if c.position else ()
        return tuple(dict.fromkeys(names))


class Reader:
    """Reads a section's signals and values against the system's instances (anything
    with ``variables`` and ``value(name)``, as :class:`.scenario.Instance`)."""

    def __init__(self, instances: Mapping[str, Any]) -> None:
        self.instances = instances

    def _split(self, path: str, text: Any) -> tuple[str, str]:
        if not isinstance(text, str) or "." not in text:
            raise DeclarationError(path, f"{text!r} is not 'instance.variable'")
        inst, name = text.split(".", 1)
        if inst not in self.instances:
            raise DeclarationError(path, f"unknown instance '{inst}'")
        return inst, name

    def _names(self, path: str, spec: Any) -> tuple[str, list[str]]:
        """The instance and the variable names one string names: ``name[a:b]``,
        ``name[*]`` (every element the instance has) or one variable."""
        vector = _VECTOR.match(spec) if isinstance(spec, str) else None
        part = _SLICE.match(spec) if isinstance(spec, str) else None
        if not (vector or part):
            inst, name = self._split(path, spec)
            return inst, [name]
        inst, name = (part or vector)["instance"], (part or vector)["name"]
        if inst not in self.instances:
            raise DeclarationError(path, f"unknown instance '{inst}'")
        if part:
            a, b = int(part["a"]), int(part["b"])
            if not 1 <= a <= b:
                raise DeclarationError(path, f"'{spec}': elements from {a} to {b}")
            return inst, [f"{name}[{k}]" for k in range(a, b + 1)]
        names = []
        while f"{name}[{len(names) + 1}]" in self.instances[inst].variables:
            names.append(f"{name}[{len(names) + 1}]")
        if not names:
            raise DeclarationError(path, f"'{inst}' has no '{name}[1]'")
        return inst, names

    def signals(self, path: str, spec: Any) -> tuple[str, ...]:
        """The outputs ``spec`` names (a string or a list of strings, ``[*]`` expanded)."""
        if isinstance(spec, list):
            return tuple(s for k, item in enumerate(spec) for s in self.signals(f"{path}[{k}]", item))
        inst, names = self._names(path, spec)
        for n in names:
            var = self.instances[inst].variables.get(n)
            if var is None or var.causality != "output":
                raise DeclarationError(path, f"'{inst}' has no output '{n}'")
        return tuple(f"{inst}.{n}" for n in names)

    def value(self, path: str, spec: Any) -> float:
        """A number, or the start value of ``instance.variable``."""
        if isinstance(spec, (int, float)) and not isinstance(spec, bool):
            return float(spec)
        inst, name = self._split(path, spec)
        try:
            value = float(self.instances[inst].value(name))
        except (ValueError, TypeError) as exc:
            raise DeclarationError(path, str(exc)) from None
        if not math.isfinite(value):
            raise DeclarationError(path, f"'{spec}' is {value}")
        return value

    def values(self, path: str, spec: Any) -> tuple[float, ...]:
        """A list of values, or ``"instance.name[*]"`` (or ``[a:b]``): the start values of its elements."""
        if isinstance(spec, str) and (_VECTOR.match(spec) or _SLICE.match(spec)):
            inst, names = self._names(path, spec)
            return tuple(self.value(path, f"{inst}.{n}") for n in names)
        if not isinstance(spec, list) or not spec:
            raise DeclarationError(path, "expected a list of values or 'instance.name[*]'")
        return tuple(self.value(f"{path}[{k}]", v) for k, v in enumerate(spec))

    def position(self, path: str, spec: Any) -> Position:
        if isinstance(spec, dict):
            chain = spec["planar_tip"]
            angles = self.signals(f"{path}.planar_tip.angles", chain["angles"])
            lengths = self.values(f"{path}.planar_tip.lengths", chain["lengths"])
            if len(lengths) != len(angles):
                raise DeclarationError(f"{path}.planar_tip.lengths",
                                       f"{len(lengths)} lengths for {len(angles)} joint angles")
            return Position(angles, lengths)
        return Position(self.signals(path, spec))


def _windows(path: str, spec: Any) -> tuple[tuple[float, float], ...]:
    for k, (a, b) in enumerate(spec):
        if not a < b:
            raise DeclarationError(f"{path}[{k}]", f"a window [{a:g}, {b:g}] must start before it ends")
    return tuple((float(a), float(b)) for a, b in spec)


def _same_size(path: str, what: str, a: tuple, b: tuple) -> None:
    if len(a) != len(b):
        raise DeclarationError(path, f"{len(b)} elements, but {what} has {len(a)}")


def declare(section: Mapping[str, Any], instances: Mapping[str, Any], report: Any) -> Declarations:
    """The declarations of an ``analysis`` section (already checked against the
    schema) for the system's ``instances``; :class:`DeclarationError` at the path at fault."""
    read = Reader(instances)
    base = "$.analysis"
    tracking = {}
    for name, t in section.get("tracking", {}).items():
        path = f"{base}.tracking.{name}"
        follower = read.signals(f"{path}.follower", t["follower"])
        error = read.signals(f"{path}.error", t["error"]) if "error" in t else None
        reference = None
        for key in ("received", "leader"):
            if key in t:
                reference = read.signals(f"{path}.{key}", t[key])
                _same_size(f"{path}.{key}", "the follower", follower, reference)
                break
        if error is None and reference is None:
            raise DeclarationError(path, "needs an error, a received or a leader signal")
        if error is not None:
            _same_size(f"{path}.error", "the follower", follower, error)
        rate = read.signals(f"{path}.rate", t["rate"]) if "rate" in t else None
        if rate is not None:
            _same_size(f"{path}.rate", "the follower", follower, rate)
        tracking[name] = Tracking(error, follower, None if error is not None else reference, rate)
    efforts = {name: read.signals(f"{base}.efforts.{name}", spec) for name, spec in section.get("efforts", {}).items()}
    states = {name: _one(f"{base}.states.{name}", read.signals(f"{base}.states.{name}", spec))
              for name, spec in section.get("states", {}).items()}
    ports = {}
    for name, p in section.get("ports", {}).items():
        path = f"{base}.ports.{name}"
        effort = read.signals(f"{path}.effort", p["effort"])
        position = read.position(f"{path}.position", p["position"])
        if position.size != len(effort):
            raise DeclarationError(f"{path}.position", f"a position of {position.size} elements for an effort of "
                                   f"{len(effort)}")
        ports[name] = Port(effort, position)
    blocks = {}
    for name, b in section.get("blocks", {}).items():
        path = f"{base}.blocks.{name}"
        members = []
        for k, port in enumerate(b["ports"]):
            if port not in ports:
                raise DeclarationError(f"{path}.ports[{k}]", f"unknown port '{port}'")
            spec = b.get("fields", {}).get(port)
            members.append(BlockPort(port, _field(read, f"{path}.fields.{port}", spec, ports[port]) if spec else None))
        for port in b.get("fields", {}):
            if port not in b["ports"]:
                raise DeclarationError(f"{path}.fields.{port}", f"'{port}' is not one of the block's ports")
        blocks[name] = tuple(members)
    contacts = {}
    for name, c in section.get("contacts", {}).items():
        path = f"{base}.contacts.{name}"
        for key in ("port", "operator"):
            if key in c and c[key] not in ports:
                raise DeclarationError(f"{path}.{key}", f"unknown port '{c[key]}'")
        normal = tuple(read.values(f"{path}.normal", c["normal"]))
        if len(normal) != ports[c["port"]].position.size or not any(normal):
            raise DeclarationError(f"{path}.normal", f"not a direction of the port's {ports[c['port']].position.size} "
                                   "position elements")
        position = read.position(f"{path}.position", c["position"]) if "position" in c else None
        contacts[name] = Contact(c["port"], normal, read.value(f"{path}.offset", c["offset"]), c.get("operator"),
                                 position)
    return Declarations(windows=_windows(f"{base}.windows", section.get("windows", [])),
                        events=_windows(f"{base}.events", section.get("events", [])),
                        quiet=_windows(f"{base}.quiet_windows", section["quiet_windows"])
                        if "quiet_windows" in section else None,
                        settle_threshold=float(section.get("settle_threshold", 0.01)),
                        late=float(section.get("late", 5.0)), tracking=tracking, efforts=efforts, states=states,
                        ports=ports, blocks=blocks, contacts=contacts, report=report)


def _one(path: str, signals: tuple[str, ...]) -> str:
    if len(signals) != 1:
        raise DeclarationError(path, f"a state is one signal, not {len(signals)}")
    return signals[0]


def _field(read: Reader, path: str, spec: Mapping, port: Port) -> Field:
    gravity = spec["planar_gravity"]
    coefficients = read.values(f"{path}.planar_gravity.coefficients", gravity["coefficients"])
    if len(coefficients) != len(port.effort) or port.position.lengths is not None:
        raise DeclarationError(path, f"a planar gravity field of {len(coefficients)} joints on a port of "
                               f"{len(port.effort)} joint efforts and angles")
    return Field(coefficients, read.value(f"{path}.planar_gravity.g", gravity["g"]))
