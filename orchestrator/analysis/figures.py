"""PNG figures of a teleoperation run, one per figure 2-9 of the paper, drawn from
the recorded rows of the outputs :func:`columns` names."""
from __future__ import annotations

import io
from pathlib import Path
from typing import Sequence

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


def columns(analysis: dict) -> list[str]:
    """The outputs (``instance.variable``) the figures plot."""
    m, s = analysis["master"], analysis["slave"]
    names = [f"{s['channel']}.delay", f"{m['channel']}.delay"]
    if analysis.get("operator"):
        names += [f"{analysis['operator']}.F[1]", f"{analysis['operator']}.F[2]"]
    for side in (m, s):
        names += [f"{side['plant']}.q[{j}]" for j in (1, 2)]
    for side in (m, s):
        names += [f"{side['controller']}.{v}" for v in ("e[1]", "e[2]", "W_norm", "omega_hat", "tau[1]", "tau[2]")]
    return names


def write_figures(out: Path, analysis: dict, t: np.ndarray, data: np.ndarray,
                  columns: Sequence[str]) -> list[Path]:
    """Write fig2_delays.png .. fig9_torques.png into ``out``; returns the paths."""
    col = {c: i for i, c in enumerate(columns)}
    m, s = analysis["master"], analysis["slave"]

    def x(name: str) -> np.ndarray:
        return data[:, col[name]]

    def plot(filename: str, title: str, ylabel: str, curves, panels: int = 1):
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
    return paths
