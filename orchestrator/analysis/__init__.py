"""The analysis of a teleoperation run: what its numbers and pictures say.

* :mod:`.metrics`    - synchronization and torque metrics, accumulated at every
  communication point while the run goes (``metrics.json``);
* :mod:`.figures`    - the paper's figures 2-9 from the recorded rows;
* :mod:`.comparison` - a study's table and overlay figures (the paper's 10-13);
* :mod:`.summary`    - the table printed at the end of a run.
"""
