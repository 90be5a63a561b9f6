"""Optional: train a small MaskablePPO policy (sb3-contrib, from the ``antplan[gym]`` extra) on
the decision-mode env, then compare it with myopic on held-out evaluation sequences.

The policy sees the flattened observation (``antplan.gym.FlatObservation``) and picks one of
A.P.'s candidate goal states per task; invalid indices are masked out. Not part of the tests or
the default install; it shows that a standard RL library trains on the env and how to score the
result against myopic on the same sequences (it makes no claim on what the policy reaches).

    pip install '.[gym]'
    python examples/gym_maskable_ppo.py --timesteps 20000 --eval-sequences 20
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np

import antplan.gym as ag
from antplan.gym.policies import MyopicPolicy, run_episode


def make_env(seeds: str, length: int) -> gymnasium.Env:
    from sb3_contrib.common.wrappers import ActionMasker

    env = ag.FlatObservation(gymnasium.make("antplan/Blockworld-v0", seeds=seeds, length=length))
    return ActionMasker(env, lambda e: e.unwrapped.action_mask().astype(bool))


def evaluate(model, length: int, sequences: int) -> tuple[float, float]:
    """Average cost per task of the policy and of the myopic policy, on the same held-out
    evaluation sequences (the ones ``antplan evaluate --envs 20000:20032`` runs)."""
    env = make_env("evaluation", length)
    myopic = MyopicPolicy()

    def learned(e, obs) -> int:
        action, _ = model.predict(obs, action_masks=e.unwrapped.action_mask().astype(bool))
        return int(action)

    totals = {"learned": [], "myopic": []}
    for k in range(sequences):
        options = {"env_seed": 20000 + k % 32, "sequence": k // 32}
        for name, policy in (("learned", learned), ("myopic", myopic)):
            totals[name] += run_episode(env, policy, options=options)["costs"]
    return float(np.mean(totals["learned"])), float(np.mean(totals["myopic"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=20_000)
    ap.add_argument("--length", type=int, default=10)
    ap.add_argument("--eval-sequences", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    try:
        from sb3_contrib import MaskablePPO
    except ImportError:
        raise SystemExit("this example needs the gym extra: pip install '.[gym]'") from None
    model = MaskablePPO("MlpPolicy", make_env("train", args.length), seed=args.seed, verbose=0)
    model.learn(total_timesteps=args.timesteps)
    policy, myopic = evaluate(model, args.length, args.eval_sequences)
    gain = 100 * (1 - policy / myopic) if myopic else float("nan")
    print(f"avg cost / task: MaskablePPO {policy:.1f}, myopic {myopic:.1f} ({gain:.1f} %)")


if __name__ == "__main__":
    main()
