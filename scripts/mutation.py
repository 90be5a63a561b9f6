"""Mutation testing of the scientific core with mutmut (outside CI; docs/testing.md).

    .venv/bin/pip install mutmut                      # or: pip install -e '.[mutation]'
    .venv/bin/python scripts/mutation.py              # every mutant of [tool.mutmut] only_mutate
    .venv/bin/python scripts/mutation.py --max-children 2 'antplan.anticipation.cost*'
    .venv/bin/python scripts/mutation.py --score-only # re-count an earlier (or stopped) run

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
import importlib.util
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MUTANTS = ROOT / "mutants"
KILLED = {"killed", "timeout", "segfault", "caught by type check"}


def _native_library() -> Path | None:
    """Where the editable install keeps the compiled extension (None: not built)."""
    spec = importlib.util.find_spec("antplan._native")
    return Path(spec.origin) if spec and spec.origin else None


def _unhook_editable_install() -> None:
    """Drop the editable install's import hook and src/ path, so that ``antplan`` is imported
    from mutants/src (mutmut puts it first on sys.path)."""
    sys.meta_path[:] = [f for f in sys.meta_path if "ScikitBuild" not in type(f).__name__]
    src = str(ROOT / "src")
    sys.path[:] = [p for p in sys.path if os.path.abspath(p) != src]
    for name in [m for m in sys.modules if m == "antplan" or m.startswith("antplan.")]:
        del sys.modules[name]


def _link_native(lib: Path | None) -> None:
    if lib is None:
        return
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


def score(out: Path) -> dict:
    """Count the verdicts mutmut stored in mutants/**/*.meta; write them to ``out``."""
    from mutmut.stats import status_by_exit_code

    files, survivors, untested, totals = {}, [], [], Counter()
    for meta in sorted(MUTANTS.rglob("*.py.meta")):
        codes = _read_meta(meta)
        counts = Counter(status_by_exit_code[c] for c in codes.values())
        rel = str(meta.relative_to(MUTANTS))[: -len(".meta")]
        files[rel] = dict(counts)
        totals.update(counts)
        survivors += sorted(k for k, c in codes.items() if status_by_exit_code[c] == "survived")
        untested += sorted(k for k, c in codes.items() if status_by_exit_code[c] == "no tests")
    killed = sum(totals[k] for k in KILLED)
    tested = killed + totals["survived"]
    doc = {
        "tool": "mutmut",
        "killed": killed,
        "survived": totals["survived"],
        "tested": tested,
        "score": round(killed / tested, 4) if tested else None,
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
    print(
        f"mutation score {killed}/{tested} = {pct} ({totals['survived']} survived, "
        f"{totals['not checked']} not checked, {totals['no tests']} without tests); {out}"
    )
    return doc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mutants", nargs="*", help="mutant name patterns (default: all)")
    ap.add_argument("--max-children", type=int, default=None, help="parallel mutants")
    ap.add_argument("--out", type=Path, default=MUTANTS / "score.json")
    ap.add_argument("--score-only", action="store_true", help="only count an earlier run")
    args = ap.parse_args(argv)
    os.chdir(ROOT)
    # one intra-op thread: fewer threads to inherit across forks, and the cores are shared
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    if not args.score_only:
        lib = _native_library()
        _unhook_editable_install()
        _link_native(lib)
        from mutmut.__main__ import cli

        cmd = ["run", *args.mutants]
        if args.max_children:
            cmd[1:1] = ["--max-children", str(args.max_children)]
        try:
            cli(cmd, standalone_mode=False)
        except (KeyboardInterrupt, SystemExit):
            pass
        os.chdir(ROOT)
    score(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
