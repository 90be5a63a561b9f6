"""Preparation references shared by the preparation tests: a state-hash estimator and the
plain sequential hill-climbing the paper states."""

import zlib

import numpy as np

from antplan.planning.simulate import simulate


def hash_estimator(env, states):
    return np.array([600.0 * (zlib.crc32(repr(s.blocks).encode()) % 1000) / 1000 for s in states])


def sequential_prepare(env, state, est, iterations, rng, planner):
    """The algorithm as the paper states it: one task, one plan, one comparison per round."""
    probs = np.array([p for _, p in env.tasks])
    tasks = rng.choice(len(env.tasks), size=iterations, p=probs)
    current, value, cost = state, est(env, [state])[0], 0
    for t in tasks:
        result = planner.solve(env, current, env.tasks[int(t)][0].goal())
        trace = simulate(env, current, result.actions)
        best = None
        running = 0
        for i, a in enumerate(result.actions):
            running += env.apply(trace.states[i], a)[1]
            if a[0] == "place":
                v = est(env, [trace.states[i + 1]])[0]
                if best is None or v < best[0]:
                    best = (v, trace.states[i + 1], running)
        if best is not None and best[0] < value:
            value, current, cost = best[0], best[1], cost + best[2]
    return current, value, cost
