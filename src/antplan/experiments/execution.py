"""Run independent units of work (shards) locally or on a Dask cluster, yielding results.

:func:`run_shards` is generic: ``fn`` is a picklable top-level function, ``items`` picklable
arguments, one call per item. Each call does its own I/O (for instance writes its shard to a
shared folder) and returns a small summary, which is yielded as soon as it completes (in
completion order, not item order). The first failure cancels what has not started and is
re-raised. A failure of the machinery itself (a local worker killed, e.g. by the out-of-memory
killer; the Dask scheduler gone) is a :class:`MachineryError`, one line that says what failed and
that re-running resumes: every finished shard is kept.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from antplan.core.errors import AntplanError, first_line

log = logging.getLogger(__name__)

RESUME = "finished shards are kept; re-run the same command to resume"

Progress = Callable[[str, int, int, Any], None]
"""``progress(stage, done, total, result)``: called with ``(stage, 0, total, None)`` before a
stage's first shard and after each shard with the shard's summary (``done`` of ``total``)."""

#: Plain names of configuration fields, used in library messages (commands use their flags).
FIELD_NAMES = {
    "envs": "environment seeds",
    "states": "states per environment",
    "workers": "workers",
    "scheduler": "Dask scheduler",
    "policies": "policies",
    "backend": "planner backend",
    "model": "model",
    "oracle_envs": "oracle environments",
    "prep_iterations": "preparation rounds",
    "domain": "domain",
    "scheduler_timeout": "scheduler timeout",
}


class ConfigError(AntplanError):
    """A bad value of one configuration field: ``field`` names it, so that a command can say
    which of its options was wrong (:meth:`named`); the message itself uses plain names."""

    def __init__(self, field: str, value: Any, problem: str):
        self.field, self.value, self.problem = field, value, problem
        super().__init__(self.named(FIELD_NAMES.get(field, field)))

    def named(self, name: str) -> str:
        """The message with ``name`` (e.g. a command-line flag) for the field."""
        value = "" if self.value in (None, "") else f" {self.value}"
        return f"{name}{value}: {self.problem}"


class FolderConflict(AntplanError):
    """An output folder holds finished work of another configuration (or a damaged file).

    ``problem`` says what; the remedy is to use another folder (when ``other_folder``) or to
    pass ``force`` to ``remedy`` (e.g. "replace it").
    """

    def __init__(self, problem: str, remedy: str, other_folder: bool = True):
        self.problem, self.remedy, self.other_folder = problem, remedy, other_folder
        super().__init__(self.advice("another output folder", "force=True"))

    def advice(self, folder: str, force: str) -> str:
        """The message with the given names for "another folder" and "force"."""
        other = f"use {folder}, or " if self.other_folder else "use "
        return f"{self.problem}; {other}{force} to {self.remedy}"


class MachineryError(AntplanError):
    """The execution machinery failed (not the work): a worker process or the scheduler."""


MAX_WORKERS = 1024
"""Most local worker processes a run may ask for."""


def check_workers(workers: int | None) -> None:
    """Reject a worker count below one or above :data:`MAX_WORKERS` (None means the default)."""
    if workers is not None and workers < 1:
        raise ConfigError("workers", workers, "expected a positive number")
    if workers is not None and workers > MAX_WORKERS:
        raise ConfigError("workers", workers, f"expected at most {MAX_WORKERS:,}")


def default_workers() -> int:
    """The number of local worker processes when none is given: the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def run_shards(
    fn: Callable[[Any], Any],
    items: Iterable[Any],
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[Any], None] | None = None,
    scheduler_timeout: float | None = None,
) -> Iterator[Any]:
    """Yield ``fn(item)`` for every item as it completes.

    ``scheduler=ADDRESS`` submits one task per item to the Dask distributed scheduler there
    (``dask.distributed.Client(ADDRESS)``; the workers must have antplan installed and see the
    same file system paths). A cluster without workers is waited for (with a message), at
    most ``scheduler_timeout`` seconds when given. Otherwise ``workers`` local processes
    (default: the number of cores; ``1`` runs in this process) started with the ``spawn``
    context. ``progress`` is called with every result before it is yielded.
    """
    items = list(items)
    check_workers(workers)
    if scheduler_timeout is not None and not scheduler_timeout > 0:
        raise ConfigError("scheduler_timeout", scheduler_timeout, "expected a positive number")
    if not items:
        return
    if scheduler is not None:
        results = _run_dask(fn, items, scheduler, scheduler_timeout)
    else:
        n = min(workers or default_workers(), len(items))
        results = _run_serial(fn, items) if n == 1 else _run_pool(fn, items, n)
    for result in results:
        if progress is not None:
            progress(result)
        yield result


def _run_serial(fn: Callable, items: list) -> Iterator[Any]:
    for item in items:
        yield fn(item)


def _run_pool(fn: Callable, items: list, workers: int) -> Iterator[Any]:
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    ctx = mp.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_watch_parent, initargs=(os.getpid(),)
    )
    try:
        # Keep a bounded window of submitted items so that a failure stops the run early.
        queue = iter(items)
        pending = set()
        for item in queue:
            pending.add(pool.submit(fn, item))
            if len(pending) >= 2 * workers:
                break
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                result = _pool_result(future)
                for item in queue:
                    pending.add(pool.submit(fn, item))
                    break
                yield result
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _pool_result(future) -> Any:
    """The future's result; a dead worker process becomes one :class:`MachineryError` line."""
    from concurrent.futures.process import BrokenProcessPool

    try:
        return future.result()
    except BrokenProcessPool:
        raise MachineryError(
            "a local worker process died (killed by a signal, e.g. the out-of-memory killer; "
            f"fewer workers need less memory); {RESUME}"
        ) from None


def _watch_parent(parent: int, interval: float = 0.5) -> None:
    """Worker initializer: exit when the parent process is gone (e.g. after ``kill -9``).

    Without it the pool's workers would wait for work forever: each holds the task queue's
    write end, so they never see end-of-file. A shard being written is abandoned as a temp
    file, which the next run removes.
    """
    import threading

    def watch() -> None:
        while True:
            time.sleep(interval)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="antplan-parent-watch", daemon=True).start()


def _run_dask(
    fn: Callable, items: list, scheduler: str, timeout: float | None = None
) -> Iterator[Any]:
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise ConfigError("scheduler", scheduler, f"needs dask.distributed ({exc})") from None
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError("scheduler", scheduler, f"cannot connect ({first_line(exc)})") from None
    quiet = _quiet_distributed()
    try:
        _wait_for_workers(client, scheduler, timeout)
        yield from _dask_results(client, fn, items, scheduler)
    finally:
        _close_quietly(client)
        quiet()


def _quiet_distributed() -> Callable[[], None]:
    """Silence distributed's own loggers (a lost scheduler makes them print tracebacks while
    reconnecting; the failure is reported as one line instead); return the undo."""
    names = ["distributed"] + [
        n for n in logging.root.manager.loggerDict if n.startswith("distributed.")
    ]
    saved = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL + 1)

    def undo() -> None:
        for n, level in saved.items():
            logging.getLogger(n).setLevel(level)

    return undo


def _wait_for_workers(client, scheduler: str, timeout: float | None) -> None:
    """Return once the cluster has a worker; say that it is waiting, and give up after
    ``timeout`` seconds (None: wait as long as it takes)."""
    if client.scheduler_info().get("workers"):
        return
    bound = f"for at most {timeout:g} s" if timeout else "until one joins (no timeout set)"
    log.warning("Dask scheduler %s has no workers; waiting %s", scheduler, bound)
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise MachineryError(
            f"Dask scheduler {scheduler}: no worker joined within {timeout:g} s; start workers "
            "(dask worker ADDRESS) and re-run"
        ) from None


def _dask_results(client, fn: Callable, items: list, scheduler: str) -> Iterator[Any]:
    """Submit every item and yield results; a lost scheduler is one :class:`MachineryError`."""
    from concurrent.futures import CancelledError

    from dask.distributed import as_completed

    futures = []
    try:
        futures = [client.submit(fn, item, pure=False, retries=0) for item in items]
        for future in as_completed(futures):
            yield future.result()
    except (CancelledError, OSError, TimeoutError) as exc:
        if isinstance(exc, AntplanError):
            raise
        raise MachineryError(
            f"Dask scheduler {scheduler}: connection lost ({type(exc).__name__}; was the "
            f"scheduler stopped?); {RESUME}"
        ) from None
    finally:
        try:
            client.cancel(futures)
        except Exception:  # noqa: BLE001 - the scheduler may be gone: nothing left to cancel
            pass


def _close_quietly(client) -> None:
    try:
        client.close(timeout=5)
    except Exception:  # noqa: BLE001 - closing a client of a dead scheduler may fail
        pass


def local_workers(workers: int | None, n_items: int) -> int:
    """The local processes a run of ``n_items`` uses: ``workers`` (default: the cores), at most
    one per item and at least one."""
    return min(workers or default_workers(), max(n_items, 1))


def run_stage(
    stage: str,
    fn: Callable[[Any], Any],
    items: Iterable[Any],
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Progress | None = None,
    scheduler_timeout: float | None = None,
) -> list[Any]:
    """:func:`run_shards` for one named stage, reporting to ``progress``; the results in
    completion order. A :class:`MachineryError` names the stage."""
    items = list(items)
    if progress is not None:
        progress(stage, 0, len(items), None)
    done = []
    shards = run_shards(
        fn, items, workers=workers, scheduler=scheduler, scheduler_timeout=scheduler_timeout
    )
    try:
        for result in shards:
            done.append(result)
            if progress is not None:
                progress(stage, len(done), len(items), result)
    except MachineryError as exc:
        raise MachineryError(f"{stage}: {exc} ({len(done)} of {len(items)} done)") from None
    return done
