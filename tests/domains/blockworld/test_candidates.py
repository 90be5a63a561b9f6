"""Candidate generators beyond Alg. 1 (issue 15): wide:K and clear:K."""

import numpy as np
import pytest

from antplan.core.candidates import GeneratorError
from antplan.domains.blockworld import generate
from antplan.domains.blockworld.candidates import (
    _moves,
    _relocations,
    _sample,
    parse,
    region_demand,
)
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
    [
        ("alg1", "alg1"),
        ("wide", "wide:1"),
        ("WIDE:2", "wide:2"),
        ("clear", "clear:1"),
        ("wide:0", "wide:0"),  # K from 0 ...
        ("clear:3", "clear:3"),  # ... to MAX_K, both ends
    ],
)
def test_generator_spellings(text, canonical):
    spec = parse(text)
    assert str(spec) == canonical and spec.k == (0 if text == "alg1" else int(canonical[-1]))


@pytest.mark.parametrize("text", ["wide:4", "alg1:1", "wide:-1", "narrow", "", "wide:x"])
def test_bad_generators_are_one_line_errors(text):
    with pytest.raises(GeneratorError) as err:
        parse(text)
    assert err.value.text == text and str(err.value).startswith(f"candidate generator '{text}': ")
    assert "\n" not in str(err.value) and "expected one of alg1, wide[:K], clear[:K]" in str(
        err.value
    )


def _start(base, c, movable):
    """The base candidate ``c`` was sampled from (it differs from it in movable blocks only)
    and the blocks that moved."""
    for a in base:
        diff = [b for b in range(len(c.blocks)) if c.blocks[b] != a.blocks[b]]
        if set(diff) <= set(movable):
            return a, diff
    raise AssertionError(f"{c} is no relocation of a base candidate")


@pytest.mark.parametrize("generator", ["wide:1", "wide:3", "clear:1"])
def test_capped_samples_move_1_to_k_blocks_and_leave_the_robot_at_the_last(generator):
    """Above the cap the extras are a random sample: each still moves 1 to K unnamed,
    unmanipulated blocks of one Alg. 1 candidate onto distinct free locations, and its robot
    stands where the last of them (by index) went. wide:3 on worlds with 2 free locations
    draws groups it cannot place (skipped)."""
    k, sampled = int(generator[-1]), 0
    for env, state, task, actions, end in _decisions(per_env=4):
        alg1 = env.alternate_goal_states(state, task, actions, end, 5000)
        limit = len(alg1) + 4
        if len(env.alternate_goal_states(state, task, actions, end, 5000, generator)) <= limit:
            continue  # no sample: every extra fits
        got = env.alternate_goal_states(state, task, actions, end, limit, generator)
        assert len(got) == limit and got[: len(alg1)] == alg1
        named = {env.block(b) for b, _ in task.directives}
        moved = set(manipulated_blocks(env, actions))
        movable = [b for b in range(len(env.blocks)) if b not in named | moved]
        for c in got[len(alg1) :]:
            a, diff = _start(alg1, c, movable)
            assert 1 <= len(diff) <= k and c.robot == c.blocks[max(diff)]
            assert all(c.blocks[b] not in a.blocks for b in diff)  # onto free locations
            sampled += 1
    assert sampled >= 40


def test_a_base_state_without_allowed_moves_is_skipped_not_the_end_of_the_sample():
    """clear:2, white blocks movable: one base state has them all where they may not move
    (nothing is lower than white), the other has 4 relocations; the sample finds all 4."""
    env, spec = generate(20001), parse("clear:2")
    movable = [b for b, blk in enumerate(env.blocks) if blk.colour == "white"]
    states = env.sample_states(40)
    stuck = next(s for s in states if not _moves(env, spec, s, movable)[0])
    good = next(s for s in states if len(list(_relocations(env, spec, s, movable))) == 4)
    every = {c.blocks for c in _relocations(env, spec, good, movable)}
    for key in (b"a", b"b", b"c"):
        got = _sample(env, spec, [stuck, good], movable, 4, set(), key)
        assert {c.blocks for c in got} == every


def test_a_sampled_relocation_moves_1_to_k_distinct_blocks_uniformly():
    """wide:2 with 2+ free locations always places its group, so the first draw moves 1 or 2
    blocks with probability 1/2 each (2 distinct blocks: never one block drawn twice)."""
    env, spec = generate(20000), parse("wide:2")
    base = env.sample_states(1)
    movable = [0, 1, 2]
    two = 0
    for k in range(400):
        (c,) = _sample(env, spec, base, movable, 1, {base[0].blocks}, b"%d" % k)
        moved = sum(x != y for x, y in zip(c.blocks, base[0].blocks, strict=True))
        assert moved in (1, 2)
        two += moved == 2
    assert abs(two / 400 - 0.5) < 0.1  # standard error 0.025


def test_region_demand_sums_every_directive_of_every_task():
    """demand(r) = sum_tau P(tau) x (directives of tau into r), by a plain loop over names."""
    env = generate(20001)  # a fresh env: region_demand caches in env.memo
    want = {r.name: 0.0 for r in env.regions}
    for task, p in env.tasks:
        for _, region in task.directives:
            want[region] += p
    assert sum(v > max(p for _, p in env.tasks) for v in want.values()) >= 1  # sums matter
    got = region_demand(env)
    assert got.tolist() == pytest.approx([want[r.name] for r in env.regions], rel=1e-12)
    assert region_demand(env) is got  # cached


def test_a_cap_every_extra_fits_under_changes_nothing_and_a_lower_one_samples():
    """At ``limit = len(uncapped)`` the list is the uncapped one (enumeration order); one
    below, the extras are a random sample of all of them, not the first ones enumerated."""
    fits = sampled = 0
    for env, state, task, actions, end in _decisions(per_env=4):
        alg1 = env.alternate_goal_states(state, task, actions, end, 5000)
        full = env.alternate_goal_states(state, task, actions, end, 5000, "wide:1")
        if not 3 <= len(full) - len(alg1) <= 40:
            continue  # few extras: a quick sample
        assert env.alternate_goal_states(state, task, actions, end, len(full), "wide:1") == full
        fits += 1
        got = env.alternate_goal_states(state, task, actions, end, len(full) - 1, "wide:1")
        sampled += got != full[:-1]
    assert fits >= 5 and sampled >= fits // 2
