"""Measure the live console's lag with a browser driving it (not a test: a benchmark).

    .venv/bin/python tests/live_lag.py paper_native 20

runs ``live SCENARIO`` at 1 times real time, opens its page in Debian's chromium
(Playwright), presses Start, drags the master's tip in a circle for SECONDS (50
pointer moves a second), presses Stop, and prints the run's ``realtime`` statistics
from ``run.json``: the figures of docs/live.md's table under a browser.
"""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

PROJECT = Path(__file__).resolve().parent.parent


def measure(scenario: str, seconds: float) -> dict:
    with tempfile.TemporaryDirectory(prefix="teleop_live_lag_") as tmp:
        out = Path(tmp) / "out"
        proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "live", scenario, "--out", str(out),
                                 "--stop", str(seconds + 30)], cwd=PROJECT, stdout=subprocess.PIPE, text=True)
        url = proc.stdout.readline().split()[-1]
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1300, "height": 800})
            page.goto(url)
            page.click("#start")
            page.wait_for_function("() => teleop.frames() > 5", timeout=30_000)
            box = page.locator("#arms").bounding_box()
            x0, y0 = box["x"] + 190 + 110 * 1.6, box["y"] + 300 - 110 * 0.2  # near the master's tip
            page.mouse.move(x0, y0)
            page.mouse.down()
            start, k = time.monotonic(), 0
            while time.monotonic() - start < seconds:
                k += 1
                page.mouse.move(x0 + 30 * math.sin(k / 20), y0 - 20 * math.cos(k / 25))
                time.sleep(0.02)
            page.mouse.up()
            page.click("#stop")
            proc.wait(60)
            browser.close()
        return json.loads((out / "run.json").read_text())["realtime"]


if __name__ == "__main__":
    name, span = sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 20.0
    print(name, json.dumps(measure(name, span), indent=1))
