"""The expected cost of the next H tasks under the myopic policy (issue 15's horizon option).

V_H(s) = E[sum_{h=1..H} V*_{tau_h}(s_{h-1})], tau_h ~ P(tau) i.i.d., s_0 = s and s_h the end
state of the myopic (optimal) plan of tau_h from s_{h-1}. V_1 is the paper's V_AP (Eq. 3).

* H = 1: exact (:func:`~antplan.anticipation.cost.anticipatory_cost`), unless ``mc=True``.
* H > 1: Monte Carlo over ``samples`` task sequences with common random numbers: the same
  sequences (drawn from one generator seeded by ``seed``) for every state of a call, so the
  differences between states (what a decision compares) carry far less noise than the values.
  The last task of a sequence is averaged exactly (its expectation given s_{H-1} is V_AP(s_{H-1})),
  so only the first H - 1 tasks are sampled; ``mc=True`` samples every task (the plain
  estimator, which the tests hold to the exact V_AP at H = 1).

Rollouts plan each (state, task) pair once per call (a memo), and the last step of all rollouts
is one cost-matrix batch.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence

import numpy as np

from antplan.anticipation.cost import anticipatory_cost, draw_tasks, task_costs
from antplan.core.domain import Env, State
from antplan.core.errors import AntplanError
from antplan.core.types import Planner

MAX_HORIZON = 10
MAX_SAMPLES = 100_000


def check_horizon(horizon: int, samples: int) -> None:
    """One-line errors for a horizon or sample count out of range."""
    if isinstance(horizon, bool) or not isinstance(horizon, int) or not 1 <= horizon <= MAX_HORIZON:
        raise AntplanError(f"horizon {horizon!r}: expected an integer from 1 to {MAX_HORIZON}")
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_SAMPLES:
        raise AntplanError(f"horizon samples {samples!r}: expected 1 to {MAX_SAMPLES:,}")


def _rollout_fronts(
    env: Env, states: Sequence[State], draws: np.ndarray, planner: Planner | None
) -> tuple[np.ndarray, list[list[State]]]:
    """Cost of the first ``draws.shape[1]`` myopic tasks of every (state, sample) and the
    state each rollout reaches: ((N, M) float64, N lists of M states)."""
    from antplan.anticipation.planners import _backend, _solve

    backend = _backend(planner, env)
    memo: dict[tuple[State, int], tuple[int, State]] = {}
    costs = np.zeros((len(states), draws.shape[0]))
    reached: list[list[State]] = []
    for i, s0 in enumerate(states):
        row = []
        for m, seq in enumerate(draws.tolist()):
            s = s0
            for t in seq:
                if (s, t) not in memo:
                    c, _, end = _solve(backend, env, s, env.tasks[t][0].goal())
                    memo[(s, t)] = (c, env.settle(end))  # the next task meets it settled
                c, s = memo[(s, t)]
                costs[i, m] += c
            row.append(s)
        reached.append(row)
    return costs, reached


def horizon_cost(
    env: Env,
    states: Sequence[State],
    horizon: int,
    samples: int = 64,
    seed: int = 0,
    planner: Planner | None = None,
    mc: bool = False,
) -> np.ndarray:
    """V_H of every state: float64 (N,) (see the module docstring)."""
    check_horizon(horizon, samples)
    states = list(states)
    if horizon == 1 and not mc:
        return anticipatory_cost(env, states, planner)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed) & (2**63 - 1), 0x40B1]))
    draws = draw_tasks(env, rng, samples * horizon).reshape(samples, horizon)
    front, reached = _rollout_fronts(env, states, draws[:, :-1], planner)
    flat = [s for row in reached for s in row]
    distinct = list(dict.fromkeys(flat))
    where = {s: j for j, s in enumerate(distinct)}
    idx = np.array([where[s] for s in flat], dtype=np.intp).reshape(len(states), samples)
    if mc:  # the last task sampled too: its cost from one cost matrix over the reached states
        last = task_costs(env, distinct, planner)[idx, draws[:, -1][None, :]]
    else:
        last = anticipatory_cost(env, distinct, planner)[idx]
    return (front + last).mean(axis=1)


def horizon_estimator(horizon: int, samples: int, planner: Planner | None = None):
    """V_H as a :data:`~antplan.anticipation.planners.ValueEstimator`. Each call draws its
    task sequences from a seed of (environment seed, first state), so the candidates of one
    decision share them (common random numbers) and a re-run gives the same values."""
    check_horizon(horizon, samples)

    def v_h(env: Env, states: Sequence[State]) -> np.ndarray:
        states = list(states)
        key = f"{env.seed}|{states[0] if states else ''}".encode()
        return horizon_cost(env, states, horizon, samples, zlib.crc32(key), planner)

    v_h.exact = horizon == 1  # type: ignore[attr-defined]
    return v_h
