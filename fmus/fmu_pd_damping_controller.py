"""FMU ``PdDampingController``: comparison law PD1, P+damping (after Nuno et al.)."""
from teleopmodels.controller_fmi import PdFace
from teleopmodels.pd import PdGains


class PdDampingController(PdFace):
    """``tau = G0(q) - K (q - qr) - B q'``; same interface as ``NtsmController``."""

    description = "PD1: P+damping teleoperation controller with gravity compensation (after Nuno, Basanez, Ortega, Spong)"

    def __init__(self, **kwargs) -> None:
        super().__init__(PdGains(K=(40.0, 40.0), D=(0.0, 0.0), B=(12.0, 12.0)), **kwargs)
