"""FMU ``DelayChannel``: a network between the two sides, continuous or by packets."""
from dataclasses import replace
from math import inf

from teleopmodels.delay import DelayModel, Retune, SampleHistory
from teleopmodels.fmi import FmuFace
from teleopmodels.kinds import ChannelMode, DelayKind, JitterKind, LossKind, checked
from teleopmodels.network import DelayEstimator, Jitter, Loss, PacketLink, bundled_traces, load_trace
from teleopmodels.timebase import nearest_tick, to_seconds

WIDTH = 6
_DEFAULT = DelayModel()


class DelayChannel(FmuFace):
    """Delays a 6-vector (q, q', q'' of a 2-DOF arm).

    ``mode = continuous`` (the paper's): ``y(t) = u(t - d(t))``. The input is
    sampled at every communication point and the output interpolated linearly between
    samples; before ``t - d(t)`` reaches the first sample the output is ``y0``;
    ``delay``, ``delay_rate``, ``delay_accel`` are the model's d, d', d''.

    ``mode = packet`` (:mod:`teleopmodels.network`): the input is sent every
    ``send_period``; each packet gets its delay (profile or trace, plus jitter) or is
    lost; the output is the newest packet delivered, held; ``delay`` is its age and
    ``delay_rate``, ``delay_accel`` are estimates from the packets' timestamps. The
    channel announces its next send or delivery as ``next_event_time``.

    No direct feedthrough in either mode.

    Tunable between steps (a live console's sliders): ``d0``, taken from the next step
    on; in continuous mode it moves to its new value at a bounded rate
    (:class:`teleopmodels.delay.Retune`), in packet mode the packets sent from then on
    get it; and, in packet mode, ``jitter_mean``, ``jitter_scale`` and ``loss_rate``,
    for the packets sent from then on.
    """

    author = "teleop-cosim"
    description = "Network channel for 6 signals: time-varying delay, or packets with jitter, loss and trace replay"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        m = _DEFAULT
        self.option("mode", ChannelMode.CONTINUOUS)
        self.option("delay_kind", DelayKind.SUM_OF_SINES)
        self.parameter("d0", m.d0, "s", "constant part of the delay", tunable=True)
        for i in (1, 2, 3):
            self.parameter(f"a[{i}]", m.a[i - 1], "s", f"amplitude of sine {i}")
        for i in (1, 2, 3):
            self.parameter(f"w[{i}]", m.w[i - 1], "rad/s", f"angular frequency of sine {i}")
        for i in range(1, WIDTH + 1):
            self.parameter(f"y0[{i}]", 0.0, None, f"output {i} before the first sample or packet arrives")
        self.parameter("send_period", 0.001, "s", "packet mode: time between two packets")
        self.parameter("seed", 1, None, "packet mode: seed of the jitter and loss random stream")
        self.option("jitter_kind", JitterKind.NONE, "packet mode: the random extra delay of a packet")
        self.parameter("jitter_mean", 0.0, "s", "mean of the normal jitter", tunable=True)
        self.parameter("jitter_scale", 0.0, "s", "uniform width, normal std, gamma or Pareto scale", tunable=True)
        self.parameter("jitter_shape", 1.0, None, "gamma or Pareto shape")
        self.option("loss_kind", LossKind.NONE, "packet mode: packet loss")
        self.parameter("loss_rate", 0.0, None, "Bernoulli loss probability", tunable=True)
        self.parameter("ge_p", 0.0, None, "Gilbert-Elliott: probability good -> bad, per packet")
        self.parameter("ge_r", 1.0, None, "Gilbert-Elliott: probability bad -> good, per packet")
        self.parameter("ge_loss_good", 0.0, None, "Gilbert-Elliott: loss probability in the good state")
        self.parameter("ge_loss_bad", 1.0, None, "Gilbert-Elliott: loss probability in the bad state")
        self.parameter("trace", "", None, "trace CSV (send_time,delay): a bundled trace name or a path")
        self.parameter("rate_filter", 0.1, "s", "packet mode: time constant of the d' and d'' estimates")
        for i in range(1, WIDTH + 1):
            self.input(f"u[{i}]", 0.0, None, f"sent signal {i}")
        for i in range(1, WIDTH + 1):
            self.output(f"y[{i}]", None, f"received signal {i}")
        self.output("delay", "s", "age of the sample or packet being output")
        self.output("delay_rate", None, "d' (packet mode: estimated from the packets)")
        self.output("delay_accel", "1/s", "d'' (packet mode: estimated from the packets)")
        self.output("next_event_time", "s", "next send or delivery (inf: none)", discrete=True)
        for name, what in (("sent", "sent"), ("delivered", "delivered and output"), ("lost", "lost"),
                           ("stale", "dropped on arrival: older than the packet held")):
            self.output(f"packets_{name}", None, f"packets {what} so far (packet mode)", discrete=True)
        self.next_event_time = inf
        self._model = m
        self._tuned = self._tunables()
        self._retune: Retune | None = None
        self._history = SampleHistory()
        self._link = None
        self._read_u = self.vector_reader("u", WIDTH)
        self._write_y = self.vector_writer("y", WIDTH)

    def initialize(self) -> None:
        kind = checked(DelayKind, self.delay_kind, "delay_kind")
        mode = checked(ChannelMode, self.mode, "mode")
        profile = DelayKind.CONSTANT if kind == DelayKind.TRACE else kind  # a trace needs no profile
        self._model = DelayModel(profile, self.d0, tuple(self.vector("a", 3)), tuple(self.vector("w", 3)))
        self._check_profile(profile)
        self._tuned, self._retune = self._tunables(), None
        if mode == ChannelMode.PACKET:
            self._start_packets(kind)
            return
        if kind == DelayKind.TRACE:
            raise ValueError("delay_kind trace needs mode packet")
        self._horizon = self._model.upper_bound()
        self._history = SampleHistory()
        self._trim_at = 4096
        self._sample(self.start_time)
        self._publish(self.start_time)

    def _check_profile(self, profile: DelayKind) -> None:
        m = self._model
        self._check_d0()
        if profile == DelayKind.SUM_OF_SINES:
            self.require("a[1]", sum(abs(a * w) for a, w in zip(m.a, m.w)) < 1.0,
                         "such that sum |a[i] w[i]| < 1 (|d'| < 1: the signal is never received backwards)")

    def _check_d0(self) -> None:
        self.require("d0", 0.0 <= self.d0 < 1e6, "a delay in s, 0 or more")
        if self._model.kind == DelayKind.SUM_OF_SINES:
            self.require("d0", self.d0 - self._model.amplitude() >= 0.0,
                         "at least sum |a[i]|, so that the delay is never negative")

    # tuning between steps

    def _tunables(self) -> tuple[float, float, float, float]:
        return self.d0, self.jitter_mean, self.jitter_scale, self.loss_rate

    def _retuned(self, t: float) -> None:
        """Take the tunable parameters set since the last step, from time t (s) on."""
        d0 = self.d0
        if d0 != self._tuned[0]:
            self._check_d0()
            if self._link is not None:
                self._link.profile = replace(self._link.profile, d0=d0)
            else:  # continuous: move there from where d0 is now, and keep what it will need
                now = self._retune.at(t)[0] if self._retune is not None else self._model.d0
                self._retune = Retune.move(now, d0, t, self._model.retune_rate()) if now != d0 else None
                self._model = replace(self._model, d0=now)
                self._horizon = max(self._horizon, d0 + self._model.amplitude())
        if self._link is not None:
            self._check_packet_parameters()
            link = self._link
            link.jitter = replace(link.jitter, mean=self.jitter_mean, scale=self.jitter_scale)
            link.loss.rate = self.loss_rate
        self._tuned = self._tunables()

    # continuous mode

    def _sample(self, t: float) -> None:
        history = self._history
        history.append(t, self._read_u())
        if len(history.times) > self._trim_at:  # amortised: forget what no delay can reach
            history.forget_before(t - self._horizon)
            self._trim_at = max(4096, 2 * len(history.times))

    def _publish(self, t: float) -> None:
        retune = self._retune
        if retune is None:
            d, dd, ddd = self._model.derivatives(t)
        elif t >= retune.end:  # the move is over: d0 is its target from now on
            self._model, self._retune = replace(self._model, d0=retune.target), None
            d, dd, ddd = self._model.derivatives(t)
        else:
            d0, rate = retune.at(t)
            d, dd, ddd = self._model.derivatives(t, d0)
            dd += rate
        y = self._history.at(t - d)
        self._write_y(self.vector("y0", WIDTH) if y is None else y)
        self.delay, self.delay_rate, self.delay_accel = d, dd, ddd

    # packet mode

    def _check_packet_parameters(self) -> None:
        self.require("jitter_scale", self.jitter_scale >= 0.0, "0 or more")
        self.require("loss_rate", 0.0 <= self.loss_rate <= 1.0, "a probability, in [0, 1]")

    def _start_packets(self, kind: int) -> None:
        jitter_kind = checked(JitterKind, self.jitter_kind, "jitter_kind")
        loss_kind = checked(LossKind, self.loss_kind, "loss_kind")
        self.require("send_period", self.send_period >= 1e-6, "at least 1e-6 s")
        self._check_packet_parameters()
        self.require("jitter_shape", self.jitter_shape > 0.0, "positive")
        self.require("rate_filter", self.rate_filter > 0.0, "positive")
        for name in ("ge_p", "ge_r", "ge_loss_good", "ge_loss_bad"):
            self.require(name, 0.0 <= getattr(self, name) <= 1.0, "a probability, in [0, 1]")
        trace = load_trace(self.trace, bundled_traces(self.resources)) if kind == DelayKind.TRACE else None
        self._link = PacketLink(self._model, Jitter(jitter_kind, self.jitter_mean, self.jitter_scale,
                                                    self.jitter_shape),
                                Loss(loss_kind, self.loss_rate, self.ge_p, self.ge_r, self.ge_loss_good,
                                     self.ge_loss_bad), trace, self.seed, DelayEstimator(self.rate_filter))
        self._period_ns = nearest_tick(self.send_period)
        self._next_send_ns = nearest_tick(self.start_time)
        self._write_y(self.vector("y0", WIDTH))
        self._publish_packets(self._next_send_ns)

    def _publish_packets(self, now_ns: int) -> None:
        link = self._link
        if link.held_value is not None:
            self._write_y(link.held_value)
            self.delay = to_seconds(now_ns - link.held_send_ns)
        else:
            self.delay = 0.0
        self.delay_rate, self.delay_accel = link.estimator.rate, link.estimator.accel
        self.packets_sent, self.packets_delivered = float(link.sent), float(link.delivered)
        self.packets_lost, self.packets_stale = float(link.lost), float(link.stale)
        # a send due now happens at the start of the next step: the next event is later
        next_send = self._next_send_ns if self._next_send_ns > now_ns else self._next_send_ns + self._period_ns
        self.next_event_time = to_seconds(min(next_send, link.next_delivery_ns()))

    def _step_packets(self, t: float, h: float) -> None:
        end_ns = nearest_tick(t + h)
        link, value = self._link, self._read_u()
        # the sends due in [t, t + h), with the input as held over the step (a host
        # that steps to every next_event_time makes that the value at each send)
        while self._next_send_ns < end_ns:
            link.send(self._next_send_ns, value)
            self._next_send_ns += self._period_ns
        link.deliver_until(end_ns)
        self._publish_packets(end_ns)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._tunables() != self._tuned:
            self._retuned(current_time)
        if self._link is not None:
            self._step_packets(current_time, step_size)
            return True
        self._sample(current_time)
        self._publish(current_time + step_size)
        return True
