"""FMU ``Environment``: the force of the environment on the slave tip."""
from teleopmodels.environment import Wall, wall_force
from teleopmodels.fmi import FmuFace

_DEFAULT = Wall()


class Environment(FmuFace):
    """Free space (zero force) unless ``wall`` is on: then a spring-damper wall on the
    half-plane ``n . x >= c``. Direct feedthrough of the slave's joint state."""

    FEEDTHROUGH = True
    author = "teleop-cosim"
    description = "Slave environment: free space or a spring-damper wall"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        w = _DEFAULT
        self.parameter("wall", w.enabled, None, "false: free space; true: spring-damper wall")
        for i in (1, 2):
            self.parameter(f"n[{i}]", w.n[i - 1], None, f"wall normal (into the wall), {'xy'[i - 1]}")
        self.parameter("c", w.c, "m", "wall plane offset: n . x = c")
        self.parameter("k", w.k, "N/m", "wall stiffness")
        self.parameter("b", w.b, "N.s/m", "wall damping")
        self.parameter("l1", 0.87, "m", "slave link 1 length")
        self.parameter("l2", 0.76, "m", "slave link 2 length")
        for i in (1, 2):
            self.input(f"q[{i}]", 0.0, "rad", f"slave joint position {i}")
        for i in (1, 2):
            self.input(f"dq[{i}]", 0.0, "rad/s", f"slave joint velocity {i}")
        for i in (1, 2):
            self.output(f"F[{i}]", "N", f"force on the slave tip, {'xy'[i - 1]} (applied as +J^T F)")
        self._wall = w

    def initialize(self) -> None:
        self.require("k", self.k >= 0.0, "0 or more")
        self.require("b", self.b >= 0.0, "0 or more")
        for name in ("l1", "l2"):
            self.require(name, getattr(self, name) > 0.0, "positive")
        self._wall = Wall(bool(self.wall), (self.n_1, self.n_2), self.c, self.k, self.b)
        self._publish()

    def _publish(self) -> None:
        self.F_1, self.F_2 = wall_force(self._wall, self.l1, self.l2, (self.q_1, self.q_2), (self.dq_1, self.dq_2))

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._publish()
        return True
