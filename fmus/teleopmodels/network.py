"""A packet network between the two sides: sending, per-packet delay and loss,
delivery, and what the receiver can estimate from the packets' timestamps.

Time is kept in integer nanoseconds (``*_ns``), as the master algorithm keeps it,
so that a packet sent at ``s`` with delay ``d`` is delivered at exactly ``s + d``.

Per packet, in send order (so the random stream depends on the seed and the
packet's index alone, never on how the host steps):

1. its **base delay**: for a delay *profile* (constant, or the paper's sum of sines)
   the delay ``d(s)`` is read as the paper reads it, a function of the *receive* time:
   the packet sent at ``s`` arrives at the ``tau`` with ``tau - d(tau) = s``, so a
   receiver sees ``y(tau) = u(tau - d(tau))`` exactly at arrival instants; a replayed
   *trace* gives the delay (or loss) of the last trace row sent at or before ``s``;
2. plus a random **jitter** ``J >= 0``: uniform on ``[0, scale]``; normal with ``mean``
   and standard deviation ``scale``, truncated at zero (redrawn until ``J >= 0``);
   ``shift + Gamma(shape, scale)`` read as ``Gamma(shape, scale)`` (the shift is the
   base delay); Lomax (Pareto II) ``scale (U^(-1/shape) - 1)``;
3. **loss**: none; Bernoulli with ``loss_rate``; or Gilbert-Elliott, a two-state
   Markov chain (good to bad with probability ``p``, bad to good with ``r``, per
   packet) that loses a packet with probability ``loss_good`` or ``loss_bad`` in
   its state: losses come in bursts.

The receiver holds the newest packet delivered (newest by send time): a packet that
arrives after a newer one is dropped as stale and counted. From each accepted
packet it knows its send timestamp ``s_k`` and its arrival time ``tau_k``, so the
delay ``d_k = tau_k - s_k``; :class:`DelayEstimator` turns those into ``d'`` and
``d''`` estimates (filtered differentiators), never using the model's own d(t).
"""
from __future__ import annotations

import heapq
import random
from bisect import bisect_right
from dataclasses import dataclass, field
from math import exp, inf
from pathlib import Path
from typing import Any, Callable, List, Optional, Sequence, Tuple

from .delay import DelayModel
from .filters import FirstOrder
from .kinds import ChannelMode, DelayKind, JitterKind, LossKind
from .timebase import nearest_tick, to_seconds


def seed_reaches(value: Callable[[str], Any]) -> bool:
    """Whether a DelayChannel's ``seed`` can change anything it delivers, from its
    parameter values (``value(name)``): only in packet mode, and only through a jitter
    of positive scale (every kind gives a constant jitter at scale 0) or a loss whose
    outcome is not certain (a Bernoulli rate strictly between 0 and 1; Gilbert-Elliott
    unless both states lose never, or both always). A study runs a condition that no
    seed reaches once, not once per seed."""
    if int(value("mode")) != ChannelMode.PACKET:
        return False
    if int(value("jitter_kind")) != JitterKind.NONE and float(value("jitter_scale")) > 0.0:
        return True
    kind = int(value("loss_kind"))
    if kind == LossKind.BERNOULLI:
        return 0.0 < float(value("loss_rate")) < 1.0
    if kind == LossKind.GILBERT_ELLIOTT:
        good, bad = float(value("ge_loss_good")), float(value("ge_loss_bad"))
        return not (good == bad and (good <= 0.0 or good >= 1.0))
    return False


@dataclass(frozen=True)
class Jitter:
    """Random extra delay per packet (s); see the module doc for each kind."""

    kind: int = JitterKind.NONE
    mean: float = 0.0
    scale: float = 0.0
    shape: float = 1.0

    def draw(self, rng: random.Random) -> float:
        kind = self.kind
        if kind == JitterKind.NONE:
            return 0.0
        if kind == JitterKind.UNIFORM:
            return rng.uniform(0.0, self.scale)
        if kind == JitterKind.NORMAL:
            if self.scale <= 0.0:
                return max(self.mean, 0.0)
            while True:
                j = rng.gauss(self.mean, self.scale)
                if j >= 0.0:
                    return j
        if kind == JitterKind.GAMMA:
            return rng.gammavariate(self.shape, self.scale)
        if kind == JitterKind.PARETO:
            return self.scale * ((1.0 - rng.random()) ** (-1.0 / self.shape) - 1.0)
        raise ValueError(f"unknown jitter kind {kind}")


@dataclass
class Loss:
    """Packet loss: none, Bernoulli, or Gilbert-Elliott (with its state)."""

    kind: int = LossKind.NONE
    rate: float = 0.0
    p: float = 0.0
    r: float = 1.0
    loss_good: float = 0.0
    loss_bad: float = 1.0
    bad: bool = False

    def lost(self, rng: random.Random) -> bool:
        """Whether the next packet is lost (one or two draws, always the same number
        for a kind, so the stream stays aligned)."""
        if self.kind == LossKind.NONE:
            return False
        if self.kind == LossKind.BERNOULLI:
            return rng.random() < self.rate
        if self.kind == LossKind.GILBERT_ELLIOTT:
            u_state, u_loss = rng.random(), rng.random()
            self.bad = (u_state >= self.r) if self.bad else (u_state < self.p)
            return u_loss < (self.loss_bad if self.bad else self.loss_good)
        raise ValueError(f"unknown loss kind {self.kind}")

    def stationary_loss_rate(self) -> float:
        """The long-run fraction of packets lost."""
        if self.kind == LossKind.BERNOULLI:
            return self.rate
        if self.kind == LossKind.GILBERT_ELLIOTT:
            pi_bad = self.p / (self.p + self.r)
            return pi_bad * self.loss_bad + (1.0 - pi_bad) * self.loss_good
        return 0.0


@dataclass(frozen=True)
class Trace:
    """A replayed delay trace: rows of send time (s) and delay (s, ``None``: lost),
    in increasing send time."""

    send_ns: Tuple[int, ...]
    delay_ns: Tuple[Optional[int], ...]

    @classmethod
    def parse(cls, text: str, name: str = "trace") -> "Trace":
        """CSV with a header line and rows ``send_time,delay``; an empty delay or
        ``lost`` marks a lost packet."""
        send, delay = [], []
        for n, line in enumerate(text.splitlines()[1:], start=2):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = [f.strip() for f in line.split(",")]
            try:
                s = nearest_tick(float(fields[0]))
                d = None if len(fields) < 2 or fields[1] in ("", "lost") else nearest_tick(float(fields[1]))
            except ValueError:
                shown = line if len(line) <= 60 else line[:60] + "..."  # a line may be megabytes
                raise ValueError(f"{name}, line {n}: expected 'send_time,delay', got '{shown}'") from None
            if d is not None and d < 0:
                raise ValueError(f"{name}, line {n}: negative delay")
            if send and s <= send[-1]:
                raise ValueError(f"{name}, line {n}: send times must increase")
            send.append(s)
            delay.append(d)
            if len(send) > MOST_PACKETS:
                raise ValueError(f"{name}: more than {MOST_PACKETS} packets")
        if not send:
            raise ValueError(f"{name}: no rows")
        return cls(tuple(send), tuple(delay))

    def at(self, send_ns: int) -> Optional[int]:
        """Delay (ns) of a packet sent at ``send_ns``: the last row at or before it
        (the first row before the trace starts); ``None`` if lost."""
        i = max(bisect_right(self.send_ns, send_ns) - 1, 0)
        return self.delay_ns[i]


#: The most packets a trace may hold (a row a packet), and the most bytes its file may
#: have: a trace is read whole when its channel initializes.
MOST_PACKETS = 10_000_000
MOST_TRACE_BYTES = 512 << 20


#: Traces bundled with the models (and so inside every FMU): ``traces/<name>``.
TRACES = Path(__file__).resolve().parent / "traces"


def bundled_traces(resources: str | None) -> Path:
    """The bundled traces of the FMU whose resources folder is ``resources``
    (:data:`TRACES` outside an FMU). Not this module's own folder: a module shared by
    FMUs of the same content can outlive the folder of the FMU that imported it."""
    return TRACES if resources is None else Path(resources) / __name__.split(".")[0] / "traces"


def load_trace(name: str, bundled: Path = TRACES) -> Trace:
    """The trace ``name``: one of the traces in ``bundled``, else a path."""
    if not name:
        raise ValueError("delay_kind trace replays a trace: set the parameter 'trace'")
    for path in (bundled / name, Path(name)):
        if path.is_file():
            size = path.stat().st_size
            if size > MOST_TRACE_BYTES:
                raise ValueError(f"trace {path}: {size} bytes, more than a trace may have ({MOST_TRACE_BYTES})")
            return Trace.parse(path.read_text(), str(path))
    listed = ", ".join(sorted(p.name for p in bundled.glob("*.csv")))
    raise ValueError(f"trace '{name}' is neither a bundled trace ({listed}) nor a file")


def arrival_for_profile(model: DelayModel, send: float) -> float:
    """The arrival time ``tau`` (s) with ``tau - d(tau) = send`` (Newton; the profile's
    ``|d'| < 1`` makes it unique)."""
    if model.kind == DelayKind.CONSTANT:
        return send + model.d0
    tau = send + model.derivatives(send)[0]
    for _ in range(50):
        d, dd, _ = model.derivatives(tau)
        step = (tau - d - send) / (1.0 - dd)
        tau -= step
        if abs(step) < 1e-13:
            break
    return tau


@dataclass
class DelayEstimator:
    """``d'`` and ``d''`` from the accepted packets' delays ``d_k = tau_k - s_k``, by a
    cascade of two filtered differentiators ``s / (T s + 1)``, ``T = filter_time`` (s)
    (:class:`teleopmodels.filters.FirstOrder`): the first follows ``d_k`` in arrival
    time and its slope is ``d'``; the second follows that ``d'`` and its slope is
    ``d''``. Nothing is divided by the time between two arrivals, which jitter makes as
    small as it likes; the price is a lag of about ``T`` and a noise gain of ``1 / T``
    on the jitter."""

    filter_time: float = 0.1
    delay: FirstOrder = field(init=False)
    slope: FirstOrder = field(init=False)
    last_ns: int = 0

    def __post_init__(self) -> None:
        self.delay = FirstOrder(self.filter_time)
        self.slope = FirstOrder(self.filter_time, y=0.0)

    @property
    def rate(self) -> float:
        """The estimate of ``d'`` (1)."""
        return self.delay.rate

    @property
    def accel(self) -> float:
        """The estimate of ``d''`` (1/s)."""
        return self.slope.rate

    def update(self, tau_ns: int, d_ns: int) -> None:
        first = self.delay.y is None  # the first packet: nothing to differentiate yet
        dt = to_seconds(tau_ns - self.last_ns)
        self.last_ns = tau_ns
        self.delay.update(dt, to_seconds(d_ns))
        if not first:
            self.slope.update(dt, self.delay.rate)


@dataclass
class PacketLink:
    """One direction of the network: packets in flight, the one held, the counters."""

    profile: DelayModel
    jitter: Jitter
    loss: Loss
    trace: Optional[Trace]
    seed: int
    estimator: DelayEstimator
    rng: random.Random = field(init=False)
    in_flight: List[Tuple[int, int, Tuple[float, ...]]] = field(default_factory=list)  # (deliver, send, value)
    held_send_ns: int = -1
    held_value: Optional[Tuple[float, ...]] = None
    sent: int = 0
    delivered: int = 0
    lost: int = 0
    stale: int = 0

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)

    def delay_ns(self, send_ns: int) -> Optional[int]:
        """The delay of the next packet (drawing its randomness), ``None`` if lost."""
        lost = self.loss.lost(self.rng)
        jitter = self.jitter.draw(self.rng)
        if self.trace is not None:
            base = self.trace.at(send_ns)
            if base is None:
                return None
        else:
            base = nearest_tick(arrival_for_profile(self.profile, to_seconds(send_ns))) - send_ns
        return None if lost else base + nearest_tick(jitter)

    def send(self, send_ns: int, value: Sequence[float]) -> None:
        self.sent += 1
        d = self.delay_ns(send_ns)
        if d is None:
            self.lost += 1
            return
        heapq.heappush(self.in_flight, (send_ns + d, send_ns, tuple(value)))

    def next_delivery_ns(self) -> float:
        return self.in_flight[0][0] if self.in_flight else inf

    def deliver_until(self, t_ns: int) -> None:
        """Deliver every packet due at or before ``t_ns``, in arrival order."""
        flight = self.in_flight
        while flight and flight[0][0] <= t_ns:
            tau, send_ns, value = heapq.heappop(flight)
            if send_ns <= self.held_send_ns:
                self.stale += 1
                continue
            self.delivered += 1
            self.held_send_ns, self.held_value = send_ns, value
            self.estimator.update(tau, tau - send_ns)


def synthetic_trace(seed: int = 2026, duration: float = 30.0, period: float = 0.001) -> str:
    """The CSV of a synthetic wide-area path, one packet every ``period`` for
    ``duration`` s: a base delay of 0.15 s that wanders as an Ornstein-Uhlenbeck
    process (standard deviation 20 ms, time constant 2 s, kept above 0.05 s), plus
    gamma jitter (shape 2, scale 2 ms), and Gilbert-Elliott loss (good to bad 0.002,
    bad to good 0.25 per packet, 60 % lost in the bad state: bursts of about 4
    packets, 0.5 % lost overall). Delays are written to the microsecond. At most
    :data:`MOST_PACKETS` packets (:class:`ValueError`)."""
    packets = round(duration / period)
    if not 0 < packets <= MOST_PACKETS:
        raise ValueError(f"a trace of {duration:g} s at one packet every {period:g} s has {packets} packets; "
                         f"a trace holds 1 to {MOST_PACKETS}")
    rng = random.Random(seed)
    loss = Loss(LossKind.GILBERT_ELLIOTT, p=0.002, r=0.25, loss_good=0.0, loss_bad=0.6)
    jitter = Jitter(JitterKind.GAMMA, scale=0.002, shape=2.0)
    a = exp(-period / 2.0)
    wander, sigma = 0.0, 0.02
    lines = ["send_time,delay"]
    for k in range(packets):
        wander = a * wander + sigma * (1.0 - a * a) ** 0.5 * rng.gauss(0.0, 1.0)
        lost, j = loss.lost(rng), jitter.draw(rng)
        delay = max(0.15 + wander, 0.05) + j
        lines.append(f"{k * period:.6f},{'lost' if lost else f'{delay:.6f}'}")
    return "\n".join(lines) + "\n"
