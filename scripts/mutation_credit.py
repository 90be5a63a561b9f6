"""pytest plugin for mutmut's stats run: every test is credited with what its shared
fixtures called.

mutmut runs, for each mutant, only the tests that called the mutated function during its
stats run, and it credits a call to the test running when the call happens. A module- or
session-scoped fixture is set up once, inside the first test that asks for it, so the later
tests that use its result were never credited with the functions it called: a mutant that
only those tests kill was never shown to them and counted as a survivor (docs/testing.md,
``train.x_train__mutmut_127``). This plugin records the calls made while each fixture is set
up and adds them to every test that uses the fixture. ``[tool.mutmut]
pytest_add_cli_args_stats_run`` loads it (``scripts/`` is on the path of scripts/mutation.py).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterator
from typing import Any

import pytest
from mutmut.state import state

_calls: dict[int, set[str]] = defaultdict(set)
"""The mutated functions each fixture definition called while it was set up, by id."""


@pytest.hookimpl(hookwrapper=True)
def pytest_fixture_setup(fixturedef: Any, request: Any) -> Iterator[None]:
    hits = state()._stats  # the set mutmut's trampolines add to, cleared after each test
    before = set(hits)
    hits.clear()
    try:
        yield
    finally:
        _calls[id(fixturedef)] |= hits
        hits |= before


@pytest.hookimpl(tryfirst=True)  # before mutmut's own teardown credits and clears the hits
def pytest_runtest_teardown(item: Any, nextitem: Any) -> None:
    hits = state()._stats
    for defs in item._fixtureinfo.name2fixturedefs.values():
        for fixturedef in defs:
            hits |= _calls.get(id(fixturedef), set())
