"""Shared test helpers (``tests/`` is on ``sys.path``: ``from planner_helpers import Plain``).

``Plain``: a planner seen without its batch capabilities (``plan_ends``, ``lower_bounds``),
the unpruned reference path of the oracle's fast paths. ``Counting``: a backend that counts
its calls (or refuses one goal), and ``no_default_backend``: any use of the domain default
backend fails the test; together they show a backend passed in is the one used. ``walk``:
random applicable actions, for states that hold objects, water, coffee and the served products.
"""

import numpy as np

from antplan.core.types import Capability, Status
from antplan.planning.simulate import validate

BASIC = Capability.SOLVE | Capability.SOLVE_MANY | Capability.COST_MATRIX
"""What a planner that implements only ``solve``, ``solve_many`` and ``cost_matrix`` declares."""
FUSED = Capability.EXACT_DECIDE | Capability.EXACT_CLIMB
"""The capabilities that compute exact V_AP inside the planner (no ``cost_matrix`` call)."""


class Plain:
    """``inner`` with only ``solve``, ``solve_many`` and ``cost_matrix``."""

    def __init__(self, inner):
        self.inner, self.name, self.capabilities = inner, inner.name, inner.capabilities & BASIC

    def solve(self, env, state, goal):
        return self.inner.solve(env, state, goal)

    def solve_many(self, env, state, goals):
        return self.inner.solve_many(env, state, goals)

    def cost_matrix(self, env, states, goals):
        return self.inner.cost_matrix(env, states, goals)


class Counting(Plain):
    """``inner`` (default: the domain default backend) counting its calls; ``refuse``: a goal
    it answers as unsolvable."""

    def __init__(self, inner=None, refuse=None):
        from antplan.planning import get_planner

        super().__init__(inner if inner is not None else get_planner())
        self.name, self.calls, self.refuse = "counting", 0, refuse

    def solve(self, env, state, goal):
        from antplan.core.types import PlanResult, Status

        self.calls += 1
        if self.refuse is not None and goal == self.refuse:
            return PlanResult(Status.UNSOLVABLE, None)
        return super().solve(env, state, goal)

    def solve_many(self, env, state, goals):
        self.calls += 1
        return super().solve_many(env, state, goals)

    def cost_matrix(self, env, states, goals):
        self.calls += 1
        return super().cost_matrix(env, states, goals)


def no_default_backend(monkeypatch) -> None:
    """Make any use of the domain default backend fail the test."""
    import antplan.anticipation.planners as planners
    import antplan.planning as planning

    def refuse(*args, **kwargs):
        raise AssertionError("the domain default backend was used")

    monkeypatch.setattr(planners, "_domain_backend", refuse)
    monkeypatch.setattr(planning, "get_planner", refuse)


def walk(env, state, rng: np.random.Generator, steps: int):
    """``steps`` random applicable actions, three in four of them not moves."""
    for _ in range(steps):
        acts = env.applicable_actions(state)
        other = [a for a in acts if a[0] != "move"]
        pool = other if other and rng.random() < 0.75 else acts
        state = env.apply(state, pool[int(rng.integers(len(pool)))])[0]
    return state


class PlanCounting:
    """The native planner, counting the candidates ``plan_ends`` plans."""

    def __init__(self, inner):
        self.inner, self.name, self.planned = inner, inner.name, 0
        self.capabilities = inner.capabilities

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def plan_ends(self, env, state, targets):
        self.planned += len(targets)
        return self.inner.plan_ends(env, state, targets)


def replayed_cost(planner, env, state, goal) -> int:
    """``planner``'s plan cost (-1 unsolvable), after replaying the plan at that cost."""
    r = planner.solve(env, state, goal)
    if r.status is Status.UNSOLVABLE:
        return -1
    assert r.solved, r.stats
    assert validate(env, state, r.actions, goal).cost == r.cost
    return r.cost
