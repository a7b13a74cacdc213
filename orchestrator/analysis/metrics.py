"""The metrics of a run's declared analysis (:mod:`.declarations`), accumulated at
every communication point by an observer, whatever the recording keeps.

Integrals over time use the trapezoidal rule on the communication points, so a
variable step weighs every sample by the time it covers. A window ``[a, b]`` uses
the samples with ``a <= t <= b``. docs/analysis.md has every entry of the result; a
scenario's report (a preset's layout, :mod:`.report`) writes it as ``metrics.json``.

*Quiet windows* are the stretches without excitation where absolute motion is
measured (an oscillation that the tracking error does not show): from
:data:`QUIET_AFTER` s after the start or the end of an event window to the start of
the next one or the stop time, when that leaves more than a second; or the declared
``quiet_windows``. The *late slope* of a state is its change per second over the
last ``late`` s of the run: near zero when an adaptation has levelled off.
"""
from __future__ import annotations

from math import inf, sqrt
from typing import Mapping

import numpy as np

from teleopmodels.timebase import to_seconds

from ..observers.blocks import FixedBlocks
from ..scenario import System
from .accumulators import Slope, Threshold, TotalVariation, WindowIntegral, WindowPeak, WindowRange
from .contact import ContactMeter, PortWindows
from .declarations import Declarations, Tracking
from .energy import EnergyMeter

#: Rows of the needed signals processed together.
BLOCK = 4096
#: Seconds after the start or an event window before a quiet window begins (transients).
QUIET_AFTER = 2.0


def quiet_windows(events: list[tuple[float, float]], start: float, stop: float) -> list[tuple[float, float]]:
    """The stretches without excitation (see the module doc): ``[end + QUIET_AFTER, next start]``."""
    edges = [start] + [b for _, b in events]
    ends = [a for a, _ in events] + [stop]
    return [(a + QUIET_AFTER, b) for a, b in zip(edges, ends) if b - (a + QUIET_AFTER) > 1.0]


def _key(a: float, b: float) -> str:
    return f"{a:g}-{b:g}"


class _Tracked:
    """Every statistic of one element of a tracking pair."""

    def __init__(self, windows: list[tuple[float, float]], events: list[tuple[float, float]], threshold: float,
                 quiet: list[tuple[float, float]], rate: bool) -> None:
        self.first_event = events[0][0] if events else inf
        self.e_before_event = Threshold(threshold)
        self.rate_sq = {w: WindowIntegral(*w) for w in quiet} if rate else {}
        self.range = {w: WindowRange(*w) for w in quiet}
        self.e_sq = WindowIntegral()
        self.e_sq_windows = {w: WindowIntegral(*w) for w in windows + events}
        self.e_peak = {w: WindowPeak(*w) for w in events}
        self.e_threshold = Threshold(threshold)

    def add(self, t: np.ndarray, e: np.ndarray, follower: np.ndarray, rate: np.ndarray | None) -> None:
        before = t < self.first_event
        if before.any():
            self.e_before_event.add(t[before], e[before])
        if rate is not None:
            r2 = rate * rate
            for acc in self.rate_sq.values():
                acc.add(t, r2)
        for acc in self.range.values():
            acc.add(t, follower)
        e2 = e * e
        self.e_sq.add(t, e2)
        for acc in self.e_sq_windows.values():
            acc.add(t, e2)
        for acc in self.e_peak.values():
            acc.add(t, e)
        self.e_threshold.add(t, e)

    def result(self, span: str, windows: list, events: list, quiet: list) -> dict:
        rms = {span: sqrt(self.e_sq.mean())}
        rms.update({_key(*w): sqrt(self.e_sq_windows[w].mean()) for w in windows + events})
        return {"rms_error": rms,
                "peak_error": {_key(*w): self.e_peak[w].peak for w in events},
                "reaching_time": self.e_threshold.reaching,
                "settling_time": self.e_threshold.settling,
                "settling_time_before_events": self.e_before_event.settling,
                "quiet": {_key(*w): {**({"rms_rate": sqrt(self.rate_sq[w].mean())} if self.rate_sq else {}),
                                     "peak_to_peak": self.range[w].range} for w in quiet}}


class _Effort:
    """RMS, peak and total variation of one element of an effort."""

    def __init__(self) -> None:
        self.sq = WindowIntegral()
        self.peak = 0.0
        self.tv = TotalVariation()

    def add(self, t: np.ndarray, tau: np.ndarray) -> None:
        self.sq.add(t, tau * tau)
        self.peak = max(self.peak, float(np.abs(tau).max()))
        self.tv.add(tau)

    def result(self) -> dict:
        return {"rms": sqrt(self.sq.mean()), "peak": self.peak, "total_variation": self.tv.value}


class MetricsObserver:
    """Accumulates the metrics the system's analysis declares at every communication
    point; :meth:`result` gives them, :meth:`report` as ``metrics.json`` has them."""

    def __init__(self, system: System) -> None:
        d: Declarations = system.declared
        self.declared = d
        ex = system.experiment
        start, stop = to_seconds(ex.start), to_seconds(ex.stop)
        self._windows, self._events = list(d.windows), sorted(d.events)
        self._quiet = list(d.quiet) if d.quiet is not None else quiet_windows(self._events, start, stop)
        self._late = max(stop - d.late, start)
        self.needs = d.needs()
        self._tracked = {(name, k): _Tracked(self._windows, self._events, d.settle_threshold, self._quiet,
                                             t.rate is not None)
                         for name, t in d.tracking.items() for k in range(len(t.follower))}
        self._efforts = {(name, k): _Effort() for name, signals in d.efforts.items() for k in range(len(signals))}
        self._slopes = {name: Slope(self._late) for name in d.states}
        self._energy = EnergyMeter(d.ports, d.blocks, start, stop)
        self._port_windows = {name: PortWindows(self._windows) for name in d.ports} if self._windows else {}
        self.contacts = {name: ContactMeter(c.normal, c.offset, self._windows) for name, c in d.contacts.items()}
        self._block = FixedBlocks(BLOCK, len(self.needs), self._process)
        self._t0: float | None = None
        self._last: np.ndarray | None = None

    def on_start(self, index: Mapping[str, int], ticks: int, values: np.ndarray) -> None:
        self._pick = np.array([index[name] for name in self.needs], dtype=np.intp)
        self._col = {name: k for k, name in enumerate(self.needs)}
        self._index: dict[tuple[str, ...], np.ndarray] = {}
        self._t0 = to_seconds(ticks)
        self.on_steps(np.array([ticks], np.int64), values[np.newaxis])

    def on_steps(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        self._block.add(ticks, rows[:, self._pick])

    def _columns(self, rows: np.ndarray, signals: tuple[str, ...]) -> np.ndarray:
        index = self._index.get(signals)
        if index is None:  # once per vector of signals, not once per block
            index = self._index[signals] = np.array([self._col[s] for s in signals], dtype=np.intp)
        return rows[:, index]

    def _error(self, rows: np.ndarray, t: Tracking, k: int) -> np.ndarray:
        col = self._col
        if t.error is not None:
            return rows[:, col[t.error[k]]]
        return rows[:, col[t.follower[k]]] - rows[:, col[t.reference[k]]]

    def _process(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        t = to_seconds(ticks)  # elementwise, one division each, as for a single tick
        d, col = self.declared, self._col
        for (name, k), acc in self._tracked.items():
            tr = d.tracking[name]
            acc.add(t, self._error(rows, tr, k), rows[:, col[tr.follower[k]]],
                    rows[:, col[tr.rate[k]]] if tr.rate is not None else None)
        for (name, k), acc in self._efforts.items():
            acc.add(t, rows[:, col[d.efforts[name][k]]])
        for name, slope in self._slopes.items():
            slope.add(t, rows[:, col[d.states[name]]])
        # each port's effort and position once a block (a planar tip computed once)
        efforts = {name: self._columns(rows, p.effort) for name, p in d.ports.items()}
        positions = {name: p.position.of(self._columns(rows, p.position.signals)) for name, p in d.ports.items()}
        self._energy.add(t, efforts, positions)
        for name, acc in self._port_windows.items():
            acc.add(t, efforts[name], positions[name])
        for name, meter in self.contacts.items():
            c = d.contacts[name]
            where = c.position.of(self._columns(rows, c.position.signals)) if c.position else positions[c.port]
            meter.add(t, where, efforts[c.port], efforts[c.operator] if c.operator else None,
                      positions[c.operator] if c.operator else None)
        self._t1, self._last = float(t[-1]), rows[-1].copy()

    def drain(self) -> None:
        """Process every row held now (a step-wise run reading its metrics)."""
        self._block.drain()

    def on_end(self, error: BaseException | None) -> None:
        self._block.drain()

    @property
    def started(self) -> bool:
        """Whether the run got as far as its start values."""
        return self._t0 is not None

    def result(self) -> dict:
        """The declared metrics of the run so far (docs/analysis.md)."""
        t0, t1 = self._t0, self._t1
        # windows that start after the run (a run cut short by --stop) have no samples
        events = [w for w in self._events if w[0] < t1]
        windows = [w for w in self._windows if w[0] < t1]
        quiet = [w for w in self._quiet if w[0] < t1]
        d, span = self.declared, _key(t0, t1)
        energy = self._energy.result()
        for name, acc in self._port_windows.items():
            energy["ports"][name]["windows"] = acc.result()
        return {
            "time_span": [t0, t1], "windows": [list(w) for w in windows], "events": [list(w) for w in events],
            "quiet_windows": [list(w) for w in quiet], "late_window": [self._late, t1],
            "settle_threshold": d.settle_threshold,
            "tracking": {name: {str(k + 1): self._tracked[(name, k)].result(span, windows, events, quiet)
                                for k in range(len(tr.follower))} for name, tr in d.tracking.items()},
            "efforts": {name: {str(k + 1): self._efforts[(name, k)].result() for k in range(len(signals))}
                        for name, signals in d.efforts.items()},
            "states": {name: {"final": float(self._last[self._col[signal]]), "late_slope": self._slopes[name].value}
                       for name, signal in d.states.items()},
            **energy,
            "contacts": {name: meter.result() for name, meter in self.contacts.items()},
        }

    def report(self) -> dict:
        """``metrics.json``'s content: :meth:`result` in the layout of the system's report."""
        return self.declared.report.metrics(self.result())

    def energy_table(self) -> tuple[list[str], np.ndarray]:
        """energy.csv's columns and rows (:meth:`.energy.EnergyMeter.table`), named by the report."""
        return self.declared.report.energy_table(*self._energy.table())
