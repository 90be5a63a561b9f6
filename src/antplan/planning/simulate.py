"""Simulator and validator: apply a plan action by action, checking every precondition."""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

from antplan.core.types import Action, Goal, InvalidAction, PlanningEnv


@dataclass(frozen=True)
class Trace:
    """The states a plan passes through (``states[0]`` is the start) and its summed cost."""

    states: tuple[Hashable, ...]
    cost: int

    @property
    def end(self) -> Hashable:
        return self.states[-1]


def simulate(env: PlanningEnv, state: Hashable, actions: Sequence[Action]) -> Trace:
    """Apply ``actions`` in order from ``state``; raise :class:`InvalidAction` at the first bad."""
    states = [state]
    cost = 0
    for i, action in enumerate(actions):
        try:
            state, c = env.apply(state, tuple(action))
        except InvalidAction as exc:
            raise InvalidAction(f"action {i} {tuple(action)}: {exc}") from None
        states.append(state)
        cost += c
    return Trace(tuple(states), cost)


def validate(env: PlanningEnv, state: Hashable, actions: Sequence[Action], goal: Goal) -> Trace:
    """Simulate ``actions`` and check that the end state satisfies ``goal``."""
    trace = simulate(env, state, actions)
    if not env.satisfies(trace.end, goal):
        raise InvalidAction(f"plan ends in a state that does not satisfy the goal {goal}")
    return trace
