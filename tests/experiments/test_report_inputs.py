"""The bootstrap refuses inputs it cannot resample: no groups, an empty group, groups that do
not cover the rows, a 2-D size list."""

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.experiments.report import bootstrap_sums


@pytest.mark.parametrize(
    "sizes,rows",
    [([], 0), ([2, 0], 2), ([2, 2], 3), ([[2, 2]], 4)],
    ids=["no-groups", "empty-group", "not-covering", "2-d"],
)
def test_bad_groups_are_refused(sizes, rows):
    with pytest.raises(AntplanError, match="^bootstrap: needs non-empty groups covering"):
        bootstrap_sums(sizes, np.ones((rows, 2)), n_boot=10)


def test_good_groups_are_resampled():
    out = bootstrap_sums([2, 1], np.ones((3, 2)), n_boot=10)
    assert out.shape == (10, 2) and set(out.ravel()) <= {2.0, 3.0, 4.0}  # groups of 2 and 1


def test_improvement_is_over_the_sequences_both_ran():
    """A.P. ran one environment more than myopic: its improvement is over the common one."""
    from antplan.experiments.report import summarise

    from .test_report import _by, _rows

    myopic = {(0, 0): [100, 100], (0, 1): [200, 100]}
    ap = {**{(0, 0): [90, 100], (0, 1): [150, 100]}, (1, 0): [10, 10]}
    e = _by(summarise(_rows({"myopic": myopic, "ap": ap})))["ap"]
    assert e["improvement_pct"] == pytest.approx(100 * (1 - 440 / 500))
    assert e["myopic_same_sequences"] == pytest.approx(500 / 4)


def test_one_sequence_has_no_intervals_and_no_warnings():
    import warnings

    from antplan.experiments.report import summarise

    from .test_report import _by, _rows

    rows = _rows({"myopic": {(0, 0): [100, 100]}, "ap": {(0, 0): [90, 100]}})
    zero = _rows(
        {"myopic": {(0, 0): [0, 0], (1, 0): [5, 0]}, "ap": {(0, 0): [3, 0], (1, 0): [1, 0]}}
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 0 / 0 is an undefined statistic, not a warning
        e = _by(summarise(rows))["ap"]
        z = _by(summarise(zero))["ap"]
    assert e["improvement_pct"] == pytest.approx(5.0)
    for key in ("improvement_lo", "improvement_seq_lo", "improvement_seq_hi"):
        assert not np.isfinite(e[key]), key
    assert z["improvement_pct"] == pytest.approx(20.0) and np.isfinite(z["improvement_hi"])


def test_improvement_by_hand():
    from antplan.experiments.report import improvement

    assert improvement(np.array([100, 300]), np.array([90, 250])) == pytest.approx(15.0)
    assert improvement(np.array([100]), np.array([120])) == pytest.approx(-20.0)
