"""FMU ``TwoLinkArm``: the 2-link arm of :mod:`teleopmodels.arm`, RK4 inside ``doStep``."""
from math import isfinite

from teleopmodels.arm import ArmParams, rk4_step
from teleopmodels.fmi import FmuFace, attribute_name
from teleopmodels.kinds import ArmAcceleration, Uncertainty, checked

_DEFAULT = ArmParams()


class TwoLinkArm(FmuFace):
    """Planar 2-link arm ``M q'' + C q' + G + F_fric = tau + J^T F``; no direct feedthrough."""

    author = "teleop-cosim"
    description = "2-DOF planar arm with friction and time-varying model uncertainty (RK4)"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        p = _DEFAULT
        self.parameter("m1", p.m1, "kg", "mass of link 1")
        self.parameter("m2", p.m2, "kg", "mass of link 2")
        self.parameter("l1", p.l1, "m", "length of link 1")
        self.parameter("l2", p.l2, "m", "length of link 2")
        self.parameter("g", p.g, "m/s2", "gravity, along -y")
        for i in (1, 2):
            self.parameter(f"fv[{i}]", p.fv[i - 1], "N.m.s/rad", f"viscous friction, joint {i}")
        for i in (1, 2):
            self.parameter(f"fc[{i}]", p.fc[i - 1], "N.m", f"Coulomb friction, joint {i}")
        self.option("uncertainty", p.uncertainty)
        for name, unit, what in (("aM", None, "amplitude of the M term"), ("wM", "rad/s", "frequency of the M term"),
                                 ("aC", None, "amplitude of the C term"), ("wC", "rad/s", "frequency of the C term"),
                                 ("aG", None, "amplitude of the G term"), ("wG", "rad/s", "frequency of the G term")):
            self.parameter(name, getattr(p, name), unit, what)
        for i in range(1, 6):
            self.parameter(f"z_nom[{i}]", p.z_nom[i - 1], None, f"nominal z{i} used by the uncertainty terms")
        for i in (1, 2):
            self.parameter(f"q0[{i}]", 0.0, "rad", f"initial position, joint {i}")
        for i in (1, 2):
            self.parameter(f"dq0[{i}]", 0.0, "rad/s", f"initial velocity, joint {i}")
        self.parameter("substeps", 1, None, "RK4 substeps per communication step")
        self.option("ddq_mode", ArmAcceleration.END_OF_STEP)
        for i in (1, 2):
            self.input(f"tau[{i}]", 0.0, "N.m", f"joint torque, joint {i}")
        for i in (1, 2):
            self.input(f"F[{i}]", 0.0, "N", f"Cartesian tip force, {'xy'[i - 1]} (applied as +J^T F)")
        for i in (1, 2):
            self.output(f"q[{i}]", "rad", f"joint position {i}")
        for i in (1, 2):
            self.output(f"dq[{i}]", "rad/s", f"joint velocity {i}")
        for i in (1, 2):
            self.output(f"ddq[{i}]", "rad/s2",
                        f"joint acceleration {i} over the last step, as ddq_mode says (0 at the start)")
        self._params = p
        self._z = p.z_true

    def initialize(self) -> None:
        for name in ("m1", "m2", "l1", "l2"):
            self.require(name, getattr(self, name) > 0.0, "positive")
        for name in ("fv[1]", "fv[2]", "fc[1]", "fc[2]"):
            self.require(name, getattr(self, attribute_name(name)) >= 0.0, "0 or more")
        self.require("substeps", self.substeps >= 1, "1 or more")
        self._params = ArmParams(
            m1=self.m1, m2=self.m2, l1=self.l1, l2=self.l2, g=self.g,
            fv=(self.fv_1, self.fv_2), fc=(self.fc_1, self.fc_2),
            uncertainty=checked(Uncertainty, self.uncertainty, "uncertainty"),
            aM=self.aM, wM=self.wM, aC=self.aC, wC=self.wC, aG=self.aG, wG=self.wG,
            z_nom=tuple(self.vector("z_nom", 5)))
        self._average = checked(ArmAcceleration, self.ddq_mode, "ddq_mode") == ArmAcceleration.STEP_AVERAGE
        self._z = self._params.z_true
        # ddq is the acceleration over the last step, so 0 before the first one (the
        # history convention for t <= 0): the outputs depend on no input, also in
        # initialization mode, as ModelStructure declares, and every importer's
        # initialization gives the same values whatever order it propagates them in.
        self._publish((self.q0_1, self.q0_2), (self.dq0_1, self.dq0_2), (0.0, 0.0))

    def _publish(self, q, dq, ddq) -> None:
        self.q_1, self.q_2 = q
        self.dq_1, self.dq_2 = dq
        self.ddq_1, self.ddq_2 = ddq

    def do_step(self, current_time: float, step_size: float) -> bool:
        dq0 = (self.dq_1, self.dq_2)
        q, dq, ddq = rk4_step(self._params, self._z, current_time, step_size,
                              (self.q_1, self.q_2), dq0,
                              (self.tau_1, self.tau_2), (self.F_1, self.F_2), self.substeps)
        if self._average:
            ddq = ((dq[0] - dq0[0]) / step_size, (dq[1] - dq0[1]) / step_size)
        if not all(map(isfinite, q + dq + ddq)):
            # a diverged arm: fail the step (fmi2Error) rather than feed NaN onwards
            raise FloatingPointError(f"state not finite after t = {current_time + step_size:.9g} s: q={q}, dq={dq}")
        self._publish(q, dq, ddq)
        return True
