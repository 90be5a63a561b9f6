"""Optional: a tiny REINFORCE policy (torch, an antplan dependency) on the decision-mode env.

An MLP over the FlatObservation vector scores the candidates; the action mask removes the
invalid ones. Not part of the tests or the default install path; it shows the env works with a
learning loop (it makes no claim on what the policy reaches).

    python examples/gym_reinforce.py --episodes 300
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np
import torch

import antplan.gym as ag


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.manual_seed(args.seed)
    env = ag.FlatObservation(gymnasium.make("antplan/Blockworld-v0", seeds="train", length=5))
    n_in, n_out = env.observation_space.shape[0], int(env.action_space.n)
    net = torch.nn.Sequential(
        torch.nn.Linear(n_in, 128), torch.nn.ReLU(), torch.nn.Linear(128, n_out)
    )
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    baseline, returns = 0.0, []
    for episode in range(args.episodes):
        obs, _ = env.reset(seed=args.seed + episode)
        logps, rewards, done = [], [], False
        while not done:
            x = torch.as_tensor(obs)
            mask = x[-n_out:] > 0
            logits = net(x).masked_fill(~mask, -1e9)
            dist = torch.distributions.Categorical(logits=logits)
            a = dist.sample()
            obs, r, terminated, truncated, _ = env.step(int(a))
            logps.append(dist.log_prob(a))
            rewards.append(r / 1000.0)
            done = terminated or truncated
        ret = float(np.sum(rewards))
        baseline = 0.95 * baseline + 0.05 * ret
        loss = -(ret - baseline) * torch.stack(logps).sum()
        opt.zero_grad()
        loss.backward()
        opt.step()
        returns.append(ret * 1000.0)
        if (episode + 1) % 50 == 0:
            print(f"episode {episode + 1}: mean return {np.mean(returns[-50:]):.0f}")


if __name__ == "__main__":
    main()
