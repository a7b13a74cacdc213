"""The table printed at the end of a run: one row per side and joint.

No number is cut: a column too narrow for its numbers folds them onto the next line,
and output that is no terminal (a log file, CI) is laid out 200 columns wide. The
same summary goes into the run folder as ``summary.txt``.
"""
from __future__ import annotations

import io
from pathlib import Path

from rich.console import Console
from rich.table import Table

from ..files import write_atomically

#: The width of output that is no terminal, and of summary.txt.
WIDE = 200


def console_for_output() -> Console:
    """A console on stdout: the terminal's width, or :data:`WIDE` when stdout is no terminal."""
    console = Console()
    return console if console.is_terminal else Console(width=WIDE)

#: Energy (J) below which a negative passivity observer is the sums' rounding, not activity.
ROUNDING = 1e-9


def print_summary(metrics: dict, steps: int, wall_time: float | None, console: Console | None = None) -> None:
    """Print the run's synchronization and torque metrics (``metrics.json``'s content)
    with its step count and wall time (s; None: left out, for a file that two runs of
    one scenario write alike)."""
    console = console or console_for_output()
    if "sides" not in metrics:
        return _print_declared(metrics, steps, wall_time, console)
    windows = [f"{a:g}-{b:g}" for a, b in metrics["force_windows"]]
    t0, t1 = metrics["time_span"]
    wall = "" if wall_time is None else f", {wall_time:.2f} s wall"
    table = Table(title=f"Synchronization over {t0:g}-{t1:g} s ({steps} steps{wall})")
    table.add_column("side / joint", overflow="fold")
    table.add_column("RMS e (rad)", justify="right", overflow="fold")
    for w in windows:
        table.add_column(f"peak |e| {w} s", justify="right", overflow="fold")
    table.add_column(f"|e| < {metrics['settle_threshold']:g} after (s)", justify="right", overflow="fold")
    table.add_column("... until the first force (s)", justify="right", overflow="fold")
    quiet = "{:g}-{:g}".format(*metrics["quiet_windows"][-1]) if metrics["quiet_windows"] else None
    if quiet:
        table.add_column(f"RMS dq {quiet} s (rad/s)", justify="right", overflow="fold")
        table.add_column(f"p-p q {quiet} s (rad)", justify="right", overflow="fold")
    table.add_column("RMS tau (N m)", justify="right", overflow="fold")
    table.add_column("TV tau (N m)", justify="right", overflow="fold")

    def time(value: float | None) -> str:
        return "never" if value is None else f"{value:.3f}"

    for side, info in metrics["sides"].items():
        for joint, m in info["joints"].items():
            motion = [f"{m['quiet'][quiet]['rms_dq']:.4g}", f"{m['quiet'][quiet]['peak_to_peak_q']:.4g}"] if quiet else []
            table.add_row(f"{side} {joint[-1]}", f"{m['rms_error'][f'{t0:g}-{t1:g}']:.4g}",
                          *[f"{m['peak_error_in_force_window'][w]:.4g}" for w in windows],
                          time(m["settling_time"]), time(m["settling_time_before_force"]), *motion,
                          f"{m['rms_torque']:.4g}", f"{m['torque_total_variation']:.4g}")
    console.print(table)
    a, b = metrics["late_window"]
    slopes = ", ".join(f"{side} {_rate(info['late_slope']['omega_hat'])}" for side, info in metrics["sides"].items())
    console.print(f"omega_hat slope over {a:g}-{b:g} s (N m/s): {slopes}")
    energy = metrics.get("energy")
    if energy:
        ports = [f"{name} {energy[key]:.4g}" for name, key in (("operator -> master", "operator"),
                                                                 ("environment -> slave", "environment"))
                 if energy[key] is not None]
        ports += [f"{side} controller -> arm {value:.4g}" for side, value in energy["controllers"].items()]
        block = energy["block"]
        console.print(f"energy (J): {', '.join(ports)}; passivity observer of the communication block: "
                      f"least {block['min']:.4g} at {block['min_time']:.4g} s, final {block['final']:.4g}"
                      + (" (active: it generated energy)" if block["min"] < -ROUNDING else " (passive)"))
    contact = metrics.get("contact")
    if contact:
        console.print(f"contact: first at {time(contact['first_contact'])} s, stable at "
                      f"{time(contact['stable_contact'])} s after {contact['bounces']} bounces, "
                      f"{contact['contact_losses']} losses, peak force {contact['peak_contact_force']:.4g} N, "
                      f"peak penetration {1e3 * contact['peak_penetration']:.3g} mm")
        for w, m in contact["windows"].items():
            console.print(f"  {w} s: operator's push {m['mean_operator_force']:.4g} N, contact force "
                          f"{m['mean_contact_force']:.4g} N, RMS difference {m['rms_force_tracking_error']:.4g} N, "
                          f"master {100 * m['mean_master_depth']:.3g} cm past the wall")


def _print_declared(metrics: dict, steps: int, wall_time: float | None, console: Console) -> None:
    """The summary of a declared analysis: a row per tracked element and per effort,
    the ports' work and the blocks' observers."""
    t0, t1 = metrics["time_span"]
    wall = "" if wall_time is None else f", {wall_time:.2f} s wall"
    table = Table(title=f"Tracking over {t0:g}-{t1:g} s ({steps} steps{wall})")
    for heading in ("declaration / element", "RMS error", "settles after (s)"):
        table.add_column(heading, justify="left" if heading.startswith("decl") else "right", overflow="fold")
    span = f"{t0:g}-{t1:g}"
    for name, elements in metrics["tracking"].items():
        for k, m in elements.items():
            settled = m["settling_time"]
            table.add_row(f"{name} {k}", f"{m['rms_error'][span]:.4g}", "never" if settled is None else f"{settled:.3f}")
    console.print(table)
    for name, elements in metrics["efforts"].items():
        console.print(f"effort {name}: RMS " + ", ".join(f"{m['rms']:.4g}" for m in elements.values()))
    if metrics["ports"]:
        console.print("work through the ports (J): " + ", ".join(f"{name} {p['work']:.4g}"
                                                                 for name, p in metrics["ports"].items()))
    for name, b in metrics["blocks"].items():
        console.print(f"passivity observer of {name}: least {b['min']:.4g} at {b['min_time']:.4g} s, final "
                      f"{b['final']:.4g}" + (" (active: it generated energy)" if b["min"] < -ROUNDING else " (passive)"))


def write_summary(out: Path, metrics: dict, steps: int) -> None:
    """The summary, as printed but for the wall time, into ``out/summary.txt`` (the same
    bytes for the same scenario)."""
    buf = io.StringIO()
    print_summary(metrics, steps, None, Console(file=buf, width=WIDE, color_system=None, force_terminal=False))
    write_atomically(out / "summary.txt", buf.getvalue())


def _rate(value: float | None) -> str:
    return "-" if value is None else f"{value:.3g}"
