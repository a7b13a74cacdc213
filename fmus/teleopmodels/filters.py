"""A first-order filter on irregularly spaced samples: a low-pass and a filtered
differentiator in one.

``y`` follows the input ``u`` through ``1 / (T s + 1)`` and ``rate``, the slope of
``y`` over the last interval, is the filtered derivative ``s / (T s + 1)`` of ``u``:
``rate = g(dt) (u - y_prev)``, ``y = y_prev + rate dt`` with
``g = (1 - exp(-dt / T)) / dt``: for a ramp sampled at a fixed interval, ``rate``
settles on its slope exactly. ``g`` tends to ``1 / T`` as
``dt -> 0``, so nothing is divided by the time between two samples, which may be as
small as it likes (packets under jitter). The price is a lag of about ``T`` (s).
"""
from __future__ import annotations

from dataclasses import dataclass
from math import expm1
from typing import Optional


@dataclass
class FirstOrder:
    """Filter state: ``y`` (``None`` until the first sample, which it takes as is)
    and ``rate``; ``time_constant`` T in s."""

    time_constant: float
    y: Optional[float] = None
    rate: float = 0.0

    def update(self, dt: float, u: float) -> None:
        """Take the sample ``u``, ``dt`` s after the previous one."""
        if self.y is None:
            self.y = u
            return
        T = self.time_constant
        g = -expm1(-dt / T) / dt if dt > 0.0 else 1.0 / T
        self.rate = g * (u - self.y)
        self.y += self.rate * dt
