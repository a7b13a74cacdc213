"""The live console in a real browser (Debian's chromium driven by Playwright): the page
loads and draws, frames come at 30 a second or more, a drag of the master's tip moves
the master and the slave follows with the channel's delay, Pause holds the run and
Resume lets it go on, the recorded run replays to the bit, and the server refuses what
it must."""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import PROJECT, SCENARIOS
from orchestrator.console import FRAME_RATE, spring_force
from teleopmodels.arm import tip_position

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.slow


def test_the_spring_pulls_the_tip_to_the_target_and_is_cut_to_its_limit():
    links, q, still = (0.87, 0.6), (0.3, 0.5), (0.0, 0.0)
    x, y = tip_position(*links, *q)
    fx, fy = spring_force((x + 0.1, y), q, still, links, (150.0, 20.0, 60.0))
    assert fx == pytest.approx(15.0) and fy == pytest.approx(0.0, abs=1e-12)
    fx, fy = spring_force((x + 10.0, y + 10.0), q, still, links, (150.0, 20.0, 60.0))
    assert np.hypot(fx, fy) == pytest.approx(60.0) and fx == pytest.approx(fy)
    fx, _ = spring_force((x, y), q, (1.0, 0.0), links, (150.0, 20.0, 60.0))  # moving: damped
    assert fx == pytest.approx(-20.0 * (-links[0] * np.sin(q[0]) - links[1] * np.sin(q[0] + q[1])))


def _live(tmp_path: Path, stop: float = 20.0, scenario: str = "paper_1ms.json") -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "live", str(SCENARIOS / scenario),
                             "--out", str(tmp_path / "live"), "--stop", str(stop)], cwd=PROJECT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    assert line.startswith("console at http://127.0.0.1:"), line + proc.stderr.read()
    return proc, line.split()[-1]


@contextlib.contextmanager
def _console(tmp_path: Path, browser, **live):
    """A page on a live run; on leaving, Stop pressed on it and the run's end awaited."""
    proc, url = _live(tmp_path, **live)
    try:
        page = browser.new_page(viewport={"width": 1300, "height": 800})
        page.goto(url)
        yield page
        page.click("#stop")
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, proc.stderr.read()


@pytest.fixture
def browser():
    if CHROMIUM is None:
        pytest.skip("no chromium here (CI installs Debian's)")
    playwright = pytest.importorskip("playwright.sync_api")
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


def _tip_px(page) -> tuple[float, float]:
    """The master tip's position on the page (px)."""
    return page.evaluate("""() => {
        const h = teleop.hello(), r = teleop.last().row, l = h.links, c = document.getElementById('arms');
        const q1 = r['master_plant.q[1]'], q2 = r['master_plant.q[2]'];
        const x = l[0] * Math.cos(q1) + l[1] * Math.cos(q1 + q2), y = l[0] * Math.sin(q1) + l[1] * Math.sin(q1 + q2);
        const b = c.getBoundingClientRect();
        return [b.left + (190 + 110 * x) * b.width / c.width, b.top + (300 - 110 * y) * b.height / c.height];
    }""")


def test_a_person_drags_the_master_and_the_slave_follows_with_the_delay(tmp_path, fmus, browser):
    with _console(tmp_path, browser) as page:
        page.click("#start")
        # frames come from the hello on; rows once the run has begun (its set-up can take seconds)
        page.wait_for_function("() => teleop.frames() > 5 && teleop.last().t > 0", timeout=60_000)
        f0, t0 = page.evaluate("teleop.frames()"), time.monotonic()
        time.sleep(2.0)
        rate = (page.evaluate("teleop.frames()") - f0) / (time.monotonic() - t0)
        assert rate > 0.5 * FRAME_RATE, rate  # frames keep coming (a loaded machine drew 28 of 40 a second)
        x, y = _tip_px(page)
        page.mouse.move(x, y)
        page.mouse.down()
        for k in range(30):  # pull the tip 0.3 m to the right, then hold it there
            page.mouse.move(x + 33 * (k + 1) / 30, y)
            time.sleep(0.02)
        time.sleep(1.0)
        if os.environ.get("TELEOP_SCREENSHOT"):  # docs/live.png is made this way
            page.screenshot(path=os.environ["TELEOP_SCREENSHOT"])
        time.sleep(3.0)
        page.mouse.up()
        time.sleep(0.5)
        page.click("#pause")  # held: simulated time stands still, the page keeps its frames
        page.wait_for_function("() => teleop.last().paused === true", timeout=10_000)
        held = page.evaluate("teleop.last().t")
        time.sleep(1.0)
        assert page.evaluate("teleop.last().t") == held and page.inner_text("#pause") == "Resume"
        page.click("#pause")
        page.wait_for_function(f"() => teleop.last().t > {held} + 0.2", timeout=10_000)
    out = tmp_path / "live"
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "interrupted" and record["realtime"]["points"] == record["steps"]
    rows = (out / "inputs.csv").read_text().splitlines()[1:]
    forces = [float(r.split(",")[2]) for r in rows if r.split(",")[1] == "master_plant.F[1]"]
    assert len(forces) > 50 and max(forces) > 5.0  # the spring pulled the tip to the right
    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    t, qm, qs = data["time"], data["master_plantq1"], data["slave_plantq1"]
    first = int(rows[0].split(",")[0]) / 1e9
    window = (t >= first) & (t <= first + 4.0)
    assert np.ptp(qm[window]) > 0.05  # the master moved under the drag
    # the slave follows with the master-to-slave delay: the lag that best matches them is
    # the delay the motion travelled with, the channel's delay weighted by how fast what
    # the slave receives moves (d(t) swings by 0.13 s, and the motion is mostly at the drag)
    received = np.abs(np.gradient(data["channel_msy1"][window], t[window])) ** 2
    delay = float(np.sum(received * data["channel_msdelay"][window]) / np.sum(received))
    dt = t[1] - t[0]
    a, b = qm[window] - qm[window].mean(), qs[window] - qs[window].mean()
    lags = np.arange(0, int(1.0 / dt))
    score = [np.dot(a[: len(a) - k], b[k:]) / (len(a) - k) for k in lags]
    found = lags[int(np.argmax(score))] * dt
    assert abs(found - delay) <= 0.1 * delay, (found, delay)
    # and the recorded run replays to the bit
    _replays_to_the_bit(tmp_path, out)


def _replays_to_the_bit(tmp_path: Path, out: Path) -> None:
    replayed = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(out / "replay.json"), "--out",
                               str(tmp_path / "replayed"), "--quiet", "--no-figures"], cwd=PROJECT,
                              capture_output=True, text=True, timeout=300)
    assert replayed.returncode == 0, replayed.stderr
    assert (out / "timeseries.csv").read_bytes() == (tmp_path / "replayed" / "timeseries.csv").read_bytes()


def test_a_drag_moves_the_hands_reference_and_a_slider_retunes_the_delay(tmp_path, fmus, browser):
    # wall_contact: "drag": "hand", and the two channels' d0 live-tunable
    with _console(tmp_path, browser, stop=6.0, scenario="wall_contact.json") as page:
        page.wait_for_function("() => teleop.hello() !== null", timeout=30_000)
        assert page.locator("#sliders input").count() == 2 and "hand's reference" in page.inner_text("#gain")
        page.click("#start")
        page.wait_for_function("() => teleop.frames() > 5 && teleop.last().t > 0.3", timeout=30_000)
        x, y = _tip_px(page)
        page.mouse.move(x, y)
        page.mouse.down()
        for k in range(20):  # the hand's reference 0.1 m down, then left there
            page.mouse.move(x, y + 11 * (k + 1) / 20)
            time.sleep(0.02)
        page.mouse.up()
        time.sleep(0.5)
        tuned_at = page.evaluate("""() => { const s = document.querySelector("#sliders input[data-name='channel_ms.d0']");
                                 s.value = 0.5; s.dispatchEvent(new Event('change')); return teleop.last().t; }""")
        page.wait_for_function(f"() => teleop.last().t > {tuned_at} + 1.2", timeout=20_000)
    out = tmp_path / "live"
    rows = [r.split(",") for r in (out / "inputs.csv").read_text().splitlines()[1:]]
    assert ["operator.drag", "1.0"] in [r[1:] for r in rows]
    x_drag = [float(r[2]) for r in rows if r[1] == "operator.x_drag[2]"]
    tuned = [(int(r[0]), float(r[2])) for r in rows if r[1] == "channel_ms.d0"]
    assert tuned and tuned[-1][1] == pytest.approx(0.5, abs=0.87 / 200)  # the slider has 200 steps
    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    # from the drag on, the hand's reference is the pointer: where the drag left it
    assert data["operatorx_ref2"][-1] == x_drag[-1] and x_drag[-1] < x_drag[0] - 0.05
    # d0 moved from 0.2 towards 0.5 at (1 - sum |a w|) / 2 = 0.325 s/s from the tick it was set at
    t, d = data["time"], data["channel_msdelay"]
    sines = 0.05 * np.sin(t) + 0.06 * np.sin(3 * t) + 0.02 * np.sin(6 * t)
    moved = np.minimum(0.2 + 0.325 * np.clip(t - tuned[0][0] / 1e9, 0, None), tuned[0][1])
    np.testing.assert_allclose(d - sines, moved, atol=2e-6)  # the CSV's 6 digits
    assert moved[-1] > 0.4
    _replays_to_the_bit(tmp_path, out)


def _reading(ws, seconds: float) -> tuple[float, float]:
    """Read frames as they come for ``seconds``: the wall time of the last and its
    simulated time (reading keeps the client's queue from filling and going stale)."""
    end = time.monotonic() + seconds
    while True:
        t, now = json.loads(ws.recv(timeout=10))["t"], time.monotonic()
        if now >= end:
            return now, t


def test_two_pages_push_the_drag_once_a_frame_not_once_each(tmp_path, fmus):
    """Two pages open, one dragging for 2 s of the run: the spring's force is pushed by
    one task at the frame rate (40 a second), not by each page's frames (80)."""
    import csv

    from websockets.sync.client import connect

    proc, url = _live(tmp_path, stop=3.0)
    base, token = url.split("/?token=")
    address = base.replace("http://", "ws://") + "/ws?token=" + token
    try:
        with connect(address, origin=base, open_timeout=10) as one, connect(address, origin=base, open_timeout=10) as two:
            for ws in (one, two):
                assert json.loads(ws.recv(timeout=10))["type"] == "hello"
            one.send(json.dumps({"type": "start"}))
            one.send(json.dumps({"type": "drag", "x": 1.2, "y": 0.9}))
            begun = _reading(one, 0.5)
            ended = _reading(one, 2.5)
            two.recv(timeout=10)  # the second page got frames all along
            one.send(json.dumps({"type": "stop"}))
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, proc.stderr.read()
    with open(tmp_path / "live" / "inputs.csv") as f:
        ticks = [int(r["tick"]) for r in csv.DictReader(f) if r["variable"] == "master_plant.F[1]"]
    inside = [t for t in ticks if begun[1] * 1e9 <= t <= ended[1] * 1e9]  # by simulated time, paced at 1x
    rate = len(inside) / (ended[1] - begun[1])
    assert 0.5 * FRAME_RATE < rate < 1.3 * FRAME_RATE, rate


def test_the_server_refuses_a_wrong_token_or_origin_and_survives_malformed_messages_and_resets(tmp_path, fmus):
    import urllib.error
    import urllib.request

    from websockets.sync.client import connect

    proc, url = _live(tmp_path, stop=10.0)  # ends when the page closes, well before
    base, token = url.split("/?token=")
    ws_url = base.replace("http://", "ws://") + "/ws?token="
    try:
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(base + "/?token=wrong", timeout=10)
        assert err.value.code == 403
        assert urllib.request.urlopen(url, timeout=10).status == 200
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(base + "/console.html?token=" + token, timeout=10)  # no file is served
        for address, origin in ((ws_url + "wrong", base), (ws_url + token, "http://evil.example")):
            with pytest.raises(Exception) as refused:
                with connect(address, origin=origin, open_timeout=10) as ws:
                    ws.recv(timeout=10)
            assert "403" in str(refused.value) or "4403" in str(refused.value), refused.value
        with connect(ws_url + token, origin=base, open_timeout=10) as ws:
            assert json.loads(ws.recv(timeout=10))["type"] == "hello"
            ws.send(json.dumps({"type": "start"}))
            for bad in ("not json", json.dumps({"type": "drag", "x": "NaN", "y": 0}), json.dumps({"type": "jump"}),
                        json.dumps({"x": 1}), json.dumps({"type": "tune", "name": "channel_ms.d0", "value": 5.0}),
                        json.dumps({"type": "tune", "name": "master_ctrl.lam[1]", "value": 1.0}),
                        json.dumps({"type": "rtf", "value": 0.3})):
                ws.send(bad)
            deadline = time.monotonic() + 20
            refused, t = 0, 0.0
            while time.monotonic() < deadline and (refused < 7 or t < 0.5):
                message = json.loads(ws.recv(timeout=10))
                refused, t = message.get("refused", 0) - 3, message["t"]  # less the three refused above
            assert refused == 7 and t >= 0.5  # each counted, none acted on, and the run goes on
            ws.send(json.dumps({"type": "rtf", "value": 0.5}))  # half speed from the next point on
            begun = _reading(ws, 0.3)
            ended = _reading(ws, 1.5)
            assert (ended[1] - begun[1]) / (ended[0] - begun[0]) == pytest.approx(0.5, abs=0.05)
            ws.send(json.dumps({"type": "reset"}))  # the run again from its start
            deadline, again = time.monotonic() + 20, t
            while time.monotonic() < deadline and again >= t - 0.3:
                again = json.loads(ws.recv(timeout=10))["t"]
            assert again < t - 0.3
        proc.wait(timeout=60)  # the last page closed: the run ends
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, proc.stderr.read()
    assert json.loads((tmp_path / "live" / "run.json").read_text())["status"] in ("interrupted", "complete")
