"""The value layout of a run: which outputs the master reads, and where they live.

The master keeps one float64 *value vector*. Each instance's outputs that anything
reads (a connection, an observer, the ``next_event_time`` announcement) occupy one
contiguous slice of it, grouped by FMI call: the Real ones first (one ``fmi2GetReal``
fills them in place), then the Integer and Enumeration ones, then the Boolean ones
(each group one call into an int32 buffer, copied in: a float64 holds every 32-bit
value exactly). Each instance's connected inputs are filled from the vector by one
``numpy.take`` over the source indices, grouped the same way. String variables have
no place in it: they are neither connected nor recorded.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .scenario import ScenarioError, System

#: The output an FMU announces its next time event on (s; ``inf``: none).
EVENT_OUTPUT = "next_event_time"
#: The FMI types the value vector holds, in the order of an instance's groups.
NUMBER_TYPES = ("Real", "Integer", "Enumeration", "Boolean")
_GROUP = {"Real": 0, "Integer": 1, "Enumeration": 1, "Boolean": 2}


@dataclass(frozen=True)
class ValueLayout:
    """``columns`` names every entry of the value vector (``instance.variable``),
    ``index`` maps a name to its entry; per instance, ``reads`` lists its outputs in
    vector order starting at ``offsets[instance]``, and ``fills`` its connected inputs
    with the vector index each takes its value from; ``events`` are the entries of the
    ``next_event_time`` outputs; ``kinds`` gives each entry's FMI type."""

    columns: list[str]
    index: dict[str, int]
    reads: dict[str, list[str]]
    offsets: dict[str, int]
    fills: dict[str, tuple[list[str], np.ndarray]]
    events: list[int]
    kinds: dict[str, str]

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
        def group(n: str, name: str) -> int:
            return _GROUP[system.instances[n].variables[name].type]

        reads = {n: sorted(dict.fromkeys(v), key=lambda name, n=n: group(n, name)) for n, v in reads.items()}
        columns, offsets = [], {}
        for n, names in reads.items():
            offsets[n] = len(columns)
            columns += [f"{n}.{v}" for v in names]
        index = {c: i for i, c in enumerate(columns)}
        fills = {}
        for n in system.instances:
            ins = sorted((c for c in system.connections if c.destination == n), key=lambda c: group(n, c.input))
            fills[n] = ([c.input for c in ins],
                        np.array([index[f"{c.source}.{c.output}"] for c in ins], dtype=np.intp))
        events = [index[f"{n}.{EVENT_OUTPUT}"] for n in reads if EVENT_OUTPUT in reads[n]]
        kinds = {f"{n}.{v}": system.instances[n].variables[v].type for n, names in reads.items() for v in names}
        return cls(columns, index, reads, offsets, fills, events, kinds)
