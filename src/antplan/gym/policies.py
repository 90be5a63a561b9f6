"""The baselines as policies over :class:`~antplan.gym.env.AntplanEnv`: myopic, A.P. and random.

A policy is called as ``policy(env, obs) -> action`` with the unwrapped env (baselines read the
world, the state and the task from it, as a planner would). Myopic and A.P. are the library's
own :mod:`antplan.anticipation.planners`, so through the env they pay exactly what
``antplan evaluate`` charges them on the same (env seed, sequence, experiment seed).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from antplan.anticipation.planners import MAX_CANDIDATES, Anticipatory
from antplan.core.errors import AntplanError


def _unwrap(env):
    return getattr(env, "unwrapped", env)


class MyopicPolicy:
    """N.L. Myopic: decision mode picks the myopic end state (index 0); primitive mode follows
    the myopic plan of each task, action by action."""

    name = "myopic"

    def __init__(self) -> None:
        self._plan: list = []
        self._key: tuple | None = None

    def __call__(self, env, obs: dict) -> int:
        env = _unwrap(env)
        if env.mode == "decision":
            return 0
        if env.task is None:  # preparing: end it at once
            return env.stop_action
        key = (env.env_seed, env.sequence, env.task_index)
        if key != self._key:  # a new task: its myopic plan from here
            self._key, self._plan = key, list(env.myopic_plan)
        return env.action_index(self._plan.pop(0))


class AnticipatoryPolicy:
    """A.P. (Alg. 1) with a learned estimator (decision mode): the candidate the library's
    :class:`~antplan.anticipation.planners.Anticipatory` chooses."""

    name = "ap"

    def __init__(self, estimator: Any, planner: Any = None):
        self.estimator = estimator
        self.planner = planner

    @classmethod
    def from_checkpoint(cls, path: str) -> AnticipatoryPolicy:
        from antplan.experiments.evaluate import load_estimator

        return cls(load_estimator(str(path)))

    def __call__(self, env, obs: dict) -> int:
        env = _unwrap(env)
        if env.mode != "decision":
            raise AntplanError("the A.P. policy needs mode 'decision'")
        if env.task is None:
            return 0  # preparation: stay
        planner = self.planner or env.planner
        ap = Anticipatory(self.estimator, planner, max_candidates=MAX_CANDIDATES)
        decision = ap(env.world, env.state, env.task)
        chosen = int(decision.stats.get("chosen", 0))
        if chosen >= env.action_space.n:
            raise AntplanError(
                f"A.P. chose candidate {chosen}, beyond option 'max_candidates' "
                f"({env.action_space.n})"
            )
        return chosen


class RandomPolicy:
    """Uniform over the valid actions (the action mask), from its own seeded generator."""

    name = "random"

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def __call__(self, env, obs: dict) -> int:
        valid = np.flatnonzero(obs["action_mask"])
        return int(valid[self.rng.integers(len(valid))])


def run_episode(env, policy, seed: int | None = None, options: dict | None = None) -> dict:
    """One episode of ``policy``: per-task costs (as ``antplan evaluate``'s rows), their myopic
    costs, the preparation cost, the return and the number of steps."""
    obs, info = env.reset(seed=seed, options=options)
    tasks = list(info["completed"])
    total, steps, done = 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(env, obs))
        total += reward
        steps += 1
        tasks += info["completed"]
        done = terminated or truncated
    return {
        "env_seed": info["env_seed"],
        "sequence": info["sequence"],
        "costs": [t["cost"] for t in tasks],
        "myopic_costs": [t["myopic_cost"] for t in tasks],
        "tasks": [t["task"] for t in tasks],
        "prep_cost": info["episode_prep_cost"],
        "return": total,
        "steps": steps,
        "truncated": bool(truncated),
    }
