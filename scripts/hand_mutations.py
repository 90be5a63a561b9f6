"""Issue 16's eight classes of wrong result, each made by hand and shown to fail its test.

    .venv/bin/python scripts/hand_mutations.py            # all eight, about 2 minutes
    .venv/bin/python scripts/hand_mutations.py 4 8        # only classes 4 and 8

Each mutation is a one-place edit of a scratch copy of ``src/antplan`` (never of ``src/``);
the class's test runs against the copy and must fail (pytest exit 1). The same tests first run
against an unmutated copy and must pass, so a failure is the mutation's doing. An edit whose
text no longer occurs exactly once is an error: the table below is then out of date with the
code. Exit status 0 only if every mutation is killed. docs/testing.md lists the classes.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from mutation import ROOT, _native_libraries, run_tests


@dataclass(frozen=True)
class HandMutation:
    what: str
    """The class of wrong result (issue 16's numbering)."""
    path: str
    """The file under src/antplan/."""
    old: str
    """Text that occurs exactly once in it..."""
    new: str
    """...and what it becomes."""
    test: str
    """The test (pytest node or file) that must fail on it."""


MUTATIONS = [
    HandMutation(
        "1. pairing: the preparation stream drawn once for all policies of a sequence",
        "experiments/evaluate.py",
        "    for name, policy in policies.items():\n"
        "        prep_rng = sequence_streams(cfg, env.seed, sequence)[2]\n",
        "    prep_rng = sequence_streams(cfg, env.seed, sequence)[2]\n"
        "    for name, policy in policies.items():\n",
        "tests/experiments/test_pairing.py",
    ),
    HandMutation(
        "2. the oracle scores the candidate states, not its plans' end states",
        "anticipation/planners.py",
        "best, stats = self._choose(env, [p[2] for p in plans], costs)",
        "best, stats = self._choose(env, cands, costs)",
        "tests/anticipation/test_oracle_scoring.py",
    ),
    HandMutation(
        "3. the per-epoch validation MAE computed on the training set",
        "learning/train.py",
        'row["val_mae"] = float(np.abs(val_pred - val_set.y.numpy()).mean())',
        'row["val_mae"] = float(np.abs(predict(model, train_set, scale)'
        " - train_set.y.numpy()).mean())",
        "tests/learning/test_train_validation.py",
    ),
    HandMutation(
        "4. the oracle-fraction bootstrap pairs the oracle with other replicates",
        "experiments/report.py",
        '/ (get("myopic", "cost") - get("oracle-ap", "cost"))',
        '/ (get("myopic", "cost") - np.roll(get("oracle-ap", "cost"), 1))',
        "tests/experiments/test_report_paired.py",
    ),
    HandMutation(
        "5. a squared-error loss instead of the paper's MAE (the PyG engine)",
        "learning/engine.py",
        "loss = (pred - y[g0:g1]).abs().mean()",
        "loss = (pred - y[g0:g1]).square().mean()",
        "tests/learning/test_train_validation.py::test_training_loss_is_the_mae",
    ),
    HandMutation(
        "6. a checkpoint of a robot-node model saved as one without it",
        "learning/checkpoint.py",
        '"graph": {"robot": bool(robot)},',
        '"graph": {"robot": False},',
        "tests/learning/test_checkpoint_flags.py",
    ),
    HandMutation(
        "7. shard metadata without the world config (a resume may mix two data sets)",
        "experiments/datagen.py",
        '            "world": self.world.to_json(),\n',
        "",
        "tests/experiments/test_datagen_world.py",
    ),
    HandMutation(
        "8. V_AP as a plain mean instead of weighted by P(tau)",
        "anticipation/cost.py",
        "weights = [float(p) for _, p in env.tasks]",
        "weights = [1.0 / len(env.tasks)] * len(env.tasks)",
        "tests/anticipation/test_cost_weights.py",
    ),
]


def _copy(into: Path) -> Path:
    """An unmutated copy of the package (with the compiled planners linked); its src dir."""
    src = into / "src"
    shutil.copytree(
        ROOT / "src" / "antplan", src / "antplan", ignore=shutil.ignore_patterns("__pycache__")
    )
    for lib in _native_libraries():
        (src / "antplan" / lib.name).symlink_to(lib)
    return src


def _mutate(src: Path, m: HandMutation) -> None:
    path = src / "antplan" / m.path
    text = path.read_text()
    if text.count(m.old) != 1:
        raise SystemExit(
            f"hand_mutations: {m.path}: the text of mutation {m.what!r} occurs "
            f"{text.count(m.old)} times, not once; update scripts/hand_mutations.py"
        )
    path.write_text(text.replace(m.old, m.new))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("classes", nargs="*", type=int, help="class numbers (default: all eight)")
    args = ap.parse_args(argv)
    chosen = [m for i, m in enumerate(MUTATIONS, 1) if not args.classes or i in args.classes]
    quiet = ["-p", "no:warnings", "--no-header", "--tb=no", "-rf"]
    with tempfile.TemporaryDirectory(prefix="antplan-hand-") as tmp:
        clean = _copy(Path(tmp) / "clean")
        tests = sorted({m.test.split("::")[0] for m in chosen})
        base = run_tests(clean, [*quiet, *tests], capture=True)
        if base.returncode != 0:
            print(base.stdout + "hand_mutations: the tests fail on the unmutated copy; fix that")
            return 1
        killed = 0
        for m in chosen:
            src = _copy(Path(tmp) / f"m{MUTATIONS.index(m) + 1}")
            _mutate(src, m)
            run = run_tests(src, [*quiet, m.test], capture=True)
            killed += run.returncode == 1
            failed = [ln[7:] for ln in run.stdout.splitlines() if ln.startswith("FAILED ")]
            verdict = {0: "SURVIVED", 1: "killed by"}.get(run.returncode, "ERROR in")
            print(f"{m.what}\n    mutation, {m.path}: {m.old.strip()!r} -> {m.new.strip()!r}")
            print(f"    {verdict} {failed[0] if failed else m.test}", flush=True)
    print(f"{killed} of {len(chosen)} hand-made mutations killed")
    return 0 if killed == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
