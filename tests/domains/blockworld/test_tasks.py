"""The task sampler: byte identity with the 0.1 sampler, any colour_match, producible tasks."""

import copy
import dataclasses
import importlib
import itertools

import numpy as np
import pytest

from antplan.core.errors import AntplanError
from antplan.domains.blockworld import Task, WorldConfig, generate
from antplan.domains.blockworld import tasks as tasks_mod
from antplan.domains.blockworld.tasks import producible_tasks, task_distribution

gen_mod = importlib.import_module("antplan.domains.blockworld.generate")


# -- the sampler as it was in git HEAD before the fix (the reference of byte identity) ---------
def reference_task_distribution(env, rng):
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

    def target(b):
        own = by_colour.get(env.blocks[b].colour)
        if own is not None and rng.random() < cfg.colour_match:
            return own
        return regions[int(rng.integers(len(regions)))]

    tasks = []
    seen = set()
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


def reference_draws(env, rng, n):
    """``n`` draws of the reference sampler's loop body (kept or not), for the oracle."""
    cfg = env.config
    blocks = [i for i, b in enumerate(env.blocks) if b.colour != "white"]
    regions = [i for i, r in enumerate(env.regions) if r.colour != "white"]
    by_colour = {env.regions[i].colour: i for i in regions}
    out = set()
    for _ in range(n):
        k = 2 if (len(blocks) >= 2 and rng.random() < cfg.two_directive_fraction) else 1
        directives = []
        for c in rng.choice(len(blocks), size=k, replace=False):
            b = blocks[int(c)]
            own = by_colour.get(env.blocks[b].colour)
            if own is not None and rng.random() < cfg.colour_match:
                r = own
            else:
                r = regions[int(rng.integers(len(regions)))]
            directives.append((env.blocks[b].name, env.regions[r].name))
        task = Task(tuple(directives))
        try:
            env.check_task(task)
        except AntplanError:
            continue
        out.add(task)
    return out


class Compare:
    """Wraps the new sampler: also runs the reference on a copy of the random stream (where it
    can succeed) and records whether tasks and the stream's end state agree."""

    def __init__(self, hopeless_skip: bool):
        self.hopeless_skip = hopeless_skip
        self.compared = self.skipped = 0

    def __call__(self, env, rng):
        before = copy.deepcopy(rng)
        got = task_distribution(env, rng)
        lo, hi = env.config.tasks
        n = int(copy.deepcopy(before).integers(lo, hi + 1))
        if self.hopeless_skip and len(producible_tasks(env)) < n:
            self.skipped += 1  # the reference can only fail here (after 100,000 draws)
            return got
        ref = copy.deepcopy(before)
        want = reference_task_distribution(env, ref)
        assert got == want, env.seed
        assert rng.bit_generator.state == ref.bit_generator.state, env.seed
        self.compared += 1
        return got


def test_default_config_is_byte_identical_to_the_old_sampler(monkeypatch):
    compare = Compare(hopeless_skip=False)
    monkeypatch.setattr(gen_mod, "task_distribution", compare)
    for seed in [*range(0, 301), *range(20000, 20032)]:
        generate(seed)
    assert compare.compared == 301 + 32


@pytest.fixture(scope="module")
def matched_envs():
    """50 worlds at colour_match 1.0 (the old sampler failed on 21 of them)."""
    cfg = WorldConfig(colour_match=1.0)
    return [generate(s, cfg) for s in range(50)]


def test_colour_match_one_samples_every_seed(matched_envs, monkeypatch):
    lowered = 0
    for env in matched_envs:
        tasks = [t for t, _ in env.tasks]
        assert len(set(tasks)) == len(tasks) >= 1
        assert sum(p for _, p in env.tasks) == pytest.approx(1.0)
        for t in tasks:
            env.check_task(t)
            for b, r in t.directives:  # every block goes home
                assert env.blocks[env.block(b)].colour == env.regions[env.region(r)].colour
        producible = producible_tasks(env)
        lo, hi = env.config.tasks
        lowered += len(producible) < lo
        # as many as were asked for (lo..hi), or every producible task when fewer exist
        assert set(tasks) <= set(producible) and len(tasks) <= hi
        assert set(tasks) == set(producible) if len(producible) < lo else len(tasks) >= lo
    assert lowered >= 10  # worlds with fewer producible tasks than the 20 asked for exist
    # where the old sampler could succeed, the new one gives its tasks and draws exactly
    compare = Compare(hopeless_skip=True)
    monkeypatch.setattr(gen_mod, "task_distribution", compare)
    again = [generate(s, WorldConfig(colour_match=1.0)) for s in range(50)]
    assert compare.compared + compare.skipped == 50 and compare.compared >= 25
    assert [e.to_json() for e in again] == [e.to_json() for e in matched_envs]


def test_producible_tasks_are_what_the_draws_produce(matched_envs):
    """Oracle: the distinct tasks 3,000 draws of the old sampler's loop actually produce."""
    for env in matched_envs:
        drawn = reference_draws(env, np.random.default_rng(env.seed), 3000)
        assert set(producible_tasks(env)) == drawn, env.seed


@pytest.mark.parametrize(
    "fields",
    [
        {"colour_match": 1.0, "two_directive_fraction": 1.0},
        {"colour_match": 1.0, "two_directive_fraction": 0.0},
        {"colour_match": 1.0, "locations_per_region": [1, 1]},
        {"colour_match": 0.0, "two_directive_fraction": 0.0},
    ],
)
def test_producible_tasks_at_the_edges(fields):
    cfg = WorldConfig(**fields)
    for seed in range(6):
        env = generate(seed, cfg)
        drawn = reference_draws(env, np.random.default_rng(seed), 3000)
        assert set(producible_tasks(env)) == drawn
        assert {t for t, _ in env.tasks} <= drawn


def test_producible_tasks_without_colour_match_are_every_achievable_combination():
    env = generate(3)
    blocks = [b.name for b in env.blocks if b.colour != "white"]
    regions = [r.name for r in env.regions if r.colour != "white"]
    every = [((b, r),) for b in blocks for r in regions] + [
        ((b, r), (c, q))
        for b, c in itertools.combinations(blocks, 2)
        for r, q in itertools.product(regions, repeat=2)
    ]
    achievable = set()
    for d in every:
        try:
            env.check_task(Task(d))
            achievable.add(Task(d))
        except AntplanError:
            pass
    got = producible_tasks(env)
    assert len(got) == len(set(got)) and set(got) == achievable
    assert producible_tasks(env, limit=7) == got[:7]


def test_colour_match_just_below_one_terminates(monkeypatch):
    """When the draws run out, the rest come from the producible tasks, deterministically."""
    monkeypatch.setattr(tasks_mod, "MAX_ATTEMPTS", 3)
    cfg = WorldConfig(colour_match=0.999)
    a, b = generate(5, cfg), generate(5, cfg)
    assert a.to_json() == b.to_json()
    tasks = [t for t, _ in a.tasks]
    assert cfg.tasks[0] <= len(tasks) == len(set(tasks)) <= cfg.tasks[1]
    assert set(tasks) <= set(producible_tasks(a))


def test_no_producible_task_is_refused_in_one_line():
    cfg = WorldConfig(colour_match=1.0, two_directive_fraction=1.0, locations_per_region=[1, 1])
    env = generate(0, cfg)
    colour = next(b.colour for b in env.blocks if b.colour != "white")
    env = dataclasses.replace(  # every block of one colour: two of them never fit its region
        env, blocks=tuple(dataclasses.replace(b, colour=colour) for b in env.blocks), memo={}
    )
    with pytest.raises(AntplanError, match="can produce no achievable task") as exc:
        task_distribution(env, np.random.default_rng(0))
    assert "\n" not in str(exc.value)
