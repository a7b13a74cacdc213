"""Operator: pulses switch exactly at their edges, and the edges are announced."""
from __future__ import annotations

from math import inf

from conftest import Single
from teleopmodels.operator import PAPER_PULSES, next_edge, pulse_force


def test_pulse_schedule_is_right_continuous():
    assert pulse_force(PAPER_PULSES, 9.999999999) == (0.0, 0.0)
    assert pulse_force(PAPER_PULSES, 10.0) == (0.0, 30.0)
    assert pulse_force(PAPER_PULSES, 11.999999999) == (0.0, 30.0)
    assert pulse_force(PAPER_PULSES, 12.0) == (0.0, 0.0)
    assert pulse_force(PAPER_PULSES, 20.0) == (0.0, 40.0)
    assert [next_edge(PAPER_PULSES, t) for t in (0.0, 10.0, 11.5, 12.0, 21.0, 22.0)] == [10.0, 12.0, 12.0, 20.0, 22.0, inf]


def test_fmu_switches_on_the_edge_it_announced(fmus):
    op = Single(fmus["Operator"], {"start[3]": 1.0, "end[3]": 1.3, "Fx[3]": -5.0})
    op.start()
    assert op.get("F[1]", "F[2]", "next_event_time") == [0.0, 0.0, 1.0]
    # step onto the edge from a time for which t + h is not exactly 1.0 in floating point
    op.step_to(0.7)
    op.step_to(0.7 + 0.1 + 0.2)  # 0.9999999999999999: within EVENT_SNAP of the edge
    assert op.get("F[1]", "next_event_time") == [-5.0, 1.3]
    op.step_to(1.2999)
    assert op.get("F[1]") == [-5.0]
    op.step_to(1.3)
    assert op.get("F[1]", "next_event_time") == [0.0, 10.0]
    op.close()
