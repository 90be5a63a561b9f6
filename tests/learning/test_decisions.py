"""Decision-level estimator quality against a slow, obvious re-computation (issue 10)."""

import math
import zlib

import numpy as np
import pytest
from scipy.stats import spearmanr

from antplan.anticipation.cost import draw_tasks
from antplan.anticipation.planners import exact_estimator
from antplan.domains.blockworld import generate
from antplan.learning import decisions as dq
from antplan.planning import get_planner
from antplan.planning.simulate import simulate


def noisy_estimator(env, states):
    """Exact V_AP plus deterministic pseudo-random noise of up to +-150 (so some choices go
    wrong, some right)."""
    exact = exact_estimator()(env, states)
    noise = [(zlib.crc32(repr(s).encode()) % 301) - 150 for s in states]
    return exact + np.array(noise, dtype=np.float64)


def _slow(estimator, envs, sequences, length, planner, weight=1.0):
    """The figures with one ``solve`` per plan and V_AP summed task by task; totals cost +
    ``weight`` x V."""
    rows, n = [], 0
    for env in envs:
        for k in range(sequences):
            ss = np.random.SeedSequence([env.seed, k, 0xDEC1])
            r_state, r_tasks = (np.random.default_rng(s) for s in ss.spawn(2))
            state = env.random_state(r_state)
            for i in draw_tasks(env, r_tasks, length):
                task = env.tasks[int(i)][0]
                r = planner.solve(env, state, task.goal())
                actions = tuple(tuple(a) for a in r.actions)
                end = simulate(env, state, actions).end
                n += 1
                cands = env.alternate_goal_states(state, task, actions, end, 5000)
                if len(cands) > 1:
                    c = [r.cost] + [
                        planner.solve(env, state, env.state_goal(g)).cost for g in cands[1:]
                    ]
                    v = [
                        math.fsum(p * planner.solve(env, g, t.goal()).cost for t, p in env.tasks)
                        for g in cands
                    ]
                    e = list(estimator(env, cands))
                    rows.append((c, v, e))
                state = end
    regret, base, agree, rho = [], [], [], []
    for c, v, e in rows:
        t = [ci + weight * vi for ci, vi in zip(c, v, strict=True)]
        score = [ci + weight * ei for ci, ei in zip(c, e, strict=True)]
        pick = min(range(len(c)), key=lambda j: (score[j], j))
        pick = pick if score[pick] < score[0] else 0
        regret.append(t[pick] - min(t))
        base.append(t[0] - min(t))
        agree.append(abs(regret[-1]) < 1e-6)
        if len(set(score)) > 1 and len(set(t)) > 1:
            rho.append(spearmanr(score, t).statistic)
    return {
        "decisions": n,
        "multi_candidate_decisions": len(rows),
        "top1": sum(agree) / len(agree),
        "regret": sum(regret) / len(regret),
        "myopic_regret": sum(base) / len(base),
        "spearman_within_decision": sum(rho) / len(rho),
    }


@pytest.fixture(scope="module")
def envs():
    return [generate(10000), generate(10001)]


def test_figures_equal_a_slow_recomputation(envs):
    planner = get_planner()
    fast = dq.decision_quality(noisy_estimator, envs, 2, 4, planner)
    slow = _slow(noisy_estimator, envs, 2, 4, planner)
    assert fast["decisions"] == slow["decisions"] == 16
    assert fast["multi_candidate_decisions"] == slow["multi_candidate_decisions"] > 3
    assert fast["top1"] == slow["top1"]
    for key in ("regret", "myopic_regret", "spearman_within_decision"):
        assert fast[key] == pytest.approx(slow[key], rel=1e-9, abs=1e-9), key
    assert fast["regret_ratio"] == pytest.approx(slow["regret"] / slow["myopic_regret"])
    assert 0 < fast["top1"] < 1 and fast["regret"] > 0  # the noise makes some choices wrong


def test_weighted_figures_equal_a_slow_recomputation(envs):
    planner = get_planner()
    fast = dq.decision_quality(noisy_estimator, envs, 2, 4, planner, weight=5.0)
    slow = _slow(noisy_estimator, envs, 2, 4, planner, weight=5.0)
    unweighted = dq.decision_quality(noisy_estimator, envs, 2, 4, planner)
    assert fast["weight"] == 5.0 and fast["candidates"] == "alg1" and "weight" not in unweighted
    assert fast["top1"] == slow["top1"]
    for key in ("regret", "myopic_regret", "spearman_within_decision"):
        assert fast[key] == pytest.approx(slow[key], rel=1e-9, abs=1e-9), key
    assert fast["myopic_regret"] != pytest.approx(unweighted["myopic_regret"])


def test_the_exact_v_ap_is_always_right(envs):
    out = dq.decision_quality(exact_estimator(), envs, 2, 5)
    assert out["multi_candidate_decisions"] > 3
    assert out["top1"] == 1.0 and out["regret"] == 0.0 and out["regret_ratio"] == 0.0
    assert out["myopic_regret"] > 0 and out["myopic_top1"] < 1
    assert out["spearman_within_decision_v_ap"] == pytest.approx(1.0)


def test_choose_keeps_the_myopic_state_on_ties():
    assert dq.choose(np.array([3.0, 3.0, 4.0])) == 0
    assert dq.choose(np.array([3.0, 2.0, 2.0])) == 1
    assert dq.summarise_decisions([], 4)["top1"] is None
