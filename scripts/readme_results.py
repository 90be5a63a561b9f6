"""Regenerate the results blocks of README.md and docs/results.md from a run record.

    python scripts/readme_results.py record runs/paper      # -> docs/results/summary-paper.json
    python scripts/readme_results.py render                 # rewrite both blocks from it
    python scripts/readme_results.py render --check         # exit 1 if a block is stale

The record gathers a ``reproduce`` folder's report/summary.json, timings.json, scale.json and
model.quality.json; ``tests/experiments/test_readme.py`` fails when a block and the committed
record disagree.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from antplan.core.errors import AntplanError
from antplan.core.io import read_json, write_json_atomic, write_text_atomic
from antplan.experiments.readme import BLOCKS, make_record, replace_block, stale_blocks

ROOT = Path(__file__).resolve().parent.parent
RECORD = ROOT / "docs" / "results" / "summary-paper.json"


def _render(record_path: Path, root: Path, check: bool) -> int:
    record = read_json(record_path)
    if check:
        stale = stale_blocks(record, root)
        for name in stale:
            print(f"stale: {name} (run: python scripts/readme_results.py render)")
        return 1 if stale else 0
    for name, (rel, render) in BLOCKS.items():
        path = root / rel
        text = path.read_text(encoding="utf-8")
        new = replace_block(text, name, render(record), str(path))
        if new != text:
            write_text_atomic(path, new)
            print(f"updated {rel} ({name})")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    rec = sub.add_parser("record", help="write the record of a reproduce folder")
    rec.add_argument("run", type=Path, help="the reproduce folder (e.g. runs/paper)")
    rec.add_argument("-o", "--output", type=Path, default=RECORD, help=f"default {RECORD}")
    ren = sub.add_parser("render", help="rewrite the blocks from a record")
    ren.add_argument("--record", type=Path, default=RECORD, help=f"default {RECORD}")
    ren.add_argument("--root", type=Path, default=ROOT, help="the repository (default: this)")
    ren.add_argument("--check", action="store_true", help="only check; exit 1 if stale")
    args = p.parse_args(argv)
    try:
        if args.what == "record":
            write_json_atomic(args.output, make_record(args.run))
            print(f"wrote {args.output}")
            return 0
        return _render(args.record, args.root, args.check)
    except AntplanError as exc:
        print(f"readme_results: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
