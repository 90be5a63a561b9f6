"""Run the baselines (myopic, random, and A.P. with a checkpoint) through the Gymnasium env.

Episodes are the evaluation's sequences (env seeds 20000.., sequence indices 0..), so the
myopic and A.P. averages equal ``antplan evaluate --envs 20000:20000+N --sequences S
--length L --seed SEED`` on the same seeds (see docs/gym.md).

    python examples/gym_baselines.py --envs 4 --sequences 5
    python examples/gym_baselines.py --model runs/smoke/model.pt
"""

from __future__ import annotations

import argparse

import gymnasium

import antplan.gym as ag


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=4, help="evaluation worlds 20000.. (4)")
    ap.add_argument("--sequences", type=int, default=5, help="sequences per world (5)")
    ap.add_argument("--length", type=int, default=10, help="tasks per sequence (10)")
    ap.add_argument("--seed", type=int, default=0, help="experiment seed (evaluate --seed)")
    ap.add_argument("--model", help="estimator checkpoint for A.P. (optional)")
    args = ap.parse_args()
    env = gymnasium.make(
        "antplan/Blockworld-v0",
        seeds=(20000, 20000 + args.envs),
        length=args.length,
        experiment_seed=args.seed,
    )
    policies = [ag.MyopicPolicy(), ag.RandomPolicy(args.seed)]
    if args.model:
        policies.append(ag.AnticipatoryPolicy.from_checkpoint(args.model))
    for policy in policies:
        costs = []
        for env_seed in range(20000, 20000 + args.envs):
            for sequence in range(args.sequences):
                opts = {"env_seed": env_seed, "sequence": sequence}
                costs += ag.run_episode(env, policy, options=opts)["costs"]
        print(
            f"{policy.name:8s} {sum(costs) / len(costs):8.1f} avg cost / task ({len(costs)} tasks)"
        )


if __name__ == "__main__":
    main()
