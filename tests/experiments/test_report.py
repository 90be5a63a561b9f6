"""Report statistics on hand-made examples with known answers and a slow reference loop."""

import numpy as np
import pytest

from antplan.experiments.evaluate import COLUMNS
from antplan.experiments.report import (
    bootstrap_indices,
    fraction_bootstrap,
    paired_bootstrap,
    summarise,
    table_csv,
    table_markdown,
)


def test_paired_bootstrap_equals_a_slow_loop_over_the_same_resamples():
    base = [1000.0, 800.0, 900.0, 1200.0, 700.0]
    other = [950.0, 820.0, 850.0, 1000.0, 700.0]
    idx = bootstrap_indices(len(base), 400, seed=3)
    slow = []
    for row in idx:
        b = sum(base[i] for i in row)
        o = sum(other[i] for i in row)
        slow.append(100 * (1 - o / b))
    point, lo, hi = paired_bootstrap(base, other, idx=idx)
    assert point == pytest.approx(100 * (1 - 4320 / 4600))  # by hand: 6.087 %
    assert lo == pytest.approx(np.percentile(slow, 2.5))
    assert hi == pytest.approx(np.percentile(slow, 97.5))
    assert lo < point < hi


def test_paired_bootstrap_two_sequences_known_distribution():
    # resamples: (0,0) p=1/4 -> 10 %, mixed p=1/2 -> 5 %, (1,1) p=1/4 -> 0 %
    point, lo, hi = paired_bootstrap([100, 100], [90, 100], n_boot=20000, seed=0)
    assert point == pytest.approx(5.0)
    assert lo == pytest.approx(0.0) and hi == pytest.approx(10.0)
    idx = bootstrap_indices(2, 20000, seed=0)
    frac_both_first = np.mean((idx == 0).all(axis=1))
    assert frac_both_first == pytest.approx(0.25, abs=0.01)


def test_paired_bootstrap_identical_ratio_gives_a_point_interval():
    base = np.array([100.0, 200.0, 300.0])
    point, lo, hi = paired_bootstrap(base, 0.9 * base)
    assert point == pytest.approx(10.0) and lo == pytest.approx(10.0) and hi == pytest.approx(10.0)


def test_oracle_fraction_by_hand():
    point, lo, hi = fraction_bootstrap([100, 100], [95, 95], [90, 90])
    assert (point, lo, hi) == pytest.approx((0.5, 0.5, 0.5))
    point, _, _ = fraction_bootstrap([100, 200], [100, 180], [80, 180])
    assert point == pytest.approx(20 / 40)


def _rows(costs):
    """Rows from {planner: {(env, seq): [task costs]}}."""
    cols = {k: [] for k in COLUMNS}
    for p, seqs in costs.items():
        for (e, s), cs in seqs.items():
            for i, c in enumerate(cs):
                for k, v in zip(
                    cols,
                    (e, s, i, p, "A:red", c, 7 if i == 0 else 0, 0.01, 0.0, 1, False),
                    strict=True,
                ):
                    cols[k].append(v)
    return {
        k: np.array(v, dtype=object if k in ("planner", "task") else None) for k, v in cols.items()
    }


def test_summarise_table_by_hand():
    rows = _rows(
        {
            "myopic": {(1, 0): [100, 300], (1, 1): [200, 200]},
            "ap": {(1, 0): [110, 250], (1, 1): [200, 180]},
        }
    )
    s = summarise(rows)
    by = {e["planner"]: e for e in s["table"]}
    assert by["myopic"]["avg_cost"] == pytest.approx(200.0)
    assert by["ap"]["avg_cost"] == pytest.approx(185.0)
    assert by["ap"]["improvement_pct"] == pytest.approx(7.5)
    # per-sequence means of ap are 180 and 190: half-width 1.96 * sd / sqrt(2)
    assert by["ap"]["ci95"] == pytest.approx(1.96 * np.std([180, 190], ddof=1) / np.sqrt(2))
    assert by["ap"]["prep_cost_per_sequence"] == pytest.approx(7.0)
    md, csv = table_markdown(s), table_csv(s)
    assert "A.P." in md and "785.1" in md and "7.5 %" in md
    assert csv.splitlines()[0].startswith("planner,label")
