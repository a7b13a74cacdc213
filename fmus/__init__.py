"""The FMU sources, installed as the package ``teleop_fmus``: one pythonfmu script per
model (``fmu_*.py``, over the plain functions of :mod:`teleopmodels`) and the C models
in ``c/`` (``name.c`` with its model description ``name.xml``). Nothing here is
imported at run time; :mod:`orchestrator.build` builds the FMUs from these files."""
