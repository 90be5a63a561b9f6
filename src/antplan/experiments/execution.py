"""Run independent units of work (shards) locally or on a Dask cluster, yielding results.

:func:`run_shards` is generic: ``fn`` is a picklable top-level function, ``items`` picklable
arguments, one call per item. Each call does its own I/O (for instance writes its shard to a
shared folder) and returns a small summary, which is yielded as soon as it completes (in
completion order, not item order). The first failure cancels what has not started and is
re-raised.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from antplan.core.errors import AntplanError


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
) -> Iterator[Any]:
    """Yield ``fn(item)`` for every item as it completes.

    ``scheduler=ADDRESS`` submits one task per item to the Dask distributed scheduler there
    (``dask.distributed.Client(ADDRESS)``; the workers must have antplan installed and see the
    same file system paths). Otherwise ``workers`` local processes (default: the number of
    cores; ``1`` runs in this process) started with the ``spawn`` context. ``progress`` is
    called with every result before it is yielded.
    """
    items = list(items)
    if workers is not None and workers < 1:
        raise AntplanError(f"--workers: expected a positive number, got {workers}")
    if not items:
        return
    if scheduler is not None:
        results = _run_dask(fn, items, scheduler)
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
                result = future.result()
                for item in queue:
                    pending.add(pool.submit(fn, item))
                    break
                yield result
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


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


def _run_dask(fn: Callable, items: list, scheduler: str) -> Iterator[Any]:
    try:
        from dask.distributed import Client, as_completed
    except ImportError as exc:
        raise AntplanError(f"--scheduler needs dask.distributed ({exc})") from None
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise AntplanError(f"--scheduler {scheduler}: cannot connect ({_one_line(exc)})") from None
    try:
        futures = [client.submit(fn, item, pure=False, retries=0) for item in items]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            client.cancel(futures)
    finally:
        client.close()


def _one_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__
