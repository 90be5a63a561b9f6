"""Decision-level estimator quality: does the estimator make Alg. 1's choices (issue 10)?

A.P. uses the estimator only to rank the candidates G_tau of one decision. So on held-out
environments, along myopic task sequences, at every decision with |G_tau| > 1, this module
compares the estimator's choice, argmin over G_tau of V*_{s'}(s0) + estimate(s'), with the
exact choice, argmin of V*_{s'}(s0) + V_AP(s') (Eq. 3), both scored at the candidate states
the learned A.P. scores (ties go to the myopic end state, as in A.P.). Reported:

* ``top1``: fraction of decisions where the estimator's choice has the exact optimal total
  (the exact choice, or a candidate tied with it); ``myopic_top1`` the same for always keeping
  the myopic end state (what a constant estimator does);
* ``regret``: mean over decisions of exact total of the chosen minus exact total of the best;
  ``myopic_regret`` the same for always keeping the myopic end state, ``regret_ratio`` the one
  over the other (0: the exact choices; 1: no better than myopic);
* ``spearman_within_decision``: mean over decisions of Spearman's rho between estimated and
  exact totals (what Alg. 1 ranks), and ``spearman_within_decision_v_ap`` between estimates and
  exact V_AP alone (the estimator's own ranking, without the shared plan costs); decisions
  where either side is constant are skipped.

Sequence ``k`` of env ``e`` draws its start state and tasks from a stream seeded by
``(e, k)`` and a tag of its own, so the figures are deterministic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import spearmanr

from antplan.anticipation.cost import anticipatory_cost, draw_tasks
from antplan.anticipation.planners import Anticipatory, ValueEstimator, exact_goal_costs
from antplan.core.candidates import ALG1
from antplan.core.domain import Env
from antplan.core.types import Planner

_TAG = 0xDEC1


@dataclass(frozen=True)
class DecisionScores:
    """One decision with |G_tau| > 1: plan costs, exact V_AP and estimates of its candidates
    (the myopic end state first)."""

    env: int
    costs: np.ndarray
    exact: np.ndarray
    estimate: np.ndarray


def choose(total: np.ndarray) -> int:
    """argmin of ``total``; ties with the first (myopic) entry keep it, as A.P. does."""
    best = int(np.argmin(total))
    return best if total[best] < total[0] else 0


def decision_scores(
    estimator: ValueEstimator,
    envs: Sequence[Env],
    sequences: int,
    length: int,
    planner: Planner | None = None,
    generator: str = ALG1,
) -> tuple[list[DecisionScores], int]:
    """(every decision with more than one candidate, number of decisions in all) along
    ``sequences`` myopic sequences of ``length`` tasks on each env, with the candidates of
    ``generator`` (``alg1``: Alg. 1)."""
    probe = Anticipatory(estimator, planner, generator=generator)
    out, total = [], 0
    for env in envs:
        for k in range(sequences):
            ss = np.random.SeedSequence([int(env.seed), int(k), _TAG])
            r_state, r_tasks = (np.random.default_rng(s) for s in ss.spawn(2))
            state = env.random_state(r_state)
            for i in draw_tasks(env, r_tasks, length):
                task = env.tasks[int(i)][0]
                myopic, cands = probe.candidates(env, state, task)
                total += 1
                if len(cands) > 1:
                    goals = [env.state_goal(c) for c in cands[1:]]
                    rest = exact_goal_costs(env, state, goals, planner)
                    costs = np.concatenate([[myopic.cost], rest]).astype(np.float64)
                    met = [env.settle(c) for c in cands]  # as A.P. scores them
                    exact = anticipatory_cost(env, met, planner)
                    est = np.asarray(estimator(env, met), dtype=np.float64).reshape(-1)
                    out.append(DecisionScores(env.seed, costs, exact, est))
                state = env.settle(myopic.end_state)
    return out, total


def _rho(a: np.ndarray, b: np.ndarray) -> float | None:
    if len(a) < 2 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return None
    rho = float(spearmanr(a, b).statistic)
    return None if math.isnan(rho) else rho


def _mean(xs: list) -> float | None:
    xs = [x for x in xs if x is not None]
    return float(np.mean(xs)) if xs else None


def summarise_decisions(
    scores: Sequence[DecisionScores], decisions: int, weight: float = 1.0
) -> dict:
    """The figures of the module doc from :func:`decision_scores`' output (strict JSON), the
    totals being plan cost + ``weight`` x V (A.P.'s choice at that weight)."""
    regret, myopic_regret, agree, rho_total, rho_v = [], [], [], [], []
    myopic_agree: list[bool] = []
    for d in scores:
        exact_total = d.costs + weight * d.exact
        chosen = choose(d.costs + weight * d.estimate)
        best = float(exact_total[choose(exact_total)])
        regret.append(float(exact_total[chosen]) - best)
        myopic_regret.append(float(exact_total[0]) - best)
        agree.append(regret[-1] == 0.0)
        myopic_agree.append(myopic_regret[-1] == 0.0)
        rho_total.append(_rho(d.costs + weight * d.estimate, exact_total))
        rho_v.append(_rho(d.estimate, d.exact))
    mean_regret, mean_myopic = _mean(regret), _mean(myopic_regret)
    ratio = None
    if mean_regret is not None and mean_myopic:
        ratio = mean_regret / mean_myopic
    return {
        "decisions": int(decisions),
        "multi_candidate_decisions": len(scores),
        "environments": len({d.env for d in scores}),
        "candidates_per_decision": _mean([len(d.costs) for d in scores]),
        "top1": _mean([float(a) for a in agree]),
        "myopic_top1": _mean([float(a) for a in myopic_agree]),
        "regret": mean_regret,
        "myopic_regret": mean_myopic,
        "regret_ratio": ratio,
        "spearman_within_decision": _mean(rho_total),
        "spearman_within_decision_v_ap": _mean(rho_v),
    }


def decision_quality(
    estimator: ValueEstimator,
    envs: Sequence[Env],
    sequences: int = 5,
    length: int = 10,
    planner: Planner | None = None,
    generator: str = ALG1,
    weight: float = 1.0,
) -> dict:
    """Decision-level quality of ``estimator`` on ``envs`` (see the module doc), with the
    sizes it was measured on; A.P.'s candidates from ``generator``, its totals cost +
    ``weight`` x V (the report names both unless they are Alg. 1's and 1)."""
    scores, decisions = decision_scores(estimator, envs, sequences, length, planner, generator)
    report = summarise_decisions(scores, decisions, weight)
    report.update(
        {"environments": len(envs), "sequences_per_env": sequences, "tasks_per_sequence": length}
    )
    if generator != ALG1 or weight != 1.0:
        report.update({"candidates": generator, "weight": weight})
    report["notes"] = (
        "held-out envs, myopic task sequences; decisions with |G_tau| > 1 only; top1 = share "
        "where the estimator's choice has the exact optimal total (plan cost + exact V_AP at "
        "the candidates A.P. scores); regret = mean exact total of the chosen minus the best; "
        "myopic_* the same for always keeping the myopic end state; regret_ratio = "
        "regret / myopic_regret; spearman_within_decision: estimated vs exact totals, "
        "_v_ap: estimate vs exact V_AP, mean over decisions"
    )
    return report
