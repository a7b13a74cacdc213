"""The value layout of a run: which outputs the master reads, and where they live.

The master keeps one float64 *value vector*. Each instance's outputs that anything
reads (a connection, an observer, the ``next_event_time`` announcement) occupy one
contiguous slice of it, grouped by FMI call: for FMI 2.0 the Real ones first (one
``fmi2GetReal`` fills them in place), then the Integer and Enumeration ones, then the
Boolean ones (each group one call into an int32 buffer, copied in: a float64 holds
every 32-bit value exactly). For FMI 3.0 one group per type, in the order of
:data:`.variables.NUMBER_TYPES`, ordered by value reference and element, and an array
whole (FMI 3.0 gets an array in one piece): each read element brings its array's
others. Each instance's connected inputs are filled from the vector by one
``numpy.take`` over the source indices, grouped the same way. String and Binary
variables have no place in it: they are neither connected nor recorded. A 64-bit
integer's entry holds its 8 bytes (:func:`.variables.storage`); ``raw`` lists them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .scenario import Instance, ScenarioError, System
from .variables import NUMBER_TYPES, RAW_TYPES, is_fmi3

#: The output an FMU announces its next time event on (s; ``inf``: none).
EVENT_OUTPUT = "next_event_time"
_GROUP2 = {"Real": 0, "Integer": 1, "Enumeration": 1, "Boolean": 2}


def _order(inst: Instance):
    """The sort key of an instance's variable names: its FMI call groups."""
    if not is_fmi3(inst.md):
        return lambda name: _GROUP2[inst.variables[name].type]
    def key(name: str) -> tuple[int, int, int]:
        var, element = inst.variables[name], inst.elements.get(name)
        return NUMBER_TYPES.index(var.type), var.valueReference, element.index if element else 0
    return key


def _whole(inst: Instance, names: list[str]) -> list[str]:
    """``names`` with every element of each FMI 3.0 array one of them belongs to."""
    arrays = {inst.elements[n].array for n in names if n in inst.elements}
    return names + [n for n, e in inst.elements.items() if e.array in arrays]


@dataclass(frozen=True)
class ValueLayout:
    """``columns`` names every entry of the value vector (``instance.variable``),
    ``index`` maps a name to its entry; per instance, ``reads`` lists its outputs in
    vector order starting at ``offsets[instance]``, and ``fills`` its connected inputs
    with the vector index each takes its value from; ``events`` are the entries of the
    ``next_event_time`` outputs; ``kinds`` gives each entry's FMI type; ``raw`` the
    entries that hold a 64-bit integer's bytes."""

    columns: list[str]
    index: dict[str, int]
    reads: dict[str, list[str]]
    offsets: dict[str, int]
    fills: dict[str, tuple[list[str], np.ndarray]]
    events: list[int]
    kinds: dict[str, str]
    raw: list[int]

    @classmethod
    def of(cls, system: System, needs: Iterable[str] = ()) -> "ValueLayout":
        """The layout of ``system`` with the outputs ``needs`` (``instance.variable``)
        read as well; a need that is no Real output is a :class:`ScenarioError`."""
        reads: dict[str, list[str]] = {n: [] for n in system.instances}
        for c in system.connections:
            reads[c.source].append(c.output)
        for ref in needs:
            inst, _, var = ref.partition(".")
            v = system.instances[inst].variables.get(var) if inst in system.instances else None
            if v is None or v.causality != "output" or v.type not in NUMBER_TYPES:
                raise ScenarioError(system.file, "$.analysis" if inst in system.instances else "$",
                                    f"'{ref}' is needed (recording or analysis) but is no output of a number type "
                                    f"({', '.join(NUMBER_TYPES)})")
            reads[inst].append(var)
        for n, inst in system.instances.items():
            v = inst.variables.get(EVENT_OUTPUT)
            if v is not None and v.causality == "output":
                reads[n].append(EVENT_OUTPUT)
        reads = {n: sorted(dict.fromkeys(_whole(system.instances[n], v)), key=_order(system.instances[n]))
                 for n, v in reads.items()}
        columns, offsets = [], {}
        for n, names in reads.items():
            offsets[n] = len(columns)
            columns += [f"{n}.{v}" for v in names]
        index = {c: i for i, c in enumerate(columns)}
        fills = {}
        for n in system.instances:
            order = _order(system.instances[n])
            ins = sorted((c for c in system.connections if c.destination == n), key=lambda c: order(c.input))
            fills[n] = ([c.input for c in ins],
                        np.array([index[f"{c.source}.{c.output}"] for c in ins], dtype=np.intp))
        events = [index[f"{n}.{EVENT_OUTPUT}"] for n in reads if EVENT_OUTPUT in reads[n]]
        kinds = {f"{n}.{v}": system.instances[n].variables[v].type for n, names in reads.items() for v in names}
        raw = [index[c] for c, kind in kinds.items() if kind in RAW_TYPES]
        return cls(columns, index, reads, offsets, fills, events, kinds, raw)
