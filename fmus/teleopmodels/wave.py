"""Wave-variable (scattering) teleoperation in joint space, joint by joint.

Sources: Anderson and Spong, "Bilateral control of teleoperators with time delay",
IEEE Trans. Automatic Control, 1989 (the scattering transform); Niemeyer and Slotine,
"Stable adaptive teleoperation", IEEE J. Oceanic Engineering, 1991 (wave variables);
Lozano, Chopra and Spong, "Passivation of force reflecting bilateral teleoperators with
time varying delay", Mechatronics'02, 2002 (the gain for a varying delay); Hannaford and
Ryu, "Time-domain passivity control of haptic interfaces", IEEE Trans. Robotics and
Automation, 2002, and Ryu and Preusche, "Stable bilateral control of teleoperators under
time-varying communication delay: time domain passivity approach", ICRA 2007 (the
observer and controller of :class:`EnergyLimiter`).

Conventions. At a port of the channel with flow ``x'`` (rad/s) and effort ``F`` (N m,
the effort the side applies to the channel), with wave impedance ``b`` (N m s/rad):
``u = (b x' + F) / sqrt(2b)`` travels from master to slave, ``v = (b x' - F) / sqrt(2b)``
back, and the power into the channel at the port is ``F x' = (u^2 - v^2) / 2`` (W). The
channel only delays waves, so with a constant delay it stores what is in flight and is
passive whatever the delay.

* Master side (:func:`master_port`): the operator moves the master, the channel is an
  impedance. From the master's ``q'`` and the wave ``v`` received: ``F = b q' - sqrt(2b) v``,
  ``u = sqrt(2b) q' - v``; the master feels ``-F``.
* Slave side (:func:`slave_port`): the channel commands a velocity
  ``qd' = (sqrt(2b) u - F) / b`` from the wave ``u`` received and the effort ``F`` of the
  slave's local controller, a PD on the commanded motion ``F = Kp (qd - q) + Kv (qd' - q')``
  (``qd`` the integral of ``qd'``); solved together,
  ``F = b (Kp (qd - q) + Kv (sqrt(2/b) u - q')) / (b + Kv)``, and ``v = u - sqrt(2/b) F``.

With a varying delay the received wave ``w(t - d(t))`` carries ``1 / (1 - d')`` times the
power that was sent, so the channel generates energy while the delay grows; Lozano,
Chopra and Spong scale it by ``sqrt(1 - d')`` (:func:`delay_gain`), which makes the
energy out equal the energy in.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import sqrt


def master_port(b: float, dq: float, v: float) -> tuple[float, float]:
    """``(F, u)``: the effort the master applies to the channel (the master feels ``-F``)
    and the wave it sends, from its velocity ``dq`` and the wave ``v`` received."""
    return b * dq - sqrt(2.0 * b) * v, sqrt(2.0 * b) * dq - v


def slave_port(b: float, kp: float, kv: float, e_d: float, dq: float, u: float) -> tuple[float, float, float]:
    """``(F, dqd, v)``: the local controller's effort on the slave, the velocity the
    channel commands and the wave sent back, from the wave ``u`` received, the slave's
    velocity ``dq`` and ``e_d = qd - q`` (rad), the commanded position's lead."""
    f = b * (kp * e_d + kv * (sqrt(2.0 / b) * u - dq)) / (b + kv)
    return f, (sqrt(2.0 * b) * u - f) / b, u - sqrt(2.0 / b) * f


def delay_gain(delay_rate: float) -> float:
    """Lozano, Chopra and Spong's gain ``sqrt(1 - d')`` on the received wave; 0 when
    ``d' >= 1`` (a delay that grows as fast as time: nothing new arrives)."""
    return sqrt(1.0 - delay_rate) if delay_rate < 1.0 else 0.0


def wave_power(sent: tuple[float, float], received: tuple[float, float]) -> float:
    """Power (W) into the channel at a port: ``(|sent|^2 - |received|^2) / 2``."""
    return 0.5 * (sent[0] * sent[0] + sent[1] * sent[1] - received[0] * received[0] - received[1] * received[1])


@dataclass
class EnergyLimiter:
    """Time-domain passivity observer and controller of one direction of the channel,
    at its receiving end, in the wave domain.

    The sender counts the energy of the waves it sends, ``E_sent`` (J), and sends the count
    beside them; the receiver gets it delayed, ``E_in``. The observer is
    ``E_in - E_out``, ``E_out`` the energy of the waves the receiver has let out of the
    channel. Before it lets the wave ``w`` out over the next ``h`` s it books
    ``h |w|^2 / 2``; when that would exceed the energy available it scales ``w`` down to
    what is left (nothing when none is): the controller is a variable damper that
    dissipates what the varying delay would have generated. Each sample is booked with
    the length of the step that led to it (Hannaford and Ryu's discrete form): exact at a
    fixed step. ``dissipated`` (J) is the energy the limiter removed."""

    out: float = 0.0
    dissipated: float = 0.0

    def book(self, w: tuple[float, float], h: float) -> None:
        """Count the wave ``w`` let out over ``h`` s, unchanged (the observer alone)."""
        self.out += 0.5 * h * (w[0] * w[0] + w[1] * w[1])

    def limit(self, w: tuple[float, float], energy_in: float, h: float) -> tuple[float, float]:
        """The wave to let out over ``h`` s, given the wave received and ``E_in``."""
        wanted = 0.5 * h * (w[0] * w[0] + w[1] * w[1])
        available = energy_in - self.out
        if available <= 0.0:
            scale = 0.0
        elif wanted > available:
            scale = sqrt(available / wanted)
        else:
            scale = 1.0
        used = (w[0] * scale, w[1] * scale)
        self.out += wanted * scale * scale
        self.dissipated += wanted * (1.0 - scale * scale)
        return used
