"""Candidate generators beyond Alg. 1 (issue 15): wide:K and clear:K."""

import numpy as np
import pytest

from antplan.core.candidates import GeneratorError
from antplan.domains.blockworld import generate
from antplan.domains.blockworld.candidates import parse, region_demand
from antplan.domains.blockworld.goals import manipulated_blocks
from antplan.planning import get_planner
from antplan.planning.simulate import simulate


def _decisions(seeds=(20000, 20001, 20002), per_env=6):
    """(env, state, task, plan actions, plan end) of random decisions."""
    planner = get_planner()
    for seed in seeds:
        env = generate(seed)
        rng = np.random.default_rng(seed)
        for _ in range(per_env):
            state = env.random_state(rng)
            task = env.tasks[int(rng.integers(len(env.tasks)))][0]
            actions = planner.solve(env, state, task.goal()).actions
            yield env, state, task, actions, simulate(env, state, actions).end


@pytest.mark.parametrize("generator", ["wide:1", "wide:2", "clear:1", "clear:2"])
def test_every_candidate_satisfies_the_task_and_is_distinct(generator):
    widened = 0
    for env, state, task, actions, end in _decisions():
        alg1 = env.alternate_goal_states(state, task, actions, end, 5000)
        cands = env.alternate_goal_states(state, task, actions, end, 5000, generator=generator)
        assert cands[: len(alg1)] == alg1 and cands[0] == end
        assert len({c.blocks for c in cands}) == len(cands)  # distinct as exact goal states
        named = {env.block(b) for b, _ in task.directives}
        for c in cands:
            assert env.satisfies(c, task.goal()) and c.held == -1
            env.check_state(c)
        # the named blocks of every extra stand as in one of Alg. 1's candidates
        placed = {tuple(a.blocks[b] for b in sorted(named)) for a in alg1}
        assert all(tuple(c.blocks[b] for b in sorted(named)) in placed for c in cands)
        widened += len(cands) > len(alg1)
    assert widened >= 5  # the generator does add candidates on these decisions


def test_wide_0_and_clear_0_are_alg1():
    for env, state, task, actions, end in _decisions(per_env=4):
        alg1 = env.alternate_goal_states(state, task, actions, end, 5000)
        assert alg1 == env.alternate_goal_states(state, task, actions, end, 5000, "alg1")
        for gen in ("wide:0", "clear:0"):
            assert env.alternate_goal_states(state, task, actions, end, 5000, gen) == alg1


def test_wide_moves_only_unnamed_untouched_blocks_and_clear_is_a_subset():
    for env, state, task, actions, end in _decisions(per_env=4):
        moved = set(manipulated_blocks(env, actions))
        named = {env.block(b) for b, _ in task.directives}
        alg1 = env.alternate_goal_states(state, task, actions, end, 5000)
        wide = env.alternate_goal_states(state, task, actions, end, 5000, "wide:1")
        clear = env.alternate_goal_states(state, task, actions, end, 5000, "clear:1")
        assert {c.blocks for c in clear} <= {c.blocks for c in wide}
        demand = region_demand(env)
        for c in wide[len(alg1) :]:
            # one Alg. 1 candidate differs from c in exactly one unnamed, unmanipulated block
            diffs = [[b for b in range(len(c.blocks)) if c.blocks[b] != a.blocks[b]] for a in alg1]
            one = [d for d in diffs if len(d) == 1]
            assert one and all(d[0] not in named and d[0] not in moved for d in one)
        for c in clear[len(alg1) :]:
            a = next(
                a for a in alg1 if sum(x != y for x, y in zip(a.blocks, c.blocks, strict=True)) == 1
            )
            b = next(b for b in range(len(c.blocks)) if c.blocks[b] != a.blocks[b])
            src, dst = (env.location_region[x] for x in (a.blocks[b], c.blocks[b]))
            assert demand[dst] < demand[src]


def test_the_cap_is_deterministic_and_keeps_alg1_first():
    capped = 0
    for env, state, task, actions, end in _decisions(per_env=5):
        alg1 = env.alternate_goal_states(state, task, actions, end, 5000)
        full = env.alternate_goal_states(state, task, actions, end, 5000, "wide:2")
        limit = len(alg1) + 5
        if len(full) <= limit:
            continue
        got = env.alternate_goal_states(state, task, actions, end, limit, "wide:2")
        assert got == env.alternate_goal_states(state, task, actions, end, limit, "wide:2")
        assert len(got) == limit and got[: len(alg1)] == alg1
        assert len({c.blocks for c in got}) == limit
        assert {c.blocks for c in got} <= {c.blocks for c in full}
        assert all(env.satisfies(c, task.goal()) for c in got)
        capped += 1
    assert capped >= 3


@pytest.mark.parametrize(
    ("text", "canonical"),
    [("alg1", "alg1"), ("wide", "wide:1"), ("WIDE:2", "wide:2"), ("clear", "clear:1")],
)
def test_generator_spellings(text, canonical):
    assert str(parse(text)) == canonical


@pytest.mark.parametrize("text", ["wide:4", "alg1:1", "wide:-1", "narrow", "", "wide:x"])
def test_bad_generators_are_one_line_errors(text):
    with pytest.raises(GeneratorError) as err:
        parse(text)
    assert "\n" not in str(err.value) and "expected one of alg1, wide[:K], clear[:K]" in str(
        err.value
    )
