"""The live console: a person drives the master from a browser while the run is paced.

``teleop-cosim live SCENARIO`` runs the scenario paced to the wall clock
(:mod:`.loops.pacing`) and serves one page on 127.0.0.1. The page draws both arms and
the delayed image of the other arm that each controller receives, and plots the
errors, torques and delays as they come. Dragging the master's tip gives, as the
scenario's ``live.drag`` says (:class:`Drive`): ``spring`` (the default), the force of
a virtual spring to the pointer as the master plant's input ``F[1]``, ``F[2]``
(:func:`spring_force`; the operator's connection to it is taken out for the live
run); ``hand``, the pointer as the reference of the hand model that drives the master
(its inputs ``drag``, ``x_drag[1]``, ``x_drag[2]``). The scenario's ``live.tunable``
variables are sliders on the page. Everything goes in through
:class:`.live_inputs.LiveInputs`, so it is recorded in ``inputs.csv`` and
``replay.json`` gives the live run again, to the bit.

The server (starlette on uvicorn, the ``live`` extra) and its rules:

* it listens on 127.0.0.1 (another address only with ``--host``, which warns);
* the page's address carries a random token; the page and its WebSocket are refused
  without it (HTTP 403, WebSocket close 4403), and a WebSocket whose ``Origin`` is
  not the page's own is refused;
* a message is at most :data:`MOST_BYTES` bytes and a page sends at most
  :data:`MOST_RATE` a second; a malformed, oversized or excess message is counted
  and logged, never acted on, and the run goes on;
* the page and its script are one string in this package: no file is served, no
  asset comes from the internet;
* Stop on the page, Ctrl-C or SIGTERM end the run like any run (results written,
  ``run.json`` says how it ended); closing the last page ends it as a Stop does.

Frames go to the page :data:`FRAME_RATE` times a second, each the latest row the
stepping loop handed over (a paced run hands over every :data:`.loops.pacing.HANDOVER` s).
"""
from __future__ import annotations

import asyncio
import dataclasses
import json
import logging
import math
import secrets
import threading
import time
from importlib import resources
from typing import Mapping, Sequence

import numpy as np

from teleopmodels.arm import jacobian, tip_position

from .live_inputs import LiveInputs
from .scenario import ScenarioError, System

LOG = logging.getLogger("orchestrator")

#: Frames per second sent to a page.
FRAME_RATE = 40
#: The real-time factors a page may choose.
RTF_CHOICES = (0.1, 0.25, 0.5, 1.0, 2.0)
#: The largest message a page may send (bytes), and the most it may send a second.
MOST_BYTES = 1024
MOST_RATE = 200
#: The virtual spring: stiffness (N/m), damping (N s/m) and the largest force (N).
SPRING = (150.0, 20.0, 60.0)


def spring_force(target: Sequence[float], q: Sequence[float], dq: Sequence[float], links: Sequence[float],
                 spring: Sequence[float] = SPRING) -> tuple[float, float]:
    """The force (N) on the tip of an arm at joint angles ``q`` (rad), speeds ``dq``
    (rad/s), links ``links`` (m), of a spring of stiffness ``k`` to the point
    ``target`` (m) with damping ``b`` on the tip's speed, its length cut to
    ``limit``: ``F = k (target - tip) - b J dq``."""
    k, b, limit = spring
    x, y = tip_position(links[0], links[1], q[0], q[1])
    j11, j12, j21, j22 = jacobian(links[0], links[1], q[0], q[1])
    vx, vy = j11 * dq[0] + j12 * dq[1], j21 * dq[0] + j22 * dq[1]
    fx, fy = k * (target[0] - x) - b * vx, k * (target[1] - y) - b * vy
    size = math.hypot(fx, fy)
    if size > limit:
        fx, fy = fx * limit / size, fy * limit / size
    return fx, fy


class LatestRow:
    """An observer that keeps the latest row the loop handed over (``needs``: the
    columns the page shows), for another thread to read."""

    def __init__(self, needs: Sequence[str]) -> None:
        self.needs = tuple(needs)
        self._lock = threading.Lock()
        self._row: dict[str, float] = {}
        self._ticks = 0

    def on_start(self, index: Mapping[str, int], ticks: int, values: np.ndarray) -> None:
        self._pick = [index[name] for name in self.needs]
        self.on_steps(np.array([ticks]), values[np.newaxis])

    def on_steps(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        row = rows[-1, self._pick].tolist()
        with self._lock:
            self._ticks, self._row = int(ticks[-1]), dict(zip(self.needs, row))

    def on_end(self, error: BaseException | None) -> None:
        pass

    def latest(self) -> tuple[int, dict[str, float]]:
        with self._lock:
            return self._ticks, dict(self._row)


@dataclasses.dataclass(frozen=True)
class Drive:
    """What a page sets: the drag's ``mode`` (``spring``: the master ``plant``'s force;
    ``hand``: the reference of the ``hand`` instance driving it) and the ``tunable``
    sliders (``instance.variable`` -> ``(least, most)``)."""

    mode: str
    plant: str
    hand: str | None
    tunable: dict[str, tuple[float, float]]

    def names(self) -> list[str]:
        """The variables the page's live inputs may set."""
        dragged = ([f"{self.hand}.drag", f"{self.hand}.x_drag[1]", f"{self.hand}.x_drag[2]"] if self.mode == "hand"
                   else [f"{self.plant}.F[1]", f"{self.plant}.F[2]"])
        return dragged + list(self.tunable)


def live_system(system: System) -> tuple[System, Drive]:
    """``system`` as a live run has it (for a spring, the master plant's force input
    unconnected: the console gives it) and what the page drives; the scenario needs an
    analysis section in the teleoperation roles (the page draws their two-link arms)."""
    if not system.analysis or "master" not in system.analysis:
        raise ScenarioError(system.file, "$.analysis" if system.analysis else "$",
                            "a live run needs an analysis section in the teleoperation roles (master, slave): the "
                            "console drives the master plant and draws both two-link arms")
    live = system.live or {"drag": "spring", "tunable": {}}
    plant = system.analysis["master"]["plant"]
    inputs = {f"F[{j}]" for j in (1, 2)}
    if not inputs <= set(system.instances[plant].variables):
        raise ScenarioError(system.file, "$.analysis.master.plant", f"the master plant '{plant}' has no force inputs "
                                                                   "F[1], F[2] for the console to drive")
    if live["drag"] == "spring":
        kept = [c for c in system.connections if not (c.destination == plant and c.input in inputs)]
        return dataclasses.replace(system, connections=kept), Drive("spring", plant, None, live["tunable"])
    sources = {c.source for c in system.connections if c.destination == plant and c.input in inputs}
    hand = next(iter(sources)) if len(sources) == 1 else None
    needed = ("drag", "x_drag[1]", "x_drag[2]")
    if hand is None or not set(needed) <= set(system.instances[hand].variables):
        raise ScenarioError(system.file, "$.live.drag", f"hand: the master plant's F[1], F[2] must come from one "
                            f"instance with the inputs {', '.join(needed)} (a HandOperator); they come from "
                            f"{', '.join(sorted(sources)) or 'nothing'}")
    return system, Drive("hand", plant, hand, live["tunable"])


class Console:
    """The page, its WebSocket and what they drive: the run's ``live`` inputs, its
    ``latest`` row, ``stop()`` (ends the run), the pace's statistics (``realtime()``),
    ``reset()`` (the run again from its start), ``rtf(factor)`` (pace at another
    real-time factor from the next point on: one of :data:`RTF_CHOICES` or the one
    the run began with)."""

    def __init__(self, system: System, drive: Drive, live: LiveInputs, latest: LatestRow, stop, realtime,
                 host: str = "127.0.0.1", port: int = 0, reset=None, rtf=None, factor: float = 1.0) -> None:
        self.system, self.drive, self.live, self.latest = system, drive, live, latest
        self._stop, self._realtime, self._reset, self._rtf = stop, realtime, reset, rtf
        self.factor = factor  # the real-time factor asked for (the page's choice, else --rtf)
        self.choices = tuple(sorted({*RTF_CHOICES, factor}))
        self.host, self.port = host, port
        self.token = secrets.token_urlsafe(24)
        self.refused = 0  # messages and connections not acted on
        self.pages = 0
        #: Set when a page presses Start: the run begins then.
        self.started = threading.Event()
        self._target: tuple[float, float] | None = None
        self._given: tuple[float, float] | None = None  # the hand's reference last pushed
        self._force: tuple[float, float] | None = None  # the spring's force last pushed, for the pages
        self._driver: asyncio.Task | None = None  # pushes the drag once a frame, whatever the pages
        self._server = None
        self._thread: threading.Thread | None = None
        inst = system.instances[drive.plant]
        self.links = (float(inst.value("l1")), float(inst.value("l2")))

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/?token={self.token}"

    # -- the server -------------------------------------------------------------------
    def start(self) -> None:
        """Serve in a thread of its own; returns once the server listens (``port`` set)."""
        import uvicorn

        config = uvicorn.Config(self._app(), host=self.host, port=self.port, log_level="warning", lifespan="off",
                                ws_max_size=MOST_BYTES, ws_ping_interval=None)
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, name="teleop-console", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + 20
        while not self._server.started and time.monotonic() < deadline:
            time.sleep(0.02)
        if not self._server.started:
            raise RuntimeError("the console's server did not start")
        self.port = self._server.servers[0].sockets[0].getsockname()[1]

    def close(self) -> None:
        if self._server is not None:
            self._server.should_exit = True
            self._thread.join(10)

    def _app(self):
        from starlette.applications import Starlette
        from starlette.responses import HTMLResponse, PlainTextResponse
        from starlette.routing import Route, WebSocketRoute

        page = resources.files("orchestrator").joinpath("console.html").read_text()

        async def index(request):
            if not secrets.compare_digest(request.query_params.get("token", ""), self.token):
                self.refused += 1
                return PlainTextResponse("this console needs the address it printed, with its token", 403)
            return HTMLResponse(page, headers={"Cache-Control": "no-store",
                                               "Content-Security-Policy": "default-src 'self'; script-src "
                                               "'unsafe-inline'; style-src 'unsafe-inline'; connect-src 'self'"})

        return Starlette(routes=[Route("/", index), WebSocketRoute("/ws", self._socket)])

    def _gain(self) -> str:
        """What the drag pulls with, as the page says it."""
        if self.drive.mode == "spring":
            k, b, limit = SPRING
            return f"a spring to the pointer: {k:g} N/m, {b:g} N s/m, at most {limit:g} N"
        v = self.system.instances[self.drive.hand].value
        return (f"the hand's reference is the pointer: muscles {float(v('k')):g} N/m, {float(v('b')):g} N s/m; "
                f"grip {float(v('kg')):g} N/m, {float(v('bg')):g} N s/m")

    def _sliders(self) -> list[dict]:
        out = []
        for name, (least, most) in self.drive.tunable.items():
            instance, _, variable = name.partition(".")
            inst = self.system.instances[instance]
            out.append({"name": name, "unit": inst.variables[variable].unit, "least": least, "most": most,
                        "value": float(inst.value(variable))})
        return out

    def _wall(self) -> dict | None:
        """The slave's wall, ``n . x = c`` in its base frame (m), when the environment has one on."""
        env = self.system.analysis.get("environment")
        inst = self.system.instances.get(env) if env else None
        if inst is None or "wall" not in inst.variables or not inst.value("wall"):
            return None
        return {"n": [float(inst.value("n[1]")), float(inst.value("n[2]"))], "c": float(inst.value("c"))}

    def _origin_ok(self, origin: str | None) -> bool:
        return origin in (f"http://{self.host}:{self.port}", f"http://localhost:{self.port}")

    async def _socket(self, ws) -> None:
        token = ws.query_params.get("token", "")
        if not secrets.compare_digest(token, self.token) or not self._origin_ok(ws.headers.get("origin")):
            self.refused += 1
            LOG.warning("console: a connection without the token or from another origin (%s) refused",
                        ws.headers.get("origin"))
            await ws.close(code=4403)
            return
        await ws.accept()
        self.pages += 1
        an = self.system.analysis
        sides = {side: {"plant": an[side]["plant"], "controller": an[side]["controller"],
                        "seen": an[side].get("channel")} for side in ("master", "slave")}
        await ws.send_text(json.dumps({"type": "hello", "links": self.links, "stop": self.system.experiment.stop / 1e9,
                                       "drag": self.drive.mode, "gain": self._gain(), "hand": self.drive.hand,
                                       "tunable": self._sliders(), "rtf": self.factor, "rtf_choices": self.choices,
                                       "frame_rate": FRAME_RATE, "sides": sides,
                                       "wall": self._wall()}))
        if self._driver is None:
            self._driver = asyncio.create_task(self._drive())
        sender = asyncio.create_task(self._frames(ws))
        try:
            await self._messages(ws)
        finally:
            sender.cancel()
            self.pages -= 1
            if self.pages == 0:
                self._driver.cancel()
                self._driver = None
                LOG.info("console: the last page closed: the run ends")
                self.started.set()
                self._stop()

    async def _messages(self, ws) -> None:
        from starlette.websockets import WebSocketDisconnect

        window, count = time.monotonic(), 0
        while True:
            try:
                text = await ws.receive_text()
            except WebSocketDisconnect:
                return
            except Exception:  # noqa: BLE001 - a binary or oversized frame: counted, never acted on
                self.refused += 1
                LOG.warning("console: an unreadable message refused")
                return
            now = time.monotonic()
            if now - window >= 1.0:
                window, count = now, 0
            count += 1
            if count > MOST_RATE:
                self.refused += 1
                continue
            self._handle(text)

    def _handle(self, text: str) -> None:
        """Act on one message from the page; anything malformed is counted and logged."""
        try:
            message = json.loads(text)
            kind = message["type"]
            if kind == "drag":
                x, y = float(message["x"]), float(message["y"])
                if not (math.isfinite(x) and math.isfinite(y)) or math.hypot(x, y) > 10 * sum(self.links):
                    raise ValueError("a target out of reach")
                self._target = (x, y)
            elif kind == "release":
                if self.drive.mode == "spring":  # the spring lets go; a hand holds where it was left
                    self._target = None
                    p = self.drive.plant
                    self.live.push_all([(f"{p}.F[1]", 0.0), (f"{p}.F[2]", 0.0)])
            elif kind == "tune":
                name, value = message["name"], float(message["value"])
                least, most = self.drive.tunable[name]
                if not least <= value <= most:
                    raise ValueError(f"{name} = {value!r} is outside [{least}, {most}]")
                self.live.push(name, value)
            elif kind == "rtf" and self._rtf is not None:
                factor = float(message["value"])
                if factor not in self.choices:
                    raise ValueError(f"a real-time factor of {factor!r} is none of {self.choices}")
                self.factor = factor
                self._rtf(factor)
            elif kind == "start":
                self.started.set()
            elif kind == "reset" and self._reset is not None:
                self._target = self._given = None
                self._reset()
            elif kind == "pause":
                self.live.hold()
            elif kind == "resume":
                self.live.release()
            elif kind == "stop":
                self.started.set()  # a stop before the start: the run begins and ends at once
                self._stop()
            else:
                raise ValueError(f"unknown type {kind!r}")
        except (ValueError, KeyError, TypeError) as exc:
            self.refused += 1
            LOG.warning("console: a malformed message refused (%s)", exc)

    def _give(self, row: dict[str, float]) -> tuple[float, float] | None:
        """Push what the drag gives now: the spring's force from the latest row, or the
        hand's reference when the pointer moved. The spring's force, for the pages."""
        target = self._target
        if target is None or not row:
            return None
        if self.drive.mode == "hand":
            if target != self._given:
                h = self.drive.hand
                self.live.push_all([(f"{h}.drag", 1.0), (f"{h}.x_drag[1]", target[0]), (f"{h}.x_drag[2]", target[1])])
                self._given = target
            return None
        p = self.drive.plant
        force = spring_force(target, (row[f"{p}.q[1]"], row[f"{p}.q[2]"]), (row[f"{p}.dq[1]"], row[f"{p}.dq[2]"]),
                             self.links)
        self.live.push_all([(f"{p}.F[1]", force[0]), (f"{p}.F[2]", force[1])])
        return force

    async def _drive(self) -> None:
        """Push the drag once a frame (one wake of the loop for all of it), one task for
        every page: two pages open push no more than one."""
        period = 1.0 / FRAME_RATE
        while True:
            self._force = self._give(self.latest.latest()[1])
            await asyncio.sleep(period)

    async def _frames(self, ws) -> None:
        period = 1.0 / FRAME_RATE
        while True:
            paused = self.live.held  # read first: when held, the row read next is the last there is
            ticks, row = self.latest.latest()
            rt = self._realtime() or {}
            await ws.send_text(json.dumps({"type": "frame", "t": ticks / 1e9, "row": row, "force": self._force,
                                           "paused": paused,
                                           "target": self._target, "lag_p99": rt.get("lag_p99_s"),
                                           "overruns": rt.get("overruns"), "rtf": rt.get("achieved_rtf"),
                                           "refused": self.refused}, allow_nan=False, default=str))
            await asyncio.sleep(period)


def shown(system: System, drive: Drive) -> list[str]:
    """The outputs a page shows: both plants' q and dq, what each channel delivers, each
    controller's e and tau, each channel's delay and losses (where it has them), and
    a dragged hand's position."""
    an = system.analysis
    names = [f"{drive.hand}.x_hand[{j}]" for j in (1, 2)] if drive.mode == "hand" else []
    for side in ("master", "slave"):
        names += [f"{an[side]['plant']}.{v}[{j}]" for v in ("q", "dq") for j in (1, 2)]
        names += [f"{an[side]['controller']}.{v}[{j}]" for v in ("e", "tau") for j in (1, 2)]
        channel = an[side].get("channel")
        if channel:
            variables = system.instances[channel].variables
            names += [f"{channel}.y[{j}]" for j in (1, 2)]
            names += [f"{channel}.{v}" for v in ("delay", "packets_lost") if v in variables]
    return list(dict.fromkeys(names))


def live(system: System, out, host: str = "127.0.0.1", port: int = 0, rtf: float = 1.0, loop: str = "auto",
         say=print):
    """Serve the console for ``system`` (its master plant's force given by the page),
    tell ``say`` the page's address, and when a page presses Start run the scenario
    paced at ``rtf`` into ``out``, until its stop time, Stop on the page or the last
    page closing (a normal end: returns the run's statistics), or a signal
    (:class:`.algorithm.RunInterrupted` propagates); Reset ends the run and begins it
    again from its start, into the same folder. None when the run was stopped."""
    from .algorithm import RunInterrupted
    from .loops.pacing import Pace
    from .runner import run_scenario

    system, drive = live_system(system)
    inputs = LiveInputs(drive.names())
    latest = LatestRow(shown(system, drive))
    running: list = []  # the master algorithm of the run going on
    stopped, resetting = threading.Event(), threading.Event()

    def stop() -> None:
        stopped.set()
        if running:
            running[0].request_stop()
        inputs.release()  # a held run must step on to end

    def reset() -> None:
        resetting.set()
        if running:
            running[0].request_stop()
        inputs.release()

    def ready(algorithm) -> None:
        running[:] = [algorithm]
        if stopped.is_set() or resetting.is_set():  # asked while the run was being made
            algorithm.request_stop()

    def retime(factor: float) -> None:
        if running:
            running[0].request_rtf(factor)

    console = Console(system, drive, inputs, latest, stop, lambda: running[0].realtime() if running else None,
                      host, port, reset, retime, rtf)
    if host not in ("127.0.0.1", "localhost", "::1"):
        LOG.warning("the console listens on %s: anyone who can reach it and has its address can drive the run", host)
    console.start()
    say(f"console at {console.url}")
    try:
        while not console.started.wait(0.2):
            pass
        while not stopped.is_set():
            resetting.clear()
            inputs.take(0)  # what the last run left unapplied is not this one's
            try:
                _, stats = run_scenario(system, out, figures_on=False, quiet=True, observers=[latest], loop=loop,
                                        pace=Pace.of(console.factor), inputs=inputs, on_ready=ready)
            except RunInterrupted as exc:
                if exc.signal or not (stopped.is_set() or resetting.is_set()):
                    raise
                continue  # Reset: again from the start, into the same folder; Stop: results written
            if not resetting.is_set():
                return stats
        return None
    finally:
        console.close()
