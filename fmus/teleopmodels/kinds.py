"""The enumerations behind the FMUs' Integer parameters, defined once.

Each kind is an :class:`~enum.IntEnum`: the FMU parameter holds its integer value,
the models compare against the members by name, and :func:`checked` turns a value
into a member or raises an error that lists every valid value by name. The FMU's
parameter descriptions are made from the same members (:func:`described`).
"""
from __future__ import annotations

from enum import IntEnum
from typing import Type, TypeVar


class ChannelMode(IntEnum):
    """How the channel carries its signal."""

    CONTINUOUS = 0  #: y(t) = u(t - d(t)), interpolated between samples
    PACKET = 1      #: packets sent every send_period, each with its own delay


class DelayKind(IntEnum):
    """The base delay."""

    CONSTANT = 0      #: d0
    SUM_OF_SINES = 1  #: d0 + sum a_i sin(w_i t)
    TRACE = 2         #: replayed from a trace (packet mode)


class JitterKind(IntEnum):
    """The random extra delay of a packet (:class:`teleopmodels.network.Jitter`)."""

    NONE = 0
    UNIFORM = 1
    NORMAL = 2   #: truncated at 0
    GAMMA = 3
    PARETO = 4   #: Lomax (Pareto II)


class LossKind(IntEnum):
    """Packet loss (:class:`teleopmodels.network.Loss`)."""

    NONE = 0
    BERNOULLI = 1
    GILBERT_ELLIOTT = 2


class ArmAcceleration(IntEnum):
    """What the TwoLinkArm publishes as ``ddq`` after ``doStep(t, h)``."""

    END_OF_STEP = 0   #: q'' at t + h with the inputs held (the default)
    STEP_AVERAGE = 1  #: (q'(t + h) - q'(t)) / h


class ReceivedAcceleration(IntEnum):
    """The remote acceleration a sliding-mode controller feeds forward (eq. (15))."""

    INPUT = 0          #: the ddqr input as received (the default)
    LOW_PASS = 1       #: ddqr through a first-order low-pass
    FROM_VELOCITY = 2  #: the filtered derivative of the received velocity dqr
    ZERO = 3           #: none


class WaveSide(IntEnum):
    """Which end of the channel a wave-variable controller is."""

    MASTER = 0  #: velocity in, effort out: the channel as an impedance to the master
    SLAVE = 1   #: effort in, velocity commanded to the slave's local controller


class WaveTreatment(IntEnum):
    """What a wave-variable controller does to the wave it receives (:mod:`teleopmodels.wave`)."""

    NONE = 0        #: the wave as received
    DELAY_GAIN = 1  #: scaled by sqrt(1 - d') (Lozano, Chopra, Spong 2002)
    TDPA = 2        #: limited by the time-domain passivity observer and controller


K = TypeVar("K", bound=IntEnum)


def _label(member: IntEnum) -> str:
    return member.name.lower().replace("_", " ")


def described(kind: Type[IntEnum]) -> str:
    """``0 constant; 1 sum of sines; ...``: the values of ``kind`` for a description."""
    return "; ".join(f"{m.value} {_label(m)}" for m in kind)


def checked(kind: Type[K], value: int, parameter: str) -> K:
    """``value`` as a member of ``kind``; a ValueError naming ``parameter`` and every
    valid value otherwise."""
    try:
        return kind(value)
    except ValueError:
        raise ValueError(f"{parameter} must be one of {described(kind)}; got {value!r}") from None
