"""FMU ``Ntsm1Controller``: comparison law NTSM1, nonsingular fast terminal sliding mode."""
from teleopmodels.controller_fmi import SlidingModeFace
from teleopmodels.ntsm1 import Ntsm1Gains, ntsm1_law


class Ntsm1Controller(SlidingModeFace):
    """NTSM1 (:mod:`teleopmodels.ntsm1`), same interface as ``NtsmController``; ``s`` in
    rad/s. Designed for a constant delay: ``delay``, ``delay_rate`` and ``delay_accel``
    are not used."""

    description = "NTSM1: nonsingular fast terminal sliding mode with RBF compensation (after Yang, Hua, Guan)"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        k = Ntsm1Gains()
        self.gain_pair("l1", k.l1, "1/s", "linear gain of the surface")
        self.gain_pair("l2", k.l2, None, "terminal gain of the surface (unit 1/s . rad^(1-gamma))")
        self.parameter("gamma", k.gamma, None, "terminal exponent, 0 < gamma < 1")
        self.parameter("eps", k.eps, "rad", "|e| below which the quadratic patch replaces sig(e)^gamma")

    def configure(self, reach) -> None:
        self.require_gains("l1", "l2")
        self.require("gamma", 0.0 < self.gamma < 1.0, "in (0, 1)")
        self.require("eps", self.eps > 0.0, "positive")
        v = self.vector
        self.gains = Ntsm1Gains(l1=tuple(v("l1", 2)), l2=tuple(v("l2", 2)), gamma=self.gamma, eps=self.eps,
                                reach=reach)

    def law(self):
        est = self.est
        return ntsm1_law(self.gains, self.net, (self.q_1, self.q_2), (self.dq_1, self.dq_2),
                         (self.qr_1, self.qr_2), (self.dqr_1, self.dqr_2), self.received_accel(),
                         est.W, est.omega)
