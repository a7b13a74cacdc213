"""Contact metrics (issue 15): the meter on a contact history whose answers are known,
fed in blocks of any size, and the contact scenario end to end."""
from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SCENARIOS
from orchestrator import build
from orchestrator.analysis.contact import ContactMeter, PortWindows
from orchestrator.analysis.declarations import planar_tip
from orchestrator.runner import run_scenario
from orchestrator.scenario import from_document

L1, L2, C = 0.87, 0.76, -0.8  # the floor y <= 0.8 m: normal (0, -1), c = -0.8


def _history():
    """4 s at 1 ms: contacts on [1, 1.1), [1.2, 1.35), [1.5, 3), [3.5, 3.6) s, 2 mm deep,
    the wall pushing up with 10 N and the operator down with 12 N throughout."""
    k = np.arange(4001)
    t = k / 1000.0
    inside = np.zeros(len(k), bool)
    for a, b in ((1000, 1100), (1200, 1350), (1500, 3000), (3500, 3600)):
        inside[a:b] = True
    pen = np.where(inside, 0.002, -0.001)
    y = -(pen + C)  # pen = n . x - c = -y - c, with the arm straight (q2 = 0)
    qs = np.column_stack((np.arcsin(y / (L1 + L2)), np.zeros(len(k))))
    f_e = np.column_stack((np.zeros(len(k)), np.where(inside, 10.0, 0.0)))
    f_h = np.column_stack((np.zeros(len(k)), np.full(len(k), -12.0)))
    xm = np.column_stack((np.full(len(k), 0.5), y - 0.01))  # the master's tip 1 cm deeper
    return t, planar_tip((L1, L2), qs), f_e, f_h, xm


@pytest.mark.parametrize("block", [4001, 1000, 37, 1])
def test_the_contact_meter_finds_the_bounces_and_the_stable_contact(block):
    meter = ContactMeter((0.0, -1.0), C, [(1.6, 2.9), (0.0, 4.0)])
    t, xs, f_e, f_h, xm = _history()
    for a in range(0, len(t), block):
        meter.add(t[a:a + block], xs[a:a + block], f_e[a:a + block], f_h[a:a + block], xm[a:a + block])
    r = meter.result()
    assert r["first_contact"] == 1.0 and r["stable_contact"] == 1.5
    assert r["time_to_stable_contact"] == pytest.approx(0.5)
    assert r["bounces"] == 2 and r["contact_losses"] == 4
    assert r["peak_contact_force"] == 10.0 and r["peak_penetration"] == pytest.approx(0.002, rel=1e-9)
    w = r["windows"]["1.6-2.9"]
    assert w["mean_operator_force"] == pytest.approx(12.0) and w["mean_contact_force"] == pytest.approx(10.0)
    assert w["force_ratio"] == pytest.approx(10 / 12) and w["rms_force_tracking_error"] == pytest.approx(2.0)
    assert w["contact_fraction"] == pytest.approx(1.0) and w["mean_penetration"] == pytest.approx(0.002, rel=1e-9)
    assert w["mean_master_depth"] == pytest.approx(0.012, rel=1e-9)
    whole = r["windows"]["0-4"]
    # time-weighted (trapezoid) fraction of the 4 s in contact: 0.1 + 0.15 + 1.5 + 0.1 s
    assert whole["contact_fraction"] == pytest.approx(1.85 / 4.0, abs=1e-3)


@pytest.mark.parametrize("block", [2001, 300, 1])
def test_the_port_windows_are_the_time_average_of_the_push_and_the_travel(block):
    # a push ramping to 3-4-5 N (|F| = 5 t) and a master moving 3-4-5 cm per second
    # from (0.5, 0.8) m: means over [0, 2] are 5 and 0.05 m, over [1, 2] 7.5 and 0.075
    t = np.arange(2001) / 1000.0
    f_h = np.column_stack((3.0 * t, -4.0 * t))
    xm = np.column_stack((0.5 + 0.03 * t, 0.8 - 0.04 * t))
    meter = PortWindows([(0.0, 2.0), (1.0, 2.0), (3.0, 4.0)])
    for a in range(0, len(t), block):
        meter.add(t[a:a + block], f_h[a:a + block], xm[a:a + block])
    w = meter.result()
    assert w["0-2"]["mean_effort"] == pytest.approx(5.0, rel=1e-12)
    assert w["0-2"]["mean_travel"] == pytest.approx(0.05, rel=1e-12)
    assert w["1-2"]["mean_effort"] == pytest.approx(7.5, rel=1e-12)
    assert w["1-2"]["mean_travel"] == pytest.approx(0.075, rel=1e-12)
    assert np.isnan(w["3-4"]["mean_effort"])  # no samples: written as null in metrics.json


def test_a_contact_too_short_and_still_going_at_the_end_is_neither_stable_nor_a_bounce():
    meter = ContactMeter((0.0, -1.0), C, [])
    t, xs, f_e, f_h, _ = _history()
    end = 3550  # inside the last contact, 50 ms into it; the stable one came before
    meter.add(t[:end], xs[:end], f_e[:end], f_h[:end])
    r = meter.result()
    assert r["bounces"] == 2 and r["contact_losses"] == 3 and r["stable_contact"] == 1.5
    late = ContactMeter((0.0, -1.0), C, [])
    late.add(t[1000:1050], xs[1000:1050], f_e[1000:1050], f_h[1000:1050])
    assert late.result()["stable_contact"] is None and late.result()["bounces"] == 0


def test_the_contact_scenario_reports_contact_and_a_passive_wall(tmp_path, fmus):
    """wall_contact.json, to 3 s: the slave reaches the floor after the hand starts
    moving (1 s), the penetration is what the wall's spring and the contact force
    say (f = k p + b p' >= k p when pressing in), and the wall absorbs energy."""
    doc = json.loads((SCENARIOS / "wall_contact.json").read_text())
    doc["experiment"]["stop"] = 3.0
    metrics, _ = run_scenario(from_document(SCENARIOS / "wall_contact.json", doc, build.resolve_model),
                              tmp_path / "wall", figures_on=True, quiet=True)
    c = metrics["contact"]
    assert 1.0 < c["first_contact"] < 3.0
    assert 0.0 < c["peak_penetration"] < 0.02
    assert c["peak_contact_force"] <= 5000.0 * c["peak_penetration"] + 20.0 * 1.0
    assert metrics["energy"]["environment"] < 0.0  # the slave pushes into the wall, which dissipates
    assert (tmp_path / "wall" / "fig_contact.png").is_file() and (tmp_path / "wall" / "fig_energy.png").is_file()
    header = (tmp_path / "wall" / "energy.csv").read_text().splitlines()[0]
    assert header.startswith("time,E_obs_min,E_obs_max,operator_min")
    from rich.console import Console

    from orchestrator.analysis.summary import print_summary

    console = Console(record=True, width=200)
    print_summary(metrics, 1, 1.0, console)
    text = console.export_text()
    assert f"contact: first at {c['first_contact']:.3f} s" in text
    assert f"least {metrics['energy']['block']['min']:.4g}" in text


def test_an_analysis_role_without_the_variables_the_metrics_read_is_refused(fmus):
    from orchestrator.scenario import ScenarioError

    doc = json.loads((SCENARIOS / "wall_contact.json").read_text())
    doc["analysis"]["environment"] = "channel_ms"
    with pytest.raises(ScenarioError) as err:
        from_document(SCENARIOS / "wall_contact.json", doc, build.resolve_model)
    assert err.value.path == "$.analysis.environment"
    assert "needs the environment 'channel_ms' to have F[1], F[2] (outputs" in err.value.message
