"""Which estimator decides better: regret of several checkpoints on the same held-out decisions.

Walks ``--sequences`` myopic sequences of ``--length`` tasks on the first ``--envs``
environments of a labelled data folder (held out from training: the reproduce run's
``data/test``), and at every decision with more than one candidate scores each checkpoint's
choice, argmin of plan cost + ``--weight`` x its V estimate over ``--candidates``' candidates,
by its exact total (plan cost + ``--weight`` x exact V_AP). Every model sees the same decisions
(the myopic walk does not depend on the estimator), so the comparison is paired. Prints one JSON
line: per model the figures of ``antplan.learning.decisions`` (regret, top-1, ...), and per
model after the first the mean-regret difference to the first with a 95 % environment-level
bootstrap interval (environments, then decisions within each).

    python scripts/compare_deciders.py runs/r/data/test runs/r/model.pt runs/r/transformer.pt \
        --candidates followup:1 --weight 5
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from _errors import reporting

from antplan.anticipation.labels import dataset_checksums, read_shard_env_json, verify_shard
from antplan.domains import env_from_json
from antplan.experiments.report import bootstrap_sums, percentile_interval
from antplan.learning.decisions import DecisionScores, choose, decision_scores, summarise_decisions
from antplan.learning.estimator import Estimator


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="compare_deciders.py",
        description=__doc__.split("\n\n")[0],
        epilog=__doc__.split("\n\n")[-1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("data", help="labelled data folder of held-out environments")
    p.add_argument("models", nargs="+", help="checkpoints (model.pt) to compare")
    p.add_argument("--envs", type=int, default=4, help="environments (default: 4)")
    p.add_argument("--sequences", type=int, default=5, help="sequences per env (default: 5)")
    p.add_argument("--length", type=int, default=10, help="tasks per sequence (default: 10)")
    p.add_argument("--candidates", default="alg1", help="candidate generator (default: alg1)")
    p.add_argument("--weight", type=float, default=1.0, help="w of cost + w V (default: 1)")
    return p


def _regrets(scores: list[DecisionScores], weight: float) -> np.ndarray:
    out = []
    for d in scores:
        exact = d.costs + weight * d.exact
        out.append(exact[choose(d.costs + weight * d.estimate)] - exact.min())
    return np.array(out)


def compare(args: argparse.Namespace) -> dict:
    """The comparison's figures (module doc)."""
    envs = []
    for path, sha in dataset_checksums(args.data)[: args.envs]:
        verify_shard(path, sha)
        envs.append(env_from_json(read_shard_env_json(path)))
    models = [Estimator.load(m) for m in args.models]
    seen: list[list[np.ndarray]] = [[] for _ in models]

    def every(env, states):  # every model's estimates recorded; the walk is myopic
        outs = [np.asarray(m(env, states), dtype=np.float64).reshape(-1) for m in models]
        for k, o in enumerate(outs):
            seen[k].append(o)
        return outs[0]

    scores, decisions = decision_scores(every, envs, args.sequences, args.length, None,
                                        args.candidates)  # fmt: skip
    report: dict = {"decisions": decisions, "environments": len(envs), "models": {}}
    per = []
    for k, path in enumerate(args.models):
        # one estimator call per decision with |G_tau| > 1, in order
        mine = [
            DecisionScores(d.env, d.costs, d.exact, e) for d, e in zip(scores, seen[k], strict=True)
        ]
        report["models"][path] = summarise_decisions(mine, decisions, args.weight)
        per.append(_regrets(mine, args.weight))
    env_ids = [d.env for d in scores]
    sizes = [env_ids.count(e) for e in dict.fromkeys(env_ids)]
    for k in range(1, len(models)):
        diff = bootstrap_sums(sizes, np.stack([per[k] - per[0], np.ones(len(per[0]))], 1))
        lo, hi = percentile_interval(diff[:, 0] / diff[:, 1])
        report["models"][args.models[k]]["regret_minus_first"] = {
            "point": float((per[k] - per[0]).mean()), "lo": lo, "hi": hi}  # fmt: skip
    return report


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    return reporting(lambda: print(json.dumps(compare(args))))


if __name__ == "__main__":
    sys.exit(main())
