"""Shared test helper (``tests/`` is on ``sys.path``): evaluation rows made by hand.

``result_rows(costs, prep)``: the columns of an evaluation's ``results.parquet`` from
{planner: {(env, seq): [task costs]}}, with ``prep`` {planner: {(env, seq): cost}} on each
sequence's first task row, as the evaluation writes it."""

import numpy as np

from antplan.experiments.evaluate import COLUMNS


def result_rows(costs: dict, prep: dict | None = None) -> dict[str, np.ndarray]:
    prep = prep or {}
    cols = {k: [] for k in COLUMNS}
    for p, seqs in costs.items():
        for (e, s), cs in seqs.items():
            for i, c in enumerate(cs):
                pc = prep.get(p, {}).get((e, s), 0) if i == 0 else 0
                values = (e, s, i, p, "A:red", c, pc, 0.01, 0.0, 1 + i % 3, False)
                for k, v in zip(cols, values, strict=True):
                    cols[k].append(v)
    return {
        k: np.array(v, dtype=object if k in ("planner", "task") else None) for k, v in cols.items()
    }
