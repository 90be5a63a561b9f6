"""make_planner builds each policy as documented: its name, whether it prepares (and on which
estimator, for how many rounds), the inner policy, exact end states for the oracles, the
candidate cap; an unknown name lists the known ones."""

import numpy as np
import pytest

from antplan.anticipation.planners import (
    ALL_POLICIES,
    MAX_CANDIDATES,
    POLICY_NAMES,
    Anticipatory,
    Myopic,
    Prepared,
    make_planner,
)
from antplan.core.errors import AntplanError


def est(env, states):
    return np.zeros(len(states))


# name -> (prepares, inner kind, exact end states)
EXPECTED = {
    "myopic": (False, Myopic, None),
    "ap": (False, Anticipatory, False),
    "prep-myopic": (True, Myopic, None),
    "prep-ap": (True, Anticipatory, False),
    "oracle-ap": (False, Anticipatory, True),
    "oracle-prep": (True, Anticipatory, True),
}


@pytest.mark.parametrize("name", POLICY_NAMES)
def test_each_policy_is_built_as_documented(name):
    prepares, kind, exact = EXPECTED[name]
    default = make_planner(name, est)
    policy = make_planner(name, est, prep_iterations=7, max_candidates=3)
    assert policy.name == name and default.name == name
    assert (policy.prepare is not None) == prepares
    inner = policy.inner if prepares else policy
    assert type(policy) is (Prepared if prepares else kind) and type(inner) is kind
    if prepares:
        assert (policy.iterations, default.iterations) == (7, 200)
        assert policy.prep_key == ("exact" if exact else "learned")
        assert (policy.estimator is est) == (not exact)
    if kind is Anticipatory:
        assert inner.name == ("oracle-ap" if exact else "ap")
        assert inner.exact_ends is exact
        assert (inner.max_candidates, (default.inner if prepares else default).max_candidates) == (
            3,
            MAX_CANDIDATES,
        )
        assert (inner.estimator is est) == (not exact)


def test_an_unknown_name_lists_the_known_ones():
    with pytest.raises(AntplanError) as err:
        make_planner("bogus", est)
    assert str(err.value) == f"unknown planner 'bogus' (known: {', '.join(ALL_POLICIES)})"


def test_oracle_prep_with_annealing_policies_hill_climbs_under_its_own_name():
    from antplan.anticipation.planners import ORACLE_PREP_ROUNDS

    policy = make_planner("oracle-prep", est, prep_method="anneal", prep_iterations=7)
    assert policy.name == "oracle-prep" and policy.iterations == ORACLE_PREP_ROUNDS
