"""Report statistics on hand-made examples with known answers and slow reference loops."""

import json

import numpy as np
import pytest

from antplan.experiments.report import (
    BOOT_CHUNK,
    N_BOOT,
    bootstrap_sums,
    json_finite,
    summarise,
    table_csv,
    table_markdown,
    two_stage_draws,
)
from report_helpers import result_rows

_rows = result_rows


def _by(summary):
    return {e["planner"]: e for e in summary["table"]}


# -- the two-stage bootstrap against slow loops ------------------------------------------------
def _slow_sums(sizes, columns, n_boot, seed):
    """The two-stage resample sums by explicit loops over the same draws (same generator,
    same chunks): slot j of resample b takes group groups[b, j], then sizes[that group] units
    of it, units[b, j, m] for m < sizes[group]."""
    rng = np.random.default_rng(seed)
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    out = []
    for start in range(0, n_boot, BOOT_CHUNK):
        groups, units = two_stage_draws(np.array(sizes), min(BOOT_CHUNK, n_boot - start), rng)
        for b in range(len(groups)):
            total = np.zeros(columns.shape[1])
            for j in range(len(sizes)):
                g = groups[b, j]
                for m in range(sizes[g]):
                    total += columns[offsets[g] + units[b, j, m]]
            out.append(total)
    return np.array(out)


@pytest.mark.parametrize("sizes", [[3, 1, 5, 2], [4, 4, 4], [7], [1, 1]])
def test_bootstrap_sums_equal_a_slow_loop_over_the_same_draws(sizes):
    rng = np.random.default_rng(11)
    columns = rng.normal(1000, 300, size=(sum(sizes), 3))  # varied, non-constant ratios
    n_boot = BOOT_CHUNK + 37  # more than one chunk
    fast = bootstrap_sums(sizes, columns, n_boot=n_boot, seed=5)
    assert fast == pytest.approx(_slow_sums(sizes, columns, n_boot, seed=5), rel=1e-12)
    assert np.array_equal(fast, bootstrap_sums(sizes, columns, n_boot=n_boot, seed=5))


def test_two_stage_draws_are_uniform_at_both_stages():
    """Each unit's resample count has mean 1 and, for E groups of m units, variance
    (1 - 1/m) + (1 - 1/E): the within-group multinomial plus the group's binomial count."""
    n_groups, m = 5, 4
    counts = bootstrap_sums([m] * n_groups, np.eye(n_groups * m), n_boot=40_000, seed=1)
    assert counts.sum(axis=1) == pytest.approx(n_groups * m)  # every resample has all units
    assert counts.mean(axis=0) == pytest.approx(np.ones(n_groups * m), abs=0.03)
    want = (1 - 1 / m) + (1 - 1 / n_groups)
    assert counts.var(axis=0) == pytest.approx(np.full(n_groups * m, want), rel=0.05)
    units = two_stage_draws(np.array([3, 1, 5]), 2000, np.random.default_rng(0))[1]
    groups = two_stage_draws(np.array([3, 1, 5]), 2000, np.random.default_rng(0))[0]
    sizes = np.array([3, 1, 5])[groups]
    assert (units[:, :, 0] < sizes).all()  # a unit drawn inside its group


def _slow_improvement_interval(base, other, seed=0):
    """Improvement 100 (1 - sum other / sum base) over two-stage resamples, by loops over
    {env: [sequence totals]} dicts (units in (env, sequence) order), then its percentiles."""
    envs = sorted(base)
    sizes = [len(base[e]) for e in envs]
    b_cols = np.array([[x] for e in envs for x in base[e]], dtype=float)
    o_cols = np.array([[x] for e in envs for x in other[e]], dtype=float)
    b = _slow_sums(sizes, b_cols, N_BOOT, seed)[:, 0]
    o = _slow_sums(sizes, o_cols, N_BOOT, seed)[:, 0]
    return tuple(np.percentile(100 * (1 - o / b), [2.5, 97.5]))


def test_summarise_improvement_interval_equals_the_slow_loop_on_varied_data():
    rng = np.random.default_rng(3)
    costs = {"myopic": {}, "ap": {}}
    for e in range(4):
        gain = rng.uniform(-0.05, 0.2)  # a different effect in every environment
        for s in range(3 + e % 2):
            m = rng.integers(300, 1500, size=3)
            costs["myopic"][(e, s)] = list(m)
            costs["ap"][(e, s)] = list(np.round(m * (1 - gain) + rng.normal(0, 40, 3)))
    entry = _by(summarise(_rows(costs)))["ap"]
    totals = {
        p: {e: [sum(v) for (ee, _), v in sorted(costs[p].items()) if ee == e] for e in range(4)}
        for p in costs
    }
    lo, hi = _slow_improvement_interval(totals["myopic"], totals["ap"])
    assert (entry["improvement_lo"], entry["improvement_hi"]) == pytest.approx((lo, hi))
    assert entry["improvement_lo"] < entry["improvement_pct"] < entry["improvement_hi"]


# -- clustered examples: two-stage against sequence-level ---------------------------------------
def test_two_identical_clusters_known_two_stage_interval():
    """Environment 0 gains 10 % on each of its 10 sequences, environment 1 nothing. Two-stage:
    both environments drawn from 0 (p 1/4) gives 10 %, both from 1 (p 1/4) 0 %, so the
    interval is [0, 10]. Sequence-level: 10 % x (share of env-0 sequences among 20 drawn),
    Binomial(20, 1/2) / 20 has 2.5 / 97.5 % quantiles 6/20 and 14/20: [3, 7]."""
    myopic = {(e, s): [100] for e in (0, 1) for s in range(10)}
    ap = {(e, s): [90 if e == 0 else 100] for e in (0, 1) for s in range(10)}
    entry = _by(summarise(_rows({"myopic": myopic, "ap": ap})))["ap"]
    assert entry["improvement_pct"] == pytest.approx(5.0)
    assert (entry["improvement_lo"], entry["improvement_hi"]) == pytest.approx((0.0, 10.0))
    assert entry["improvement_seq_lo"] == pytest.approx(3.0, abs=0.5)
    assert entry["improvement_seq_hi"] == pytest.approx(7.0, abs=0.5)


def test_strong_between_environment_variation_widens_the_interval():
    rng = np.random.default_rng(0)
    costs = {"myopic": {}, "ap": {}}
    for e in range(8):
        level, gain = rng.uniform(500, 1200), rng.uniform(-0.05, 0.15)
        for s in range(30):
            m = rng.normal(level, 50, size=4).round()
            costs["myopic"][(e, s)] = list(m)
            costs["ap"][(e, s)] = list((m * (1 - gain) + rng.normal(0, 10, 4)).round())
    by = _by(summarise(_rows(costs)))
    ap, my = by["ap"], by["myopic"]
    env_width = ap["improvement_hi"] - ap["improvement_lo"]
    seq_width = ap["improvement_seq_hi"] - ap["improvement_seq_lo"]
    assert env_width > 2 * seq_width
    assert ap["improvement_lo"] < ap["improvement_pct"] < ap["improvement_hi"]
    # the average cost's interval is environment-level too: wider than the naive normal one
    means = [np.mean(v) for v in costs["myopic"].values()]
    naive = 1.96 * np.std(means, ddof=1) / np.sqrt(len(means))
    assert my["ci95"] > 2 * naive
    assert my["avg_cost_lo"] < my["avg_cost"] < my["avg_cost_hi"]


# -- preparation, net, and the last half ------------------------------------------------------
def test_net_of_preparation_and_last_half_by_hand():
    """Two sequences of 4 tasks. Myopic 1000 + 800; prep-myopic 780 + 620 after preparing for
    150 + 250. Plain 100 (1 - 1400/1800) = 22.2 %; net 100 (1 - 1800/1800) = 0 %; last half
    (tasks 3-4): myopic 600 + 500, prep 450 + 440: 100 (1 - 890/1100) = 19.1 %."""
    myopic = {(0, 0): [100, 300, 200, 400], (1, 0): [100, 200, 300, 200]}
    prep = {(0, 0): [80, 250, 150, 300], (1, 0): [60, 120, 240, 200]}
    rows = _rows(
        {"myopic": myopic, "prep-myopic": prep}, {"prep-myopic": {(0, 0): 150, (1, 0): 250}}
    )
    e = _by(summarise(rows))["prep-myopic"]
    assert e["improvement_pct"] == pytest.approx(100 * (1 - 1400 / 1800))
    assert e["prep_cost_per_sequence"] == pytest.approx(200.0)
    assert e["net_improvement_pct"] == pytest.approx(0.0)
    assert e["late_improvement_pct"] == pytest.approx(100 * (1 - 890 / 1100))
    assert e["net_improvement_lo"] <= e["net_improvement_pct"] <= e["net_improvement_hi"]


def test_last_half_of_an_odd_length_is_the_tasks_from_index_three_of_five():
    myopic = {(0, 0): [10, 10, 10, 100, 100], (1, 0): [10, 10, 10, 100, 100]}
    other = {(0, 0): [0, 0, 0, 50, 100], (1, 0): [0, 0, 0, 50, 100]}  # index >= 2.5: 3, 4
    e = _by(summarise(_rows({"myopic": myopic, "ap": other})))["ap"]
    assert e["late_improvement_pct"] == pytest.approx(25.0)


# -- the table --------------------------------------------------------------------------------
def test_summarise_table_by_hand():
    rows = _rows(
        {
            "myopic": {(1, 0): [100, 300], (1, 1): [200, 200]},
            "ap": {(1, 0): [110, 250], (1, 1): [200, 180]},
        },
        {"ap": {(1, 0): 7, (1, 1): 7}},
    )
    s = summarise(rows)
    by = _by(s)
    assert by["myopic"]["avg_cost"] == pytest.approx(200.0)
    assert by["ap"]["avg_cost"] == pytest.approx(185.0)
    assert by["ap"]["improvement_pct"] == pytest.approx(7.5)
    assert by["ap"]["net_improvement_pct"] == pytest.approx(100 * (1 - 754 / 800))
    assert by["ap"]["prep_cost_per_sequence"] == pytest.approx(7.0)
    assert by["ap"]["single_candidate_fraction"] == pytest.approx(0.5)
    # one environment: no environment-level interval (undefined, not a sequence-level one)
    assert by["ap"]["improvement_lo"] is None or not np.isfinite(by["ap"]["improvement_lo"])
    assert np.isfinite(by["ap"]["improvement_seq_lo"])
    assert json_finite(s)["table"][0]["ci95"] is None
    md, csv = table_markdown(s), table_csv(s)
    assert "A.P." in md and "785.1" in md and "7.5 %" in md and "two-stage" in md
    assert csv.splitlines()[0].startswith("planner,label")
    assert "net_improvement_pct" in csv.splitlines()[0]


def test_oracle_fraction_is_paired_and_environment_level():
    costs = {"myopic": {}, "ap": {}, "oracle-ap": {}}
    for e in range(3):
        for s in range(4):
            m = 1000 + 100 * e + 10 * s
            costs["myopic"][(e, s)] = [m]
            costs["ap"][(e, s)] = [m - 5 - e]
            costs["oracle-ap"][(e, s)] = [m - 10 - 2 * e]
    s = summarise(_rows(costs))
    frac = s["oracle_fraction"]
    assert frac["fraction"] == pytest.approx((5 + 6 + 7) / (10 + 12 + 14))
    assert frac["lo"] <= frac["fraction"] <= frac["hi"]
    assert 0.5 == pytest.approx(frac["lo"]) and 0.5 == pytest.approx(frac["hi"])  # 1/2 per env


def test_summary_is_deterministic():
    rows = _rows(
        {
            "myopic": {(e, 0): [100 + e, 50] for e in range(3)},
            "ap": {(e, 0): [99, 60 - e] for e in range(3)},
        }
    )
    a, b = json_finite(summarise(rows)), json_finite(summarise(rows))
    assert json.dumps(a) == json.dumps(b)


def test_cost_by_index_lines_are_the_means_and_bands_the_environment_level_interval():
    """What Fig. 5 draws, read back from the axes: per planner a line at the mean cost per task
    index, labelled, and a band of its colour at mean +- 1.96 sd(environment means) / sqrt(n)."""
    from matplotlib.colors import to_rgba
    from matplotlib.figure import Figure

    from antplan.experiments.report import LABELS, _draw_lines

    rng = np.random.default_rng(5)
    costs = {p: {(e, s): rng.integers(10, 90, 4).astype(float) for e in range(3) for s in range(2)}
             for p in ("myopic", "ap")}  # fmt: skip
    ax = Figure().subplots()
    _draw_lines(ax, costs, ["myopic", "ap"], "t")
    for p, line, band in zip(costs, ax.get_lines(), ax.collections, strict=True):
        m = np.array(list(costs[p].values()))
        by_env = np.array([m[2 * e : 2 * e + 2].mean(axis=0) for e in range(3)])
        half = 1.96 * by_env.std(axis=0, ddof=1) / np.sqrt(3)
        np.testing.assert_allclose(line.get_ydata(), m.mean(axis=0))
        assert line.get_label() == LABELS[p]
        ys = band.get_paths()[0].vertices[:, 1]
        np.testing.assert_allclose(
            [ys.min(), ys.max()], [(m.mean(0) - half).min(), (m.mean(0) + half).max()]
        )
        assert tuple(band.get_facecolor()[0][:3]) == to_rgba(line.get_color())[:3]
