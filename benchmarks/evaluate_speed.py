"""The evaluation's fast paths against the reference paths, on the same sequences in one run.

Every policy runs the same task sequences of the first evaluation environments twice:
* fast: the defaults (the native planner's waypoint batch and fused exact hill-climbing, the
  native SAGE kernel, the exact V_AP's memo);
* reference: the same policies with those paths off (the planner seen with only ``solve``,
  ``solve_many`` and ``cost_matrix``, the estimator's torch path, the exact V_AP behind a plain
  callable without memo, so preparation takes the batched algorithm).
Both must make the same decisions (costs, end states, preparation); the script fails otherwise.
Seconds are CPU seconds of this process (robust when other work shares the cores), after one
untimed sequence per policy (imports, compiled goals, the torch path's model). Prints one JSON
line: per policy the seconds of each and their ratio, and the totals.

    python benchmarks/evaluate_speed.py --model runs/paper/model.pt [--envs 2] [--sequences 10]
"""

from __future__ import annotations

import argparse
import json
import time

from antplan.core.types import Capability

BASIC = Capability.SOLVE | Capability.SOLVE_MANY | Capability.COST_MATRIX


class Reference:
    """A planner seen without its fast capabilities (and so without their methods)."""

    def __init__(self, inner):
        self.inner, self.name = inner, inner.name
        self.capabilities = inner.capabilities & BASIC

    def __getattr__(self, name):
        if name in ("plan_waypoints", "exact_climb"):
            raise AttributeError(name)
        return getattr(self.inner, name)


class Opaque:
    """The exact V_AP as a plain callable without memo (preparation's batched path)."""

    exact = True

    def __init__(self, planner):
        from antplan.anticipation.cost import ExactVAP

        self.inner = ExactVAP(planner, memo_states=0)

    def __call__(self, env, states):
        return self.inner(env, states)


def reference_policies(cfg, names):
    """The policies of ``cfg`` on the reference paths."""
    from antplan.anticipation.cost import ExactVAP
    from antplan.anticipation.planners import make_planner
    from antplan.learning.estimator import Estimator
    from antplan.planning import get_planner

    backend = Reference(get_planner(cfg.backend, domain=cfg.domain))
    est = None
    if cfg.model:
        est = Estimator.load(cfg.model, threads=1)
        est._native = None  # the torch path
    out = {}
    for n in names:
        opts = {"prep_iterations": cfg.prep_iterations, "generator": cfg.candidates}
        opts |= {"prep_method": cfg.prep_method, "ap_weight": cfg.ap_weight}
        pol = make_planner(n, est, backend, **opts)
        inner = getattr(pol, "inner", pol)
        for p in (pol, inner):
            if isinstance(getattr(p, "estimator", None), ExactVAP):
                p.estimator = ExactVAP(backend, memo_states=0) if p is inner else Opaque(backend)
        out[n] = pol
    return out


def run(cfg, env_seeds, policies) -> tuple[dict, dict]:
    """{policy: seconds}, {(env, sequence, policy): decisions} over every sequence."""
    from antplan.experiments.evaluate import run_policies

    seconds = dict.fromkeys(policies, 0.0)
    seen = {}
    warm = cfg.generate(env_seeds[0])
    for name, policy in policies.items():
        run_policies(cfg, warm, cfg.sequences, {name: policy})  # a sequence not measured
    for seed in env_seeds:
        env = cfg.generate(seed)
        for s in range(cfg.sequences):
            for name, policy in policies.items():
                t = time.process_time()
                runs = run_policies(cfg, env, s, {name: policy})
                seconds[name] += time.process_time() - t
                r = runs[name]
                prep = r.preparation
                seen[seed, s, name] = (
                    [(d.cost, d.end_state) for d in r.decisions],
                    None if prep is None else (prep.state, prep.cost, prep.actions),
                )
    return seconds, seen


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", required=True, help="checkpoint of the learned policies")
    ap.add_argument("--domain", default="blockworld")
    ap.add_argument("--envs", type=int, default=2, help="first evaluation environments")
    ap.add_argument("--sequences", type=int, default=10)
    ap.add_argument("--length", type=int, default=None, help="tasks per sequence (default: paper)")
    args = ap.parse_args()

    from antplan.anticipation.planners import POLICY_NAMES
    from antplan.experiments.evaluate import ExperimentConfig, build_policies
    from antplan.experiments.reproduce import scale_for

    scale = scale_for("paper", args.domain)
    cfg = ExperimentConfig(
        envs=(scale.eval_envs[0], scale.eval_envs[0] + args.envs), sequences=args.sequences,
        length=args.length or scale.length, policies=POLICY_NAMES, model=args.model,
        domain=args.domain, prep_iterations=scale.prep_iterations, task_mix=scale.task_mix,
        prep_method=scale.prep_method, candidates=scale.candidates,
    )  # fmt: skip
    seeds = list(cfg.seeds)
    fast_s, fast = run(cfg, seeds, build_policies(cfg, POLICY_NAMES))
    ref_s, ref = run(cfg, seeds, reference_policies(cfg, POLICY_NAMES))
    differ = [k for k in fast if fast[k] != ref[k]]
    out = {
        "domain": args.domain, "envs": args.envs, "sequences": args.sequences,
        "fast_s": {k: round(v, 3) for k, v in fast_s.items()},
        "reference_s": {k: round(v, 3) for k, v in ref_s.items()},
        "ratio": {k: round(ref_s[k] / max(fast_s[k], 1e-9), 2) for k in fast_s},
        "total_ratio": round(sum(ref_s.values()) / max(sum(fast_s.values()), 1e-9), 2),
        "decisions_differ": len(differ),
    }  # fmt: skip
    print(json.dumps(out))
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
