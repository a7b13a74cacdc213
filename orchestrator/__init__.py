"""fmpy-based master algorithm for the teleoperation co-simulation.

Modules, one idea each:

* :mod:`.timebase`   - simulation time as an exact integer count of ticks
* :mod:`.build`      - which FMUs the project builds, and building them when stale
* :mod:`.packaging`  - packaging one FMU (runs in a subprocess)
* :mod:`.scenario`   - the system structure read and validated from a scenario file
* :mod:`.slave`      - one FMU instance behind checked, preallocated FMI calls
* :mod:`.algorithm`  - the master algorithm: coupling order, variable step, stepping
* :mod:`.observers`  - what is recorded during a run (time series, progress bar)
* :mod:`.metrics`, :mod:`.figures`, :mod:`.report` - what a run writes under results/
* :mod:`.cli`        - the ``python -m orchestrator`` commands
"""
