"""Why the restaurant's figures differ from the follow-up's: three protocol choices, measured.

From a restaurant reproduce run (its model, data and results), on ``--envs`` maps x
``--sequences`` sequences x 40 tasks (the family mix, the run's candidates and weight):

1. **Training maps against held-out maps.** myopic and A.P. on the first maps the model was
   trained on (seeds 0...) and on as many held-out evaluation maps (seeds 20000...): A.P.'s
   improvement on each, with environment-level 95 % intervals, and their difference (the two
   sets resampled independently).
2. **A satisficing myopic baseline.** The same held-out sequences on the ``weighted`` backend
   (the native search as a weighted A*, w = 2; the follow-up's myopic planner is
   satisficing): its myopic's cost above the optimal myopic's, and A.P. re-ranking on top of it
   measured against it and against the optimal myopic (paired: the same sequences).
3. **Preparation uncharged against charged.** The run's own prep + A.P. row: its improvement
   with the preparation free (the follow-up teleports) and with its plan's cost charged to the
   sequence, on all of the run's maps.

Writes OUT/protocol.json and OUT/protocol.md (the table docs/results-restaurant.md shows) and
prints the table; the evaluations go to OUT/{held,train,weighted} and resume.

    python scripts/protocol_differences.py runs/restaurant -o runs/protocol
    python scripts/protocol_differences.py runs/restaurant -o /tmp/p --envs 2 --sequences 2
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from _errors import reporting

from antplan.core.errors import AntplanError
from antplan.core.io import check_output_folder, file_sha256, write_json_atomic, write_text_atomic
from antplan.domains.restaurant.planners.native import WeightedNativePlanner
from antplan.experiments.evaluate import ExperimentConfig, load_config, load_rows, run_evaluation
from antplan.experiments.report import Resampled, percentile_interval, sequences

TRAIN_SEED, HELD_SEED = 0, 20000


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="protocol_differences.py",
        description=__doc__.split("\n\n")[0],
        epilog="examples:\n" + __doc__.split("\n\n")[-1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("run", help="a restaurant reproduce folder (model.pt, results/)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--envs", type=int, default=8, help="maps per arm (default: 8)")
    p.add_argument("--sequences", type=int, default=10, help="sequences per map (default: 10)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument(
        "--other-model",
        default=None,
        metavar="MODEL.pt",
        help="also run A.P. with this checkpoint on the held-out sequences (e.g. the follow-up's "
        "TransformerConv) and compare it with the run's model, paired",
    )
    return p


def _arm(base: ExperimentConfig, model: str, start: int, n: int, seqs: int, backend: str):
    return ExperimentConfig(
        envs=(start, start + n), sequences=seqs, length=base.length, policies=("myopic", "ap"),
        model=model, model_sha256=file_sha256(model), seed=base.seed,
        backend=backend, world=base.world, domain=base.domain, candidates=base.candidates,
        task_mix=base.task_mix, ap_weight=base.ap_weight, accept=base.accept,
    )  # fmt: skip


def _sums(folder: Path, tag: str = "") -> dict:
    return {p + tag: d for p, d in sequences(load_rows(folder)).items()}


def _gain(r: Resampled, base: str, other: str, charged: bool = False):
    def f(get):
        extra = get(other, "prep") if charged else 0.0
        return 100.0 * (1.0 - (get(other, "cost") + extra) / get(base, "cost"))

    return f


def _env_replicates(r: Resampled, f) -> np.ndarray:
    return f(lambda p, q: r.env_boot[..., r.index[(p, q)]])


def _measure(out: Path, run: Path, wastar: float, other: bool) -> dict:
    held, train, weighted = _sums(out / "held"), _sums(out / "train"), _sums(out / "weighted", "~w")
    keys = sorted(held["myopic"])
    names = ["myopic", "ap", "myopic~w", "ap~w"]
    if other:
        weighted |= {"ap~o": _sums(out / "other")["ap"]}
        names.append("ap~o")
    both = Resampled({**held, **weighted}, keys, names)
    rt = Resampled(train, sorted(train["myopic"]), ["myopic", "ap"])
    gain = _gain(both, "myopic", "ap")
    diff = _env_replicates(rt, _gain(rt, "myopic", "ap")) - _env_replicates(both, gain)
    lo, hi = percentile_interval(diff)
    point = rt.stat(_gain(rt, "myopic", "ap"))["point"] - both.stat(gain)["point"]
    full = _sums(run / "results")
    fkeys = sorted(full["prep-ap"])
    rp = Resampled(full, fkeys, ["myopic", "prep-ap"])
    extra = {}
    if other:
        extra["other_model"] = {
            "ap_gain": both.stat(_gain(both, "myopic", "ap~o")),
            "gain_over_the_run_s_ap": both.stat(_gain(both, "ap", "ap~o")),
        }
    return extra | {
        "maps": {"train": rt.environments, "held_out": both.environments},
        "sequences_per_map": len(keys) // both.environments,
        "training_vs_held_out": {
            "ap_gain_training_maps": rt.stat(_gain(rt, "myopic", "ap")),
            "ap_gain_held_out_maps": both.stat(gain),
            "difference": {"point": point, "lo": lo, "hi": hi},
        },
        "satisficing_myopic": {
            "wastar_weight": wastar,
            "myopic_excess_over_optimal": both.stat(_gain(both, "myopic~w", "myopic")),
            "ap_gain_over_satisficing_myopic": both.stat(_gain(both, "myopic~w", "ap~w")),
            "ap_on_satisficing_vs_optimal_myopic": both.stat(_gain(both, "myopic", "ap~w")),
            "ap_gain_over_optimal_myopic": both.stat(gain),
        },
        "preparation": {
            "maps": rp.environments,
            "sequences": rp.sequences,
            "prep_ap_gain_uncharged": rp.stat(_gain(rp, "myopic", "prep-ap")),
            "prep_ap_gain_charged": rp.stat(_gain(rp, "myopic", "prep-ap", charged=True)),
        },
    }


def _cell(s: dict, unit: str = " %") -> str:
    return f"{s['point']:.1f}{unit} [{s['lo']:.1f}, {s['hi']:.1f}]"


def markdown(m: dict) -> str:
    """The table of :func:`_measure`'s figures."""
    tv, sm, pr = m["training_vs_held_out"], m["satisficing_myopic"], m["preparation"]
    w = f"{sm['wastar_weight']:g}"
    rows = [
        ("A.P. gain over myopic, training maps", tv["ap_gain_training_maps"]),
        ("A.P. gain over myopic, held-out maps", tv["ap_gain_held_out_maps"]),
        ("difference (training - held-out), in points", tv["difference"]),
        (f"optimal myopic below weighted-A* (w {w}) myopic", sm["myopic_excess_over_optimal"]),
        (f"A.P. on weighted A* (w {w}) over its myopic", sm["ap_gain_over_satisficing_myopic"]),
        (f"A.P. on weighted A* (w {w}) over the optimal myopic",
         sm["ap_on_satisficing_vs_optimal_myopic"]),
        ("prep + A.P. over myopic, preparation free", pr["prep_ap_gain_uncharged"]),
        ("prep + A.P. over myopic, preparation charged", pr["prep_ap_gain_charged"]),
    ]  # fmt: skip
    head = (
        f"{m['maps']['held_out']} maps x {m['sequences_per_map']} sequences per arm "
        f"(preparation: the run's {pr['maps']} maps x {pr['sequences'] // pr['maps']} sequences); "
        "95 % environment-level intervals\n\n| Comparison | Figure |\n|---|---:|\n"
    )
    if "other_model" in m:
        o = m["other_model"]
        rows += [
            ("A.P. with the other model, over myopic (held-out maps)", o["ap_gain"]),
            ("the other model's A.P. below the run's model's A.P.", o["gain_over_the_run_s_ap"]),
        ]
    return head + "".join(
        f"| {name} | {_cell(s, ' points' if 'points' in name else ' %')} |\n" for name, s in rows
    )


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    return reporting(lambda: _run(args))


def _run(args: argparse.Namespace) -> None:
    """The arms, evaluated (resumable), then the figures written and printed."""
    run, out = Path(args.run), Path(args.output)
    if not 2 <= args.envs <= 10_000 or not 1 <= args.sequences <= 10_000:
        raise AntplanError(
            f"--envs {args.envs} --sequences {args.sequences}: expected at least 2 maps (the "
            "intervals resample maps) and 1 sequence"
        )
    check_output_folder(out)
    base = load_config(run / "results")
    if base.domain != "restaurant":
        raise AntplanError(f"{run}: a {base.domain} run; expected a restaurant reproduce run")
    n, k, model = args.envs, args.sequences, str(run / "model.pt")
    arms = {
        "held": _arm(base, model, HELD_SEED, n, k, "native"),
        "train": _arm(base, model, TRAIN_SEED, n, k, "native"),
        "weighted": _arm(base, model, HELD_SEED, n, k, "weighted"),
    }
    if args.other_model:
        arms["other"] = _arm(base, args.other_model, HELD_SEED, n, k, "native")
    for name, cfg in arms.items():
        print(f"protocol: {name}", file=sys.stderr, flush=True)
        run_evaluation(cfg, out / name, workers=args.workers)
    m = _measure(out, run, WeightedNativePlanner().weight, bool(args.other_model))
    write_json_atomic(out / "protocol.json", m)
    write_text_atomic(out / "protocol.md", markdown(m))
    print(markdown(m))


if __name__ == "__main__":
    sys.exit(main())
