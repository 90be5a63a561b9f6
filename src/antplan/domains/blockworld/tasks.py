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


MAX_ATTEMPTS = 100_000
"""Draws of the rejection sampler before the rest of the tasks come from the enumeration."""


def task_distribution(env: Env, rng: np.random.Generator) -> tuple[tuple[Task, float], ...]:
    """Sample the environment's 20-25 distinct tasks; uniform probabilities.

    Each task has one or two directives over distinct non-white blocks into non-white regions.
    With probability ``config.colour_match`` a directive sends a block to the region of its own
    colour (when that region exists), otherwise to a uniformly chosen non-white region. Two
    directives into one region are kept only if the region holds two blocks, so every task is
    achievable from every state (at least one location is always free).

    Tasks are drawn until ``n`` are distinct (``n`` drawn from ``config.tasks``). When the
    sampler can produce fewer than ``n`` distinct tasks at all (:func:`producible_tasks`; e.g.
    ``colour_match`` 1.0 with few blocks), the distribution is every one of them, in a seeded
    order. When ``n`` exist but :data:`MAX_ATTEMPTS` draws did not find them all, the rest are
    drawn without replacement from the producible tasks not yet found. Where drawing alone
    succeeds, the tasks (and the random draws) are exactly those of antplan before this rule.
    """
    lo, hi = env.config.tasks
    n_tasks = int(rng.integers(lo, hi + 1))
    found = producible_tasks(env, limit=n_tasks)
    if not found:
        raise AntplanError(
            f"environment {env.seed}: the task sampler can produce no achievable task under "
            "this config (every two-directive task overfills a region and "
            "two_directive_fraction is 1)"
        )
    if len(found) < n_tasks:
        tasks = [found[int(i)] for i in rng.permutation(len(found))]
    else:
        tasks = _draw_distinct(env, rng, n_tasks)
        if len(tasks) < n_tasks:
            seen = set(tasks)
            rest = [t for t in producible_tasks(env) if t not in seen]
            pick = rng.choice(len(rest), size=n_tasks - len(tasks), replace=False)
            tasks += [rest[int(i)] for i in pick]
    p = 1.0 / len(tasks)
    return tuple((t, p) for t in tasks)


def _sampled_blocks_regions(env: Env) -> tuple[list[int], list[int], dict[str, int]]:
    """Non-white blocks, non-white regions and the region of each colour (by index)."""
    blocks = [i for i, b in enumerate(env.blocks) if b.colour != "white"]
    regions = [i for i, r in enumerate(env.regions) if r.colour != "white"]
    return blocks, regions, {env.regions[i].colour: i for i in regions}


def _draw_distinct(env: Env, rng: np.random.Generator, n_tasks: int) -> list[Task]:
    """Up to ``n_tasks`` distinct achievable tasks from at most :data:`MAX_ATTEMPTS` draws
    (the draws, in their order, are the sampler's since antplan 0.1: do not reorder them)."""
    cfg = env.config
    blocks, regions, by_colour = _sampled_blocks_regions(env)

    def target(b: int) -> int:
        own = by_colour.get(env.blocks[b].colour)
        if own is not None and rng.random() < cfg.colour_match:
            return own
        return regions[int(rng.integers(len(regions)))]

    tasks: list[Task] = []
    seen: set[Task] = set()
    for _ in range(MAX_ATTEMPTS):
        if len(tasks) == n_tasks:
            break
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
    return tasks


def producible_tasks(env: Env, limit: int | None = None) -> list[Task]:
    """The distinct achievable tasks :func:`task_distribution`'s draws can produce under the
    env's config (the first ``limit`` of them, in a fixed order: singles, then pairs).

    A draw sends a block to its own colour's region only when ``colour_match`` is 1 (a uniform
    draw in [0, 1) is always below 1), else anywhere non-white; it has one directive unless
    ``two_directive_fraction`` is 1 (and two blocks exist), two unless it is 0 (or one block
    exists); and it is kept only if achievable (two blocks fit the region they share).
    """
    cfg = env.config
    blocks, regions, by_colour = _sampled_blocks_regions(env)
    name = {b: env.blocks[b].name for b in blocks}

    def targets(b: int) -> list[int]:
        own = by_colour.get(env.blocks[b].colour)
        return [own] if own is not None and cfg.colour_match >= 1.0 else regions

    def candidates():
        if len(blocks) < 2 or cfg.two_directive_fraction < 1.0:
            for b in blocks:
                for r in targets(b):
                    yield ((name[b], env.regions[r].name),)
        if len(blocks) >= 2 and cfg.two_directive_fraction > 0.0:
            for i, b in enumerate(blocks):
                for c in blocks[i + 1 :]:
                    for r in targets(b):
                        for q in targets(c):
                            yield (name[b], env.regions[r].name), (name[c], env.regions[q].name)

    out: list[Task] = []
    for directives in candidates():
        if limit is not None and len(out) >= limit:
            break
        task = Task(directives)
        try:
            env.check_task(task)
        except AntplanError:
            continue
        out.append(task)
    return out
