"""The FMI interface shared by every controller FMU, so one swaps for another.

Every controller (``NtsmController``, ``Ntsm1Controller``, ``Ntsm2Controller``,
``PdDampingController``, ``PdPlusDampingController``) has exactly these inputs and
outputs; only the parameters differ. A law that does not use an input ignores it,
and an output that a law does not have stays 0 (documented per FMU).

* inputs: ``q[1..2]`` (rad), ``dq[1..2]`` (rad/s) of the local arm; ``qr``, ``dqr``,
  ``ddqr`` ``[1..2]`` (rad, rad/s, rad/s2) of the remote arm as received; ``delay``,
  ``delay_rate``, ``delay_accel`` (s, 1, 1/s) of the received signal;
* outputs: ``tau[1..2]`` (N.m), ``e[1..2] = q - qr`` (rad), ``s[1..2]`` (the sliding
  variable), ``W_norm`` (Frobenius norm of W_hat), ``omega_hat`` (N.m), and
  ``next_event_time`` (s), the next sample instant;
* the parameter ``sample_period`` (s).

Controllers are sampled with direct feedthrough: the law is evaluated at each sample
instant from the inputs as set there, its outputs held until the next sample, and the
internal states advanced over every step by explicit Euler with the sample held. With
``sample_period = 0`` (the default) every communication point is a sample instant.
With ``sample_period = P > 0`` the samples are at ``start + k P``, exactly, in integer
ticks (a digital controller at 1/P Hz over a plant integrated at the host's finer
step); the next one is announced as ``next_event_time`` so that a host that steps to
events (this project's master) lands on it. A host that steps past an instant has the
sample taken at the first communication point at or after it.
"""
from __future__ import annotations

from math import inf
from typing import Sequence

from .filters import FirstOrder
from .fmi import FmuFace
from .kinds import ReceivedAcceleration, checked
from .pd import PdGains, pd_law
from .sliding import Estimates, LawOutput, RbfNetwork, ReachingGains
from .timebase import nearest_tick, to_seconds

_INPUTS = (("q", "rad", "local joint position"), ("dq", "rad/s", "local joint velocity"),
           ("qr", "rad", "remote joint position, delayed"), ("dqr", "rad/s", "remote joint velocity, delayed"),
           ("ddqr", "rad/s2", "remote joint acceleration, delayed"))


class ControllerFace(FmuFace):
    """The common inputs and outputs; a subclass declares its parameters and
    implements :meth:`initialize` and :meth:`do_step`."""

    FEEDTHROUGH = True
    author = "teleop-cosim"
    #: Unit of the sliding variable s (a law without one leaves s = 0).
    S_UNIT = "rad/s"
    #: Whether the law has the adaptive estimates ``W_hat`` and ``omega_hat``.
    ADAPTIVE = True

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        for name, unit, what in _INPUTS:
            for i in (1, 2):
                self.input(f"{name}[{i}]", 0.0, unit, f"{what}, joint {i}")
        self.input("delay", 0.0, "s", "delay d of the remote signal")
        self.input("delay_rate", 0.0, None, "d'")
        self.input("delay_accel", 0.0, "1/s", "d''")
        for name, unit, what in (("tau", "N.m", "control torque"), ("e", "rad", "synchronization error q - qr"),
                                 ("s", self.S_UNIT, "sliding variable")):
            for i in (1, 2):
                self.output(f"{name}[{i}]", unit, f"{what}, joint {i}")
        none = "" if self.ADAPTIVE else " (this law has none: constant 0)"
        self.output("W_norm", None, "Frobenius norm of W_hat" + none, constant=not self.ADAPTIVE)
        self.output("omega_hat", "N.m", "estimated uncertainty bound" + none, constant=not self.ADAPTIVE)
        self.parameter("sample_period", 0.0, "s",
                       "time between two samples of the law, outputs held in between (0: every communication point)")
        self.output("next_event_time", "s", "next sample instant (inf: every communication point)", discrete=True)
        self.next_event_time = inf
        self._period_ns = 0

    def start_sampling(self) -> None:
        """Take the start time as the first sample instant (call from ``initialize``)."""
        self.require("sample_period", self.sample_period >= 0.0, "0 or more")
        self._period_ns = nearest_tick(self.sample_period)
        self._first_ns = nearest_tick(self.start_time)
        self._next_ns = self._first_ns + self._period_ns
        self.next_event_time = to_seconds(self._next_ns) if self._period_ns else inf

    def sample_due(self, t_end: float) -> bool:
        """Whether the law is sampled at the end ``t_end`` (s) of a step; if so, the
        next instant after it becomes ``next_event_time``."""
        if not self._period_ns:
            return True
        now = nearest_tick(t_end)
        if now < self._next_ns:
            return False
        self._next_ns = self._first_ns + ((now - self._first_ns) // self._period_ns + 1) * self._period_ns
        self.next_event_time = to_seconds(self._next_ns)
        return True

    def gain_pair(self, name: str, default: Sequence[float], unit: str | None, what: str) -> None:
        """Declare the parameters ``name[1]``, ``name[2]``."""
        for i in (1, 2):
            self.parameter(f"{name}[{i}]", float(default[i - 1]), unit, f"{what}, joint {i}")

    def require_gains(self, *names: str) -> None:
        """Refuse a negative (or NaN) ``name[1]`` or ``name[2]`` of the gain pairs ``names``."""
        for name in names:
            for i in (1, 2):
                self.require(f"{name}[{i}]", getattr(self, f"{name}_{i}") >= 0.0, "0 or more")

    def nominal_model(self, z_nom: Sequence[float], g: float) -> None:
        """Declare the parameters ``z_nom[1..5]`` and ``g`` of the model the law uses."""
        for i in range(1, 6):
            self.parameter(f"z_nom[{i}]", z_nom[i - 1], None, f"nominal model z{i}")
        self.parameter("g", g, "m/s2", "gravity of the nominal model")

    def publish(self, out: LawOutput, w_norm: float, omega: float) -> None:
        """Write one evaluation of the law to the outputs."""
        self.tau_1, self.tau_2 = out.tau
        self.e_1, self.e_2 = out.e
        self.s_1, self.s_2 = out.s
        self.W_norm = w_norm
        self.omega_hat = omega


class SlidingModeFace(ControllerFace):
    """A sliding-mode law over :func:`teleopmodels.sliding.sliding_torque`: declares
    the reaching gains (16)-(20), the boundary layer and the RBF network, and owns
    W_hat and omega_hat. A subclass declares its surface gains and implements
    :meth:`configure` (read them) and :meth:`law` (evaluate at the inputs as set)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        k = ReachingGains()
        self.gain_pair("K1", k.K1, "N.m.s/rad", "K1, eq. (16)")
        self.gain_pair("K2", k.K2, None, "K2, eq. (16)")
        self.parameter("sigma", k.sigma, None, "exponent sigma of eq. (16), 0 < sigma < 1")
        self.parameter("Gamma", k.Gamma, None, "adaptation gain of W_hat, eq. (18)")
        self.parameter("xi", k.xi, None, "adaptation gain of omega_hat, eq. (20)")
        self.parameter("mu", k.mu, self.S_UNIT, "dead zone of eq. (20)")
        self.parameter("eta", k.eta, "N.m", "robust gain of eq. (17)")
        self.parameter("delta", k.delta, self.S_UNIT, "boundary layer of eq. (17): s / (||s|| + delta); 0 = paper")
        self.parameter("s_eps", k.s_eps, self.S_UNIT, "||s|| + delta at or below which the switching term is off")
        self.nominal_model(k.z_nom, k.g)
        self.parameter("rbf_nodes", 7, None, "number of RBF nodes")
        self.parameter("rbf_c0", -1.5, None, "centre of the first RBF node (every input dimension)")
        self.parameter("rbf_dc", 0.5, None, "spacing of the RBF centres")
        self.parameter("rbf_b", 10.0, None, "RBF width b")
        self.option("ddqr_source", ReceivedAcceleration.INPUT)
        self.parameter("ddqr_filter", 0.01, "s", "time constant of the low-pass or the differentiator of ddqr_source")
        self.est = Estimates()

    def reaching_gains(self) -> ReachingGains:
        self.require("sigma", 0.0 < self.sigma <= 1.0, "in (0, 1]: 1 is the linear, not finite-time, reaching law")
        for name in ("Gamma", "xi", "mu", "eta", "delta", "s_eps"):
            self.require(name, getattr(self, name) >= 0.0, "0 or more")
        self.require_gains("K1", "K2")
        self.require("rbf_nodes", self.rbf_nodes >= 1, "1 or more")
        self.require("rbf_b", self.rbf_b > 0.0, "positive")
        v = self.vector
        return ReachingGains(K1=tuple(v("K1", 2)), K2=tuple(v("K2", 2)), sigma=self.sigma, Gamma=self.Gamma,
                             mu=self.mu, xi=self.xi, eta=self.eta, delta=self.delta, s_eps=self.s_eps,
                             z_nom=tuple(v("z_nom", 5)), g=self.g)

    def configure(self, reach: ReachingGains) -> None:
        """Read the surface gains into the law's gains record (``reach`` included)."""
        raise NotImplementedError

    def law(self) -> LawOutput:
        """Evaluate the law at the inputs as set and the current internal states."""
        raise NotImplementedError

    def advance(self, h: float) -> None:
        """Advance the internal states over h seconds with the last sample held."""
        self.est.advance(self.reach, self.sample.phi, self.sample.s, h)

    def received_accel(self) -> tuple[float, float]:
        """The remote acceleration the law feeds forward, as ``ddqr_source`` says."""
        return self._ddqr

    def _filter_accel(self, dt: float) -> None:
        """Update the fed-forward acceleration at a sample, ``dt`` s after the last."""
        source = self._ddqr_source
        if source == ReceivedAcceleration.INPUT:
            self._ddqr = (self.ddqr_1, self.ddqr_2)
        elif source == ReceivedAcceleration.ZERO:
            self._ddqr = (0.0, 0.0)
        else:
            inputs = (self.ddqr_1, self.ddqr_2) if source == ReceivedAcceleration.LOW_PASS else (self.dqr_1, self.dqr_2)
            for f, u in zip(self._accel_filters, inputs):
                f.update(dt, u)
            if source == ReceivedAcceleration.LOW_PASS:
                self._ddqr = tuple(f.y for f in self._accel_filters)
            else:
                self._ddqr = tuple(f.rate for f in self._accel_filters)

    def initialize(self) -> None:
        self._ddqr_source = checked(ReceivedAcceleration, self.ddqr_source, "ddqr_source")
        filtered = self._ddqr_source in (ReceivedAcceleration.LOW_PASS, ReceivedAcceleration.FROM_VELOCITY)
        self.require("ddqr_filter", not filtered or self.ddqr_filter > 0.0, "positive")
        self._accel_filters = (FirstOrder(self.ddqr_filter), FirstOrder(self.ddqr_filter))
        self._since_sample = 0.0
        self._filter_accel(0.0)
        self.reach = self.reaching_gains()
        self.net = RbfNetwork(self.rbf_nodes, self.rbf_c0, self.rbf_dc, self.rbf_b)
        self.est = Estimates(W=[[0.0, 0.0] for _ in range(self.rbf_nodes)])
        self.configure(self.reach)
        self.start_sampling()
        self._evaluate()

    def _evaluate(self) -> None:
        self.sample = self.law()
        self.publish(self.sample, self.est.w_norm(), self.est.omega)

    def do_step(self, current_time: float, step_size: float) -> bool:
        self.advance(step_size)
        self._since_sample += step_size
        if self.sample_due(current_time + step_size):
            self._filter_accel(self._since_sample)
            self._since_sample = 0.0
            self._evaluate()
        return True


class PdFace(ControllerFace):
    """A PD-like law (:mod:`teleopmodels.pd`): parameters ``K``, ``B`` (and ``D`` when
    the defaults have a nonzero D), the nominal model for ``G0``. Stateless: ``s``
    stays 0, ``W_norm`` and ``omega_hat`` are constant 0 outputs; ``ddqr`` and the
    delay inputs are not used.

    A subclass must define its own ``__init__`` (passing its default gains): with
    pythonfmu 0.7.0, a model class that inherits ``__init__`` crashes the host
    process when a second instance is created."""

    ADAPTIVE = False

    def __init__(self, defaults: PdGains, **kwargs) -> None:
        super().__init__(**kwargs)
        k = defaults
        self.with_d = any(k.D)
        self.gain_pair("K", k.K, "N.m/rad", "position gain K")
        if self.with_d:
            self.gain_pair("D", k.D, "N.m.s/rad", "gain D on the velocity error q' - qr'")
        self.gain_pair("B", k.B, "N.m.s/rad", "damping gain B on q'")
        self.nominal_model(k.z_nom, k.g)

    def initialize(self) -> None:
        self.require_gains("K", "B", *(("D",) if self.with_d else ()))
        v = self.vector
        self.gains = PdGains(K=tuple(v("K", 2)), D=tuple(v("D", 2)) if self.with_d else (0.0, 0.0),
                             B=tuple(v("B", 2)), z_nom=tuple(v("z_nom", 5)), g=self.g)
        self.start_sampling()
        self._evaluate()

    def _evaluate(self) -> None:
        tau, e = pd_law(self.gains, (self.q_1, self.q_2), (self.dq_1, self.dq_2), (self.qr_1, self.qr_2),
                        (self.dqr_1, self.dqr_2))
        self.tau_1, self.tau_2 = tau
        self.e_1, self.e_2 = e

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.sample_due(current_time + step_size):
            self._evaluate()
        return True
