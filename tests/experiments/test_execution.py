"""run_shards: every item once, results as they complete, failures re-raised; serial and pool.

Worker functions must be importable in spawned processes, so a standard-library one is used
(test modules are imported by path and cannot be unpickled there)."""

from math import isqrt

import pytest

from antplan.core.errors import AntplanError
from antplan.experiments.execution import run_shards


@pytest.mark.parametrize("workers", [1, 2])
def test_every_item_once(workers):
    seen = []
    items = [x * x for x in range(12)]
    out = list(run_shards(isqrt, items, workers=workers, progress=seen.append))
    assert sorted(out) == list(range(12))
    assert seen == out


@pytest.mark.parametrize("workers", [1, 2])
def test_failure_is_reraised(workers):
    with pytest.raises(ValueError, match="nonnegative"):
        list(run_shards(isqrt, [1, -1, 4, 9, 16, 25], workers=workers))


def test_bad_workers():
    with pytest.raises(AntplanError, match="^workers 0: expected a positive number"):
        list(run_shards(isqrt, [1], workers=0))
    assert list(run_shards(isqrt, [], workers=2)) == []


def test_the_library_bounds_seed_ranges_and_worker_counts():
    from antplan.experiments.datagen import MAX_ENVS, parse_range
    from antplan.experiments.execution import MAX_WORKERS, check_workers

    assert len(parse_range(f"0:{MAX_ENVS}")) == MAX_ENVS
    with pytest.raises(AntplanError, match="at most 1,000,000 in one run"):
        parse_range(f"0:{MAX_ENVS + 1}")
    with pytest.raises(AntplanError, match="below 2\\^63"):
        parse_range(f"0:{2**63 + 1}")
    check_workers(MAX_WORKERS)
    with pytest.raises(AntplanError, match="^workers 1025: expected at most 1,024"):
        check_workers(MAX_WORKERS + 1)
