"""The table printed at the end of a run: one row per side and joint."""
from __future__ import annotations

from rich.console import Console
from rich.table import Table


def print_summary(metrics: dict, steps: int, wall_time: float, console: Console | None = None) -> None:
    """Print the run's synchronization and torque metrics (``metrics.json``'s content)
    with its step count and wall time (s)."""
    console = console or Console()
    windows = [f"{a:g}-{b:g}" for a, b in metrics["force_windows"]]
    t0, t1 = metrics["time_span"]
    table = Table(title=f"Synchronization over {t0:g}-{t1:g} s ({steps} steps, {wall_time:.2f} s wall)")
    table.add_column("side / joint")
    table.add_column("RMS e (rad)", justify="right")
    for w in windows:
        table.add_column(f"peak |e| {w} s", justify="right")
    table.add_column(f"|e| < {metrics['settle_threshold']:g} after (s)", justify="right")
    table.add_column("RMS tau (N m)", justify="right")
    table.add_column("TV tau (N m)", justify="right")
    for side, info in metrics["sides"].items():
        for joint, m in info["joints"].items():
            settle = m["settling_time"]
            table.add_row(f"{side} {joint[-1]}", f"{m['rms_error'][f'{t0:g}-{t1:g}']:.4g}",
                          *[f"{m['peak_error_in_force_window'][w]:.4g}" for w in windows],
                          "never" if settle is None else f"{settle:.3f}",
                          f"{m['rms_torque']:.4g}", f"{m['torque_total_variation']:.4g}")
    console.print(table)
