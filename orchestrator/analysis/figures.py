"""PNG figures of a run, drawn from the recorded rows: panels of any signals and the
energies' bands (any declared analysis), and the teleoperation preset's figures, one per
figure 2-9 of the paper, of the outputs :func:`columns` names."""
from __future__ import annotations

import io
from pathlib import Path
from typing import Collection, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..files import write_atomically  # noqa: E402


def save_png(fig, path: Path) -> None:
    """Write a matplotlib figure as a PNG (atomically, without a timestamp) and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    write_atomically(path, buf.getvalue())


def panels(path: Path, title: str, t: np.ndarray, curves: Sequence[Sequence[tuple[np.ndarray, str]]],
           ylabel: str) -> Path:
    """One panel per entry of ``curves`` (its ``(values, label)`` pairs) against ``t`` (s)."""
    fig, axes = plt.subplots(len(curves), 1, figsize=(7.5, 2.6 + 1.7 * len(curves)), sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], curves):
        for y, label in panel:
            ax.plot(t, y, label=label, lw=1.0)
        ax.set_ylabel(ylabel)
    axes[-1, 0].set_xlabel("time (s)")
    axes[0, 0].set_title(title)
    return _finish(fig, axes[:, 0], path)


def write_energy_bands(path: Path, columns: Sequence[str], data: np.ndarray) -> Path:
    """The energies of energy.csv's table: every port's work (the top of its bucket)
    and every block's passivity observer (its range in each bucket, shaded)."""
    col = {c: i for i, c in enumerate(columns)}
    names = [c[:-4] for c in columns if c.endswith("_max")]
    t = data[:, col["time"]]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    for name in (n for n in names if not n.startswith("E_obs")):
        top.plot(t, data[:, col[f"{name}_max"]], lw=1.0, label=name)
    top.set_ylabel("work through the port (J)")
    for k, name in enumerate(n for n in names if n.startswith("E_obs")):
        low, high = data[:, col[f"{name}_min"]], data[:, col[f"{name}_max"]]
        bottom.fill_between(t, low, high, color=f"C{k}", alpha=0.5, lw=0.0)
        bottom.plot(t, high, color=f"C{k}", lw=0.8, label=name)
    bottom.axhline(0.0, color="k", lw=0.6)
    bottom.set_ylabel("$E_{obs}$ (J)")
    bottom.set_xlabel("time (s)")
    bottom.set_title("Passivity observers (negative: the block has generated energy)")
    return _finish(fig, (top, bottom), path)


def columns(analysis: dict, outputs: Collection[str]) -> list[str]:
    """The outputs (``instance.variable``) the figures plot, of those the system has
    (a controller without adaptive estimates has no W_norm, omega_hat curves)."""
    m, s = analysis["master"], analysis["slave"]
    names = [f"{s['channel']}.delay", f"{m['channel']}.delay"]
    for role in ("operator", "environment"):
        if analysis.get(role):
            names += [f"{analysis[role]}.F[1]", f"{analysis[role]}.F[2]"]
    for side in (m, s):
        names += [f"{side['plant']}.q[{j}]" for j in (1, 2)]
    for side in (m, s):
        names += [f"{side['controller']}.{v}" for v in ("e[1]", "e[2]", "W_norm", "omega_hat", "tau[1]", "tau[2]")]
    return [n for n in names if n in outputs]


def write_figures(out: Path, analysis: dict, t: np.ndarray, data: np.ndarray,
                  columns: Sequence[str]) -> list[Path]:
    """Write fig2_delays.png .. fig9_torques.png into ``out`` (a figure none of whose
    curves was recorded is left out); returns the paths."""
    col = {c: i for i, c in enumerate(columns)}
    m, s = analysis["master"], analysis["slave"]

    def x(name: str) -> np.ndarray:
        return data[:, col[name]]

    def plot(filename: str, title: str, ylabel: str, curves, panels: int = 1):
        curves = [[(name, label) for name, label in panel if name in col] for panel in curves]
        if not any(curves):
            return None
        fig, axes = plt.subplots(panels, 1, figsize=(7.5, 2.6 + 1.7 * panels), sharex=True, squeeze=False)
        for k, ax in enumerate(axes[:, 0]):
            for name, label in curves[k]:
                ax.plot(t, x(name), label=label, lw=1.0)
            ax.set_ylabel(ylabel if panels == 1 else ylabel[k])
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        axes[-1, 0].set_xlabel("time (s)")
        axes[0, 0].set_title(title)
        fig.tight_layout()
        path = out / filename
        save_png(fig, path)
        return path

    paths = [
        plot("fig2_delays.png", "Communication delays (Fig. 2)", "delay (s)",
             [[(f"{s['channel']}.delay", "$d_m$ (master to slave)"), (f"{m['channel']}.delay", "$d_s$ (slave to master)")]]),
    ]
    if analysis.get("operator"):
        op = analysis["operator"]
        paths.append(plot("fig3_operator_force.png", "Human operator force (Fig. 3)", "force (N)",
                          [[(f"{op}.F[2]", "$f_h$, y"), (f"{op}.F[1]", "$f_h$, x")]]))
    paths += [
        plot("fig4_joint_positions.png", "Joint positions (Fig. 4)", "position (rad)",
             [[(f"{m['plant']}.q[{j}]", f"$q_{{m{j}}}$") for j in (1, 2)]
              + [(f"{s['plant']}.q[{j}]", f"$q_{{s{j}}}$") for j in (1, 2)]]),
        plot("fig5_master_error.png", "Synchronization error, master side (Fig. 5)", "error (rad)",
             [[(f"{m['controller']}.e[{j}]", f"$e_{{m{j}}}$") for j in (1, 2)]]),
        plot("fig6_slave_error.png", "Synchronization error, slave side (Fig. 6)", "error (rad)",
             [[(f"{s['controller']}.e[{j}]", f"$e_{{s{j}}}$") for j in (1, 2)]]),
        plot("fig7_W_hat.png", r"Adaptive weights $\|\hat W\|_F$ (Fig. 7)", "norm (1)",
             [[(f"{m['controller']}.W_norm", r"$\|\hat W_m\|$"), (f"{s['controller']}.W_norm", r"$\|\hat W_s\|$")]]),
        plot("fig8_omega_hat.png", r"Estimated bounds $\hat\omega$ (Fig. 8)", r"$\hat\omega$ (N m)",
             [[(f"{m['controller']}.omega_hat", r"$\hat\omega_m$"), (f"{s['controller']}.omega_hat", r"$\hat\omega_s$")]]),
        plot("fig9_torques.png", "Control torques (Fig. 9)", ("master torque (N m)", "slave torque (N m)"),
             [[(f"{m['controller']}.tau[{j}]", f"$\\tau_{{m{j}}}$") for j in (1, 2)],
              [(f"{s['controller']}.tau[{j}]", f"$\\tau_{{s{j}}}$") for j in (1, 2)]], panels=2),
    ]
    return [p for p in paths if p is not None]


def write_energy_figure(out: Path, columns: Sequence[str], data: np.ndarray) -> Path:
    """fig_energy.png from energy.csv's table: the port energies, and the passivity
    observer of the communication block (its range in each bucket, shaded)."""
    col = {c: i for i, c in enumerate(columns)}
    t = data[:, col["time"]]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    for name, label in (("operator", "operator -> master"), ("environment", "environment -> slave"),
                        ("master_controller", "master controller -> arm"),
                        ("slave_controller", "slave controller -> arm")):
        top.plot(t, data[:, col[f"{name}_max"]], lw=1.0, label=label)
    top.set_ylabel("energy (J)")
    top.set_title("Energy through the ports")
    low, high = data[:, col["E_obs_min"]], data[:, col["E_obs_max"]]
    bottom.fill_between(t, low, high, color="C0", alpha=0.5, lw=0.0)
    bottom.plot(t, high, color="C0", lw=0.8, label="$E_{obs}$ of the communication block")
    bottom.axhline(0.0, color="k", lw=0.6)
    bottom.set_ylabel("$E_{obs}$ (J)")
    bottom.set_xlabel("time (s)")
    bottom.set_title("Passivity observer (negative: the block has generated energy)")
    return _finish(fig, (top, bottom), out / "fig_energy.png")


def write_contact_figure(out: Path, analysis: dict, meter, where, t: np.ndarray, data: np.ndarray,
                         columns: Sequence[str]) -> Path:
    """fig_contact.png: the forces along the wall normal and the penetration, from the
    recorded rows; ``meter`` (a :class:`~.contact.ContactMeter`) gives the wall,
    ``where`` (a :class:`~.declarations.Position`) the slave tip it sees."""
    col = {c: i for i, c in enumerate(columns)}

    def pair(inst: str, name: str) -> np.ndarray:
        return data[:, [col[f"{inst}.{name}[{j}]"] for j in (1, 2)]]

    f_h = pair(analysis["operator"], "F") if analysis.get("operator") else None
    xs = where.of(data[:, [col[s] for s in where.signals]])
    pen, f_e, f_h = meter.normal(xs, pair(analysis["environment"], "F"), f_h)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    top.plot(t, f_h, lw=1.0, label="operator's push $f_h$")
    top.plot(t, np.where(pen > 0.0, f_e, 0.0), lw=1.0, label="contact force $f_e$")
    top.set_ylabel("force along the normal (N)")
    top.set_title("Force at the wall and force the operator feels")
    bottom.plot(t, 1e3 * np.maximum(pen, 0.0), lw=1.0, color="C2")
    bottom.set_ylabel("penetration (mm)")
    bottom.set_xlabel("time (s)")
    return _finish(fig, (top, bottom), out / "fig_contact.png")


def _finish(fig, axes, path: Path) -> Path:
    """Grid every panel, a legend where there are labelled curves, and save."""
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    save_png(fig, path)
    return path
