"""Shared fixtures: small generated environments."""

import numpy as np
import pytest

from antplan.domains.blockworld import generate


@pytest.fixture(scope="session")
def env():
    """The default environment of seed 0."""
    return generate(0)


@pytest.fixture(scope="session")
def envs():
    """Default environments of seeds 0..9."""
    return [generate(s) for s in range(10)]


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
