"""FMU ``ThreeLinkArm``: the planar 3-link arm of :mod:`teleopmodels.chain`, RK4 inside ``doStep``."""
from math import isfinite

from teleopmodels.chain import ChainParams, rk4_step, tip
from teleopmodels.fmi import FmuFace

#: Links; the dynamics take any number, the FMU's interface is fixed at three.
N = 3
_MASSES, _LENGTHS = (2.0, 1.5, 0.8), (0.6, 0.5, 0.35)


class ThreeLinkArm(FmuFace):
    """Planar 3-link arm ``M q'' + h + G + F_fric = tau + J^T F``; no direct feedthrough."""

    author = "teleop-cosim"
    description = "3-DOF planar arm in a vertical plane, point masses at the link ends, with friction (RK4)"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        for i in range(1, N + 1):
            self.parameter(f"m[{i}]", _MASSES[i - 1], "kg", f"point mass at the far end of link {i}")
        for i in range(1, N + 1):
            self.parameter(f"l[{i}]", _LENGTHS[i - 1], "m", f"length of link {i}")
        self.parameter("g", 9.8, "m/s2", "gravity, along -y")
        for name, unit, what, value in (("fv", "N.m.s/rad", "viscous", 0.3), ("fc", "N.m", "Coulomb", 0.0)):
            for i in range(1, N + 1):
                self.parameter(f"{name}[{i}]", value, unit, f"{what} friction, joint {i}")
        for name, unit, what in (("q0", "rad", "position"), ("dq0", "rad/s", "velocity")):
            for i in range(1, N + 1):
                self.parameter(f"{name}[{i}]", 0.0, unit, f"initial {what}, joint {i}")
        self.parameter("substeps", 1, None, "RK4 substeps per communication step")
        for i in range(1, N + 1):
            self.input(f"tau[{i}]", 0.0, "N.m", f"joint torque, joint {i}")
        for i in (1, 2):
            self.input(f"F[{i}]", 0.0, "N", f"Cartesian tip force, {'xy'[i - 1]} (applied as +J^T F)")
        for name, unit, what in (("q", "rad", "joint position"), ("dq", "rad/s", "joint velocity")):
            for i in range(1, N + 1):
                self.output(f"{name}[{i}]", unit, f"{what} {i}")
        for i in (1, 2):
            self.output(f"x[{i}]", "m", f"tip position, {'xy'[i - 1]}")
        # fast accessors, each an attribute of its own (the FMU state leaves functions out)
        self._read_q, self._read_dq, self._read_tau = (self.vector_reader(n, N) for n in ("q", "dq", "tau"))
        self._write_q, self._write_dq = self.vector_writer("q", N), self.vector_writer("dq", N)
        self._read_force, self._write_tip = self.vector_reader("F", 2), self.vector_writer("x", 2)

    def initialize(self) -> None:
        v = self.vector
        for i in range(1, N + 1):
            for name, what in (("m", "positive"), ("l", "positive")):
                self.require(f"{name}[{i}]", v(name, N)[i - 1] > 0.0, what)
            for name in ("fv", "fc"):
                self.require(f"{name}[{i}]", v(name, N)[i - 1] >= 0.0, "0 or more")
        self.require("substeps", self.substeps >= 1, "1 or more")
        self._params = ChainParams(tuple(v("m", N)), tuple(v("l", N)), self.g, tuple(v("fv", N)), tuple(v("fc", N)))
        self._publish(tuple(v("q0", N)), tuple(v("dq0", N)))

    def _publish(self, q, dq) -> None:
        self._write_q(q)
        self._write_dq(dq)
        self._write_tip(tip(self._params.lengths, q))

    def do_step(self, current_time: float, step_size: float) -> bool:
        q, dq = rk4_step(self._params, step_size, self._read_q(), self._read_dq(), self._read_tau(),
                         self._read_force(), self.substeps)
        if not all(map(isfinite, q + dq)):
            # a diverged arm: fail the step (fmi2Error) rather than feed NaN onwards
            raise FloatingPointError(f"state not finite after t = {current_time + step_size:.9g} s: q={q}, dq={dq}")
        self._publish(q, dq)
        return True
