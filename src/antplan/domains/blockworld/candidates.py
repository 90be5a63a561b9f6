"""Candidate generators beyond Alg. 1 (issue 15): extra relocations of blocks the task does not
name, added to Alg. 1's G_tau (:mod:`antplan.domains.blockworld.goals`).

* ``alg1``: Alg. 1 only (the paper's candidates, the default).
* ``wide:K``: Alg. 1's candidates, then for each of them (in order) every way of moving 1 to K
  of the blocks that neither the task names nor the myopic plan manipulated to distinct free
  locations of that candidate. ``wide:0`` is Alg. 1.
* ``clear:K``: the subset of ``wide:K`` that moves blocks *out of demanded regions*: a block may
  move only if it stands in a region the task distribution targets (demand(r) = sum_tau P(tau)
  x the directives of tau into r) and only to a free location of a region with strictly lower
  demand (e.g. white, which no task targets). Putting clutter away from where future tasks
  will put blocks is what preparation discovers by hill-climbing; ``clear`` offers it at the
  decision, with far fewer candidates than ``wide``.

Every extra candidate satisfies the task (only unnamed blocks move, onto free locations) and
differs in its blocks from every earlier candidate (duplicates are dropped). Its robot place is
the new location of the block moved last (where a plan reaching it would plausibly end; only a
learned estimator with a robot node sees it). Cap: at most ``limit`` candidates in all; Alg.
1's come first (capped as in goals.py), and when the extras would pass the cap, ``limit -
len(alg1)`` distinct extras are drawn by a generator seeded from (environment seed, start state,
task, generator) instead (deterministic: same inputs, same list).
"""

from __future__ import annotations

import itertools
import zlib
from collections.abc import Iterator, Sequence

import numpy as np

from antplan.core.candidates import ALG1, GeneratorSpec, parse_generator
from antplan.domains.blockworld.tasks import Task
from antplan.domains.blockworld.world import Env, State

GENERATORS: dict[str, tuple[int, str]] = {
    ALG1: (0, "Alg. 1: re-place the blocks the myopic plan manipulated"),
    "wide": (1, "Alg. 1 plus up to K relocations of blocks the task does not name"),
    "clear": (1, "wide's relocations out of regions the tasks target, into less targeted ones"),
}
"""Name -> (default K, description) of every blockworld candidate generator."""
_DEMAND = "blockworld.region_demand"


def parse(text: str) -> GeneratorSpec:
    """The blockworld generator ``text`` names (one-line error otherwise)."""
    return parse_generator(text, GENERATORS)


def region_demand(env: Env) -> np.ndarray:
    """Expected number of blocks the next task puts into each region: float64 (R,) (cached)."""
    out = env.memo.get(_DEMAND)
    if out is None:
        out = np.zeros(len(env.regions))
        for task, p in env.tasks:
            for _, r in task.directives:
                out[env.region(r)] += p
        env.memo[_DEMAND] = out
    return out


def _moves(env: Env, spec: GeneratorSpec, state: State, movable: Sequence[int]):
    """(blocks that may move, per block the free locations it may go to) in ``state``."""
    held = set(state.blocks)
    free = [loc for loc in range(env.n_locations) if loc not in held]
    if spec.name == "wide":
        return list(movable), {b: free for b in movable}
    demand = region_demand(env)
    region = env.location_region
    blocks, dest = [], {}
    for b in movable:
        here = demand[region[state.blocks[b]]]
        if here > 0:
            targets = [loc for loc in free if demand[region[loc]] < here]
            if targets:
                blocks.append(b)
                dest[b] = targets
    return blocks, dest


def _relocations(
    env: Env, spec: GeneratorSpec, base: State, movable: Sequence[int]
) -> Iterator[State]:
    """Every state moving 1..K of ``movable`` in ``base`` to distinct allowed free locations
    (fewest blocks first, then blocks and locations in lexicographic order)."""
    blocks, dest = _moves(env, spec, base, movable)
    for j in range(1, spec.k + 1):
        for group in itertools.combinations(blocks, j):
            for locs in itertools.product(*(dest[b] for b in group)):
                if len(set(locs)) < j:
                    continue
                new = list(base.blocks)
                for b, loc in zip(group, locs, strict=True):
                    new[b] = loc
                yield State(tuple(new), locs[-1])


def _sample(
    env: Env, spec: GeneratorSpec, base: list[State], movable, count: int, seen: set, key: bytes
) -> list[State]:
    """Up to ``count`` distinct random relocations (a base state, 1..K blocks, locations)."""
    rng = np.random.default_rng(zlib.crc32(key))
    found: dict[tuple, State] = {}
    for _ in range(50 * count):
        if len(found) >= count:
            break
        start = base[int(rng.integers(len(base)))]
        blocks, dest = _moves(env, spec, start, movable)
        if not blocks:
            continue
        j = int(rng.integers(1, min(spec.k, len(blocks)) + 1))
        group = [blocks[i] for i in sorted(rng.choice(len(blocks), j, replace=False))]
        new, used, last = list(start.blocks), set(), -1
        for b in group:
            options = [loc for loc in dest[b] if loc not in used]
            if not options:
                break
            last = new[b] = options[int(rng.integers(len(options)))]
            used.add(last)
        else:
            if tuple(new) not in seen and tuple(new) not in found:
                found[tuple(new)] = State(tuple(new), last)
    return [found[k] for k in sorted(found)]


def widen(
    env: Env,
    state0: State,
    task: Task,
    base: list[State],
    manipulated: Sequence[int],
    spec: GeneratorSpec,
    limit: int,
) -> list[State]:
    """``base`` (Alg. 1's G_tau) followed by the extra candidates of ``spec`` (at most ``limit``
    states in all; see the module docstring)."""
    if spec.name == ALG1 or spec.k == 0 or len(base) >= limit:
        return base
    named = {env.block(b) for b, _ in task.directives}
    moved = set(int(b) for b in manipulated)
    movable = [b for b in range(len(env.blocks)) if b not in named and b not in moved]
    seen = {s.blocks for s in base}
    extras: list[State] = []
    room = limit - len(base)
    every = (c for start in base for c in _relocations(env, spec, start, movable))
    for cand in every:
        if cand.blocks not in seen:
            seen.add(cand.blocks)
            extras.append(cand)
            if len(extras) > room:
                break
    if len(extras) > room:
        key = f"{env.seed}|{state0.blocks}|{state0.robot}|{task}|{spec}".encode()
        extras = _sample(env, spec, base, movable, room, {s.blocks for s in base}, key)
    return base + extras
