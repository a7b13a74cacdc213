"""FMU ``PdPlusDampingController``: comparison law PD2, PD+damping (after Hua and Liu)."""
from teleopmodels.controller_fmi import PdFace
from teleopmodels.pd import PdGains


class PdPlusDampingController(PdFace):
    """``tau = G0(q) - K (q - qr) - D (q' - qr') - B q'``; same interface as ``NtsmController``."""

    description = "PD2: PD+damping teleoperation controller with gravity compensation (after Hua and Liu)"

    def __init__(self, **kwargs) -> None:
        super().__init__(PdGains(K=(40.0, 40.0), D=(4.0, 4.0), B=(10.0, 10.0)), **kwargs)
