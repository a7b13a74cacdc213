"""FMU ``Ntsm2Controller``: comparison law NTSM2, the classic nonsingular terminal sliding mode."""
from teleopmodels.controller_fmi import SlidingModeFace
from teleopmodels.ntsm2 import Ntsm2Gains, ntsm2_law


class Ntsm2Controller(SlidingModeFace):
    """NTSM2 (:mod:`teleopmodels.ntsm2`), same interface as ``NtsmController``; its
    ``s = e + sig(e')^rho / beta`` is in rad, and so are ``mu``, ``delta``, ``s_eps``."""

    S_UNIT = "rad"
    description = "NTSM2: nonsingular terminal sliding mode with RBF compensation (after Feng, Yu, Man)"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        k = Ntsm2Gains()
        self.gain_pair("beta", k.beta, None, "surface gain beta (unit (rad/s)^rho / rad)")
        self.parameter("rho", k.rho, None, "terminal exponent p/q, 1 < rho < 2")

    def configure(self, reach) -> None:
        self.require_gains("beta")
        self.require("rho", 1.0 < self.rho < 2.0, "in (1, 2)")
        self.gains = Ntsm2Gains(beta=tuple(self.vector("beta", 2)), rho=self.rho, reach=reach)

    def law(self):
        est = self.est
        return ntsm2_law(self.gains, self.net, (self.q_1, self.q_2), (self.dq_1, self.dq_2),
                         (self.qr_1, self.qr_2), (self.dqr_1, self.dqr_2), self.received_accel(),
                         self.delay_rate, self.delay_accel, est.W, est.omega)
