# ruff: noqa: B023 - every lambda is called at once by attempt()
"""Fuzz script for the native binding (run by test_native.py in a subprocess).

Random malformed inputs must raise a Python exception; a crash fails the calling test.
"""

import numpy as np

from antplan import _native as N
from antplan.core.errors import AntplanError
from antplan.core.types import Goal
from antplan.domains.blockworld import State, generate
from antplan.domains.blockworld.planners.native import NativePlanner, compile_env, cost_matrix

rng = np.random.default_rng(int(__import__("sys").argv[1]))
OK = (ValueError, TypeError, OverflowError, AntplanError, IndexError)
raised = solved = 0


def attempt(f):
    global raised, solved
    try:
        f()
        solved += 1
    except OK:
        raised += 1


def metric(n):
    pts = rng.uniform(0, 100, size=(n, 2))
    d = np.rint(np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))).astype(np.int64)
    for k in range(n):
        d = np.minimum(d, d[:, k : k + 1] + d[k : k + 1, :])
    return d


def junk_int():
    return int(rng.choice([-(2**40), -5, -2, -1, 0, 1, 3, 62, 63, 64, 65, 2**31, 2**62]))


for _ in range(400):
    P = int(rng.integers(2, 9))
    d = metric(P)
    reg = rng.integers(0, 2, size=P - 1).astype(np.int32)
    nb = int(rng.integers(0, P))
    mode = int(rng.integers(8))
    if mode == 0:
        d[rng.integers(P), rng.integers(P)] = junk_int()
    elif mode == 1:
        d = d[:, :-1].copy()
    elif mode == 2:
        reg = reg.astype(np.int64)
        reg[rng.integers(P - 1)] = junk_int()
        reg = reg.astype(np.int32) if rng.random() < 0.7 else reg
    elif mode == 3:
        nb = junk_int()
    elif mode == 4:
        d = d.astype(np.float64)
        d[0, 1] = np.nan
    elif mode == 5:
        reg = reg[:-1].copy()
    attempt(lambda: N.Problem(d, reg, int(rng.integers(-1, 4)) or 2, nb, junk_int()))
    try:
        prob = N.Problem(metric(P), np.zeros(P - 1, np.int32), 1, nb if 0 <= nb < P else 0, 100)
    except OK:
        continue
    n = prob.n_blocks
    gr = rng.integers(-2, 3, size=max(0, n + int(rng.integers(-1, 2))) if rng.random() < 0.3 else n)
    gl = rng.integers(-2, P + 1, size=len(gr))
    attempt(lambda: prob.goal(gr.astype(np.int32), gl.astype(np.int32), bool(rng.integers(2))))
    try:
        goal = prob.goal(np.full(n, -1, np.int32), np.full(n, -1, np.int32), True)
    except OK:
        continue
    blocks = [int(x) for x in rng.integers(-3, P + 2, size=max(0, n + int(rng.integers(-1, 2))))]
    attempt(lambda: prob.solve(blocks, junk_int() if rng.random() < 0.5 else 0, junk_int(), goal))
    attempt(lambda: prob.solve(blocks, 0, -1, goal, True, int(rng.integers(-2, 3))))
    arr = np.array(blocks + [0] * 3, dtype=np.int32)[:n].reshape(1, -1)
    attempt(
        lambda: prob.costs(
            arr,
            np.zeros(1, np.int32),
            np.full(1, -1, np.int32),
            [goal, None][: int(rng.integers(1, 3))],
            int(rng.integers(-1, 3)),
        )
    )
    attempt(
        lambda: prob.costs(
            arr.astype(np.int64), np.zeros(1, np.int32), np.full(1, -1, np.int32), [goal]
        )
    )

env = generate(0)
native = NativePlanner()
other = N.Problem(metric(3), np.zeros(2, np.int32), 1, 1, 100)
foreign = other.goal(np.full(1, -1, np.int32), np.full(1, 0, np.int32), False)
attempt(lambda: compile_env(env).solve(list(env.initial_state.blocks), 0, -1, foreign))
for _ in range(300):
    n = len(env.blocks)
    blocks = tuple(
        int(x) for x in rng.integers(-2, env.n_locations + 2, size=n + int(rng.integers(-1, 2)))
    )
    held = int(rng.integers(-2, n + 1))
    state = State(blocks, junk_int() if rng.random() < 0.3 else env.start_place, held)
    names = [b.name for b in env.blocks] + ["Q"]
    places = list(env.place_names) + ["nowhere"]
    atoms = tuple(
        ("at", str(rng.choice(names)), str(rng.choice(places)))
        if rng.random() < 0.5
        else (
            "in-region",
            str(rng.choice(names)),
            str(rng.choice([r.name for r in env.regions] + ["mauve"])),
        )
        for _ in range(int(rng.integers(1, 5)))
    )
    attempt(lambda: native.solve(env, state, Goal(atoms)))
    attempt(
        lambda: cost_matrix(
            env,
            rng.integers(-3, 20, size=(2, max(0, n + int(rng.integers(-1, 2))))),
            [Goal(atoms)],
            robot=junk_int(),
        )
    )
print("ok", raised, solved)
