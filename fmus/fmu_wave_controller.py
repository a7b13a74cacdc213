"""FMU ``WaveController``: one end of a wave-variable teleoperator (``teleopmodels.wave``)."""
from teleopmodels.arm import gravity
from teleopmodels.controller_fmi import ControllerFace
from teleopmodels.kinds import WaveSide, WaveTreatment, checked
from teleopmodels.wave import EnergyLimiter, delay_gain, master_port, slave_port, wave_power


class WaveController(ControllerFace):
    """The master or the slave end (``side``) of a wave-variable channel, with gravity
    compensation of the nominal model: ``tau = G0(q) - F`` at the master, ``G0(q) + F``
    at the slave. Sends ``w_out`` and the energy count ``E_sent`` through a DelayChannel,
    receives the other end's as ``w_in`` and ``E_in``. Besides the controllers' common
    interface (``e = q - qr`` is reported; the law does not use ``qr``)."""

    ADAPTIVE = False
    description = "Wave-variable teleoperation (Niemeyer and Slotine), with a varying-delay gain or a time-domain passivity controller"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.option("side", WaveSide.MASTER)
        self.option("treatment", WaveTreatment.NONE)
        self.gain_pair("b", (25.0, 25.0), "N.m.s/rad", "wave impedance")
        self.gain_pair("Kp", (300.0, 300.0), "N.m/rad", "slave side: local position gain on the commanded motion")
        self.gain_pair("Kv", (30.0, 30.0), "N.m.s/rad", "slave side: local velocity gain on the commanded motion")
        self.nominal_model((2.5, 0.7, 0.8, 3.0, 0.8), 9.8)
        for i in (1, 2):
            self.input(f"w_in[{i}]", 0.0, None, f"wave received, joint {i}")
        self.input("E_in", 0.0, "J", "the other end's E_sent, as received")
        for i in (1, 2):
            self.output(f"w_out[{i}]", None, f"wave sent, joint {i}")
        self.output("E_sent", "J", "energy of the waves sent so far")
        self.output("E_port", "J", "energy that has flowed into the channel at this port")
        self.output("E_obs", "J", "passivity observer of the incoming direction: E_in - energy let out")
        self.output("E_pc", "J", "energy dissipated by the passivity controller")

    def initialize(self) -> None:
        self._side = checked(WaveSide, self.side, "side")
        self._treatment = checked(WaveTreatment, self.treatment, "treatment")
        self.require_gains("Kp", "Kv")
        for i in (1, 2):
            self.require(f"b[{i}]", getattr(self, f"b_{i}") > 0.0, "positive")
        v = self.vector
        self._b, self._kp, self._kv = tuple(v("b", 2)), tuple(v("Kp", 2)), tuple(v("Kv", 2))
        self._z, self._g = tuple(v("z_nom", 5)), self.g
        self._qd = (self.q_1, self.q_2)  # the commanded position starts where the slave is
        self._dqd = (0.0, 0.0)
        self._limiter = EnergyLimiter()
        self.E_sent = self.E_port = self._power = 0.0
        self._since_sample = 0.0
        self.start_sampling()
        self._evaluate()

    def _evaluate(self) -> None:
        h = self._since_sample
        received = (self.w_in_1, self.w_in_2)
        if self._treatment == WaveTreatment.DELAY_GAIN:
            k = delay_gain(self.delay_rate)
            received = (k * received[0], k * received[1])
        if self._treatment == WaveTreatment.TDPA:
            received = self._limiter.limit(received, self.E_in, h)
        else:
            self._limiter.book(received, h)
        q, dq = (self.q_1, self.q_2), (self.dq_1, self.dq_2)
        g0 = gravity(self._z, self._g, q[0], q[1])
        if self._side == WaveSide.MASTER:
            (f1, u1), (f2, u2) = (master_port(self._b[j], dq[j], received[j]) for j in (0, 1))
            self.tau_1, self.tau_2 = g0[0] - f1, g0[1] - f2
        else:
            (f1, d1, u1), (f2, d2, u2) = (slave_port(self._b[j], self._kp[j], self._kv[j], self._qd[j] - q[j],
                                                     dq[j], received[j]) for j in (0, 1))
            self.tau_1, self.tau_2 = g0[0] + f1, g0[1] + f2
            self._dqd = (d1, d2)
        self.w_out_1, self.w_out_2 = u1, u2
        self.E_sent += 0.5 * h * (u1 * u1 + u2 * u2)
        self._power = wave_power((u1, u2), received)
        self.e_1, self.e_2 = q[0] - self.qr_1, q[1] - self.qr_2
        self.E_obs, self.E_pc = self.E_in - self._limiter.out, self._limiter.dissipated

    def do_step(self, current_time: float, step_size: float) -> bool:
        self.E_port += step_size * self._power  # the outputs were held over the step
        self._qd = (self._qd[0] + step_size * self._dqd[0], self._qd[1] + step_size * self._dqd[1])
        self._since_sample += step_size
        if self.sample_due(current_time + step_size):
            self._evaluate()
            self._since_sample = 0.0
        return True
