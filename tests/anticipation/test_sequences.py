"""Evaluation sequences: P(tau) draws (unchanged) and the follow-up's family mix."""

from collections import Counter

import numpy as np
import pytest

from antplan.anticipation.cost import draw_sequence, draw_tasks
from antplan.core.errors import AntplanError
from antplan.domains.restaurant.generate import generate
from antplan.domains.restaurant.world import mix_counts

MIX = {"service": 20, "solid": 3, "cleaning": 5, "clear": 3, "organising": 9}


@pytest.fixture(scope="module")
def restaurant():
    return generate(11)


def _families(env, idx):
    return [env.tasks[int(i)][0].family for i in idx]


def test_forty_tasks_have_exactly_the_followups_mix(restaurant):
    for seed in range(20):
        idx = draw_sequence(restaurant, np.random.default_rng(seed), 40, mix="family")
        assert idx.dtype == np.int64 and idx.shape == (40,)
        assert Counter(_families(restaurant, idx)) == MIX
        for family in ("solid", "cleaning", "clear", "organising"):  # without replacement
            mine = [int(i) for i in idx if restaurant.tasks[int(i)][0].family == family]
            assert len(set(mine)) == len(mine)


def test_the_mix_is_seeded_and_shuffled(restaurant):
    a = draw_sequence(restaurant, np.random.default_rng(1), 40, mix="family")
    b = draw_sequence(restaurant, np.random.default_rng(1), 40, mix="family")
    c = draw_sequence(restaurant, np.random.default_rng(2), 40, mix="family")
    assert a.tobytes() == b.tobytes() and a.tobytes() != c.tobytes()
    grouped = 0
    for seed in range(10):
        fam = _families(
            restaurant, draw_sequence(restaurant, np.random.default_rng(seed), 40, "family")
        )
        runs = 1 + sum(x != y for x, y in zip(fam, fam[1:], strict=False))
        grouped += runs == 5  # families in contiguous blocks: not shuffled
    assert grouped == 0


def test_within_a_family_each_task_is_equally_likely(restaurant):
    rng = np.random.default_rng(0)
    counts = Counter()
    for _ in range(300):
        counts.update(int(i) for i in draw_sequence(restaurant, rng, 40, mix="family"))
    service = [i for i, (t, _) in enumerate(restaurant.tasks) if t.family == "service"]
    expected = 300 * 20 / len(service)
    assert all(abs(counts[i] - expected) < 0.2 * expected for i in service)


def test_mix_counts_scale_with_the_length():
    assert mix_counts(40) == [20, 3, 5, 3, 9] and mix_counts(80) == [40, 6, 10, 6, 18]
    for n in range(0, 101):
        counts = mix_counts(n)
        assert sum(counts) == n
        assert all(abs(k - n * w / 40) < 1 for k, w in zip(counts, MIX.values(), strict=True))


def test_ptau_draws_are_draw_tasks(restaurant, env):
    for e in (restaurant, env):
        a = draw_sequence(e, np.random.default_rng(3), 25)
        b = draw_tasks(e, np.random.default_rng(3), 25)
        assert a.tobytes() == b.tobytes()


def test_errors_name_the_choice(restaurant, env):
    with pytest.raises(AntplanError, match="^task mix 'family': the blockworld domain has no"):
        draw_sequence(env, np.random.default_rng(0), 10, mix="family")
    with pytest.raises(AntplanError, match="^task mix 'even': expected one of ptau, family$"):
        draw_sequence(restaurant, np.random.default_rng(0), 10, mix="even")
    with pytest.raises(AntplanError, match="^sequence length: expected an integer >= 0"):
        draw_sequence(restaurant, np.random.default_rng(0), -1, mix="family")
