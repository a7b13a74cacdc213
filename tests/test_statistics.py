"""What a study's numbers say: convergence per column against an analytic refinement,
paired differences over common seeds against scipy on constructed data, conditions
that no seed reaches run once, and missing values kept missing."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from orchestrator.analysis import convergence, seeds
from test_network import MS, Host
from orchestrator.study import read_study
from teleopmodels.network import seed_reaches

PROJECT = Path(__file__).resolve().parent.parent
SCENARIOS = PROJECT / "scenarios"

STEPS = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5]


@pytest.mark.parametrize("p", [1.0, 2.0, 0.5])
def test_observed_order_is_the_exponent_of_an_analytic_error(p):
    # x(h) = 3 + 7 h^p at steps of unequal ratios (2, 2.5, 2, 2): Richardson finds p
    x = [3.0 + 7.0 * h ** p for h in STEPS]
    for i in range(1, len(STEPS) - 1):
        assert convergence.observed_order(tuple(STEPS[i - 1:i + 2]), tuple(x[i - 1:i + 2])) == pytest.approx(p, rel=1e-8)


def test_an_oscillating_column_has_no_order_and_a_growing_one_a_power():
    assert convergence.observed_order((1e-3, 5e-4, 2e-4), (1.0, 2.0, 1.5)) is None  # differences change sign
    x = [2.0 * h ** -0.75 for h in STEPS]  # a total variation that grows as the step shrinks
    record = convergence.column_convergence(STEPS, x, 0.05)
    assert record["power"] == pytest.approx(-0.75, rel=1e-12)
    assert not any(record["converged"]) and record["converged_from"] is None


def test_converged_needs_every_finer_step_and_the_last_refinement_within_the_tolerance():
    # within 5 % of the finest at 1 ms and from 0.2 ms on, not at 0.5 ms: converged from 0.2 ms only
    x = [1.04, 1.08, 1.03, 1.01, 1.0]
    record = convergence.column_convergence(STEPS, x, 0.05)
    assert record["converged"] == [False, False, True, True, True]
    assert record["converged_from"] == 2e-4
    assert record["relative_difference"][1] == pytest.approx(0.08)
    # still moving at the last refinement: converged nowhere, not even at the finest step
    moving = convergence.column_convergence(STEPS, [1.0, 1.0, 1.0, 1.2, 1.0], 0.05)
    assert not any(moving["converged"])
    # a missing value (a time never reached) has no verdict
    missing = convergence.column_convergence(STEPS, [None, 1.0, 1.0, 1.0, 1.0], 0.05)
    assert missing["converged"][0] is False and missing["order"][1] is None


def test_the_convergence_table_orders_the_variants_from_coarse_to_fine(tmp_path):
    rows = {f"h{i}": {"a": 1.0 + h, "b": None if i == 0 else 2.0 * h ** 0.5} for i, h in enumerate(STEPS)}
    settings = {f"h{i}": h for i, h in enumerate(STEPS)}
    shuffled = dict(sorted(rows.items(), reverse=True))
    table = convergence.convergence_table(shuffled, settings)
    assert table["names"] == [f"h{i}" for i in range(len(STEPS))] and table["settings"] == STEPS
    assert table["columns"]["a"]["order"][1] == pytest.approx(1.0, rel=1e-8)
    assert table["columns"]["b"]["values"][0] is None


def _design(conditions: dict[str, dict], n: int, fixed: set[str] = frozenset()):
    """Variants ``<cond>_seed<k>`` of conditions with levels; a ``fixed`` condition ran once."""
    levels, seeds_of, labels = {}, {}, {}
    for cond, lv in conditions.items():
        for k in range(1, n + 1):
            if cond in fixed and k > 1:
                continue
            name = f"{cond}_seed{k}"
            levels[name], labels[name] = lv, f"{cond}, seed {k}"
            seeds_of[name] = tuple(range(1, n + 1)) if cond in fixed else (k,)
    return seeds.Design(levels, seeds_of, {"loss": "l0"}), labels


def test_paired_differences_find_a_known_shift_that_the_marginal_intervals_hide():
    from scipy import stats
    rng = np.random.default_rng(11)
    n = 16
    common = rng.normal(50.0, 5.0, n)  # what seed k does to every condition alike
    design, labels = _design({"a": {"loss": "l0"}, "b": {"loss": "l5"}, "c": {"loss": "l20"}}, n)
    rows = {}
    for k in range(1, n + 1):
        rows[f"a_seed{k}"] = {"rms_tau": common[k - 1] + rng.normal(0, 0.2)}
        rows[f"b_seed{k}"] = {"rms_tau": common[k - 1] + 1.0 + rng.normal(0, 0.2)}  # a shift of 1
        rows[f"c_seed{k}"] = {"rms_tau": common[k - 1] + rng.normal(0, 0.2)}  # none
    groups = seeds.conditions(design, labels)
    marginal = {r["condition"]: r for r in seeds.table(rows, groups)}
    assert marginal["b"]["ci_low"] < marginal["a"]["ci_high"]  # the marginal intervals overlap
    found = {r["condition"]: r for r in seeds.paired(rows, groups, design.references)}
    assert set(found) == {"b", "c"} and found["b"]["reference_condition"] == "a"
    for cond in ("b", "c"):
        x = np.array([rows[f"{cond}_seed{k}"]["rms_tau"] for k in range(1, n + 1)])
        y = np.array([rows[f"a_seed{k}"]["rms_tau"] for k in range(1, n + 1)])
        d = x - y
        r = found[cond]
        half = stats.t.ppf(0.975, n - 1) * d.std(ddof=1) / np.sqrt(n)
        assert r["n"] == n and r["mean"] == pytest.approx(d.mean(), rel=1e-13)
        assert r["ci_low"] == pytest.approx(d.mean() - half, rel=1e-12)
        assert r["p"] == pytest.approx(stats.ttest_rel(x, y).pvalue, rel=1e-12)
    assert found["b"]["ci_low"] > 0.5 and found["b"]["p"] < 1e-6  # the shift is found
    assert found["c"]["ci_low"] < 0.0 < found["c"]["ci_high"] and found["c"]["p"] > 0.05  # none is found


def test_a_deterministic_condition_stands_for_every_seed():
    design, labels = _design({"a": {"loss": "l0"}, "b": {"loss": "l5"}}, 8, fixed={"a"})
    rows = {"a_seed1": {"x": 10.0}, **{f"b_seed{k}": {"x": 10.0 + k} for k in range(1, 9)}}
    groups = seeds.conditions(design, labels)
    a = next(c for c in groups if c.label == "a")
    assert a.deterministic and set(a.runs) == set(range(1, 9)) and set(a.runs.values()) == {"a_seed1"}
    record = next(r for r in seeds.table(rows, groups) if r["condition"] == "a")
    assert record["deterministic"] and record["n"] == 1 and record["sd"] == 0.0 and record["ci_low"] == 10.0
    diff = next(r for r in seeds.paired(rows, groups, design.references) if r["condition"] == "b")
    assert diff["n"] == 8 and diff["mean"] == pytest.approx(4.5)  # each seed of b against a's one run


def test_the_seed_rule_says_when_a_channel_draws_nothing(fmus):
    defaults = {"mode": 1, "jitter_kind": 0, "jitter_scale": 0.0, "loss_kind": 1, "loss_rate": 0.0,
                "ge_loss_good": 0.0, "ge_loss_bad": 1.0}

    def reaches(**changes):
        return seed_reaches({**defaults, **changes}.__getitem__)

    assert not reaches() and not reaches(mode=0, jitter_kind=3, jitter_scale=0.01)
    assert not reaches(jitter_kind=3) and not reaches(loss_rate=1.0)  # zero scale; certain loss
    assert reaches(jitter_kind=3, jitter_scale=0.0025) and reaches(loss_rate=0.05) and reaches(loss_kind=2)
    assert not reaches(loss_kind=2, ge_loss_bad=0.0)

    def delivered(seed: int, **changes) -> list[tuple]:
        params = {**defaults, **changes, "seed": seed, "send_period": 0.001, "delay_kind": 0, "d0": 0.05}
        return Host(fmus, params).run(300 * MS, u=lambda t: np.sin(30.0 * t))

    # the rule against the FMU: two seeds give the same delivery exactly where it says no seed reaches
    assert delivered(1) == delivered(2)
    assert delivered(1, loss_rate=0.2) != delivered(2, loss_rate=0.2)


def test_the_monte_carlo_runs_its_deterministic_conditions_once():
    study = read_study(SCENARIOS / "network_montecarlo.json")
    assert len(study.variants) == 2 * 3 * 3 * 16 - 2 * 15
    kept = study.variants["proposed_j0_l0_seed1"]
    assert kept.seeds == tuple(range(1, 17)) and "proposed_j0_l0_seed2" not in study.variants
    assert study.variants["proposed_j0_l5_seed2"].seeds == (2,)
    assert study.references == {"law": "proposed", "jitter": "j0", "loss": "l0"}


def _no_nan(name: str):
    raise AssertionError(f"metrics.json holds {name}")


def test_a_table_of_wall_and_free_variants_and_pd_keeps_missing_values_missing(tmp_path, fmus):
    study = tmp_path / "mixed.json"
    pd = {"fmu": "PdPlusDampingController", "parameters": {"z_nom[1]": 2.898927, "z_nom[2]": 0.762432,
                                                             "z_nom[3]": 0.872784, "z_nom[4]": 3.3321, "z_nom[5]": 1.0032}}
    study.write_text(json.dumps({
        "base": str(SCENARIOS / "wall_contact.json"), "experiment": {"stop": 2.2, "step": 0.001},
        "recording": {"variables": ["master_ctrl.e*"]},
        "variants": {"proposed_wall": {}, "proposed_free": {"instances": {"environment": {"parameters": {"wall": False}}}},
                     "PD2_wall": {"instances": {"master_ctrl": pd, "slave_ctrl": pd}}}}))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "compare", str(study), "--out", str(out), "--jobs", "1"],
                          cwd=PROJECT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    table = pq.read_table(out / "comparison.parquet").to_pylist()
    by = {r["variant"]: r for r in table}
    assert set(by) == {"proposed_wall", "proposed_free", "PD2_wall"}
    assert by["proposed_wall"]["first_contact"] > 1.0 and by["proposed_free"]["first_contact"] is None
    assert by["proposed_wall"]["omega_final_master"] > 0.0 and by["PD2_wall"]["omega_final_master"] is None
    assert by["PD2_wall"]["w_slope_slave"] is None and by["PD2_wall"]["first_contact"] is not None
    metrics = json.loads((out / "PD2_wall" / "metrics.json").read_text(), parse_constant=_no_nan)
    assert metrics["sides"]["master"]["final_omega_hat"] is None  # null in JSON, not 0
    # the hold 3-6 s lies after a 2.2 s run: its averages are missing, not NaN
    assert metrics["contact"]["windows"]["3-6"]["mean_operator_force"] is None
    assert by["proposed_wall"]["fh_3-6"] is None and by["proposed_wall"]["push_3-6"] is None
    csv_rows = (out / "comparison.csv").read_text().splitlines()
    header = csv_rows[0].split(",")
    free = next(r for r in csv_rows if r.startswith("proposed_free")).split(",")
    assert free[header.index("first_contact")] == "" and free[header.index("rms_tau")] != ""
    md = (out / "comparison.md").read_text()
    cells = [c.strip() for c in next(line for line in md.splitlines() if line.startswith("| PD2_wall")).split("|")]
    heads = [c.strip() for c in md.splitlines()[2].split("|")]
    assert cells[heads.index("final omega_hat, master (N m)")] == "-"
    assert cells[heads.index("first contact (s)")] != "-"
