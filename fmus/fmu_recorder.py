"""FMU ``Recorder``: writes its inputs, exactly, to a CSV file.

For hosts whose own logging rounds (the ``ecos`` host prints 6 decimals): at the
start of every ``doStep(t, h)`` the recorder keeps ``t`` and its inputs as set (the
values at ``t`` that the host delivered), and ``fmi2Terminate`` writes them to
``file`` (a relative path below the host's working directory: an absolute path or
``..`` is refused at initialization), one row per step, each number in shortest
round-trip form. The rows are part of the FMU state, so a rollback
rolls the recording back too. No outputs.
"""
import os
import tempfile

from teleopmodels.fmi import FmuFace

CHANNELS = 16


class Recorder(FmuFace):
    """Records ``x[1..16]`` at the start of every step; writes ``file`` on terminate."""

    author = "teleop-cosim"
    description = "Records its 16 inputs at every communication point to a CSV file, in full precision"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.parameter("file", "recording.csv", None, "CSV file written on terminate (relative to the host's working directory)")
        for i in range(1, CHANNELS + 1):
            self.input(f"x[{i}]", 0.0, None, f"recorded signal {i}")
        self._rows: list = []
        self._read = self.vector_reader("x", CHANNELS)

    def initialize(self) -> None:
        parts = self.file.replace("\\", "/").split("/")
        if not self.file or os.path.isabs(self.file) or ".." in parts:
            raise ValueError(f"file must be a relative path below the working directory, without '..': got {self.file!r}")
        self._rows = []

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._rows.append((current_time, *self._read()))
        return True

    def terminate(self) -> None:
        path = os.path.abspath(self.file)
        fd, tmp = tempfile.mkstemp(prefix=".recording.", dir=os.path.dirname(path))
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # an ordinary file, not mkstemp's 0600
        with os.fdopen(fd, "w") as f:
            f.write(",".join(["time"] + [f"x[{i}]" for i in range(1, CHANNELS + 1)]) + "\n")
            f.writelines(",".join(map(repr, row)) + "\n" for row in self._rows)
        os.replace(tmp, path)
