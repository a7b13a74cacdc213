"""FMU ``NtsmController``: the proposed adaptive integral-NTSM law, eqs. (10)-(20)."""
from teleopmodels.controller_fmi import SlidingModeFace
from teleopmodels.ntsm import NtsmGains, NtsmState, ntsm_law


class NtsmController(SlidingModeFace):
    """The proposed law (:mod:`teleopmodels.ntsm`); ``s`` is eq. (12), in rad/s."""

    description = "Adaptive finite-time integral NTSM controller with RBF compensation (Zhang, Song, Shen)"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        k = NtsmGains()
        self.gain_pair("lam", k.lam, "1/s", "lambda, eq. (12)")
        self.gain_pair("alpha", k.alpha, "1/s", "alpha, eq. (12)")
        self.gain_pair("beta", k.beta, "1/s2", "beta, eq. (12)")
        self.parameter("r1", k.r1, None, "exponent r1, 1 < r1 < 2")
        self.parameter("r2", k.r2, None, "exponent r2, 0 < r2 < 1")

    def configure(self, reach) -> None:
        self.require_gains("lam", "alpha", "beta")
        self.require("r1", 1.0 < self.r1 < 2.0, "in (1, 2)")
        self.require("r2", 0.0 < self.r2 < 1.0, "in (0, 1)")
        v = self.vector
        self.gains = NtsmGains(lam=tuple(v("lam", 2)), alpha=tuple(v("alpha", 2)), beta=tuple(v("beta", 2)),
                               r1=self.r1, r2=self.r2, reach=reach)
        self.state = NtsmState(est=self.est)

    def law(self):
        st = self.state
        return ntsm_law(self.gains, self.net, (self.q_1, self.q_2), (self.dq_1, self.dq_2),
                        (self.qr_1, self.qr_2), (self.dqr_1, self.dqr_2), self.received_accel(),
                        self.delay_rate, self.delay_accel, st.integral, st.est.W, st.est.omega)

    def advance(self, h: float) -> None:
        self.state.advance(self.gains, self.sample, h)
