"""Shared test helpers (``tests/`` is on ``sys.path``: ``from planner_helpers import Plain``).

``Plain``: a planner seen without its batch capabilities (``plan_ends``, ``lower_bounds``),
the unpruned reference path of the oracle's fast paths. ``walk``: random applicable actions,
for states that hold objects, water, coffee and the served products.
"""

import numpy as np


class Plain:
    """``inner`` with only ``solve``, ``solve_many`` and ``cost_matrix``."""

    def __init__(self, inner):
        self.inner, self.name, self.capabilities = inner, inner.name, inner.capabilities

    def solve(self, env, state, goal):
        return self.inner.solve(env, state, goal)

    def solve_many(self, env, state, goals):
        return self.inner.solve_many(env, state, goals)

    def cost_matrix(self, env, states, goals):
        return self.inner.cost_matrix(env, states, goals)


def walk(env, state, rng: np.random.Generator, steps: int):
    """``steps`` random applicable actions, three in four of them not moves."""
    for _ in range(steps):
        acts = env.applicable_actions(state)
        other = [a for a in acts if a[0] != "move"]
        pool = other if other and rng.random() < 0.75 else acts
        state = env.apply(state, pool[int(rng.integers(len(pool)))])[0]
    return state
