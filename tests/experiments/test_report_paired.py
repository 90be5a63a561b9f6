"""Every interval of the report against a slow loop over the same two-stage draws, on varied
data (a different effect in every environment, noisy sequences): the oracle fraction resamples
myopic, A.P. and oracle A.P. together, and resampling the oracle on its own would give another
interval."""

import numpy as np
import pytest

from antplan.experiments.report import (
    BOOT_CHUNK,
    BOOT_SEED,
    N_BOOT,
    json_finite,
    oracle_sentence,
    summarise,
    table_markdown,
    two_stage_draws,
)

from .test_report import _by, _rows

POLICIES = ("myopic", "ap", "oracle-ap", "prep-ap")


def varied(seed=7, n_envs=5):
    """{policy: {(env, seq): [4 task costs]}} and {policy: {(env, seq): preparation cost}}."""
    rng = np.random.default_rng(seed)
    costs = {p: {} for p in POLICIES}
    prep = {"prep-ap": {}}
    for e in range(n_envs):
        gain, ceiling = rng.uniform(0.0, 0.1), rng.uniform(0.1, 0.3)
        for s in range(2 + e % 3):
            m = rng.integers(300, 1500, size=4)
            costs["myopic"][(e, s)] = [int(x) for x in m]
            for p, g in (("ap", gain), ("oracle-ap", ceiling), ("prep-ap", gain + 0.05)):
                noisy = m * (1 - g) + rng.normal(0, 60, 4)
                costs[p][(e, s)] = [int(x) for x in np.round(noisy)]
            prep["prep-ap"][(e, s)] = int(rng.integers(0, 300))
    return costs, prep


def slow_replicates(costs, prep, sequence_level=False):
    """{(policy, quantity): (N_BOOT,) replicate sums}, by explicit loops over the report's draws
    (same generator, same chunks): slot j of a replicate takes environment groups[b, j] and
    then that many of its sequences, units[b, j, m]."""
    keys = sorted(costs["myopic"])
    envs = sorted({e for e, _ in keys})
    per_env = [keys] if sequence_level else [[k for k in keys if k[0] == e] for e in envs]
    sizes = np.array([len(g) for g in per_env])
    half = 2  # 4 tasks: the last half is indices 2 and 3

    def unit(p, k):
        c = costs[p][k]
        return {
            "cost": sum(c),
            "tasks": len(c),
            "prep": prep.get(p, {}).get(k, 0),
            "late_cost": sum(c[half:]),
        }

    cols = [(p, q) for p in POLICIES for q in ("cost", "tasks", "prep", "late_cost")]
    table = np.array([[unit(p, k)[q] for p, q in cols] for k in keys], dtype=float)
    row = {k: i for i, k in enumerate(keys)}
    out = []
    rng = np.random.default_rng(BOOT_SEED)
    for start in range(0, N_BOOT, BOOT_CHUNK):
        groups, units = two_stage_draws(sizes, min(BOOT_CHUNK, N_BOOT - start), rng)
        for b in range(len(groups)):
            drawn = [
                row[per_env[g][units[b, j, m]]]
                for j, g in enumerate(groups[b])
                for m in range(sizes[g])
            ]
            out.append(table[drawn].sum(axis=0))
    out = np.array(out)
    return {c: out[:, i] for i, c in enumerate(cols)}


def interval(x):
    return tuple(np.percentile(x[np.isfinite(x)], [2.5, 97.5]))


@pytest.fixture(scope="module")
def case():
    costs, prep = varied()
    return summarise(_rows(costs, prep)), slow_replicates(costs, prep), costs, prep


def test_oracle_fraction_interval_is_paired(case):
    summary, rep, costs, prep = case
    m, a, o = (rep[(p, "cost")] for p in ("myopic", "ap", "oracle-ap"))
    frac = summary["oracle_fraction"]
    paired = interval((m - a) / (m - o))
    assert (frac["lo"], frac["hi"]) == pytest.approx(paired, rel=1e-9)
    # resampling the oracle separately (its replicates in another order) is another interval
    separate = interval((m - a) / (m - np.random.default_rng(1).permutation(o)))
    assert abs(separate[0] - paired[0]) + abs(separate[1] - paired[1]) > 0.05
    assert frac["lo"] < frac["fraction"] < frac["hi"] and frac["hi"] - frac["lo"] > 0.05


def test_improvement_net_late_and_cost_intervals_equal_the_slow_loop(case):
    summary, rep, costs, prep = case
    by = _by(summary)
    m = rep[("myopic", "cost")]
    for p in ("ap", "prep-ap"):
        e = by[p]
        c, pr, late = rep[(p, "cost")], rep[(p, "prep")], rep[(p, "late_cost")]
        want = {
            "improvement": interval(100 * (1 - c / m)),
            "net_improvement": interval(100 * (1 - (c + pr) / m)),
            "late_improvement": interval(100 * (1 - late / rep[("myopic", "late_cost")])),
        }
        for key, (lo, hi) in want.items():
            assert (e[f"{key}_lo"], e[f"{key}_hi"]) == pytest.approx((lo, hi), rel=1e-9), key
    lo, hi = interval(m / rep[("myopic", "tasks")])
    assert (by["myopic"]["avg_cost_lo"], by["myopic"]["avg_cost_hi"]) == pytest.approx((lo, hi))


def test_oracle_fraction_record_by_hand(case):
    """Every field of the oracle-fraction record: counts, per-task averages over the common
    sequences, the point fraction and the sequence-level interval (its own slow loop)."""
    summary, _, costs, prep = case
    frac = summary["oracle_fraction"]
    keys = sorted(costs["myopic"])
    tasks = sum(len(costs["myopic"][k]) for k in keys)
    total = {p: sum(sum(costs[p][k]) for k in keys) for p in ("myopic", "ap", "oracle-ap")}
    assert (frac["environments"], frac["sequences"]) == (5, len(keys))
    assert frac["myopic"] == pytest.approx(total["myopic"] / tasks)
    assert frac["ap"] == pytest.approx(total["ap"] / tasks)
    assert frac["oracle_ap"] == pytest.approx(total["oracle-ap"] / tasks)
    gain = (total["myopic"] - total["ap"]) / (total["myopic"] - total["oracle-ap"])
    assert frac["fraction"] == pytest.approx(gain)
    seq = slow_replicates(costs, prep, sequence_level=True)
    m, a, o = (seq[(p, "cost")] for p in ("myopic", "ap", "oracle-ap"))
    assert (frac["seq_lo"], frac["seq_hi"]) == pytest.approx(interval((m - a) / (m - o)))


# -- the oracle fraction's sentence under Table I --------------------------------------------
def _pct(x):
    return f"{100 * x:.0f}"


@pytest.mark.parametrize("seed", [5, 7])
def test_the_oracle_sentence_shows_the_figures_of_its_record(seed):
    """Every figure of the sentence is the record's, as a whole percentage or a cost to 0.1."""
    summary = summarise(_rows(*varied(seed)))
    frac = summary["oracle_fraction"]
    line = oracle_sentence(frac)
    assert f"(on the {frac['environments']} environments, {frac['sequences']} sequences " in line
    shown = f"{_pct(frac['fraction'])} % (95 % CI [{_pct(frac['lo'])}, {_pct(frac['hi'])}] %);"
    assert f"where the oracle ran): {shown} avg cost per task there: " in line
    costs = [frac[k] for k in ("myopic", "ap", "oracle_ap")]
    assert line.endswith("myopic {:.1f}, ap {:.1f}, oracle-ap {:.1f}.".format(*costs))
    assert "\n" not in line and f"\n\n{line}\n" in table_markdown(summary)


def test_an_undefined_oracle_fraction_reads_n_a_without_an_interval():
    """No improvement for the oracle (0 / 0) in one environment (no interval): as summary.json
    stores it (NaN as null), the sentence says n/a and shows no interval."""
    same = {(0, s): [100 + 10 * s, 200] for s in range(3)}
    summary = summarise(_rows({"myopic": same, "ap": same, "oracle-ap": same}))
    frac = json_finite(summary["oracle_fraction"])
    assert frac["fraction"] is None and frac["lo"] is None and frac["hi"] is None
    line = oracle_sentence(frac)
    assert (
        f"where the oracle ran): n/a; avg cost per task there: myopic {frac['myopic']:.1f}, "
        in line
    )
    assert "CI" not in line
    # before summary.json is written the fraction is NaN: table.md says n/a too
    assert oracle_sentence(summary["oracle_fraction"]) == line
    assert "(on the 1 environment, 3 sequences where" in line


def test_table_rows_have_the_header_s_columns_and_show_deviations_and_time(case):
    summary = case[0]
    lines = table_markdown(summary).splitlines()
    columns = lines[0].count("|") - 1
    assert lines[1] == "|---|" + "---:|" * (columns - 1)  # the approach left, figures right
    for e in summary["table"]:
        (row,) = [line for line in lines if line.startswith(f"| {e['label']} |")]
        assert row.count("|") - 1 == columns
        deviated, ms = 100 * (e["deviated_fraction"] or 0), 1e3 * e["seconds_per_task"]
        assert row.endswith(f"| {deviated:.1f} % | {ms:.1f} ms |"), row
