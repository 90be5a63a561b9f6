"""Gymnasium env speed: random-policy steps per second in both modes, one JSON line.

A random policy (uniform over the action mask) runs ``--steps`` steps of each mode on the
unwrapped :class:`antplan.gym.AntplanEnv` (episodes of ``--length`` tasks over ``--envs``
worlds, generated once before the clock starts, resets included in the time). The reference,
measured in the same run on the same states, is the bare planner: optimal solves per second of
the episodes' tasks from their start states (``planner_solves_per_s``), so ``*_per_solve`` is
how many env steps cost one planner call. Targets (docs/gym.md): decision >= 20,000 steps/s,
primitive >= 2,000 steps/s; ``ok`` says whether both were met. One core: the process pins
itself to ``--cpu`` (default 0) with numpy/torch threads at 1, and records the load average
and the CPU time per step (less sensitive than the rate to other jobs on the machine).

    python benchmarks/gym_speed.py --steps 20000 --envs 16
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from antplan.gym import AntplanEnv  # noqa: E402

TARGETS = {"decision": 20_000, "primitive": 2_000}


def random_steps(env: AntplanEnv, steps: int, seed: int, cpu: list | None = None) -> float:
    """Steps per second of a random policy over ``steps`` steps (resets included); appends
    the CPU microseconds per step to ``cpu``."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        valid = np.flatnonzero(obs["action_mask"])
        obs, _, terminated, truncated, _ = env.step(int(valid[rng.integers(len(valid))]))
        if terminated or truncated:
            obs, _ = env.reset()
    if cpu is not None:
        cpu.append((time.process_time() - c0) / steps * 1e6)
    return steps / (time.perf_counter() - t0)


def solves_per_second(env: AntplanEnv, n: int, seed: int) -> float:
    """Bare planner calls per second: each task of ``n`` episodes from the episode's start."""
    problems = []
    for i in range(n):
        env.reset(seed=seed + i)
        problems += [(env.world, env.state, t.goal()) for t in env._tasks]
    t0 = time.perf_counter()
    for world, state, goal in problems:
        env.planner.solve(world, state, goal)
    return len(problems) / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000, help="steps per mode (default 20000)")
    ap.add_argument("--envs", type=int, default=16, help="worlds, train seeds 0..N-1 (16)")
    ap.add_argument("--length", type=int, default=10, help="tasks per episode (default 10)")
    ap.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    ap.add_argument("--cpu", type=int, default=0, help="core to pin to (-1: do not pin)")
    ap.add_argument("--validate", action="store_true", help="replay every plan (validate=True)")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.envs < 1 or args.length < 1:
        ap.error("--steps, --envs and --length must be >= 1")
    if args.cpu >= 0 and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})
    out: dict = {"benchmark": "gym_speed", "steps": args.steps, "envs": args.envs}
    out["validate"] = args.validate
    out["loadavg_1m"] = round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None
    ok = True
    for mode, target in TARGETS.items():
        env = AntplanEnv(
            mode=mode, seeds=(0, args.envs), length=args.length, validate=args.validate
        )
        for s in range(args.envs):  # generate every world before timing
            env.reset(options={"env_seed": s, "sequence": 0})
        random_steps(env, min(2000, args.steps), args.seed)  # warm-up
        cpu: list = []
        rate = random_steps(env, args.steps, args.seed, cpu)
        out[f"{mode}_steps_per_s"] = round(rate)
        out[f"{mode}_cpu_us_per_step"] = round(cpu[0], 1)
        out[f"{mode}_target"] = target
        ok &= rate >= target
    ref = solves_per_second(env, 200, args.seed)
    out["planner_solves_per_s"] = round(ref)
    for mode in TARGETS:
        out[f"{mode}_steps_per_solve"] = round(out[f"{mode}_steps_per_s"] / ref, 3)
    out["cpu_count"] = os.cpu_count()
    out["pinned"] = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    out["ok"] = bool(ok)
    print(json.dumps(out))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
