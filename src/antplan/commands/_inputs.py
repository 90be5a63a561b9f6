"""Loading the CLI's input files (environment, state, task, plan) with one-line errors."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from antplan.core.errors import AntplanError
from antplan.core.io import load_with, read_json

if TYPE_CHECKING:
    from antplan.core.domain import Env, State, Task
    from antplan.core.types import Action


def load_env(path: str | os.PathLike) -> Env:
    """An environment JSON file of any registered domain (``antplan env new``)."""
    from antplan.domains import env_from_json

    return load_with(path, env_from_json)


def load_state(env: Env, path: str | os.PathLike | None) -> State:
    """A state JSON file of ``env``; ``None`` gives the environment's initial state."""
    if path is None:
        return env.initial_state
    return load_with(path, env.state_from_json)


def task_arg(env: Env, text: str | None, path: str | os.PathLike | None) -> Task:
    """The task from ``--task A:red,B:blue`` or ``--task-file T.json``, checked against ``env``."""
    from antplan.domains import domain_of

    domain = domain_of(env)
    if path is not None:
        task = load_with(path, domain.task_from_json)
        try:
            return _checked(env, task)
        except AntplanError as exc:
            raise AntplanError(f"{path}: {exc}") from None
    try:
        return _checked(env, domain.parse_task(text))
    except AntplanError as exc:
        raise AntplanError(f"--task '{text}': {exc}") from None


def _checked(env: Env, task: Task) -> Task:
    """``task`` checked against ``env``; a domain whose tasks have ``canonical(env)`` (the
    blockworld: the env's spelling of the names) gets that form."""
    canonical = getattr(task, "canonical", None)
    if canonical is not None:
        return canonical(env)
    env.check_task(task)
    return task


def plan_actions(data: object, where: str = "plan") -> list[Action]:
    """Actions from an ``antplan plan --json`` record or a bare list of ``[name, arg, ...]``."""
    field = "actions"
    if isinstance(data, dict):
        if "actions" not in data:
            raise AntplanError(f"{where}: field 'actions' is missing")
        status = data.get("status", "solved")
        if status != "solved":
            raise AntplanError(f"{where}: field 'status' is '{status}', not 'solved': no plan")
        data = data["actions"]
    if not isinstance(data, list):
        raise AntplanError(f"{where}: field '{field}': expected a list of actions [name, arg, ...]")
    actions = []
    for i, a in enumerate(data):
        if not isinstance(a, list) or not a or not all(isinstance(x, str) for x in a):
            raise AntplanError(
                f"{where}: field '{field}[{i}]': expected a list of strings [name, arg, ...]"
            )
        actions.append(tuple(a))
    return actions


def load_plan(path: str | os.PathLike) -> list[Action]:
    """A plan JSON file: the ``antplan plan --json`` record or a bare list of actions."""
    return plan_actions(read_json(path), str(path))
