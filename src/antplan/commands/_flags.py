"""Options shared by several commands, deprecated spellings, and library errors in flag terms.

Library errors name configuration fields (:class:`~antplan.experiments.execution.ConfigError`)
and folder conflicts (:class:`~antplan.experiments.execution.FolderConflict`) in plain words;
:func:`cli_errors` re-raises them naming this command line's flags instead.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from antplan.core.errors import AntplanError, first_line

#: Configuration field -> the flag that sets it.
FLAGS = {
    "envs": "--envs",
    "states": "--states",
    "workers": "--workers",
    "scheduler": "--scheduler",
    "policies": "--policies",
    "backend": "--backend",
    "model": "--model",
    "sequences": "--sequences",
    "length": "--length",
    "prep_iterations": "--prep-iterations",
    "oracle_envs": "--oracle-envs",
    "domain": "--domain",
    "scheduler_timeout": "--scheduler-timeout",
    "candidates": "--candidates",
    "horizon": "--horizon",
    "prep_method": "--prep-method",
    "task_mix": "--task-mix",
    "ap_weight": "--ap-weight",
    "accept": "--accept",
}


@contextmanager
def cli_errors() -> Iterator[None]:
    """Re-raise library configuration errors and folder conflicts naming the flags."""
    from antplan.experiments.execution import ConfigError, FolderConflict

    try:
        yield
    except ConfigError as exc:
        raise AntplanError(exc.named(FLAGS.get(exc.field, exc.field))) from None
    except FolderConflict as exc:
        raise AntplanError(exc.advice("another -o folder", "--force")) from None


class Deprecated(argparse.Action):
    """An old spelling of an option: prints one warning line, then stores like ``new``."""

    def __init__(self, option_strings, dest, new: str, **kwargs):
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"antplan: warning: {option_string} is deprecated; use {self.new}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_backend_option(p: argparse.ArgumentParser, default: str) -> None:
    """``--backend NAME`` (and its deprecated spelling ``--planner``); ``default`` for help."""
    p.add_argument(
        "--backend",
        default=None,
        metavar="NAME",
        help="optimal planner backend: fd (Fast Downward) or the domain's own "
        f"(blockworld: native, python); default: {default}",
    )
    p.add_argument(
        "--planner",
        dest="backend",
        action=Deprecated,
        new="--backend",
        metavar="NAME",
        help="deprecated spelling of --backend",
    )


def add_domain_option(p: argparse.ArgumentParser) -> None:
    """``--domain NAME``: a registered domain (checked when the command runs, one line)."""
    from antplan.domains import DEFAULT_DOMAIN, domain_names

    p.add_argument(
        "--domain",
        default=DEFAULT_DOMAIN,
        metavar="NAME",
        help=f"domain of the environments: {', '.join(domain_names())} (default: %(default)s)",
    )


def domain_arg(name: str):
    """The registered domain ``--domain name`` asks for."""
    from antplan.domains import domain_names, get_domain

    if name not in domain_names():
        raise AntplanError(f"--domain {name}: unknown domain (known: {', '.join(domain_names())})")
    return get_domain(name)


def add_config_option(p: argparse.ArgumentParser) -> None:
    """``--config CONFIG.json``: the world generator configuration of the domain."""
    p.add_argument(
        "--config",
        default=None,
        metavar="CONFIG.json",
        help="world generator configuration (default: the built-in defaults)",
    )


def world_config(args: argparse.Namespace, domain):
    """The world configuration ``--config`` names (checked by the domain), or None."""
    from antplan.core.io import load_with

    return load_with(args.config, domain.config_from_json) if args.config else None


MAX_STATES = 100_000
"""Most ``--states`` per environment (a labelled state is a Python object and a row of task
costs in memory while its environment is labelled: ten billion would need terabytes)."""
MEMORY = "the limit keeps one environment's work within memory"


def bounded(value, flag: str, lo, hi, why: str = ""):
    """``value`` of option ``flag`` if it is a finite number in ``[lo, hi]`` (integer bounds)
    or ``(lo, hi]`` (float bounds); else a one-line :class:`AntplanError` naming the flag, the
    range and (``why``) the reason for the limit."""
    import math

    ok = isinstance(value, int) or (isinstance(value, float) and math.isfinite(value))
    if ok and (lo <= value <= hi if isinstance(lo, int) else lo < value <= hi):
        return value
    shown = value if isinstance(value, int) and abs(value) < 10**30 else f"{value:.6g}"
    span = f"from {lo:,} to {hi:,}" if isinstance(lo, int) else f"in ({lo:g}, {hi:g}]"
    reason = f" ({why})" if why else ""
    raise AntplanError(f"{flag} {shown}: expected a number {span}{reason}")


def seeds_arg(text: str) -> range:
    """The seeds of ``--envs START:STOP`` (checked by the library's ``parse_range``, before
    anything is created), with errors naming the flag."""
    from antplan.experiments.datagen import parse_range

    with cli_errors():
        return parse_range(text)


def check_workers_arg(workers: int | None) -> None:
    """``--workers N``: the library's check, before any work, with errors naming the flag."""
    from antplan.experiments.execution import check_workers

    with cli_errors():
        check_workers(workers)


SCHEDULER_TIMEOUT = 10.0
"""Seconds :func:`check_scheduler` waits for the scheduler to answer."""


def bar_columns() -> int | None:
    """Width for a tqdm bar on stderr: None (tqdm sizes it) unless the terminal reports zero
    columns (some CI terminals and ``stty cols 0``), where a bar would be invisible: then 80."""
    import os
    import sys

    try:
        columns = os.get_terminal_size(sys.stderr.fileno()).columns
    except (OSError, ValueError, AttributeError):
        return None
    return None if columns > 0 else 80


def check_scheduler(address: str | None) -> None:
    """Connect to the Dask scheduler of ``--scheduler`` once, before any output exists, so
    that an unreachable address leaves nothing behind."""
    if address is None:
        return
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise AntplanError(f"--scheduler {address}: needs dask.distributed ({exc})") from None
    try:
        client = Client(address, timeout=f"{SCHEDULER_TIMEOUT:g}s")
    except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError, ...
        raise AntplanError(f"--scheduler {address}: cannot connect ({first_line(exc)})") from None
    client.close()


def _generator_names() -> str:
    """Every registered domain's own generators, from its ``candidate_generators``."""
    from antplan.core.candidates import ALG1
    from antplan.domains import domain_names, get_domain

    return "; ".join(
        f"{name}: "
        + ", ".join(f"{g}[:K]" for g in get_domain(name).candidate_generators if g != ALG1)
        for name in domain_names()
    )


def add_candidates_option(
    p: argparse.ArgumentParser, default: str | None = "alg1", default_help: str | None = None
) -> None:
    """``--candidates GEN``: the A.P. policies' candidate generator (checked with the
    configuration, one line naming the flag); ``default`` None: the caller's own default,
    which ``default_help`` describes (without it, the help names ``default``)."""
    p.add_argument(
        "--candidates",
        default=default,
        metavar="GEN",
        help="candidate generator of the A.P. policies: alg1 (the paper's Alg. 1) or a "
        f"domain's own ({_generator_names()}; K objects relocated or edits combined, "
        f"docs/beyond-alg1.md); default: {default_help or default}",
    )


def add_ap_options(
    p: argparse.ArgumentParser, weight: float | None = 1.0, accept: str | None = "all"
) -> None:
    """``--ap-weight W`` and ``--accept RULE`` of the A.P. policies; a default None leaves the
    caller's own (a reproduce scale's)."""
    from antplan.anticipation.planners import ACCEPT_RULES

    said = "the scale's (restaurant: 5, the follow-up's)" if weight is None else f"{weight:g}"
    p.add_argument(
        "--ap-weight",
        type=float,
        default=weight,
        metavar="W",
        help="A.P. policies choose argmin of plan cost + W x V (the paper: 1; the restaurant "
        f"follow-up: 5; a policy NAME@wW uses W); default: {said}",
    )
    p.add_argument(
        "--accept",
        choices=ACCEPT_RULES,
        default=accept,
        help="which candidates A.P. may choose: all (Alg. 1) or below-myopic (only those whose"
        " V is below the myopic end state's, the restaurant follow-up's rule); default: "
        + (accept or "the scale's (all)"),
    )


def add_horizon_options(p: argparse.ArgumentParser) -> None:
    """``--horizon H`` and ``--horizon-samples M`` of the ``oracle-h`` policy."""
    p.add_argument(
        "--horizon",
        type=int,
        default=1,
        metavar="H",
        help="tasks ahead the oracle-h policy scores, myopic rollouts (default: 1, V_AP)",
    )
    p.add_argument(
        "--horizon-samples",
        type=int,
        default=64,
        metavar="M",
        help="Monte Carlo task sequences per oracle-h decision for H > 1 (default: 64)",
    )
