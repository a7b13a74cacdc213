"""FMU ``Operator``: the human force on the master tip as rectangular pulses."""
from teleopmodels.fmi import FmuFace, snap_to_event
from teleopmodels.operator import PAPER_PULSES, Pulse, next_edge, pulse_force

SLOTS = 8


class Operator(FmuFace):
    """Up to 8 pulses ``[start, end)`` with force ``(Fx, Fy)``; a slot with end <= start
    is unused. Announces its next edge as ``next_event_time``. No inputs."""

    author = "teleop-cosim"
    description = "Human operator force as a schedule of rectangular pulses"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        slots = list(PAPER_PULSES) + [Pulse(0.0, 0.0, 0.0, 0.0)] * (SLOTS - len(PAPER_PULSES))
        for i, p in enumerate(slots, start=1):
            self.parameter(f"start[{i}]", p.start, "s", f"start of pulse {i}")
            self.parameter(f"end[{i}]", p.end, "s", f"end of pulse {i} (excluded)")
            self.parameter(f"Fx[{i}]", p.fx, "N", f"x force of pulse {i}")
            self.parameter(f"Fy[{i}]", p.fy, "N", f"y force of pulse {i}")
        for i in (1, 2):
            self.output(f"F[{i}]", "N", f"operator force on the master tip, {'xy'[i - 1]}", discrete=True)
        self.output("next_event_time", "s", "next pulse edge (inf: none)", discrete=True)
        self._pulses = tuple(slots)

    def initialize(self) -> None:
        v = self.vector
        self._pulses = tuple(Pulse(*p) for p in zip(v("start", SLOTS), v("end", SLOTS), v("Fx", SLOTS), v("Fy", SLOTS)))
        self._publish(self.start_time)

    def _publish(self, t: float) -> None:
        self.F_1, self.F_2 = pulse_force(self._pulses, t)
        self.next_event_time = next_edge(self._pulses, t)

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._publish(snap_to_event(current_time + step_size, self.next_event_time))
        return True
