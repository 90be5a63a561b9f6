"""``antplan report``: Table I, the cost-per-task-index figure and an example from results."""

from __future__ import annotations

import argparse
import sys

DESCRIPTION = """\
Summarise an 'antplan evaluate' results folder (paper Table I and Fig. 5):
  table.md / table.csv   average cost per task per planner with a 95 % interval, the improvement
                         over myopic with a paired 95 % bootstrap interval over sequences, beside
                         the domain's published figures (blockworld: the paper's 827.8 / 785.1 /
                         779.0 / 735.9; restaurant: the follow-up's -31.5 / -42.5 %), and the
                         fraction of oracle-ap's improvement that ap achieves where the oracle ran
  cost_by_index.png      average cost at each task index, one line per planner, 95 % bands
  example.png            a side effect avoided: from the same state, the decision where ap (else
                         oracle-ap) deviated and saved most on the next task, both replayed
  summary.json           all of the above as numbers
An 'antplan ablation' folder (it holds ablation.json) gets the ablation report instead:
  ablation.md, ablation.json, ablation_gain.png (docs/beyond-alg1.md)"""

EPILOG = """\
examples:
  antplan report results -o report
  antplan report runs/small/results -o /tmp/report --no-example
  antplan report runs/ablation -o /tmp/ablation-report"""


def register(subparsers: argparse._SubParsersAction) -> None:
    from antplan.cli import HelpFormatter

    p = subparsers.add_parser(
        "report",
        help="Table I and figures from evaluation results",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument("results", metavar="RESULTS", help="folder written by antplan evaluate")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="report folder")
    p.add_argument(
        "--no-example",
        action="store_true",
        help="skip the example figure (it replays one sequence with the model)",
    )
    p.set_defaults(func=run)


OUTPUTS = ("table.md", "table.csv", "cost_by_index.png", "example.png", "summary.json")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from antplan.core.io import check_output_file, check_output_folder
    from antplan.experiments.report import write_report

    check_output_folder(args.output)
    if (Path(args.results) / "ablation.json").is_file():
        return _ablation(args)
    for name in OUTPUTS:
        check_output_file(Path(args.output) / name)
    summary = write_report(args.results, args.output, example=not args.no_example)
    print((Path(args.output) / "table.md").read_text(), end="")
    if summary.get("example"):
        print(f"example: {summary['example']}", file=sys.stderr)
    print(
        f"antplan report: wrote table.md, table.csv, cost_by_index.png"
        f"{', example.png' if summary.get('example') else ''}, summary.json in {args.output}",
        file=sys.stderr,
    )
    return 0


def _ablation(args: argparse.Namespace) -> int:
    """The ablation report of an ``antplan ablation`` folder."""
    from pathlib import Path

    from antplan.core.io import check_output_file
    from antplan.experiments.ablation import REPORT_FILES, write_ablation_report

    for name in REPORT_FILES:
        check_output_file(Path(args.output) / name)
    write_ablation_report(args.results, args.output)
    print((Path(args.output) / "ablation.md").read_text(), end="")
    print(f"antplan report: wrote {', '.join(REPORT_FILES)} in {args.output}", file=sys.stderr)
    return 0
