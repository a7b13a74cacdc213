"""Sweep specifications: a study's ``sweep`` expanded into named variants.

A sweep is a list of *factors*; the variants are their cartesian product, the first
factor outermost. Each factor has levels, and each level sets *targets* of the base
scenario:

* ``instance.parameter``: a parameter of an instance (``channel_*.loss_rate``: a glob
  over the base's instance names, every match set alike);
* ``instance``: the whole instance, replaced by the level's value
  (``{"fmu": ..., "parameters": ...}``: an FMU choice), or ``null`` for the base's;
* ``experiment.entry``: an experiment entry (``experiment.step``).

The factors:

* a **dimension** ``{"name", "set": [targets], "values": [...], "names", "labels"}``:
  one level per value; with several targets each value is a list, one entry per
  target, and the targets advance together;
* a **zip** ``{"zip": [dimension, ...]}``: dimensions of one length advancing together
  (level k sets the k-th value of each; its name and label join theirs);
* **samples** ``{"name", "samples": N, "method": "random" | "lhs", "seed",
  "distributions": {target: {"uniform": [low, high]} | {"normal": [mean, sd]} |
  {"loguniform": [low, high]} | {"choice": [values]}}}``: N draws, each a level; a
  Latin hypercube (``scipy.stats.qmc.LatinHypercube``) or independent uniforms, turned
  into each distribution by its inverse CDF, reproducible from ``seed``;
* **seeds** ``{"seeds": K | [s1, s2, ...], "base", "set"}``: one level per seed, for
  Monte Carlo over the random network; K seeds are ``base, base + 1, ...``. A level
  with seed ``s`` sets each target (default: every instance parameter named ``seed``
  of the base's FMUs) to its own stream's seed, drawn from
  ``numpy.random.SeedSequence([s, k])`` for the k-th target, so that two channels
  never share a stream.

A variant's name joins its levels' names with ``_`` and its label their labels with
``, ``; its *swept values* (a column each in the comparison) are every factor's level
name and every target's value where it is a number or a string. Each variant also
keeps its *design*: the level of every dimension or zip factor, its seed, and which
targets the seed set; a dimension or zip names with ``reference`` the level that
paired differences are taken against (default: its first).
"""
from __future__ import annotations

import copy
import fnmatch
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from .scenario import ScenarioError

#: The largest seed a seeds factor takes (the tables hold seeds as 64-bit integers).
LARGEST_SEED = 2**63 - 1
#: The most variants a sweep makes (each is a scenario document in memory, then a run).
MOST_VARIANTS = 10_000

#: The swept column of a seeds factor (statistics group the variants that differ only there).
SEED = "seed"


@dataclass(frozen=True)
class Level:
    """One level of a factor: its name and label, the targets it sets (target ->
    value, globs already expanded), the swept values it adds."""

    name: str
    label: str
    sets: dict[str, Any]
    swept: dict[str, Any] = field(default_factory=dict)
    #: The factor's name (None: a seeds factor).
    factor: str | None = None


@dataclass(frozen=True)
class Expanded:
    """One variant of a sweep: name, label, the base document with its levels applied,
    the instances it changes, its swept values and its design (``levels``: factor ->
    level name of every factor but the seeds; ``seed`` and the targets it set)."""

    name: str
    label: str
    document: dict
    changed: frozenset[str]
    swept: dict[str, Any]
    levels: dict[str, str] = field(default_factory=dict)
    seed: int | None = None
    seeded: tuple[str, ...] = ()


def references(variants: Iterable[Expanded], factors: list[dict]) -> dict[str, str]:
    """Factor -> its reference level (its ``reference``, else its first), of every
    dimension and zip of the sweep ``factors`` (the study's ``$.sweep``)."""
    named = {_factor_name(spec): spec.get("reference") for spec in factors if "values" in spec or "zip" in spec}
    out: dict[str, str] = {}
    for v in variants:
        for factor, level in v.levels.items():
            if factor in named:
                out.setdefault(factor, named[factor] or level)
    return out


def _factor_name(spec: dict) -> str:
    """The name of a dimension (its ``name``, else its first target's last part) or of
    a zip (its dimensions' names joined with ``+``)."""
    if "zip" in spec:
        return "+".join(_factor_name(d) for d in spec["zip"])
    return spec.get("name") or spec["set"][0].rpartition(".")[2]


def _fail(file: Path, path: str, message: str):
    raise ScenarioError(file, path, message)


def _targets(file: Path, where: str, base: dict, pattern: str) -> list[str]:
    """The targets a pattern names: globs over the base's instances expanded, sorted."""
    head, dot, rest = pattern.partition(".")
    if head == "experiment" and dot:
        return [pattern]
    matches = sorted(n for n in base["instances"] if fnmatch.fnmatchcase(n, head))
    if not matches:
        _fail(file, where, f"'{pattern}': the base scenario has no instance matching '{head}'")
    return [f"{n}{dot}{rest}" for n in matches]


def _name(value: Any) -> str:
    """A level name made from a value (the characters a variant name may hold)."""
    text = repr(value) if isinstance(value, float) else str(value)
    return "".join(c if c.isalnum() or c in "._+-" else "-" for c in text)


def _dimension(file: Path, where: str, base: dict, spec: dict) -> list[Level]:
    patterns = spec["set"]
    values = spec["values"]
    names, labels = spec.get("names"), spec.get("labels")
    factor = _factor_name(spec)
    for key, given in (("names", names), ("labels", labels)):
        if given is not None and len(given) != len(values):
            _fail(file, f"{where}.{key}", f"{len(given)} {key} for {len(values)} values")
    levels = []
    for k, value in enumerate(values):
        row = value if len(patterns) > 1 else [value]
        if len(patterns) > 1 and (not isinstance(value, list) or len(value) != len(patterns)):
            _fail(file, f"{where}.values[{k}]", f"a list of {len(patterns)} values, one per target in 'set'")
        sets, swept = {}, {factor: None}
        for pattern, v in zip(patterns, row):
            if "." not in pattern and v is not None and not (isinstance(v, dict) and "fmu" in v):
                _fail(file, f"{where}.values[{k}]", f"'{pattern}' is an instance: its value is an instance "
                                                     "({\"fmu\": ..., \"parameters\": ...}) or null")
            for target in _targets(file, f"{where}.set", base, pattern):
                sets[target] = v
            if isinstance(v, (int, float, str)) and not isinstance(v, bool):
                swept[pattern] = v
        if names is None and any(isinstance(v, (dict, list)) for v in row):
            _fail(file, f"{where}.names", "give the levels' names: a value that is an object names none")
        name = names[k] if names is not None else "-".join(_name(v) for v in row)
        swept[factor] = name
        levels.append(Level(name, labels[k] if labels is not None else name, sets, swept, factor))
    _check_reference(file, where, spec, levels)
    return levels


def _check_reference(file: Path, where: str, spec: dict, levels: list[Level]) -> None:
    if "reference" in spec and spec["reference"] not in [lv.name for lv in levels]:
        _fail(file, f"{where}.reference", f"no level is named '{spec['reference']}' "
                                          f"(levels: {', '.join(lv.name for lv in levels)})")


def _zip(file: Path, where: str, base: dict, spec: dict) -> list[Level]:
    parts = [_dimension(file, f"{where}.zip[{i}]", base, d) for i, d in enumerate(spec["zip"])]
    if len({len(p) for p in parts}) != 1:
        _fail(file, f"{where}.zip", f"dimensions of different lengths ({', '.join(str(len(p)) for p in parts)})")
    levels = [Level(name, ", ".join(lv.label for lv in row), {k: v for lv in row for k, v in lv.sets.items()},
                    {k: v for lv in row for k, v in lv.swept.items()}, _factor_name(spec))
              for row in zip(*parts) for name in ["_".join(lv.name for lv in row)]]
    _check_reference(file, where, spec, levels)
    return levels


def _inverse(file: Path, where: str, dist: dict, u: np.ndarray) -> list:
    """Uniforms ``u`` in [0, 1) through the inverse CDF of one distribution."""
    from scipy import stats

    (kind, args), = dist.items()
    if kind == "choice":
        return [args[min(int(x * len(args)), len(args) - 1)] for x in u]
    a, b = args
    if kind == "uniform":
        return [float(a + x * (b - a)) for x in u]
    if kind == "normal":
        return [float(v) for v in stats.norm.ppf(u, loc=a, scale=b)]
    if not 0 < a < b:
        _fail(file, where, f"loguniform needs 0 < low < high, got [{a}, {b}]")
    return [float(math.exp(math.log(a) + x * (math.log(b) - math.log(a)))) for x in u]


def _samples(file: Path, where: str, base: dict, spec: dict) -> list[Level]:
    from scipy.stats import qmc

    n, dists = spec["samples"], spec["distributions"]
    factor = spec.get("name", "sample")
    seed = spec.get("seed", 0)
    if spec.get("method", "random") == "lhs":
        u = qmc.LatinHypercube(d=len(dists), seed=np.random.default_rng(seed)).random(n)
    else:
        u = np.random.default_rng(seed).random((n, len(dists)))
    for pattern in dists:
        if "." not in pattern:  # a number drawn in place of an instance
            _fail(file, f"{where}.distributions", f"'{pattern}' names a whole instance: a sample sets "
                                                  "instance.parameter or experiment.entry")
    drawn = {pattern: _inverse(file, f"{where}.distributions.{pattern}", d, u[:, j])
             for j, (pattern, d) in enumerate(dists.items())}
    digits = len(str(n - 1))
    levels = []
    for k in range(n):
        sets = {t: drawn[p][k] for p in dists for t in _targets(file, f"{where}.distributions", base, p)}
        name = f"{factor}{k:0{digits}d}"
        levels.append(Level(name, f"{factor} {k}", sets, {factor: name, **{p: drawn[p][k] for p in dists}}, factor))
    return levels


def stream_seed(seed: int, k: int) -> int:
    """The seed of the k-th target at a level of seed ``seed`` (a 31-bit Integer)."""
    return int(np.random.SeedSequence([seed, k]).generate_state(1)[0] & 0x7FFFFFFF)


def _seeds(file: Path, where: str, base: dict, spec: dict, seed_targets: Callable[[], list[str]]) -> list[Level]:
    given = spec["seeds"]
    seeds = list(range(spec.get("base", 0), spec.get("base", 0) + given)) if isinstance(given, int) else given
    if max(seeds) > LARGEST_SEED:  # the tables hold the seed column as int64
        _fail(file, f"{where}.{'base' if isinstance(given, int) else 'seeds'}",
              f"seed {max(seeds)} is beyond 2^63 - 1, the largest the tables hold")
    if "set" in spec:
        for p in spec["set"]:
            head, dot, _ = p.partition(".")
            if not dot or head == "experiment":
                _fail(file, f"{where}.set", f"'{p}' is no instance parameter: a seed sets instance.parameter")
        targets = [t for p in spec["set"] for t in _targets(file, f"{where}.set", base, p)]
    else:
        targets = seed_targets()
        if not targets:
            _fail(file, where, "no instance of the base has a parameter named 'seed': name the targets in 'set'")
    return [Level(f"seed{s}", f"seed {s}", {t: stream_seed(s, k) for k, t in enumerate(targets)}, {SEED: s})
            for s in seeds]


def apply(file: Path, doc: dict, sets: dict[str, Any]) -> set[str]:
    """Set the targets ``sets`` in the scenario document ``doc`` (in place); returns the
    instances changed. An instance's FMU path is relative to the study ``file``."""
    changed = set()
    for target, value in sets.items():
        head, dot, rest = target.partition(".")
        if head == "experiment" and dot:
            doc["experiment"][rest] = value
            continue
        if not dot:
            if value is not None:  # None: the base's instance
                new = copy.deepcopy(value)
                if new["fmu"].endswith(".fmu"):
                    new["fmu"] = str((file.parent / new["fmu"]).resolve())
                doc["instances"][head] = new
                changed.add(head)
        else:
            doc["instances"][head].setdefault("parameters", {})[rest] = value
            changed.add(head)
    return changed


def expand(file: Path, base: dict, factors: list[dict], seed_targets: Callable[[], list[str]]) -> list[Expanded]:
    """The variants of the sweep ``factors`` (the study's ``$.sweep``) on the base
    document; ``seed_targets`` lists the base's ``instance.seed`` parameters (asked
    only when a seeds factor names no targets); none without factors."""
    if not factors:
        return []
    per_factor: list[list[Level]] = []
    for i, spec in enumerate(factors):
        where = f"$.sweep[{i}]"
        if "zip" in spec:
            per_factor.append(_zip(file, where, base, spec))
        elif "samples" in spec:
            per_factor.append(_samples(file, where, base, spec))
        elif "seeds" in spec:
            per_factor.append(_seeds(file, where, base, spec, seed_targets))
        else:
            per_factor.append(_dimension(file, where, base, spec))
    count = math.prod(len(levels) for levels in per_factor)
    if count > MOST_VARIANTS:  # refused before a single document is copied
        raise ScenarioError(file, "$.sweep", f"makes {count:,} variants; a sweep makes at most {MOST_VARIANTS:,}")
    variants = []
    for combo in _product(per_factor):
        doc = copy.deepcopy(base)
        changed: set[str] = set()
        swept: dict[str, Any] = {}
        for level in combo:
            changed |= apply(file, doc, level.sets)
            swept.update(level.swept)
        seeding = [lv for lv in combo if SEED in lv.swept]
        variants.append(Expanded("_".join(lv.name for lv in combo), ", ".join(lv.label for lv in combo), doc,
                                 frozenset(changed), swept, {lv.factor: lv.name for lv in combo if lv.factor},
                                 seeding[0].swept[SEED] if seeding else None,
                                 tuple(t for lv in seeding for t in lv.sets)))
    return variants


def _product(levels: list[list[Level]]) -> Iterable[tuple[Level, ...]]:
    if not levels:
        return [()]
    return [(first, *rest) for first in levels[0] for rest in _product(levels[1:])]
