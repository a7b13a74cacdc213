"""fmpy-based master algorithm for the teleoperation co-simulation.

What is connected, how it is stepped, what is recorded, each in its own place:

* :mod:`.scenario`   - the system structure read and validated from a scenario file
* :mod:`.build`      - which FMUs the project builds, and building them when stale
* :mod:`.cache`      - the per-user folder they are built into
* :mod:`.bundled`    - the scenarios and studies that ship with the package
* :mod:`.packaging`  - packaging one FMU (runs in a subprocess)
* :mod:`.slave`      - one FMU instance behind checked, preallocated FMI calls
* :mod:`.layout`     - the value vector: which outputs are read, where they live
* :mod:`.execution`  - a system's instances alive and bound to the value vector
* :mod:`.coupling`   - the coupling schemes (``gauss-seidel``, ``jacobi``), a registry
* :mod:`.algorithm`  - the master algorithm: initialization, variable step, stepping
* :mod:`.observers`  - what watches a run: the recorder, progress (the protocol)
* :mod:`.writers`    - result formats (``csv``, ``parquet``, ``mat``), a registry
* :mod:`.analysis`   - the declared analysis and its teleoperation preset: metrics, figures, the comparison table, the summary
* :mod:`.provenance` - run.json: what produced a run and how it ended
* :mod:`.files`      - atomic file writing
* :mod:`.runner`     - one run of a scenario into its results folder
* :mod:`.study`      - a comparison study: one base scenario, many variants
* :mod:`.ssp`, :mod:`.container` - the system for other tools (SSP, fmucontainer)
* :mod:`.cli`        - the ``teleop-cosim`` (``python -m orchestrator``) commands

Time is the integer tick count of :mod:`teleopmodels.timebase`, shared with the FMUs.

The Python API (docs/python-api.md): :func:`run`, :func:`compare` and :func:`cluster` (:mod:`.api`), the
:class:`Result` of a run, and :class:`Simulation` (:mod:`.stepwise`), a system stepped
from Python.
"""
from .api import Result, cluster, compare, run
from .stepwise import Simulation

__all__ = ["Result", "Simulation", "cluster", "compare", "run"]
