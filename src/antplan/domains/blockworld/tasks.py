"""Tasks ("block X into region R" directives) and each environment's task distribution."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.types import Goal

if TYPE_CHECKING:
    from antplan.domains.blockworld.world import Env

TASK_SCHEMA, TASK_VERSION = "antplan.blockworld.task", 1

_DIRECTIVE = re.compile(r"^\s*([A-Za-z][A-Za-z0-9_-]*)\s*:\s*([A-Za-z][A-Za-z0-9_-]*)\s*$")


@dataclass(frozen=True, order=True)
class Task:
    """One or more directives ``(block, region)``; compact form ``A:red,B:blue``."""

    directives: tuple[tuple[str, str], ...]

    def __post_init__(self) -> None:
        if not self.directives:
            raise AntplanError("task: needs at least one directive")
        blocks = [b.lower() for b, _ in self.directives]
        if len(set(blocks)) != len(blocks):
            raise AntplanError(f"task '{self}': names a block twice")
        object.__setattr__(self, "directives", tuple(sorted(self.directives)))

    @classmethod
    def parse(cls, text: str) -> Task:
        """Parse ``A:red,B:blue``."""
        if not isinstance(text, str) or not text.strip():
            raise AntplanError(
                "task: expected 'BLOCK:REGION[,BLOCK:REGION...]', got an empty string"
            )
        directives = []
        for part in text.split(","):
            m = _DIRECTIVE.match(part)
            if not m:
                raise AntplanError(f"task '{text}': bad directive '{part}', expected BLOCK:REGION")
            directives.append((m.group(1), m.group(2)))
        return cls(tuple(directives))

    def __str__(self) -> str:
        return ",".join(f"{b}:{r}" for b, r in self.directives)

    def to_json(self) -> dict:
        """Versioned JSON: ``{"schema", "version", "directives": [{"block", "region"}, ...]}``."""
        return {
            "schema": TASK_SCHEMA,
            "version": TASK_VERSION,
            "directives": [{"block": b, "region": r} for b, r in self.directives],
        }

    @classmethod
    def from_json(cls, data: dict) -> Task:
        """Inverse of :meth:`to_json`; errors name the offending field."""
        from antplan.core.io import Fields

        f = Fields(data)
        f.check_schema(TASK_SCHEMA, TASK_VERSION)
        directives = []
        for i, d in enumerate(f.get("directives", list)):
            df = Fields(d, f"directives[{i}]")
            directives.append((df.get("block", str), df.get("region", str)))
        return cls(tuple(directives))

    def goal(self) -> Goal:
        """The PDDL-level goal: ``(in-region X R)`` for every directive."""
        return Goal(tuple(("in-region", b, r) for b, r in self.directives))

    def canonical(self, env: Env) -> Task:
        """The same task with the environment's spelling of the names (checked)."""
        env.check_task(self)
        return Task(
            tuple(
                (env.blocks[env.block(b)].name, env.regions[env.region(r)].name)
                for b, r in self.directives
            )
        )


def task_distribution(env: Env, rng: np.random.Generator) -> tuple[tuple[Task, float], ...]:
    """Sample the environment's 20-25 distinct tasks; uniform probabilities.

    Each task has one or two directives over distinct non-white blocks into non-white regions.
    With probability ``config.colour_match`` a directive sends a block to the region of its own
    colour (when that region exists), otherwise to a uniformly chosen non-white region. Two
    directives into one region are kept only if the region holds two blocks, so every task is
    achievable from every state (at least one location is always free).
    """
    cfg = env.config
    blocks = [i for i, b in enumerate(env.blocks) if b.colour != "white"]
    regions = [i for i, r in enumerate(env.regions) if r.colour != "white"]
    by_colour = {env.regions[i].colour: i for i in regions}
    lo, hi = cfg.tasks
    n_tasks = int(rng.integers(lo, hi + 1))
    singles = len(blocks) * len(regions)
    pairs = len(blocks) * (len(blocks) - 1) // 2 * len(regions) ** 2
    if singles + pairs < n_tasks:
        raise AntplanError(
            f"environment {env.seed}: only {singles + pairs} distinct tasks, {n_tasks} needed"
        )

    def target(b: int) -> int:
        own = by_colour.get(env.blocks[b].colour)
        if own is not None and rng.random() < cfg.colour_match:
            return own
        return regions[int(rng.integers(len(regions)))]

    tasks: list[Task] = []
    seen: set[Task] = set()
    attempts = 0
    while len(tasks) < n_tasks:
        attempts += 1
        if attempts > 100_000:
            raise AntplanError(f"environment {env.seed}: could not sample {n_tasks} distinct tasks")
        k = 2 if (len(blocks) >= 2 and rng.random() < cfg.two_directive_fraction) else 1
        chosen = rng.choice(len(blocks), size=k, replace=False)
        directives = []
        for c in chosen:
            b = blocks[int(c)]
            directives.append((env.blocks[b].name, env.regions[target(b)].name))
        task = Task(tuple(directives))
        try:
            env.check_task(task)
        except AntplanError:
            continue
        if task not in seen:
            seen.add(task)
            tasks.append(task)
    p = 1.0 / len(tasks)
    return tuple((t, p) for t in tasks)
