"""The oracle's fast paths give its unpruned decisions exactly: batched (cost, end) plans of
the candidates, and branch and bound on the exact V_AP with the planner's lower bounds."""

import numpy as np
import pytest

from antplan.anticipation import planners as pl
from antplan.anticipation.cost import expected_cost, task_costs
from antplan.anticipation.planners import _solve, make_planner
from antplan.domains.blockworld import WorldConfig, generate
from antplan.planning import get_planner
from planner_helpers import Plain


def _sequences(seeds, steps, config=None):
    """Decisions along oracle sequences: (env, state, task) with the state the oracle reached."""
    for seed in seeds:
        env = generate(seed, config) if config is not None else generate(seed)
        rng = np.random.default_rng(seed + 11)
        for _ in range(steps):
            yield env, env.random_state(rng), env.tasks[int(rng.integers(len(env.tasks)))][0]


@pytest.mark.parametrize(
    ("generator", "config", "weight"),
    [("wide:1", None, 1.0), ("clear:1", None, 1.0), ("alg1", None, 1.0),
     ("wide:1", WorldConfig(cost_scale=25), 1.0), ("wide:1", None, 5.0)],
)  # fmt: skip
def test_fast_oracle_decides_exactly_as_the_unpruned_one(generator, config, weight):
    """The bounded oracle (argmin of cost + weight x V_AP, pruned on cost / weight + V_AP)
    decides as planning and scoring every candidate, at the paper's weight and the follow-up's."""
    native = get_planner("native")
    fast = make_planner("oracle-ap", generator=generator, ap_weight=weight)
    slow = make_planner("oracle-ap", Plain(native), generator=generator, ap_weight=weight)
    deviated = 0
    few = config is not None or weight != 1
    envs = (20000, 20001, 20002) if few else (20000, 20001, 20002, 20003, 20004)
    for env, state, task in _sequences(envs, 20, config):
        a, b = fast(env, state, task), slow(env, state, task)
        assert (a.end_state, a.actions, a.cost) == (b.end_state, b.actions, b.cost)
        assert a.stats == b.stats  # candidates, chosen and both estimates, bit for bit
        deviated += a.stats.get("chosen", 0) > 0
    if generator != "alg1":
        assert deviated >= 3  # not vacuous: the choice did move away from the myopic state


def test_ties_keep_the_first_index_as_unpruned():
    """Equal totals everywhere: the bounded path must keep state 0 (the unpruned rule)."""
    env = generate(20000)
    state = env.random_state(np.random.default_rng(0))
    est = pl.exact_estimator()
    states = [state] * 6
    values = _solve_values(env, states)
    out = pl._bounded_exact(est, env, states, np.zeros(6))
    assert np.array_equal(out, values)


def _solve_values(env, states):
    from antplan.anticipation.cost import anticipatory_cost

    return anticipatory_cost(env, states)


def test_lower_bounds_are_admissible():
    native = get_planner("native")
    for seed in (20000, 20003):
        env = generate(seed)
        rng = np.random.default_rng(seed)
        states = [env.random_state(rng) for _ in range(40)]
        goals = [t.goal() for t, _ in env.tasks]
        lb = native.lower_bounds(env, states, goals)
        exact = task_costs(env, states)
        assert (lb >= 0).all() and (lb <= exact).all()
        assert (lb > 0).mean() > 0.5  # not vacuous


def test_plan_ends_are_the_solved_plans_ends():
    native = get_planner("native")
    ap = make_planner("oracle-ap", generator="wide:1")
    checked = 0
    for env, state, task in _sequences((20000, 20002), 6):
        _, cands = ap.candidates(env, state, task)
        batch = native.plan_ends(env, state, cands)
        for cand, (cost, end) in zip(cands, batch, strict=True):
            ref = _solve(native, env, state, env.state_goal(cand), False)
            assert (cost, end) == (ref[0], ref[2])
            checked += 1
    assert checked > 100


def test_learned_ap_costs_from_the_batch_match_the_goal_costs():
    """ap's candidate plan costs from ``plan_ends`` equal solve_many's on the exact goals."""
    inner = pl.exact_estimator()

    def learned(env, states):  # not flagged exact: no bounds, scored at the candidates
        return inner(env, states)

    native = get_planner("native")
    fast = make_planner("ap", learned, generator="wide:1")
    slow = make_planner("ap", learned, Plain(native), generator="wide:1")
    deviated = 0
    for env, state, task in _sequences((20000, 20001, 20002, 20003, 20004), 16):
        a, b = fast(env, state, task), slow(env, state, task)
        assert (a.end_state, a.actions, a.cost, a.stats) == (
            b.end_state,
            b.actions,
            b.cost,
            b.stats,
        )
        deviated += a.stats.get("chosen", 0) > 0
    assert deviated >= 3


def _states_and_exact(seed: int, n: int = 40):
    env = generate(seed)
    rng = np.random.default_rng(seed + 5)
    states = [env.random_state(rng) for _ in range(n)]
    return env, states, _solve_values(env, states), rng


@pytest.mark.parametrize("weight", [1.0, 5.0])
def test_bounded_estimates_are_exact_wherever_they_could_decide(weight):
    """The oracle's estimates given plan costs: exact for every state that could be chosen
    (cost + weight x estimate not above the least exact total); elsewhere a lower bound."""
    ap = make_planner("oracle-ap", generator="wide:1", ap_weight=weight)
    pruned = 0
    for seed in (20000, 20003):
        env, states, exact, rng = _states_and_exact(seed)
        for _ in range(4):
            costs = rng.integers(0, 80, size=len(states)).astype(np.float64)
            est = ap._estimate(env, states, costs)
            least = np.min(costs + weight * exact)
            could = costs + weight * est <= least + 1e-9
            assert (est <= exact).all()
            assert np.array_equal(est[could], exact[could])
            assert ap._pick(costs, est) == ap._pick(costs, exact)
            pruned += int((est < exact).sum())
    assert pruned > 20  # not vacuous: the bound did stand in for many exact values


def test_the_bound_computes_exact_values_in_full_batches_in_bound_order(monkeypatch):
    """Exact V_AP rows come in batches of _BATCH (only the last one smaller), and at most one
    batch's worth of them has a bounded total above the least exact total (the price of
    batching, not of a weak order or a late stop)."""
    batches = []
    exact_rows = pl._exact_rows

    def recorded(env, states, costs, matrix, rows, planner):
        batches.append(list(rows))
        return exact_rows(env, states, costs, matrix, rows, planner)

    monkeypatch.setattr(pl, "_exact_rows", recorded)
    native = get_planner("native")
    for seed in (20000, 20003):
        env, states, exact, rng = _states_and_exact(seed)
        goals = [t.goal() for t, _ in env.tasks]
        bound = expected_cost(env, native.lower_bounds(env, states, goals))
        for _ in range(4):
            costs = rng.integers(0, 30, size=len(states)).astype(np.float64)
            batches.clear()
            pl._bounded_exact(pl.exact_estimator(), env, states, costs)
            sizes = [len(b) for b in batches]
            assert batches[0][0] == 0 and all(s == pl._BATCH for s in sizes[:-1]), sizes
            done = [i for b in batches for i in b]
            assert len(done) < len(states)  # not vacuous: some states were left to the bound
            above = [i for i in done if costs[i] + bound[i] > np.min(costs + exact) + 1e-9]
            assert len(above) < pl._BATCH, (sizes, above)
