"""The analysis of a run: what its numbers and pictures say.

* :mod:`.declarations` - what a scenario's ``analysis`` section declares (tracking
  pairs, efforts, states, ports, blocks, contacts), checked against the system;
* :mod:`.metrics`      - the declared metrics, accumulated at every communication
  point while the run goes (with :mod:`.energy` and :mod:`.contact`);
* :mod:`.report`       - how they are written (``metrics.json``, energy.csv, figures);
* :mod:`.teleoperation` - the preset: the teleoperation roles as declarations, in the
  paper's layout and figures (:mod:`.figures`);
* :mod:`.comparison`   - a study's table and overlay figures (the paper's 10-13);
* :mod:`.summary`      - the table printed at the end of a run.
"""
