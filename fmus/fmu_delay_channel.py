"""FMU ``DelayChannel``: ``y(t) = u(t - d(t))`` over a time-varying network delay."""
from teleopmodels.delay import DELAY_SUM_OF_SINES, DelayModel, SampleHistory
from teleopmodels.fmi import FmuFace

WIDTH = 6
_DEFAULT = DelayModel()


class DelayChannel(FmuFace):
    """Delays a 6-vector (q, q', q'' of a 2-DOF arm) by the delay model's d(t).

    The input is sampled at every communication point (at the start of each step)
    and the output interpolated linearly between samples; before ``t - d(t)``
    reaches the first sample the output is ``y0``. No direct feedthrough: a delay
    shorter than the communication step outputs the newest sample.
    """

    author = "teleop-cosim"
    description = "Time-varying delay channel for 6 signals (constant or sum-of-sines delay)"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        m = _DEFAULT
        self.parameter("delay_kind", DELAY_SUM_OF_SINES, None, "0 constant d0; 1 d0 + sum a_i sin(w_i t)")
        self.parameter("d0", m.d0, "s", "constant part of the delay")
        for i in (1, 2, 3):
            self.parameter(f"a[{i}]", m.a[i - 1], "s", f"amplitude of sine {i}")
        for i in (1, 2, 3):
            self.parameter(f"w[{i}]", m.w[i - 1], "rad/s", f"angular frequency of sine {i}")
        for i in range(1, WIDTH + 1):
            self.parameter(f"y0[{i}]", 0.0, None, f"output {i} before the first sample arrives")
        for i in range(1, WIDTH + 1):
            self.input(f"u[{i}]", 0.0, None, f"sent signal {i}")
        for i in range(1, WIDTH + 1):
            self.output(f"y[{i}]", None, f"received signal {i}, u[{i}](t - delay)")
        self.output("delay", "s", "d(t): age of the sample being output")
        self.output("delay_rate", None, "d'(t)")
        self.output("delay_accel", "1/s", "d''(t)")
        self.output("next_event_time", "s", "next time event of the channel (inf: none)", discrete=True)
        self.next_event_time = float("inf")
        self._model = m
        self._history = SampleHistory()
        self._read_u = self.vector_reader("u", WIDTH)
        self._write_y = self.vector_writer("y", WIDTH)

    def initialize(self) -> None:
        self._model = DelayModel(self.delay_kind, self.d0, tuple(self.vector("a", 3)), tuple(self.vector("w", 3)))
        self._horizon = self._model.upper_bound()
        self._history = SampleHistory()
        self._trim_at = 4096
        self._sample(self.start_time)
        self._publish(self.start_time)

    def _sample(self, t: float) -> None:
        history = self._history
        history.append(t, self._read_u())
        if len(history.times) > self._trim_at:  # amortised: forget what no delay can reach
            history.forget_before(t - self._horizon)
            self._trim_at = max(4096, 2 * len(history.times))

    def _publish(self, t: float) -> None:
        d, dd, ddd = self._model.derivatives(t)
        y = self._history.at(t - d)
        self._write_y(self.vector("y0", WIDTH) if y is None else y)
        self.delay, self.delay_rate, self.delay_accel = d, dd, ddd

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._sample(current_time)
        self._publish(current_time + step_size)
        return True
