"""A flat ``Box`` observation for MLP baselines."""

from __future__ import annotations

import gymnasium
import gymnasium.utils
import numpy as np
from gymnasium import spaces

from antplan.core.errors import AntplanError


class FlatObservation(gymnasium.ObservationWrapper, gymnasium.utils.RecordConstructorArgs):
    """The Dict observation as one float32 vector: node features padded to ``max_nodes`` rows,
    the node mask, the dense adjacency (``max_nodes`` x ``max_nodes``, 1 per edge), the task
    tokens, the remaining tasks, the preparing flag, the candidates' columns (decision mode)
    and the action mask last. A world with more than ``max_nodes`` graph nodes is an error
    naming the option (default 32: the default blockworld has at most 31, 32 with the robot)."""

    def __init__(self, env: gymnasium.Env, max_nodes: int = 32):
        gymnasium.utils.RecordConstructorArgs.__init__(self, max_nodes=max_nodes)
        gymnasium.ObservationWrapper.__init__(self, env)
        if not isinstance(max_nodes, int) or max_nodes < 1:
            raise AntplanError(f"option 'max_nodes': expected an integer >= 1, got {max_nodes!r}")
        self.max_nodes = max_nodes
        space = env.observation_space
        self.n_features = space["graph"].node_space.shape[0]
        self._rest = [k for k in space if k not in ("graph", "action_mask")]
        n = max_nodes * (self.n_features + 1 + max_nodes)
        n += sum(spaces.flatdim(space[k]) for k in self._rest) + space["action_mask"].n
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)

    def observation(self, obs: dict) -> np.ndarray:
        g = obs["graph"]
        m, n_nodes = self.max_nodes, len(g.nodes)
        if n_nodes > m:
            raise AntplanError(
                f"state graph has {n_nodes} nodes, more than option 'max_nodes' ({m})"
            )
        x = np.zeros((m, self.n_features), dtype=np.float32)
        x[:n_nodes] = g.nodes
        mask = np.zeros(m, dtype=np.float32)
        mask[:n_nodes] = 1
        adj = np.zeros((m, m), dtype=np.float32)
        adj[g.edge_links[:, 0], g.edge_links[:, 1]] = 1
        space = self.env.observation_space
        rest = [spaces.flatten(space[k], obs[k]).astype(np.float32) for k in self._rest]
        parts = [x.ravel(), mask, adj.ravel(), *rest, obs["action_mask"].astype(np.float32)]
        return np.concatenate(parts)
