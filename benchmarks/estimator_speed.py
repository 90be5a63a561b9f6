"""Estimator throughput: the fast dense path vs PyG, measured in the same run (issue 5).

Prints one JSON line with ``fast_states_per_s`` (``Estimator.__call__``: graph building from
State objects included), ``naive_states_per_s`` (one PyG graph per forward call, the reference),
``pyg_batch_states_per_s`` (the vectorised graph builder, one ``Data`` per state, PyG's
``Batch.from_data_list`` and one forward call), their ratios and the largest difference
between the fast and the PyG estimates.
Target: fast >= 50,000 states/s on 2 cores (floor 20,000).

    python benchmarks/estimator_speed.py [--model model.pt] [--states 20000] [--threads 2]

Without ``--model`` a randomly initialised model of the default size is timed (speed does not
depend on the weights).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
import torch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="checkpoint (default: random init)")
    ap.add_argument("--hidden", type=int, default=None, help="width of the random model")
    ap.add_argument("--states", type=int, default=20000, help="states per env for the fast path")
    ap.add_argument("--envs", type=int, default=3, help="environments (seeds 20000..)")
    ap.add_argument(
        "--threads",
        type=int,
        default=os.cpu_count() or 1,
        help="also time the fast path with this many torch threads (default: cores)",
    )
    ap.add_argument("--repeats", type=int, default=3, help="best of this many fast runs")
    args = ap.parse_args()

    from torch_geometric.data import Batch, Data

    from antplan.domains import get_domain
    from antplan.learning.estimator import Estimator
    from antplan.learning.model import AntModel, ModelConfig

    if args.model:
        est = Estimator.load(args.model)
    else:
        torch.manual_seed(0)
        cfg = ModelConfig() if args.hidden is None else ModelConfig(hidden=args.hidden)
        est = Estimator(AntModel(cfg), target_scale=1000.0)
    domain = get_domain("blockworld")
    envs = [domain.generate(20000 + i) for i in range(args.envs)]
    rng = np.random.default_rng(0)
    states = {e.seed: [e.random_state(rng) for _ in range(args.states)] for e in envs}

    fast_rates = {}
    for threads in sorted({1, args.threads}):
        est.threads = threads
        est(envs[0], states[envs[0].seed][:1000])  # warm-up
        best = float("inf")
        for _ in range(args.repeats):
            t = time.perf_counter()
            fast = {e.seed: est(e, states[e.seed]) for e in envs}
            best = min(best, time.perf_counter() - t)
        fast_rates[threads] = args.envs * args.states / best
    torch.set_num_threads(1)  # the references run on one thread, as the default estimator does
    est.threads = 1

    n_naive = 300
    t = time.perf_counter()
    naive = {e.seed: est.naive(e, states[e.seed][:n_naive]) for e in envs}
    naive_s = time.perf_counter() - t

    n_pyg = min(args.states, 5000)
    t = time.perf_counter()
    pyg = {}
    with torch.inference_mode():
        for e in envs:
            g = domain.graph.state_graphs(e, states[e.seed][:n_pyg], est.robot)  # as fast does
            data = []
            for i in range(n_pyg):
                x, ei = g.graph(i)
                data.append(Data(x=torch.from_numpy(x), edge_index=torch.from_numpy(ei)))
            b = Batch.from_data_list(data)
            pyg[e.seed] = est.model(b.x, b.edge_index, b.batch, b.num_graphs).double().numpy()
    pyg_s = time.perf_counter() - t

    diff = max(
        float(np.abs(fast[e.seed][:n_pyg] - pyg[e.seed] * est.target_scale).max()) for e in envs
    )
    diff_naive = max(float(np.abs(fast[e.seed][:n_naive] - naive[e.seed]).max()) for e in envs)
    fast_rate = max(fast_rates.values())
    naive_rate = args.envs * n_naive / naive_s
    pyg_rate = args.envs * n_pyg / pyg_s
    print(
        json.dumps(
            {
                "benchmark": "estimator_speed",
                "model": args.model or "random-init",
                "hidden": est.model.config.hidden,
                "robot_node": est.robot,
                "threads_tried": sorted(fast_rates),
                "envs": args.envs,
                "fast_states_per_s": round(fast_rate),
                **{f"fast_states_per_s_{t}_threads": round(r) for t, r in fast_rates.items()},
                "naive_states_per_s": round(naive_rate),
                "pyg_batch_states_per_s": round(pyg_rate),
                "fast_over_naive": round(fast_rate / naive_rate, 1),
                "fast_over_pyg_batch": round(fast_rate / pyg_rate, 2),
                "max_abs_diff_vs_pyg": diff,
                "max_abs_diff_vs_naive": diff_naive,
                "target_states_per_s": 50000,
            }
        )
    )


if __name__ == "__main__":
    main()
