"""FMU ``ThreeJointPdController``: PD+damping with gravity compensation for a 3-link arm."""
from teleopmodels.chain import gravity
from teleopmodels.fmi import FmuFace
from teleopmodels.pd import joint_pd

N = 3


class ThreeJointPdController(FmuFace):
    """``tau = G0(q) - K (q - qr) - D (q' - qr') - B q'`` per joint, ``G0`` the gravity of a
    nominal chain (its coefficients ``c_nom[k]``, :func:`teleopmodels.chain.gravity`);
    direct feedthrough: evaluated at the end of every step from the inputs set for it."""

    FEEDTHROUGH = True
    author = "teleop-cosim"
    description = "PD+damping teleoperation controller for three joints, with gravity compensation"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        for name, unit, what, value in (("K", "N.m/rad", "stiffness", 30.0), ("D", "N.m.s/rad", "relative damping", 3.0),
                                        ("B", "N.m.s/rad", "damping", 8.0)):
            for i in range(1, N + 1):
                self.parameter(f"{name}[{i}]", value, unit, f"{what}, joint {i}")
        for i, c in enumerate((2.5, 1.1, 0.3), start=1):
            self.parameter(f"c_nom[{i}]", c, "kg.m", f"nominal gravity coefficient of link {i} (l_k times the mass beyond)")
        self.parameter("g", 9.8, "m/s2", "gravity of the nominal model")
        for name, unit, what in (("q", "rad", "local joint position"), ("dq", "rad/s", "local joint velocity"),
                                 ("qr", "rad", "remote joint position, delayed"),
                                 ("dqr", "rad/s", "remote joint velocity, delayed")):
            for i in range(1, N + 1):
                self.input(f"{name}[{i}]", 0.0, unit, f"{what}, joint {i}")
        for name, unit, what in (("tau", "N.m", "control torque"), ("e", "rad", "synchronization error q - qr")):
            for i in range(1, N + 1):
                self.output(f"{name}[{i}]", unit, f"{what}, joint {i}")
        # fast accessors, each an attribute of its own (the FMU state leaves functions out)
        self._read_q, self._read_dq, self._read_qr, self._read_dqr = (self.vector_reader(n, N)
                                                                      for n in ("q", "dq", "qr", "dqr"))
        self._write_tau, self._write_e = self.vector_writer("tau", N), self.vector_writer("e", N)

    def initialize(self) -> None:
        v = self.vector
        for name in ("K", "D", "B"):
            for i in range(1, N + 1):
                self.require(f"{name}[{i}]", v(name, N)[i - 1] >= 0.0, "0 or more")
        self._gains = tuple(tuple(v(name, N)) for name in ("K", "D", "B"))
        self._c = tuple(v("c_nom", N))
        self._evaluate()

    def _evaluate(self) -> None:
        q = self._read_q()
        tau, e = joint_pd(*self._gains, gravity(self._c, self.g, q), q, self._read_dq(), self._read_qr(),
                          self._read_dqr())
        self._write_tau(tau)
        self._write_e(e)

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._evaluate()  # from the inputs set for the step's end (FEEDTHROUGH)
        return True
