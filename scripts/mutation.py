"""Mutation testing of the scientific core with mutmut (outside CI; docs/testing.md).

    .venv/bin/pip install mutmut                      # or: pip install -e '.[mutation]'
    .venv/bin/python scripts/mutation.py              # every mutant of [tool.mutmut] only_mutate
    .venv/bin/python scripts/mutation.py --max-children 2 'antplan.anticipation.cost*'
    .venv/bin/python scripts/mutation.py --score-only # re-count an earlier (or stopped) run
    .venv/bin/python scripts/mutation.py --max-children 2 --sample 400  # a seeded random sample
    .venv/bin/python scripts/mutation.py --max-children 2 --sample 400 --again  # + its survivors
    .venv/bin/python scripts/mutation.py --check NAME tests/x/test_y.py  # does a test kill NAME?

The mutated files and the tests that judge them are configured in ``pyproject.toml``
(``[tool.mutmut]``). mutmut copies ``src/antplan`` into ``mutants/`` and imports it from there;
this wrapper makes that work with the editable install (whose import hook would otherwise load
the unmutated ``src/``: it is removed from this process before mutmut forks its workers) and
with the compiled planner (``antplan._native`` is linked into the copy). After the run (also
after Ctrl-C) it writes the score to ``mutants/score.json`` (``--out``): killed / tested, per
file, and every surviving mutant by name (``mutmut show NAME`` prints its diff).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import json
import math
import os
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MUTANTS = ROOT / "mutants"
KILLED = {"killed", "timeout", "segfault", "caught by type check"}


NATIVE_MODULES = ("antplan._native", "antplan._restaurant", "antplan._sage")
"""The compiled planners (blockworld, restaurant) and training engine: each is linked into the
mutated copy, or the planners' tests would quietly fall back to the slow reference planner and
time out, and every training test would fail (a false kill)."""


def _native_libraries() -> list[Path]:
    """Where the install keeps the compiled extensions; exits if one is not built."""
    found = []
    for name in NATIVE_MODULES:
        spec = importlib.util.find_spec(name)
        if not (spec and spec.origin):
            raise SystemExit(f"mutation: {name} is not built; run .venv/bin/pip install -e . first")
        found.append(Path(spec.origin))
    return found


def _unhook_editable_install() -> None:
    """Drop the editable install's import hook and src/ path, so that ``antplan`` is imported
    from mutants/src (mutmut puts it first on sys.path)."""
    sys.meta_path[:] = [f for f in sys.meta_path if "ScikitBuild" not in type(f).__name__]
    src = str(ROOT / "src")
    sys.path[:] = [p for p in sys.path if os.path.abspath(p) != src]
    for name in [m for m in sys.modules if m == "antplan" or m.startswith("antplan.")]:
        del sys.modules[name]


def _link_native(libs: list[Path]) -> None:
    for lib in libs:
        target = MUTANTS / "src" / "antplan" / lib.name
        target.parent.mkdir(parents=True, exist_ok=True)
        if not target.exists():
            target.symlink_to(lib)


def _read_meta(meta: Path) -> dict:
    """A .meta file's verdicts (a running mutmut may be rewriting it: read it again)."""
    for _ in range(20):
        try:
            return json.loads(meta.read_text())["exit_code_by_key"]
        except (json.JSONDecodeError, KeyError):
            time.sleep(0.1)
    raise SystemExit(f"{meta}: unreadable")


def _verdicts() -> dict[str, dict[str, int | None]]:
    """Every mutant's exit code (None: not run yet), per mutated file of mutants/."""
    return {
        str(meta.relative_to(MUTANTS))[: -len(".meta")]: _read_meta(meta)
        for meta in sorted(MUTANTS.rglob("*.py.meta"))
    }


def _all_verdicts() -> dict[str, int | None]:
    """Every mutant's exit code (None: not run yet), over all mutated files."""
    return {k: c for codes in _verdicts().values() for k, c in codes.items()}


def sample(names, n: int, seed: int) -> set[str]:
    """The ``n`` mutants of ``names`` ranked first by sha256(seed:name): a simple random sample,
    the same for the same seed whatever else is mutated, and nested (``n`` within ``n + k``)."""
    rank = sorted(names, key=lambda k: hashlib.sha256(f"{seed}:{k}".encode()).hexdigest())
    return set(rank[:n])


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson 95 % interval of a proportion ``k`` / ``n`` (a sampled score's precision)."""
    if n == 0:
        return (0.0, 1.0)
    p, d = k / n, 1 + z * z / n
    mid, half = (p + z * z / (2 * n)) / d, z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (round(mid - half, 4), round(mid + half, 4))


def score(out: Path, only: set[str] | None = None) -> dict:
    """Count the verdicts mutmut stored in mutants/**/*.meta (``only``: of those mutants, a
    sample); write them to ``out``."""
    from mutmut.stats import status_by_exit_code

    files, survivors, untested, totals = {}, [], [], Counter()
    for rel, codes in _verdicts().items():
        codes = {k: c for k, c in codes.items() if only is None or k in only}
        counts = Counter(status_by_exit_code[c] for c in codes.values())
        files[rel] = dict(counts)
        totals.update(counts)
        survivors += sorted(k for k, c in codes.items() if status_by_exit_code[c] == "survived")
        untested += sorted(k for k, c in codes.items() if status_by_exit_code[c] == "no tests")
    killed = sum(totals[k] for k in KILLED)
    tested = killed + totals["survived"]
    doc = {
        "tool": "mutmut",
        "sample": len(only) if only is not None else None,
        "killed": killed,
        "survived": totals["survived"],
        "tested": tested,
        "score": round(killed / tested, 4) if tested else None,
        "score_95": wilson(killed, tested) if only is not None else None,
        "not_checked": totals["not checked"],
        "no_tests": totals["no tests"],
        "by_status": dict(totals),
        "by_file": files,
        "survivors": survivors,
        "without_tests": untested,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1) + "\n")
    pct = f"{100 * doc['score']:.1f} %" if tested else "n/a"
    if doc["score_95"] is not None and tested:
        pct += " [{:.1f}, {:.1f}]".format(*(100 * x for x in doc["score_95"]))
    print(
        f"mutation score {killed}/{tested} = {pct} ({totals['survived']} survived, "
        f"{totals['not checked']} not checked, {totals['no tests']} without tests); {out}"
    )
    return doc


def run_tests(
    src: Path, tests: list[str], env: dict[str, str] | None = None, capture: bool = False
) -> subprocess.CompletedProcess:
    """Run ``tests`` (this repository's, any pytest arguments) in a fresh process that imports
    ``antplan`` from ``src`` (a mutated copy) instead of the install; pytest's exit code is
    the ``returncode`` (``capture``: its output is kept, as text, not printed)."""
    code = (
        f"import sys; sys.path.insert(0, {str(ROOT / 'scripts')!r}); import mutation;"
        f" mutation._unhook_editable_install(); sys.path.insert(0, {str(src)!r});"
        " import pytest; sys.exit(pytest.main(sys.argv[1:]))"
    )
    # -n 0: in this process (addopts' -n auto would run the tests in xdist workers, which
    # import the installed antplan, not the mutated copy)
    args = [sys.executable, "-c", code, "-q", "-x", "-n", "0", "-p", "no:randomly", *tests]
    env = {**os.environ, **(env or {})}
    return subprocess.run(args, cwd=ROOT, env=env, check=False, capture_output=capture, text=True)


def check(name: str, tests: list[str]) -> int:
    """Run ``tests`` against mutant ``name`` of an earlier run's ``mutants/``; 0 means the
    mutant survives them. A test written after the run is judged without re-running mutmut."""
    if not (MUTANTS / "src" / "antplan").is_dir():
        raise SystemExit("mutation: no mutants/ yet; run scripts/mutation.py first")
    return run_tests(MUTANTS / "src", tests, {"MUTANT_UNDER_TEST": name}).returncode


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mutants", nargs="*", help="mutant name patterns (default: all)")
    ap.add_argument("--max-children", type=int, default=None, help="parallel mutants")
    ap.add_argument("--out", type=Path, default=MUTANTS / "score.json")
    ap.add_argument("--score-only", action="store_true", help="only count an earlier run")
    ap.add_argument(
        "--sample", type=int, metavar="N", help="only N mutants, a seeded random sample (nested)"
    )
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default: 0)")
    ap.add_argument("--again", action="store_true", help="with --sample: re-run its survivors")
    ap.add_argument(
        "--check", metavar="NAME", help="--check NAME PYTEST-ARGS...: do these tests kill NAME?"
    )
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--check"] and len(argv) > 2:  # the rest is pytest's, unparsed
        rc = check(argv[1], argv[2:])
        print(f"{argv[1]}: {'survived' if rc == 0 else f'killed (pytest exit {rc})'}")
        return 0 if rc else 1
    args = ap.parse_args(argv)
    os.chdir(ROOT)
    # one intra-op thread: fewer threads to inherit across forks, and the cores are shared
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    only = None
    if args.sample is not None:
        if args.mutants:
            raise SystemExit("mutation: --sample takes no mutant patterns")
        if not MUTANTS.is_dir():  # a fresh clone: make the mutants first, then sample them
            _generate(args.max_children)
            return subprocess.run([sys.executable, __file__, *argv], check=False).returncode
        verdicts = _all_verdicts()
        only = sample(verdicts, args.sample, args.seed)
        # what the sample still needs (a named mutant is always re-run); none left: count only.
        # --again: its survivors too (exit 0; 33: no tests), judged by the tests written since
        again = {0, 33} if args.again else set()
        args.mutants = sorted(k for k in only if verdicts[k] is None or verdicts[k] in again)
        args.score_only = args.score_only or not args.mutants
    if not args.score_only:
        reset = _run_mutmut(args.mutants, args.max_children, only)
        if reset and not os.environ.get("ANTPLAN_MUTATION_RERUN"):
            # mutmut resets verdicts when tests changed only after it was told what to run
            print(f"mutation: {len(reset)} mutants of the sample were reset; testing them now")
            again = [sys.executable, __file__, *(a for a in argv if a != "--again")]
            env = {**os.environ, "ANTPLAN_MUTATION_RERUN": "1"}
            return subprocess.run(again, env=env, check=False).returncode
    score(args.out, only)
    return 0


NO_MUTANT = "antplan.__no_such_mutant__"


def _generate(max_children: int | None) -> None:
    """Make ``mutants/`` (every mutant, and mutmut's map of the tests that reach each function)
    without testing a mutant. mutmut has no command for that; asked for a mutant that does not
    exist, it stops with an AssertionError after both steps."""
    print("mutation: no mutants/ yet; generating the mutants and mutmut's test map first")
    try:
        _run_mutmut([NO_MUTANT], max_children, None)
    except AssertionError as exc:
        if "nothing matches" not in str(exc):
            raise


def _run_mutmut(names: list[str], max_children: int | None, only: set[str] | None) -> list[str]:
    """``mutmut run`` of ``names`` (all when empty) in this process; the mutants of the sample
    ``only`` left without a verdict that were not named (mutmut reset them: tests changed)."""
    libs = _native_libraries()
    _unhook_editable_install()
    _link_native(libs)
    from mutmut.__main__ import cli

    cmd = ["run", *names]
    if max_children:
        cmd[1:1] = ["--max-children", str(max_children)]
    try:
        cli(cmd, standalone_mode=False)
    except (KeyboardInterrupt, SystemExit):
        pass
    finally:
        os.chdir(ROOT)
    if only is None:
        return []
    named = set(names)
    verdicts = _all_verdicts()
    return sorted(k for k in only if verdicts[k] is None and k not in named)


if __name__ == "__main__":
    sys.exit(main())
