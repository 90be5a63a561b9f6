"""Planner backends by name: ``get_planner("fd" | <a domain's backend>, domain=..., **options)``.

``fd`` (Fast Downward, :mod:`antplan.planning.fast_downward`) plans in every domain, from its
PDDL. A domain adds its own exact backends (:meth:`~antplan.core.domain.Domain.planners`; the
blockworld's ``native`` C++ planner and its ``python`` reference). Backends are imported only
when asked for.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from functools import cache

from antplan.core.domain import PlannerSpec
from antplan.core.errors import AntplanError
from antplan.core.types import Planner
from antplan.domains import DEFAULT_DOMAIN, get_domain

FAST_DOWNWARD = PlannerSpec(
    "antplan.planning.fast_downward", "FastDownward", "Fast Downward, A* (subprocess)"
)


def planner_specs(domain: str = DEFAULT_DOMAIN) -> dict[str, PlannerSpec]:
    """Every backend of ``domain``: its own, then ``fd``."""
    return {**get_domain(domain).planners(), "fd": FAST_DOWNWARD}


def _factory(name: str, domain: str) -> Callable[..., Planner]:
    specs = planner_specs(domain)
    if name not in specs:
        raise AntplanError(f"unknown planner backend '{name}' (known: {', '.join(specs)})")
    spec = specs[name]
    try:
        module = importlib.import_module(spec.module)
    except ImportError as exc:
        raise AntplanError(f"planner backend '{name}' is not available: {exc}") from None
    try:
        return getattr(module, spec.cls)
    except AttributeError:
        raise AntplanError(f"planner backend '{name}': {spec.module} has no {spec.cls}") from None


def get_planner(name: str | None = None, domain: str = DEFAULT_DOMAIN, **options) -> Planner:
    """A planner instance by name (default :func:`default_planner_name`) with backend options.

    ``fd`` takes ``search``, ``time_limit``, ``memory_limit_mb``, ``keep_pddl``; its default
    search is the domain's ``fd_search`` where it has one (the restaurant's needs LM-cut: hmax
    cannot finish its coffee tasks), else the paper's ``astar(hmax())``. An unknown
    name, a missing backend or an option the backend does not take raises :class:`AntplanError`.
    """
    name = default_planner_name(domain) if name is None else name
    factory = _factory(name, domain)
    search = getattr(get_domain(domain), "fd_search", None)
    if name == "fd" and search is not None and "search" not in options:
        options = {**options, "search": search}
    _check_options(name, factory, options)
    try:
        return factory(**options)
    except TypeError as exc:
        raise AntplanError(f"planner backend '{name}': {exc}") from None


def _check_options(name: str, factory: Callable[..., Planner], options: dict) -> None:
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):
        return
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    takes = [k for k, p in params.items() if p.kind is not inspect.Parameter.VAR_POSITIONAL]
    for key in options:
        if key not in takes:
            raise AntplanError(
                f"planner backend '{name}' does not take option '{key}'"
                f" (it takes: {', '.join(takes) or 'none'})"
            )


@cache
def default_planner_name(domain: str = DEFAULT_DOMAIN) -> str:
    """The domain's first backend that imports and constructs, else ``fd``."""
    for name in get_domain(domain).planners():
        try:
            _factory(name, domain)()
        except Exception:  # noqa: BLE001 - any failure of an optional backend means "try the next"
            continue
        return name
    return "fd"
