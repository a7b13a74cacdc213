"""Real-time pacing: simulated time never ahead of the wall clock times the factor, in
both loops, the same bytes as an unpaced run, the lag in run.json, a strict bound."""
from __future__ import annotations

import json
import time

import pytest

from conftest import SCENARIOS
from orchestrator import loops
from orchestrator.loops import pacing
from orchestrator.loops.pacing import FellBehind, Pace, retime
from orchestrator.runner import load_system, run_scenario
from orchestrator.stepwise import Simulation
from teleopmodels.timebase import TICKS_PER_SECOND

PAPER = SCENARIOS / "paper_1ms.json"
LOOPS = ["python", "native"]


def _native(loop: str) -> None:
    if loop == "native" and loops.native.unavailable():
        pytest.skip("no C compiler here")


@pytest.mark.parametrize("loop", LOOPS)
@pytest.mark.parametrize("rtf", [1.0, 4.0])
def test_simulated_time_is_never_ahead_of_the_wall_clock_times_the_factor(fmus, loop, rtf):
    _native(loop)
    with Simulation(PAPER, stop=0.2, loop=loop) as sim:  # how long the 100 steps take unpaced, here
        sim.initialize()
        t0 = time.monotonic()
        for _ in range(100):
            sim.step()
        unpaced = time.monotonic() - t0
    with Simulation(PAPER, stop=0.2, loop=loop, realtime=rtf) as sim:
        sim.initialize()
        start, seen = sim.system.experiment.start, []
        for _ in range(100):  # one step at a time: each returns once its point is due
            sim.step()
            seen.append((time.monotonic(), sim._algorithm.ticks))
        wall0 = sim._algorithm._stepping.pace.wall0
    for now, ticks in seen:
        assert now - wall0 >= (ticks - start) / TICKS_PER_SECOND / rtf
    # and not held back more than it must be: 100 steps of 1 ms at rtf take about 0.1 / rtf
    # s, or as long as they take unpaced on a machine slower than that
    assert seen[-1][0] - wall0 < max(0.1 / rtf, unpaced) + 0.25


@pytest.mark.parametrize("loop", LOOPS)
def test_a_paced_run_gives_the_bytes_of_an_unpaced_one_and_says_its_lag(tmp_path, fmus, loop):
    _native(loop)
    system = load_system(PAPER, stop=0.3)
    _, free = run_scenario(system, tmp_path / "free", figures_on=False, quiet=True, loop=loop)
    # a factor this machine reaches with room to spare: a third of its unpaced speed, at most 2
    rtf = min(2.0, round(0.3 / free.wall_time / 3, 2))
    _, stats = run_scenario(system, tmp_path / "paced", figures_on=False, quiet=True, loop=loop, pace=Pace.of(rtf))
    for name in ("timeseries.csv", "metrics.json"):
        assert (tmp_path / "free" / name).read_bytes() == (tmp_path / "paced" / name).read_bytes()
    record = json.loads((tmp_path / "paced" / "run.json").read_text())
    rt = record["realtime"]
    assert "realtime" not in json.loads((tmp_path / "free" / "run.json").read_text())
    assert rt == stats.realtime and rt["rtf"] == rtf and rt["points"] == record["steps"] == 300
    assert 0.0 <= rt["lag_mean_s"] <= rt["lag_max_s"] and 0.0 < rt["lag_p99_s"] <= rt["lag_max_s"] * 1.024
    assert abs(rt["achieved_rtf"] / rtf - 1.0) < 0.05  # held to the clock: 0.3 s of simulation in 0.3 / rtf s
    assert 0 <= rt["overruns"] <= rt["late_points"] <= 300 and rt["strict_s"] is None


@pytest.mark.parametrize("loop", LOOPS)
def test_a_strict_run_that_falls_behind_ends_as_failed_naming_the_time_and_the_lag(tmp_path, fmus, loop):
    _native(loop)
    system = load_system(PAPER, stop=0.3)
    with pytest.raises(FellBehind, match=r"fell behind real time by [0-9.e-]+ s at t = [0-9.]+ s \(the strict bound "
                                         r"is 1e-06 s\)"):
        run_scenario(system, tmp_path / "out", figures_on=False, quiet=True, loop=loop, pace=Pace.of(1e4, 1e-6))
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    assert record["status"] == "failed" and "FellBehind" in record["error"]
    assert record["realtime"]["lag_max_s"] > 1e-6 and record["realtime"]["strict_s"] == 1e-6
    assert (tmp_path / "out" / "timeseries.csv").read_text().count("\n") == record["steps"] + 2  # header, t = 0


def test_late_points_and_overruns_are_counted_by_their_rule():
    """A clock at which the points 3, 4, 5 and 8 (ms) are computed late: four late
    points, two overruns, the longest from point 3's due time to point 5's taking."""
    pace = Pace.of(1.0)
    computed = {k: (k - 0.5) * 1e-3 for k in range(1, 11)}  # on time: half a millisecond early
    computed.update({3: 4.0e-3, 4: 6.0e-3, 5: 6.5e-3, 8: 8.5e-3})
    assert pacing.wait(pace, 0, 0, lambda: 0.0)  # the clock starts at 0
    for k, at in computed.items():
        assert pacing.wait(pace, 0, k * 1_000_000, lambda at=at: at)
    assert pace.points == 11 and pace.late == 4 and pace.overruns == 2
    assert pace.longest_overrun == pytest.approx(3.5e-3) and pace.lag_max == pytest.approx(2e-3)
    summary = pacing.summary(pace, 0, 10_000_000)
    assert summary["lag_mean_s"] == pytest.approx(5e-3 / 11)
    assert 2e-3 <= summary["lag_p99_s"] <= 2e-3 * 1.024  # the upper edge of the largest lag's bin
    strict = Pace.of(1.0, strict=1e-3)
    assert pacing.wait(strict, 0, 0, lambda: 0.0) and pacing.wait(strict, 0, 1_000_000, lambda: 1.5e-3)
    assert not pacing.wait(strict, 0, 2_000_000, lambda: 3.5e-3)  # 1.5 ms behind: past the bound
    assert strict.behind_tick == 2_000_000 and strict.behind_by == pytest.approx(1.5e-3)


def test_pacing_refuses_factors_and_bounds_that_are_no_positive_numbers():
    for rtf, strict in ((0.0, None), (-1.0, None), (float("inf"), None), (1.0, 0.0), (1.0, float("nan"))):
        with pytest.raises(ValueError):
            Pace.of(rtf, strict)


def test_a_new_factor_keeps_the_point_it_is_taken_at_due_when_it_was():
    pace = Pace.of(1.0)
    pace.started, pace.wall0 = 1, 100.0
    start, tick = 0, 2 * TICKS_PER_SECOND  # 2 s simulated: due at wall 102 s
    retime(pace, start, tick, 0.5)
    assert pace.rtf == 0.5 and pace.wall0 + 2.0 / 0.5 == 102.0  # still due at 102 s
    assert pace.wall0 + 3.0 / 0.5 == 104.0  # a simulated second later: two wall seconds later
    with pytest.raises(ValueError, match="positive and finite"):
        retime(pace, start, tick, 0.0)
