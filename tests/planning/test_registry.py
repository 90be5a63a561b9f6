"""get_planner / default_planner_name / planner_specs."""

import pytest

from antplan.core.domain import PlannerSpec
from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.planning import Planner, default_planner_name, get_planner, registry
from antplan.planning.fast_downward import LMCUT, FastDownward
from markers import HAS_NATIVE, requires_fd

NO_SUCH = PlannerSpec("antplan.planning.no_such", "X", "")


@pytest.fixture
def domain_planners(monkeypatch):
    """The blockworld's own backend table, patchable; the default-name cache cleared around."""
    table = dict(get_domain("blockworld").planners())
    monkeypatch.setattr(type(get_domain("blockworld")), "planners", lambda self: table)
    registry.default_planner_name.cache_clear()
    yield table
    registry.default_planner_name.cache_clear()


@requires_fd
def test_fd_with_options(tmp_path):
    p = get_planner("fd", search=LMCUT, time_limit=5, memory_limit_mb=512, keep_pddl=tmp_path)
    assert isinstance(p, FastDownward) and isinstance(p, Planner)
    assert (p.search, p.time_limit, p.memory_limit_mb, p.keep_pddl) == (LMCUT, 5.0, 512, tmp_path)
    assert p.name == "fd"


def test_specs_list_the_domain_backends_then_fd():
    assert list(registry.planner_specs("blockworld")) == ["native", "python", "fd"]


def test_unknown_name_and_option():
    with pytest.raises(AntplanError, match="unknown planner backend 'ff'.*fd"):
        get_planner("ff")
    with pytest.raises(AntplanError, match="backend 'fd' does not take option 'heuristic'"):
        get_planner("fd", heuristic="hmax")
    with pytest.raises(AntplanError, match="unknown domain 'nowhere'"):
        get_planner("fd", domain="nowhere")


def test_missing_backend_reports_the_import_error(domain_planners):
    domain_planners["native"] = NO_SUCH
    with pytest.raises(AntplanError, match="backend 'native' is not available.*no_such"):
        get_planner("native")


@requires_fd
def test_default_name_follows_the_native_backend(domain_planners):
    assert default_planner_name() == ("native" if HAS_NATIVE else "python")
    registry.default_planner_name.cache_clear()
    domain_planners["native"] = NO_SUCH
    assert default_planner_name() == "python"
    registry.default_planner_name.cache_clear()
    domain_planners["python"] = NO_SUCH
    assert default_planner_name() == "fd"
    assert isinstance(get_planner("fd"), FastDownward)
