"""Every bundled study gives the same results on the C twins (``"c_twins": true``,
``compare --c-twins``) as on the pythonfmu FMUs: each variant's recorded time series to
the bit over 0.3 s, the pythonfmu run on the Python loop against the twins on the
native loop (up to six variants of a study, spread over its sweep)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SCENARIOS, variant_documents
from orchestrator import build, loops
from orchestrator.runner import simulate
from orchestrator.scenario import from_document, with_overrides

STOP = 0.3
MOST = 6


def _cases() -> list[tuple[str, str]]:
    cases = []
    for file in sorted(SCENARIOS.glob("*.json")):
        if "base" not in json.loads(file.read_text()):
            continue
        names = list(variant_documents(file.name))
        cases += [(file.name, n) for n in names[::-(-len(names) // MOST)]]
    return cases


CASES = _cases()


def _table(base, doc: dict, loop: str) -> np.ndarray:
    _, table = simulate(with_overrides(from_document(base, doc, build.resolve_model), stop=STOP), loop=loop)
    return np.column_stack(table.table())


@pytest.mark.slow
@pytest.mark.parametrize("study, variant", CASES, ids=[f"{f[:-5]}-{n}" for f, n in CASES])
def test_every_study_gives_the_same_results_on_the_c_twins(fmus, study, variant):
    base, doc = variant_documents(study)[variant]
    doc = {**doc, "instances": {n: {**i, "fmu": next((m for m, t in build.C_TWINS.items() if t == i["fmu"]), i["fmu"])}
                                for n, i in doc["instances"].items()}}  # every model as pythonfmu
    twins = build.with_c_twins(doc)
    swapped = [n for n, i in doc["instances"].items() if i["fmu"] != twins["instances"][n]["fmu"]]
    assert swapped, "a variant with no model that has a C twin proves nothing"
    python = _table(base, doc, "python")
    assert python.shape[0] > 100
    loop = "python" if loops.native.unavailable() else "native"
    assert np.array_equal(python, _table(base, twins, loop), equal_nan=True)
