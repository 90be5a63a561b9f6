"""The exported PDDL is portable: an independent tool (unified-planning) reads it as it is and
its plan validator accepts the native planner's plans at the native planner's costs."""

import re

import numpy as np
import pytest

from antplan.domains import get_domain
from antplan.planning import get_planner

up_io = pytest.importorskip("unified_planning.io")
up_plans = pytest.importorskip("unified_planning.plans")
up_engines = pytest.importorskip("unified_planning.engines")

DOMAIN = get_domain("blockworld")


def _cases(n_envs: int = 4, per_env: int = 5):
    """(env, state, task) triples: random start states and tasks of the first environments."""
    for seed in range(n_envs):
        env = DOMAIN.generate(seed, DOMAIN.default_config())
        rng = np.random.default_rng(seed)
        for _ in range(per_env):
            task = env.tasks[int(rng.integers(len(env.tasks)))][0]
            yield env, env.random_state(rng), task


def _up_problem(env, state, task):
    # The default reader: no ignoring of names used twice.
    reader = up_io.PDDLReader()
    return reader.parse_problem_string(env.pddl_domain(), env.pddl_problem(state, task.goal()))


def _up_plan(problem, actions):
    by_name = {a.name.lower(): a for a in problem.actions}
    objects = {o.name.lower(): o for o in problem.all_objects}
    return up_plans.SequentialPlan(
        [
            up_plans.ActionInstance(by_name[a[0].lower()], [objects[x.lower()] for x in a[1:]])
            for a in actions
        ]
    )


def test_no_name_is_both_a_type_and_an_action():
    text = DOMAIN.generate(0, DOMAIN.default_config()).pddl_domain().lower()
    types_block = re.search(r"\(:types(.*?)\)", text, re.S).group(1)
    types = set(re.findall(r"[a-z][a-z0-9_-]*", types_block)) - {"object"}
    actions = set(re.findall(r"\(:action\s+([a-z][a-z0-9_-]*)", text))
    assert actions == {"move", "pick", "place"}
    assert types and not types & actions, types & actions


def test_unified_planning_validates_native_plans_at_their_cost():
    native = get_planner("native", domain="blockworld")
    validator = up_engines.SequentialPlanValidator()
    checked = 0
    for env, state, task in _cases():
        result = native.solve(env, state, task.goal())
        problem = _up_problem(env, state, task)
        verdict = validator.validate(problem, _up_plan(problem, result.actions))
        assert verdict.status == up_engines.ValidationResultStatus.VALID, (env.seed, str(task))
        (cost,) = verdict.metric_evaluations.values()
        assert int(cost) == result.cost, (env.seed, str(task), cost, result.cost)
        checked += 1
    assert checked >= 20


def test_unified_planning_rejects_a_broken_plan():
    """The validator is not a rubber stamp: a plan missing its last step fails."""
    native = get_planner("native", domain="blockworld")
    for env, state, task in _cases(2, 3):
        result = native.solve(env, state, task.goal())
        if not result.actions:
            continue
        problem = _up_problem(env, state, task)
        verdict = up_engines.SequentialPlanValidator().validate(
            problem, _up_plan(problem, result.actions[:-1])
        )
        assert verdict.status == up_engines.ValidationResultStatus.INVALID
