"""Training throughput: the native engine against the PyG path, measured in the same run (issue 29).

Both train the paper's model (SAGE, hidden 32, batch 8, Adam, MAE) from the same initial weights
on the same graphs in the same order, one thread each; the epochs are timed in turns (PyG, then
native, ``--repeats`` times) and the best time of each is kept, so that both see the same load.
Prints one JSON line: ``graphs``, ``steps_per_epoch``, ``pyg_graphs_per_s``,
``native_graphs_per_s``, ``ratio`` (native / PyG), the same for the validation pass
(``*_predict_graphs_per_s``, ``predict_ratio``), the native code path (``isa``) and the target.
Target: ratio >= 5 (the paper's 10 epochs took PyG 104 s on 2 cores; the train stage's budget is
30 s, so the epochs must take at most about 20 s).

    python benchmarks/train_speed.py [--envs 20] [--domain blockworld] [--data DIR] [--repeats 3]

Without ``--data`` the data set is made first with the datagen library call (``--envs``
environments x 200 random states, labelled exactly; 4,000 graphs by default).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time

TARGET_RATIO = 5.0


def make_data(folder: str, envs: int, domain: str) -> str:
    from antplan.experiments.datagen import DatagenConfig, resolve_backend, run_datagen

    cfg = DatagenConfig(
        seeds=range(envs), states=200, backend=resolve_backend(None, domain), domain=domain
    )
    run_datagen(cfg, folder, workers=1)
    return folder


def best_epoch_seconds(engines, graphs, repeats: int) -> dict[str, float]:
    """The best wall time of one epoch of each engine, timed in turns."""
    import torch

    y = (graphs.y / float(graphs.y.mean())).float()
    order = torch.randperm(len(graphs), generator=torch.Generator().manual_seed(0))
    best = {name: float("inf") for name in engines}
    for _ in range(repeats):
        for name, engine in engines.items():
            t = time.perf_counter()
            engine.epoch(graphs, order, y, 8, "epoch")
            best[name] = min(best[name], time.perf_counter() - t)
    return best


def best_predict_seconds(engines, graphs, repeats: int) -> dict[str, float]:
    best = {name: float("inf") for name in engines}
    for _ in range(repeats):
        for name, engine in engines.items():
            t = time.perf_counter()
            engine.predict(graphs, 1.0)
            best[name] = min(best[name], time.perf_counter() - t)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=None, help="a data set folder (default: make one)")
    ap.add_argument("--envs", type=int, default=20, help="environments to make (x 200 states)")
    ap.add_argument("--domain", default="blockworld", help="domain of the data to make")
    ap.add_argument("--repeats", type=int, default=3, help="epochs timed per engine (best kept)")
    args = ap.parse_args()

    import torch

    from antplan.learning.dataset import load_graphs
    from antplan.learning.engine import NativeEngine, PygEngine
    from antplan.learning.model import AntModel, ModelConfig

    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory(prefix="train-bench-") as tmp:
        folder = args.data or make_data(f"{tmp}/data", args.envs, args.domain)
        graphs, _ = load_graphs(folder, cache_dir=f"{tmp}/cache")
    engines = {}
    for name, make in (("pyg", PygEngine), ("native", NativeEngine)):
        torch.manual_seed(0)
        engines[name] = make(AntModel(ModelConfig(in_features=graphs.x.shape[1])), 0.01)
    train_s = best_epoch_seconds(engines, graphs, args.repeats)
    predict_s = best_predict_seconds(engines, graphs, args.repeats)
    n = len(graphs)
    rate = {k: n / v for k, v in train_s.items()}
    predict_rate = {k: n / v for k, v in predict_s.items()}
    print(
        json.dumps(
            {
                "domain": graphs.domain,
                "graphs": n,
                "steps_per_epoch": -(-n // 8),
                "pyg_graphs_per_s": round(rate["pyg"]),
                "native_graphs_per_s": round(rate["native"]),
                "ratio": round(rate["native"] / rate["pyg"], 2),
                "pyg_predict_graphs_per_s": round(predict_rate["pyg"]),
                "native_predict_graphs_per_s": round(predict_rate["native"]),
                "predict_ratio": round(predict_rate["native"] / predict_rate["pyg"], 2),
                "isa": engines["native"].isa,
                "target_ratio": TARGET_RATIO,
                "target_met": rate["native"] / rate["pyg"] >= TARGET_RATIO,
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
