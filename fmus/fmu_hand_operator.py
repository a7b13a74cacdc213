"""FMU ``HandOperator``: the operator's hand, an impedance tracking a reference trajectory."""
from teleopmodels.arm import jacobian, tip_position
from teleopmodels.fmi import FmuFace
from teleopmodels.hand import HandParams, Move, grip_force, hand_step, reference

SLOTS = 4


class HandOperator(FmuFace):
    """A hand of mass ``m`` pulled to its reference by ``k``, ``b`` and holding the master
    tip through the grip ``kg``, ``bg`` (``teleopmodels.hand``); the reference makes up to
    4 minimum-jerk moves from the master's initial tip. While ``drag`` is true the
    reference is ``x_drag`` instead, at rest (a person's pointer in a live console).
    Direct feedthrough of the master's joint state (the grip force depends on where
    the tip is)."""

    FEEDTHROUGH = True
    author = "teleop-cosim"
    description = "Human operator: hand impedance tracking a reference hand trajectory"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        p = HandParams()
        self.parameter("m", p.m, "kg", "hand mass")
        self.parameter("k", p.k, "N/m", "muscle stiffness to the reference")
        self.parameter("b", p.b, "N.s/m", "muscle damping to the reference")
        self.parameter("kg", p.kg, "N/m", "grip stiffness to the master tip")
        self.parameter("bg", p.bg, "N.s/m", "grip damping to the master tip")
        self.parameter("l1", 0.87, "m", "master link 1 length")
        self.parameter("l2", 0.76, "m", "master link 2 length")
        self.parameter("substeps", 1, None, "RK4 substeps per step")
        self.parameter("moves", 0, None, f"number of reference moves used (0 to {SLOTS})")
        for i in range(1, SLOTS + 1):
            self.parameter(f"move_start[{i}]", 0.0, "s", f"start of move {i}")
            self.parameter(f"move_duration[{i}]", 1.0, "s", f"duration of move {i} (0: a step)")
            self.parameter(f"move_x[{i}]", 0.0, "m", f"target x of move {i}")
            self.parameter(f"move_y[{i}]", 0.0, "m", f"target y of move {i}")
        for i in (1, 2):
            self.input(f"q[{i}]", 0.0, "rad", f"master joint position {i}")
        for i in (1, 2):
            self.input(f"dq[{i}]", 0.0, "rad/s", f"master joint velocity {i}")
        self.input("drag", False, None, "true: the reference is x_drag (a person's pointer), not the moves")
        for i in (1, 2):
            self.input(f"x_drag[{i}]", 0.0, "m", f"the reference while drag is true, {'xy'[i - 1]}")
        for i in (1, 2):
            self.output(f"F[{i}]", "N", f"hand force on the master tip, {'xy'[i - 1]}")
        for i in (1, 2):
            self.output(f"x_hand[{i}]", "m", f"hand position, {'xy'[i - 1]}")
        for i in (1, 2):
            self.output(f"x_ref[{i}]", "m", f"reference hand position, {'xy'[i - 1]}")
        self._p, self._moves, self._x0 = p, (), (0.0, 0.0)
        self._xh, self._vh = (0.0, 0.0), (0.0, 0.0)

    def initialize(self) -> None:
        for name in ("m", "l1", "l2"):
            self.require(name, getattr(self, name) > 0.0, "positive")
        for name in ("k", "b", "kg", "bg"):
            self.require(name, getattr(self, name) >= 0.0, "0 or more")
        self.require("substeps", self.substeps >= 1, "1 or more")
        self.require("moves", 0 <= self.moves <= SLOTS, f"0 to {SLOTS}")
        v = self.vector
        moves = [Move(*m) for m in zip(v("move_start", SLOTS), v("move_duration", SLOTS), v("move_x", SLOTS),
                                       v("move_y", SLOTS))][:self.moves]
        for i, mv in enumerate(moves, start=1):
            self.require(f"move_duration[{i}]", mv.duration >= 0.0, "0 or more")
            if i > 1:
                self.require(f"move_start[{i}]", mv.start >= moves[i - 2].start + moves[i - 2].duration,
                             f"at or after the end of move {i - 1}")
        self._p = HandParams(self.m, self.k, self.b, self.kg, self.bg)
        self._moves = tuple(moves)
        self._x0 = self._tip()[0]
        self._xh, self._vh = self._x0, (0.0, 0.0)
        self._publish(self.start_time)

    def _tip(self):
        q1, q2, dq1, dq2 = self.q_1, self.q_2, self.dq_1, self.dq_2
        j11, j12, j21, j22 = jacobian(self.l1, self.l2, q1, q2)
        return tip_position(self.l1, self.l2, q1, q2), (j11 * dq1 + j12 * dq2, j21 * dq1 + j22 * dq2)

    def _publish(self, t: float) -> None:
        xm, vm = self._tip()
        self.F_1, self.F_2 = grip_force(self._p, self._xh, self._vh, xm, vm)
        self.x_hand_1, self.x_hand_2 = self._xh
        self.x_ref_1, self.x_ref_2 = reference(*self._reference(), t)[0]

    def _reference(self):
        """The moves and their start point the reference follows now: the pointer
        held (no moves from ``x_drag``) while ``drag`` is true."""
        return ((), (self.x_drag_1, self.x_drag_2)) if self.drag else (self._moves, self._x0)

    def do_step(self, current_time: float, step_size: float) -> bool:
        xm, vm = self._tip()
        self._xh, self._vh = hand_step(self._p, *self._reference(), current_time, step_size, self._xh,
                                       self._vh, xm, vm, self.substeps)
        self._publish(current_time + step_size)
        return True
