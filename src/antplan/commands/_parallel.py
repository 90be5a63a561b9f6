"""The ``--workers`` / ``--scheduler`` options shared by the commands that run shards."""

from __future__ import annotations

import argparse
import sys

from antplan.core.errors import AntplanError


def add_parallel_options(p: argparse.ArgumentParser, what: str) -> None:
    """Add ``--workers N`` (local process pool) and ``--scheduler ADDRESS`` (Dask) to ``p``."""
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


def check_workers(workers: int | None) -> None:
    """Reject ``--workers`` below one with a one-line error."""
    if workers is not None and workers < 1:
        raise AntplanError(f"--workers {workers}: expected a positive number")


def env_progress_bar(total: int, desc: str):
    """A tqdm bar on stderr counting environments (rate and ETA; off when not a terminal)."""
    from tqdm import tqdm

    return tqdm(
        total=total, unit="env", desc=desc, file=sys.stderr, disable=None, dynamic_ncols=True
    )
