"""How a declared analysis is reported: the layout of ``metrics.json``, the names of
energy.csv's columns, the figures of a run and the signals a study overlays.

:class:`Report` reports the declarations as they are (docs/analysis.md): metrics.json
holds the sections ``tracking``, ``efforts``, ``states``, ``ports``, ``blocks`` and
``contacts`` keyed by the declared names (a vector's elements ``"1"``, ``"2"``, ...), and
a run draws ``fig_tracking_<name>.png`` and ``fig_effort_<name>.png`` (one panel per
element) and ``fig_energy.png``. A preset (:mod:`.teleoperation`) is a report of its
own layout over the declarations it expands to.
"""
from __future__ import annotations

from pathlib import Path
from typing import Collection, Mapping, Sequence

import numpy as np

from .declarations import Declarations


class Report:
    """The declarations' own layout."""

    def metrics(self, result: dict) -> dict:
        """metrics.json's content from :meth:`.metrics.MetricsObserver.result`."""
        return result

    def energy_table(self, columns: list[str], rows: np.ndarray) -> tuple[list[str], np.ndarray]:
        """energy.csv from the meter's table (columns ``time``, ``E_obs.<block>_min``,
        ``<port>_max``, ...)."""
        return columns, rows

    def series(self, declared: Declarations) -> dict[str, str]:
        """The signals a study's overlay figures draw, ``<name>.e[k]`` (a tracking pair's
        declared error) and ``<name>.tau[k]`` (an effort) -> ``instance.variable``; a
        computed error is no recorded signal, and has none."""
        out = {f"{name}.e[{k + 1}]": s for name, t in declared.tracking.items() for k, s in enumerate(t.error or ())}
        out.update({f"{name}.tau[{k + 1}]": s for name, signals in declared.efforts.items()
                    for k, s in enumerate(signals)})
        return out

    def figure_columns(self, declared: Declarations, outputs: Collection[str]) -> list[str]:
        """The outputs the figures draw."""
        names = []
        for t in declared.tracking.values():
            names += [*(t.error or ()), *t.follower, *(t.reference or ())]
        for signals in declared.efforts.values():
            names += signals
        return [n for n in dict.fromkeys(names) if n in outputs]

    def write_figures(self, out: Path, declared: Declarations, t: np.ndarray, data: np.ndarray,
                      columns: Sequence[str], energy: tuple[list[str], np.ndarray], contacts: Mapping) -> None:
        """A figure per tracking pair (its error) and per effort, and the energies."""
        from .figures import panels, write_energy_bands

        col = {c: i for i, c in enumerate(columns)}
        for name, tr in declared.tracking.items():
            errors = [data[:, col[e]] for e in tr.error] if tr.error else \
                [data[:, col[f]] - data[:, col[r]] for f, r in zip(tr.follower, tr.reference)]
            panels(out / f"fig_tracking_{name}.png", f"Tracking error, {name}", t,
                   [[(e, f"error of {f}")] for e, f in zip(errors, tr.follower)], "error")
        for name, signals in declared.efforts.items():
            panels(out / f"fig_effort_{name}.png", f"Effort, {name}", t,
                   [[(data[:, col[s]], s)] for s in signals], "effort")
        if len(energy[0]) > 1:
            write_energy_bands(out / "fig_energy.png", *energy)
