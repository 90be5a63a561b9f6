"""The follow-up's acceptance rule (``accept="below-myopic"``) and weighted policy variants
(``NAME@wW``): the choice against a brute-force argmin over the candidates, the pruned paths
against the unpruned ones, and the names."""

import numpy as np
import pytest

from antplan.anticipation.planners import (
    Anticipatory,
    exact_estimator,
    exact_goal_costs,
    make_planner,
    parse_policy,
)
from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.planning import get_planner
from markers import requires_native
from planner_helpers import Plain, walk


def stand_in(env, states):
    """A state-dependent estimate (cost units of a few hundred)."""
    rows = [getattr(s, "where", None) or s.blocks for s in states]
    return np.array([15.0 * sum((c * 37 + o * 11) % 23 for o, c in enumerate(r)) for r in rows])


def brute_force(env, state, task, est, weight, accept, planner, generator):
    """argmin over G_tau of cost + w V(settled candidate), ties to the myopic end state,
    among the candidates the rule accepts: the definition, one plan per candidate."""
    probe = Anticipatory(est, Plain(planner), generator=generator, max_candidates=400)
    myopic, cands = probe.candidates(env, state, task)
    goals = [env.state_goal(c) for c in cands[1:]]
    rest = exact_goal_costs(env, state, goals, Plain(planner))
    costs = np.concatenate([[myopic.cost], rest]).astype(float)
    values = np.asarray(est(env, [env.settle(c) for c in cands]), dtype=float)
    best, best_total = 0, costs[0] + weight * values[0]
    for i in range(1, len(cands)):
        if accept == "below-myopic" and not values[i] < values[0]:
            continue
        total = costs[i] + weight * values[i]
        if total < best_total:
            best, best_total = i, total
    return best, len(cands)


def _decisions(env, rng, n):
    tasks = [t for t, _ in env.tasks]
    out = []
    for _ in range(n):
        s = env.random_state(rng)
        if env.domain == "restaurant":
            s = walk(env, s, rng, int(rng.integers(0, 4)))
        out.append((s, tasks[int(rng.integers(len(tasks)))]))
    return out


@requires_native
@pytest.mark.parametrize(
    "domain, generator", [("blockworld", "alg1"), ("restaurant", "followup:1")]
)
@pytest.mark.parametrize("weight", [1.0, 5.0])
def test_the_rule_chooses_the_brute_force_argmin(domain, generator, weight):
    """Under either rule A.P. chooses the definition's argmin. With an optimal myopic plan the
    rule never changes a choice: every candidate costs at least the myopic plan, so one whose
    total is below the myopic total has the lower V too (docs/results-restaurant.md); the rule
    matters only beside a satisficing myopic plan."""
    d = get_domain(domain)
    native = get_planner("native", domain=domain)
    env = d.generate(20000, d.default_config())
    rng, moved = np.random.default_rng(5), 0
    for state, task in _decisions(env, rng, 12 if domain == "restaurant" else 30):
        chosen = {}
        for accept in ("all", "below-myopic"):
            pol = Anticipatory(stand_in, native, generator=generator, weight=weight,
                               accept=accept, max_candidates=400, prune_from=3)  # fmt: skip
            want, n = brute_force(env, state, task, stand_in, weight, accept, native, generator)
            dec = pol(env, state, task)
            assert dec.stats.get("chosen", 0) == want and dec.stats["candidates"] == n
            chosen[accept] = want
        assert chosen["all"] == chosen["below-myopic"]
        moved += chosen["all"] > 0
    assert moved > 0  # the estimate does move some choices off the myopic end state


@requires_native
@pytest.mark.parametrize("domain", ["blockworld", "restaurant"])
def test_the_oracle_under_the_rule_equals_its_unpruned_self(domain):
    d = get_domain(domain)
    native = get_planner("native", domain=domain)
    gen = "followup:1" if domain == "restaurant" else "alg1"
    env = d.generate(20001, d.default_config())
    fast = Anticipatory(exact_estimator(native), native, exact_ends=True, weight=5.0,
                        accept="below-myopic", generator=gen, prune_from=3)  # fmt: skip
    slow = Anticipatory(exact_estimator(Plain(native)), Plain(native), exact_ends=True,
                        weight=5.0, accept="below-myopic", generator=gen)  # fmt: skip
    rng = np.random.default_rng(8)
    for state, task in _decisions(env, rng, 8 if domain == "restaurant" else 25):
        a, b = fast(env, state, task), slow(env, state, task)
        assert (a.cost, a.end_state, a.stats) == (b.cost, b.end_state, b.stats)


def test_policy_names_with_a_weight():
    assert parse_policy("ap") == ("ap", None)
    assert parse_policy("prep-ap@w1") == ("prep-ap", 1.0)
    assert parse_policy("oracle-ap@w2.5") == ("oracle-ap", 2.5)
    for bad, says in (("myopic@w1", "only ap, prep-ap"), ("ap@w0", "W a number above 0"),
                      ("ap@x1", "W a number above 0"), ("apx", "unknown planner")):  # fmt: skip
        with pytest.raises(AntplanError, match=says):
            parse_policy(bad)
    pol = make_planner("ap@w1", stand_in, ap_weight=5.0)
    assert pol.name == "ap@w1" and pol.weight == 1.0
    assert make_planner("ap", stand_in, ap_weight=5.0).weight == 5.0
    prep = make_planner("prep-ap@w1", stand_in, ap_weight=5.0)
    assert prep.name == "prep-ap@w1" and prep.inner.weight == 1.0 and prep.prep_key == "learned"
    with pytest.raises(AntplanError, match="acceptance rule 'some'"):
        make_planner("ap", stand_in, accept="some")
