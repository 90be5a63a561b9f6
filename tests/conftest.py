"""Shared fixtures (small generated environments), the ``fd`` marker's skip, and what keeps
parallel workers apart (docs/testing.md): Hypothesis's files in the worker's temporary folder."""

import numpy as np
import pytest

from antplan.domains.blockworld import generate
from markers import requires_fd


def pytest_collection_modifyitems(config, items):
    """A test marked ``fd`` (calls Fast Downward) needs the driver: skipped without it."""
    for item in items:
        if item.get_closest_marker("fd") is not None:
            item.add_marker(requires_fd)


@pytest.hookimpl(optionalhook=True)  # a pytest-xdist hook
def pytest_xdist_auto_num_workers(config):
    """``-n auto`` (in ``addopts``): pytest-xdist's count (one worker per physical core), but
    no workers when every argument names single tests (``path::test``): they run in this
    process, as with ``-n 0``, since starting the workers would take longer than the tests."""
    if config.args and all("::" in arg for arg in config.args):
        return 0
    return None  # xdist's own count


@pytest.fixture(scope="session", autouse=True)
def _hypothesis_files_of_this_worker(tmp_path_factory):
    """Hypothesis's files (its constants cache; the example database of a test that keeps the
    default one) go to this worker's temporary folder, not to ``.hypothesis/`` of the checkout,
    where every worker, and every run, would share them."""
    from hypothesis.configuration import set_hypothesis_home_dir

    set_hypothesis_home_dir(tmp_path_factory.mktemp("hypothesis"))
    yield
    set_hypothesis_home_dir(None)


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


def greedy_plan(env, state, task):
    """A plan for ``task`` built directly (no search): an achievability witness and an upper bound.

    For each directive (block X, region R) not yet met: if R is full, move a block that no
    directive sends to R into a free location outside R (one exists: some location is always
    free); then carry X into a free location of R. Satisfied directives are never disturbed.
    """
    from antplan.domains.blockworld.world import State

    assert state.held == -1
    blocks, robot = list(state.blocks), state.robot
    actions = []
    wanted = {(env.block(b), env.region(r)) for b, r in task.directives}

    def carry(b, dest):
        nonlocal robot
        src = blocks[b]
        for a, c in ((robot, src), (src, dest)):
            if a != c:
                actions.append(("move", env.place_names[a], env.place_names[c]))
            if c == src:
                region = env.regions[env.locations[src].region].name
                actions.append(("pick", env.blocks[b].name, env.place_names[src], region))
        region = env.regions[env.locations[dest].region].name
        actions.append(("place", env.blocks[b].name, env.place_names[dest], region))
        blocks[b], robot = dest, dest

    for b, r in sorted(wanted):
        if env.locations[blocks[b]].region == r:
            continue
        members = env.regions[r].locations
        free = [loc for loc in members if loc not in blocks]
        if not free:
            blocker = next(
                x for x, loc in enumerate(blocks) if loc in members and (x, r) not in wanted
            )
            outside = next(
                loc
                for loc in range(env.n_locations)
                if loc not in blocks and env.locations[loc].region != r
            )
            carry(blocker, outside)
            free = [loc for loc in members if loc not in blocks]
        carry(b, free[0])
    return actions, State(tuple(blocks), robot)


@pytest.fixture(scope="session")
def greedy():
    """:func:`greedy_plan` as a fixture (tests are not a package)."""
    return greedy_plan
