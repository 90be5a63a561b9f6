"""Regenerate the results blocks of README.md and the docs from the run records.

    python scripts/readme_results.py record runs/paper        # -> docs/results/summary-paper.json
    python scripts/readme_results.py record runs/restaurant-paper
                                   # -> docs/results/summary-restaurant-paper.json
    python scripts/readme_results.py render                   # rewrite the blocks from them
    python scripts/readme_results.py render --check           # exit 1 if a block is stale
    python scripts/readme_results.py check runs/paper         # a fresh run against its record

``check RUN`` compares the record a fresh run would make with the committed one (the run's
domain names it; ``--record PATH`` another), figure by figure and artifact by artifact (the
data sets, the model, the results, Table I; digests of their bytes), and prints every figure
that differs; exit status 0 when all agree, 1 otherwise. Timings are shown, never compared.

A record gathers a ``reproduce`` folder's report/summary.json, timings.json, scale.json and
model.quality.json; its default file follows the run's domain (``antplan.experiments.readme``,
RECORDS). ``render`` renders every block whose record exists (a block whose record is missing is
skipped with a note); ``tests/experiments/test_readme.py`` fails when a block and the committed
record disagree.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from antplan.core.errors import AntplanError, plural
from antplan.core.io import read_json, write_json_atomic, write_text_atomic
from antplan.experiments.readme import (
    BLOCKS,
    RECORDS,
    compare_records,
    make_record,
    read_text,
    record_key,
    rendered,
    replace_block,
    stale_blocks,
)

ROOT = Path(__file__).resolve().parent.parent


def _default_output(record: dict) -> Path:
    key = record_key(record)
    if key not in RECORDS:
        raise AntplanError(f"no default record for the run's domain ({key}); pass -o PATH")
    return ROOT / RECORDS[key]


def _records(paths: list[Path], root: Path) -> dict[str, dict]:
    """{key: record}: the ``--record`` files (each under its own key), else the existing
    files of RECORDS under ``root`` (a missing one: its blocks are skipped, with a note)."""
    records: dict[str, dict] = {}
    for path in paths:
        record = read_json(path)
        key = record_key(record)
        if key in records:
            raise AntplanError(f"{path}: a second record of {key}")
        records[key] = record
    if paths:
        return records
    for key, rel in RECORDS.items():
        path = root / rel
        if path.exists():
            records[key] = read_json(path)
        else:
            names = ", ".join(n for n, (k, _, _) in BLOCKS.items() if k == key)
            print(f"note: {rel} is missing; skipped {names}")
    if not records:
        raise AntplanError(f"{root}: no record ({', '.join(RECORDS.values())})")
    return records


def _render(records: dict[str, dict], root: Path, check: bool) -> int:
    if check:
        stale = stale_blocks(records, root)
        for name in stale:
            print(f"stale: {name} (run: python scripts/readme_results.py render)")
        return 1 if stale else 0
    for name, rel, body in rendered(records):
        path = root / rel
        text = read_text(path)
        new = replace_block(text, name, body, str(path))
        if new != text:
            write_text_atomic(path, new)
            print(f"updated {rel} ({name})")
    return 0


def _check(run: Path, record: Path | None) -> int:
    fresh = make_record(run)
    path = record or _default_output(fresh)
    committed = read_json(path)
    t_old, t_new = committed.get("timings", {}), fresh["timings"]
    times = ", ".join(f"{k} {t_old.get(k, 0):.0f} -> {v:.0f} s" for k, v in t_new.items())
    print(f"timings (not compared): {times}")
    differ = compare_records(committed, fresh)
    for line in differ:
        print(f"differs: {line}")
    n = len(differ)
    verdict = "every figure and artifact agrees" if not n else plural(n, "figure") + " differ"
    print(f"{run} against {path}: " + (verdict if n != 1 else "1 figure differs"))
    return 1 if n else 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    rec = sub.add_parser("record", help="write the record of a reproduce folder")
    rec.add_argument("run", type=Path, help="the reproduce folder (e.g. runs/paper)")
    rec.add_argument(
        "-o",
        "--output",
        type=Path,
        help="default by the run's domain: " + ", ".join(RECORDS.values()),
    )
    ren = sub.add_parser("render", help="rewrite the blocks from the records")
    ren.add_argument(
        "--record",
        type=Path,
        action="append",
        default=[],
        help="a record to render its blocks from, alone (repeatable; default: the records of "
        "--root that exist)",
    )
    ren.add_argument("--root", type=Path, default=ROOT, help="the repository (default: this)")
    ren.add_argument("--check", action="store_true", help="only check; exit 1 if stale")
    chk = sub.add_parser("check", help="compare a fresh run with the committed record")
    chk.add_argument("run", type=Path, help="the fresh reproduce folder (e.g. runs/paper)")
    chk.add_argument("--record", type=Path, help="the record to compare with (default: by domain)")
    args = p.parse_args(argv)
    try:
        if args.what == "check":
            return _check(args.run, args.record)
        if args.what == "record":
            record = make_record(args.run)
            output = args.output or _default_output(record)
            write_json_atomic(output, record)
            print(f"wrote {output}")
            return 0
        return _render(_records(args.record, args.root), args.root, args.check)
    except AntplanError as exc:
        print(f"readme_results: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
