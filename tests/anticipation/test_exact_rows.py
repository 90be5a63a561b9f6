"""ExactVAP.row_until: the task costs chunk by chunk (likeliest tasks first), against rows()."""

import numpy as np

from antplan.anticipation.cost import ExactVAP, task_chunks, task_probabilities
from antplan.domains import get_domain

DOMAIN = get_domain("restaurant")


def test_chunks_cover_every_task_likeliest_first():
    env = DOMAIN.generate(20001, DOMAIN.default_config())
    chunks = task_chunks(env)
    order = np.concatenate([idx for idx, _ in chunks])
    assert sorted(order.tolist()) == list(range(len(env.tasks)))
    p = task_probabilities(env)[order]
    assert (np.diff(p) <= 0).all() and [len(i) for i, _ in chunks][:2] == [6, 6]
    assert task_chunks(env) is chunks  # built once per environment


def test_a_complete_row_is_rows_own_and_an_early_stop_is_a_bound():
    env = DOMAIN.generate(20001, DOMAIN.default_config())
    states = env.sample_states(6)
    exact = ExactVAP().rows(env, states)
    lower = np.zeros(len(env.tasks), dtype=np.int64)
    first = task_chunks(env)[0][0]
    for s, want in zip(states, exact, strict=True):
        fresh = ExactVAP()
        row, complete = fresh.row_until(env, s, lower, lambda r: False)
        assert complete and np.array_equal(row, want)
        assert np.array_equal(fresh.rows(env, [s])[0], want)  # kept in the memo
        fresh = ExactVAP()
        row, complete = fresh.row_until(env, s, lower, lambda r: True)
        assert not complete and np.array_equal(row[first], want[first])
        rest = np.setdiff1d(np.arange(len(env.tasks)), first)
        assert (row[rest] == 0).all() and (row <= want).all()
        assert s not in fresh._env_memo(env)  # an incomplete row is never kept
        again, complete = fresh.row_until(env, s, lower, lambda r: False)
        assert complete and np.array_equal(again, want)


def test_row_value_has_expected_cost_s_bits():
    from antplan.anticipation.cost import expected_cost, row_value

    env = DOMAIN.generate(20002, DOMAIN.default_config())
    rng = np.random.default_rng(3)
    for _ in range(200):
        row = rng.integers(0, 10**7, size=len(env.tasks)).astype(np.int64)
        assert row_value(env, row) == expected_cost(env, row[None])[0]
        assert (
            row_value(env, row).hex() == float(expected_cost(env, row[None].astype(float))[0]).hex()
        )
