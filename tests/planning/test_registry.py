"""get_planner / default_planner_name."""

import importlib

import pytest

from antplan.core.errors import AntplanError
from antplan.planning import Planner, default_planner_name, get_planner, registry
from antplan.planning.fast_downward import LMCUT, FastDownward


def test_fd_with_options(tmp_path):
    p = get_planner("fd", search=LMCUT, time_limit=5, memory_limit_mb=512, keep_pddl=tmp_path)
    assert isinstance(p, FastDownward) and isinstance(p, Planner)
    assert (p.search, p.time_limit, p.memory_limit_mb, p.keep_pddl) == (LMCUT, 5.0, 512, tmp_path)
    assert p.name == "fd"


def test_unknown_name_and_option():
    with pytest.raises(AntplanError, match="unknown planner 'ff'.*fd"):
        get_planner("ff")
    with pytest.raises(AntplanError, match="planner 'fd' does not take option 'heuristic'"):
        get_planner("fd", heuristic="hmax")


def test_missing_backend_reports_the_import_error(monkeypatch):
    monkeypatch.setitem(registry.PLANNERS, "native", ("antplan.planning.no_such", "X", ""))
    with pytest.raises(AntplanError, match="planner 'native' is not available.*no_such"):
        get_planner("native")


def _native_works() -> bool:
    try:
        importlib.import_module("antplan.domains.blockworld.planners.native").NativePlanner()
    except Exception:
        return False
    return True


def test_default_name_follows_the_native_backend(monkeypatch):
    registry.default_planner_name.cache_clear()
    try:
        assert default_planner_name() == ("native" if _native_works() else "fd")
        registry.default_planner_name.cache_clear()
        monkeypatch.setitem(registry.PLANNERS, "native", ("antplan.planning.no_such", "X", ""))
        assert default_planner_name() == "fd"
        assert isinstance(get_planner("fd"), FastDownward)
    finally:
        registry.default_planner_name.cache_clear()
