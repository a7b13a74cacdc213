"""Energy through the declared ports of a system, and the passivity observer of each
declared block, at every communication point.

Every effort a run exchanges is held over a communication step (inputs set at
``t_k`` hold until ``t_{k+1}``), so the work of a held effort ``f_k`` on a position ``x``
over a step is exactly ``f_k . (x_{k+1} - x_k)``: these energies carry no integration
error. A port's work is counted into what its effort acts on (an operator's force on
the master tip, an environment's on the slave tip, a controller's torque on its arm).

A *block* (:mod:`.declarations`) is a set of ports whose efforts act from the block on
what it drives: a teleoperator's communication block acts through both controllers on
both arms. Its time-domain passivity observer (Hannaford and Ryu 2002) is the energy
that has flowed into it,

    E_obs(t) = - sum over its ports of  integral_0^t (f - grad V(q)) . q' dt   (J),

negative when the block has generated energy (it is *active*). ``grad V`` is an
optional conservative field of a port (a controller's own gravity compensation),
counted with the arm as the conservative field that it is: otherwise an arm that is
raised would look as if the network had spent energy, and one that sags as if it had
absorbed some.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from .declarations import BlockPort, Port

#: Buckets of the run's time span in which each energy's range is kept for the figures.
BUCKETS = 1000


class HeldWork:
    """The work of a held effort on a position, summed step by step: the cumulative
    work at every row (J)."""

    def __init__(self) -> None:
        self.total = 0.0
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def add(self, effort: np.ndarray, position: np.ndarray) -> np.ndarray:
        """The cumulative work at each of the rows (``effort``, ``position``: rows of two)."""
        # the first row of a run has no step before it: it joins itself, a step of length 0
        before = self._last if self._last is not None else (effort[:1], position[:1])
        effort, position = np.concatenate((before[0], effort)), np.concatenate((before[1], position))
        steps = np.einsum("ij,ij->i", effort[:-1], np.diff(position, axis=0))
        self._last = effort[-1:].copy(), position[-1:].copy()
        cumulative = self.total + np.cumsum(steps)
        self.total = float(cumulative[-1])
        return cumulative


class Envelope:
    """The least and greatest value of a series in each of :data:`BUCKETS` equal
    buckets of ``[start, stop]`` (NaN where a bucket has no sample)."""

    def __init__(self, start: float, stop: float) -> None:
        self.start, self.width = start, max(stop - start, 1e-300) / BUCKETS
        self.low = np.full(BUCKETS, np.inf)
        self.high = np.full(BUCKETS, -np.inf)

    def add(self, t: np.ndarray, x: np.ndarray) -> None:
        """Samples in time order (so each bucket's are one run of them)."""
        k = np.clip(((t - self.start) / self.width).astype(np.intp), 0, BUCKETS - 1)
        starts = np.flatnonzero(np.concatenate(([True], k[1:] != k[:-1])))
        b = k[starts]
        self.low[b] = np.minimum(self.low[b], np.minimum.reduceat(x, starts))
        self.high[b] = np.maximum(self.high[b], np.maximum.reduceat(x, starts))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bucket centres (s), lows and highs."""
        seen = self.high >= self.low
        t = self.start + (np.arange(BUCKETS) + 0.5) * self.width
        return t[seen], self.low[seen], self.high[seen]


class EnergyMeter:
    """The work through every port and the passivity observer of every block, block
    of rows by block of rows. :meth:`table` keeps each energy's range over time under
    the name ``E_obs.<block>`` or ``<port>``."""

    def __init__(self, ports: Mapping[str, Port], blocks: Mapping[str, tuple[BlockPort, ...]],
                 start: float, stop: float) -> None:
        self._blocks = blocks
        self._work = {name: HeldWork() for name in ports}
        self._coupling = {(name, m.port): HeldWork() for name, members in blocks.items() for m in members}
        self._envelopes = {**{f"E_obs.{name}": Envelope(start, stop) for name in blocks},
                           **{name: Envelope(start, stop) for name in ports}}
        #: Per block: its least value, when, and its last value.
        self._obs = {name: [0.0, start, 0.0] for name in blocks}

    def add(self, t: np.ndarray, efforts: Mapping[str, np.ndarray], positions: Mapping[str, np.ndarray]) -> None:
        """Rows of one block: each port's effort and position (rows of its elements)."""
        for name, work in self._work.items():
            self._envelopes[name].add(t, work.add(efforts[name], positions[name]))
        for name, members in self._blocks.items():
            total = None
            for m in members:
                f, q = efforts[m.port], positions[m.port]
                cum = self._coupling[(name, m.port)].add(f - m.field.gradient(q) if m.field else f, q)
                total = cum if total is None else total + cum
            obs = 0.0 - total  # 0.0 - : no negative zero
            self._envelopes[f"E_obs.{name}"].add(t, obs)
            k = int(np.argmin(obs))
            state = self._obs[name]
            if obs[k] < state[0]:
                state[0], state[1] = float(obs[k]), float(t[k])
            state[2] = float(obs[-1])

    def result(self) -> dict:
        """The ``ports`` (J of work) and ``blocks`` (``final``, ``min``, ``min_time``,
        ``generated``, ``fields``) entries of the declared metrics."""
        return {"ports": {name: {"work": w.total} for name, w in self._work.items()},
                "blocks": {name: {"final": final, "min": low, "min_time": when, "generated": max(0.0, -low),
                                  "fields": {m.port: m.field is not None for m in self._blocks[name]}}
                           for name, (low, when, final) in self._obs.items()}}

    def table(self) -> tuple[list[str], np.ndarray]:
        """energy.csv: per bucket, its centre and the low and high of every energy."""
        names = list(self._envelopes)
        t = self._envelopes[names[0]].arrays()[0] if names else np.empty(0)
        cols, data = ["time"], [t]
        for name in names:
            _, low, high = self._envelopes[name].arrays()
            cols += [f"{name}_min", f"{name}_max"]
            data += [low, high]
        return cols, np.column_stack(data)
