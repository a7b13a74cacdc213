"""Live inputs: unconnected inputs set between steps from a source, and recorded.

An *input source* gives changes of unconnected inputs (``instance.variable``, value)
and the tick from which each is due. The master pauses its loop (either loop:
:attr:`.loops.Stepping.pause_at`) at the first communication point at or after the
next due tick, sets the changes due there on their FMUs (``fmi2Set*``, before the
step from that point), records each as (tick, variable, value), and steps on. So a
change takes effect at a communication point, never inside a step, and the point is
a function of the change's tick alone: a run driven by the recorded changes of
another (:class:`RecordedInputs`) takes them at the same points and gives the same
bytes.

Sources:

* :class:`ScriptedInputs`: a list of (time s, variable, value), for the Python API;
* :class:`RecordedInputs`: the ``inputs.csv`` a run wrote, replayed tick for tick;
* :class:`LiveInputs`: values pushed from another thread (a person at a console),
  due at once: the loop pauses after the step in progress and takes them at the point
  it reached; it can also hold the run there (Pause) until released.

``inputs.csv`` has a header ``tick,variable,value`` and one line per change applied:
the tick (ns) of the point it took effect at, the variable, and the value in Python's
shortest round-trip form (``repr``), so the text reads back to the same double.
"""
from __future__ import annotations

import csv
import io
import math
import threading
from pathlib import Path
from typing import Iterable, Protocol, Sequence

from teleopmodels.timebase import to_ticks

from .files import GrowingFile
from .loops import NEVER
from .writers.csv_writer import header_field

#: The file of the changes a run applied.
FILE = "inputs.csv"
HEADER = "tick,variable,value\n"


class InputSource(Protocol):
    def names(self) -> set[str]:
        """The variables it may set (each checked before the run starts)."""

    def due(self) -> int:
        """The tick from which the next change is due (:data:`NEVER`: none)."""

    def take(self, ticks: int) -> list[tuple[str, float]]:
        """The changes due at the point ``ticks`` (removed from the source), in order."""


class ScriptedInputs:
    """Changes at given times: ``(time s, "instance.variable", value)``, in any order
    (changes at one time are applied in the order given)."""

    def __init__(self, changes: Iterable[tuple[float, str, float]]) -> None:
        listed = []
        for k, (t, name, value) in enumerate(changes):
            if not math.isfinite(t) or t < 0:
                raise ValueError(f"input change {k}: the time {t!r} is not a finite time at or after 0")
            listed.append((to_ticks(t), k, name, float(value)))
        self._changes = sorted(listed)

    def names(self) -> set[str]:
        return {name for _, _, name, _ in self._changes}

    def due(self) -> int:
        return self._changes[0][0] if self._changes else NEVER

    def take(self, ticks: int) -> list[tuple[str, float]]:
        out = []
        while self._changes and self._changes[0][0] <= ticks:
            _, _, name, value = self._changes.pop(0)
            out.append((name, value))
        return out


class RecordedInputs(ScriptedInputs):
    """The changes of an ``inputs.csv``, each at the tick it was recorded at."""

    def __init__(self, file: Path | str) -> None:
        file = Path(file)
        rows = list(csv.reader(io.StringIO(file.read_text())))
        if not rows or rows[0] != HEADER.strip().split(","):
            raise ValueError(f"{file}: not an inputs file (its header must be {HEADER.strip()})")
        changes = []
        for n, row in enumerate(rows[1:], start=2):
            try:
                tick, name, value = int(row[0]), row[1], float(row[2])
            except (ValueError, IndexError):
                raise ValueError(f"{file}, line {n}: expected tick,variable,value, got {','.join(row)[:60]!r}") from None
            if tick < 0 or not math.isfinite(value):
                raise ValueError(f"{file}, line {n}: a tick at or after 0 and a finite value are needed")
            changes.append((tick, n, name, value))
        self._changes = sorted(changes)


class LiveInputs:
    """Changes of the variables ``names`` pushed by another thread (:meth:`push`), due
    at once: ``wake`` is the loop's pause flag (:attr:`.loops.Stepping.pause_at`), set
    to 0 so that a running loop pauses after the step in progress."""

    def __init__(self, names: Iterable[str]) -> None:
        self._names = set(names)
        self._lock = threading.Condition()
        self._changes: list[tuple[str, float]] = []
        self._hold = False
        self._held = False  # the loop is waiting at a point
        self.wake = None

    def hold(self) -> None:
        """Pause the run at the next point until :meth:`release` (its pace waits too)."""
        with self._lock:
            self._hold = True
        if self.wake is not None:
            self.wake.value = 0

    def release(self) -> None:
        """Let a held run go on."""
        with self._lock:
            self._hold = False
            self._lock.notify_all()

    @property
    def holding(self) -> bool:
        """A hold was asked (the loop may still be stepping to the point it stops at)."""
        return self._hold

    @property
    def held(self) -> bool:
        """The loop is held at a point: its rows so far handed over, none coming."""
        return self._held

    def names(self) -> set[str]:
        return set(self._names)

    def push(self, name: str, value: float) -> None:
        """Set ``name`` to ``value`` at the next communication point."""
        self.push_all([(name, value)])

    def push_all(self, changes: Iterable[tuple[str, float]]) -> None:
        """Set each ``(name, value)`` at the next communication point, all at the same
        one (one wake of the loop for all)."""
        checked = []
        for name, value in changes:
            if name not in self._names:
                raise KeyError(f"'{name}' is not one of the live inputs ({', '.join(sorted(self._names))})")
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"'{name}': {value!r} is not a finite value")
            checked.append((name, value))
        with self._lock:
            self._changes += checked
        if self.wake is not None:
            self.wake.value = 0

    def due(self) -> int:
        with self._lock:
            return 0 if self._changes or self._hold else NEVER

    def take(self, ticks: int) -> list[tuple[str, float]]:
        """The changes pushed so far, once the run is not held (waiting while it is)."""
        with self._lock:
            while self._hold:
                self._held = True
                self._lock.wait()
            self._held = False
            out, self._changes = self._changes, []
        return out


class AppliedInputs:
    """``inputs.csv``, streamed: one line per change as it is applied."""

    def __init__(self, folder: Path) -> None:
        self._file = GrowingFile(folder / FILE)
        self._file.append(HEADER.encode())

    def write(self, ticks: int, changes: Sequence[tuple[str, float]]) -> None:
        self._file.append("".join(f"{ticks},{header_field(name)},{value!r}\n" for name, value in changes).encode())

    def close(self) -> None:
        self._file.close()
