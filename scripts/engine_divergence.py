"""How fast do two float32 trainings that differ only in rounding drift apart? (docs/learning.md)

Trains the paper's model (seed 0) on a data set with the PyG engine and with the native engine
side by side, on the same batches, ``--every`` steps at a time, and prints one JSON line: the
first step after which the largest weight difference exceeds 1e-6, 1e-5, ..., 1e-1 (null: not
within ``--steps``), and the difference at the end.

    python scripts/engine_divergence.py DATA [--steps 1500] [--every 10]
"""

from __future__ import annotations

import argparse
import json
import sys


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", help="a data set folder (e.g. runs/paper/data/train)")
    ap.add_argument("--steps", type=int, default=1500, help="steps of batch 8 to run")
    ap.add_argument("--every", type=int, default=10, help="steps between comparisons")
    args = ap.parse_args()

    import torch

    import antplan.learning.engine as engine
    from antplan.learning.dataset import load_graphs
    from antplan.learning.model import AntModel, ModelConfig
    from antplan.learning.train import mean_of

    torch.set_num_threads(1)
    engine.STEPS_PER_CALL = 1
    graphs, _ = load_graphs(args.data)
    y = (graphs.y / mean_of(graphs.y)).float()
    engines = []
    for make in (engine.PygEngine, engine.NativeEngine):
        torch.manual_seed(0)
        engines.append(make(AntModel(ModelConfig(in_features=graphs.x.shape[1])), 0.01))
    order = torch.randperm(len(graphs), generator=torch.Generator().manual_seed(0))
    steps = min(args.steps, len(graphs) // 8)
    thresholds = {f"1e-{k}": None for k in range(6, 0, -1)}
    diff = 0.0
    for start in range(0, steps, args.every):
        batch = order[start * 8 : min(start + args.every, steps) * 8]
        for e in engines:
            e.epoch(graphs, batch, y, 8, "steps")
        a, b = (e.state_dict() for e in engines)
        diff = max(float((a[k] - b[k]).abs().max()) for k in a)
        for key, seen in thresholds.items():
            if seen is None and diff > float(key):
                thresholds[key] = min(start + args.every, steps)
    print(json.dumps({"steps": steps, "first_step_above": thresholds, "final_diff": diff}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
