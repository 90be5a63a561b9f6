"""The ``antplan`` command line: one sub-command module per stage under ``antplan.commands``.

Each module defines ``register(subparsers)``, which adds its parser and sets ``func`` to a
function ``run(args) -> int``. Heavy imports (torch, pyarrow, dask) happen inside ``run`` so that
``antplan --help`` stays fast. While a command runs, messages of the library's ``antplan.*``
loggers are printed on stderr as ``antplan STAGE: message`` (STAGE: the logger's last part).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import NoReturn

from antplan import __version__
from antplan.core.errors import AntplanError

#: Sub-command modules in the order ``antplan --help`` lists them (data flows top to bottom).
COMMANDS = (
    "env",
    "tasks",
    "plan",
    "demo",
    "datagen",
    "train",
    "evaluate",
    "report",
    "reproduce",
    "ablation",
)

EPILOG = """examples:
  antplan env new --seed 0 -o env.json
  antplan env show env.json -o env.png
  antplan tasks env.json
  antplan plan env.json --task "A:red,B:blue" --backend fd
  antplan datagen --envs 0:250 --states 200 -o data/train
  antplan train data/train --val data/test -o model.pt
  antplan evaluate --model model.pt --envs 20000:20032 -o results/
  antplan report results/ -o report/
  antplan reproduce --scale small           # all of the above at small sizes (budget 5 min)
  antplan ablation --scale small -o runs/ablation   # gain over cost_scale x candidate sets
run 'antplan COMMAND --help' for the options and an example of each command."""


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the examples in descriptions and epilogs as written."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are the one-line ``antplan: error: ...`` (exit
    status 2) of every other error, naming the command and pointing at its ``--help``."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        print(f"antplan: error: {text} (see '{self.prog} --help')", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="antplan",
        description="Anticipatory planning: plan each task so that the tasks that may follow "
        "are cheap (Dhakal, Talukder and Stein).",
        epilog=EPILOG,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"antplan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"antplan.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"antplan.commands.{name}":
                continue  # a stage not implemented yet
            raise
        module.register(sub)
    return parser


class StageFormatter(logging.Formatter):
    """``antplan STAGE: message``, STAGE the last part of the logger's name."""

    def format(self, record: logging.LogRecord) -> str:
        return f"antplan {record.name.rsplit('.', 1)[-1]}: {record.getMessage()}"


@contextmanager
def library_messages() -> Iterator[None]:
    """Show the ``antplan`` loggers' INFO and above on the current stderr while inside."""
    logger = logging.getLogger("antplan")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(StageFormatter())
    level = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)  # usage errors: one line and SystemExit(2)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        with library_messages():
            return int(args.func(args) or 0)
    except AntplanError as exc:
        print(f"antplan: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("antplan: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `antplan tasks env.json | head`: the reader left, not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
