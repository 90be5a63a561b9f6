"""Alg. 1's random placements (``goals._sample``): a dead end (a block left without a free
allowed location) is skipped, not returned; every valid placement is found given the tries."""

import numpy as np

from antplan.domains.blockworld.goals import _sample


def test_dead_ends_are_skipped_and_every_placement_is_found():
    # block 0 in {0, 1}, block 1 in {1, 2}, block 2 in {0, 2}: picking 0 then 2 is a dead end
    allowed = [[0, 1], [1, 2], [0, 2]]
    for seed in range(5):
        got = _sample(allowed, 5, np.random.default_rng(seed), exclude=())
        assert got == [(0, 1, 2), (1, 2, 0)]
    assert _sample(allowed, 5, np.random.default_rng(0), exclude=(0, 1, 2)) == [(1, 2, 0)]


def test_enumeration_equals_a_brute_force_filter_of_the_product():
    import itertools

    from antplan.domains.blockworld.goals import _enumerate

    cases = [
        [[1, 2], [3, 4]],  # no two lists alike
        [[0, 1, 2], [0, 1, 2]],  # unconstrained
        [[0, 1], [1, 2], [0, 2]],
        [[5], [5, 6], [6, 7], [5, 7]],  # four blocks: the recursion
        [[0, 1, 2]],
    ]
    for allowed in cases:
        want = [p for p in itertools.product(*allowed) if len(set(p)) == len(p)]
        assert list(_enumerate(allowed)) == want, allowed


def test_the_cap_keeps_at_most_limit_distinct_states_with_the_plans_end_first():
    from antplan.anticipation.planners import Anticipatory
    from antplan.domains.blockworld import generate
    from antplan.planning import get_planner

    env = generate(1)
    ap = Anticipatory(lambda e, s: np.zeros(len(s)), get_planner())
    rng = np.random.default_rng(2)
    checked = 0
    while checked < 5:
        state = env.random_state(rng)
        task = env.tasks[int(rng.integers(len(env.tasks)))][0]
        myopic, full = ap.candidates(env, state, task)
        if not 3 <= len(full) <= 30:
            continue
        for limit in (len(full) - 1, 2):  # exactly `limit` others, and far fewer
            got = env.alternate_goal_states(state, task, myopic.actions, myopic.end_state, limit)
            assert len(got) <= limit and got[0] == myopic.end_state
            assert len(set(got)) == len(got) and set(got) <= set(full)
        checked += 1
