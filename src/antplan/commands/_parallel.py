"""The ``--workers`` / ``--scheduler`` options and the progress bars of the shard stages."""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any


def _seconds(text: str) -> float:
    """A positive, finite number of seconds (argparse type of ``--scheduler-timeout``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got '{text}'") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got '{text}'")
    return value


def add_parallel_options(p: argparse.ArgumentParser, what: str) -> None:
    """Add ``--workers N`` (local process pool), ``--scheduler ADDRESS`` (Dask) and
    ``--scheduler-timeout S`` to ``p``."""
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: the number of cores)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help=f"run {what} on this Dask distributed scheduler, e.g. tcp://host:8786",
    )
    p.add_argument(
        "--scheduler-timeout",
        type=_seconds,
        default=None,
        metavar="S",
        help="with --scheduler: give up when no Dask worker has joined after S seconds "
        "(default: wait, saying so)",
    )


def env_progress_bar(total: int, desc: str):
    """A tqdm bar on stderr counting environments (rate and ETA; off when not a terminal)."""
    from tqdm import tqdm

    from antplan.commands._flags import bar_columns

    ncols = bar_columns()  # 80 where the terminal reports zero columns (else invisible)
    return tqdm(
        total=total,
        unit="env",
        desc=desc,
        file=sys.stderr,
        disable=None,
        dynamic_ncols=ncols is None,
        ncols=ncols,
    )


class ShardBars:
    """Renders the library's ``progress(stage, done, total, result)`` as one bar per stage:
    plans and plans/s for ``datagen``, task executions for ``evaluate``."""

    def __init__(self) -> None:
        self.bar = None
        self.t0 = 0.0
        self.count = 0

    def __call__(self, stage: str, done: int, total: int, result: Any) -> None:
        if result is None:
            self.close()
            self.bar, self.t0, self.count = env_progress_bar(total, stage), time.perf_counter(), 0
            return
        if stage == "datagen":
            self.count += result["plans"]
            rate = self.count / max(time.perf_counter() - self.t0, 1e-9)
            self.bar.set_postfix_str(f"{self.count:,} plans, {rate:,.0f} plans/s", refresh=False)
        else:
            self.count += result["rows"]
            self.bar.set_postfix_str(f"{self.count:,} tasks", refresh=False)
        self.bar.update(1)
        if done == total:
            self.close()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
