"""Planner backends by name: ``get_planner("fd" | "native" | "python", **options)``.

``fd`` is Fast Downward (:mod:`antplan.planning.fast_downward`), ``native`` the C++ exact planner
(:mod:`antplan.planning.native`) and ``python`` the pure-Python macro A* it is checked against
(:mod:`antplan.planning.macro`). Backends are imported only when asked for.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from functools import cache

from antplan.errors import AntplanError
from antplan.planning.base import Planner

#: name -> (module, class, one-line description)
PLANNERS: dict[str, tuple[str, str, str]] = {
    "fd": ("antplan.planning.fast_downward", "FastDownward", "Fast Downward, A* (subprocess)"),
    "native": ("antplan.planning.native", "NativePlanner", "C++ exact macro A* (extension)"),
    "python": ("antplan.planning.macro", "MacroPlanner", "pure-Python macro A* (reference)"),
}


def _factory(name: str) -> Callable[..., Planner]:
    if name not in PLANNERS:
        raise AntplanError(f"unknown planner '{name}' (known: {', '.join(PLANNERS)})")
    module_name, cls_name, _ = PLANNERS[name]
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise AntplanError(f"planner '{name}' is not available: {exc}") from None
    try:
        return getattr(module, cls_name)
    except AttributeError:
        raise AntplanError(f"planner '{name}': {module_name} has no {cls_name}") from None


def get_planner(name: str | None = None, **options) -> Planner:
    """A planner instance by name (default :func:`default_planner_name`) with backend options.

    ``fd`` takes ``search=``, ``time_limit=``, ``memory_limit_mb=``, ``keep_pddl=``. An unknown
    name, a missing backend or an option the backend does not take raises :class:`AntplanError`.
    """
    name = default_planner_name() if name is None else name
    factory = _factory(name)
    _check_options(name, factory, options)
    try:
        return factory(**options)
    except TypeError as exc:
        raise AntplanError(f"planner '{name}': {exc}") from None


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
                f"planner '{name}' does not take option '{key}'"
                f" (it takes: {', '.join(takes) or 'none'})"
            )


@cache
def default_planner_name() -> str:
    """``native`` when the C++ extension imports and constructs, else ``fd``."""
    try:
        _factory("native")()
    except Exception:  # noqa: BLE001 - any failure of the optional backend means "use fd"
        return "fd"
    return "native"
