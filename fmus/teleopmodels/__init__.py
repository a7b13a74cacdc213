"""Plain, importable physics and control laws of the teleoperation co-simulation.

Every FMU in ``fmus/`` is a thin FMI face over the functions of this package, and
the tests call the same functions. All quantities are SI: rad, rad/s, rad/s^2, N m,
N, s. Vectors of the 2-DOF arm are plain tuples of floats (joint 1 first): at this
size plain floats are several times faster than numpy, which matters because every
function here runs once per communication step.
"""
