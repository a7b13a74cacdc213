"""The options behind the FMUs' Enumeration parameters, defined once.

Each option is an :class:`Option` (an :class:`~enum.IntEnum` whose members carry a
description). The FMU declares the parameter as an FMI 2.0 Enumeration of that type
(:meth:`teleopmodels.fmi.FmuFace.option`): the model description's
``TypeDefinitions`` list each member as an item named :attr:`Option.item` (the member's
name in lower case, what a scenario writes: ``"jitter_kind": "gamma"``) with its
integer value and description. The host sets the value as an Integer (FMI 2.0), the
models compare against the members, and :func:`checked` turns a value into a member
or raises an error that lists every item.
"""
from __future__ import annotations

from enum import IntEnum
from typing import Type, TypeVar


class Option(IntEnum):
    """An integer-coded option; each member is ``NAME = value, "description"``."""

    def __new__(cls, value: int, description: str = ""):
        member = int.__new__(cls, value)
        member._value_ = value
        member.description = description
        return member

    @property
    def item(self) -> str:
        """The member's name as an item of the FMI enumeration type: ``sum_of_sines``."""
        return self.name.lower()


class ChannelMode(Option):
    """How the channel carries its signal."""

    CONTINUOUS = 0, "y(t) = u(t - d(t)), interpolated between samples"
    PACKET = 1, "packets sent every send_period, each with its own delay"


class DelayKind(Option):
    """The base delay."""

    CONSTANT = 0, "d0"
    SUM_OF_SINES = 1, "d0 + sum a_i sin(w_i t)"
    TRACE = 2, "replayed from a trace (packet mode)"


class JitterKind(Option):
    """The random extra delay of a packet (teleopmodels.network.Jitter)."""

    NONE = 0, "no jitter"
    UNIFORM = 1, "uniform on [0, jitter_scale]"
    NORMAL = 2, "normal of mean jitter_mean and deviation jitter_scale, redrawn until >= 0"
    GAMMA = 3, "gamma of shape jitter_shape and scale jitter_scale"
    PARETO = 4, "Lomax (Pareto II): jitter_scale (U^(-1/jitter_shape) - 1)"


class LossKind(Option):
    """Packet loss (teleopmodels.network.Loss)."""

    NONE = 0, "no loss"
    BERNOULLI = 1, "each packet lost with probability loss_rate"
    GILBERT_ELLIOTT = 2, "bursts: a two-state chain (ge_p, ge_r) losing ge_loss_good or ge_loss_bad"


class Uncertainty(Option):
    """The time-varying model uncertainty of the arm (teleopmodels.arm.effective_z)."""

    NONE = 0, "M, C and G of the true parameters"
    ADDITIVE = 1, "M = M(z_true) + aM sin(wM t) M(z_nom), likewise C and G (MODEL-NOTES default)"
    LITERAL = 2, "M = (1 + aM sin(wM t)) M(z_nom), likewise C and G (the paper's eq. (2) as printed)"


class ArmAcceleration(Option):
    """What the arm publishes as ddq after doStep(t, h)."""

    END_OF_STEP = 0, "q'' at t + h with the inputs held"
    STEP_AVERAGE = 1, "(q'(t + h) - q'(t)) / h"


class ReceivedAcceleration(Option):
    """The remote acceleration a sliding-mode controller feeds forward (eq. (15))."""

    INPUT = 0, "the ddqr input as received"
    LOW_PASS = 1, "ddqr through a first-order low-pass of time constant ddqr_filter"
    FROM_VELOCITY = 2, "the filtered derivative of the received velocity dqr"
    ZERO = 3, "none"


class WaveSide(Option):
    """Which end of the channel a wave-variable controller is."""

    MASTER = 0, "velocity in, effort out: the channel as an impedance to the master"
    SLAVE = 1, "effort in, velocity commanded to the slave's local controller"


class WaveTreatment(Option):
    """What a wave-variable controller does to the wave it receives (teleopmodels.wave)."""

    NONE = 0, "the wave as received"
    DELAY_GAIN = 1, "scaled by sqrt(1 - d') (Lozano, Chopra, Spong 2002)"
    TDPA = 2, "limited by the time-domain passivity observer and controller"


K = TypeVar("K", bound=Option)


def described(kind: Type[Option]) -> str:
    """``0 constant; 1 sum_of_sines; 2 trace``: the items of ``kind`` with their values."""
    return "; ".join(f"{m.value} {m.item}" for m in kind)


def checked(kind: Type[K], value: int, parameter: str) -> K:
    """``value`` as a member of ``kind``; a ValueError naming ``parameter`` and every
    item otherwise."""
    try:
        return kind(value)
    except ValueError:
        raise ValueError(f"{parameter} must be one of {described(kind)}; got {value!r}") from None
