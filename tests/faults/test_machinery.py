"""Faults of the machinery (issue 11, class 6): a killed local worker (what the out-of-memory
killer does) or a killed Dask scheduler ends the run with one line that says what failed and that
re-running resumes, and the re-run gives the same bytes as an undisturbed run; a Dask cluster
without workers is waited for with a message, and ``--scheduler-timeout`` bounds the wait."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from antplan.cli import main
from markers import requires_native

sys.path.insert(0, str(Path(__file__).parent))
from _procs import (  # noqa: E402
    ANTPLAN,
    children,
    dask_scheduler,
    dask_worker,
    error_lines,
    kill_group,
    shards,
    start,
    wait_for,
)

pytestmark = [pytest.mark.fault, requires_native]
RUN = ["datagen", "--envs", "0:24", "--states", "100", "--backend", "native"]


def files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*.*"))}


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    folder = tmp_path_factory.mktemp("machinery") / "clean"
    assert main([*RUN, "--workers", "1", "-o", str(folder)]) == 0
    return files(folder)


def test_killed_local_worker_is_one_line_and_the_rerun_resumes(tmp_path, clean):
    out = tmp_path / "out"
    proc = start([*ANTPLAN, *RUN, "--workers", "2", "-o", str(out)])
    try:
        wait_for(lambda: shards(out) >= 1, 120, proc)
        workers = [pid for pid, cmd in children(proc.pid) if "spawn_main" in cmd]
        assert workers, children(proc.pid)
        os.kill(workers[0], signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        kill_group(proc)
    assert proc.returncode == 2, err
    (line,) = error_lines(err)
    assert "datagen: a local worker process died" in line, line
    assert "re-run the same command to resume" in line
    assert shards(out) < 24 and not (out / "manifest.json").exists()
    rerun = subprocess.run([*ANTPLAN, *RUN, "--workers", "2", "-o", str(out)], capture_output=True)
    assert rerun.returncode == 0, rerun.stderr
    assert files(out) == clean


@pytest.mark.dask
def test_killed_dask_scheduler_is_one_line_and_the_rerun_resumes(tmp_path, clean):
    out = tmp_path / "out"
    sched, address = dask_scheduler(tmp_path)
    worker = dask_worker(address, tmp_path)
    proc = start([*ANTPLAN, *RUN, "--scheduler", address, "-o", str(out)])
    try:
        wait_for(lambda: shards(out) >= 1, 120, proc)
        os.kill(sched.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        for p in (proc, worker, sched):
            kill_group(p)
    assert proc.returncode == 2, err
    (line,) = error_lines(err)
    assert f"datagen: Dask scheduler {address}: connection lost" in line, line
    assert "re-run the same command to resume" in line
    assert len(err.strip().splitlines()) <= 3, err  # no log tracebacks from distributed
    assert shards(out) < 24
    assert main([*RUN, "--workers", "2", "-o", str(out)]) == 0
    assert files(out) == clean


@pytest.mark.dask
def test_cluster_without_workers_says_so_and_times_out(tmp_path):
    out = tmp_path / "out"
    sched, address = dask_scheduler(tmp_path)
    try:
        run = subprocess.run(
            [*ANTPLAN, "datagen", "--envs", "0:2", "--states", "5", "-o", str(out),
             "--scheduler", address, "--scheduler-timeout", "2"],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    finally:
        kill_group(sched)
    assert run.returncode == 2, run.stderr
    assert f"Dask scheduler {address} has no workers; waiting for at most 2 s" in run.stderr
    (line,) = error_lines(run.stderr)
    assert "no worker joined within 2 s" in line, line


@pytest.mark.parametrize("bad", ["0", "-1", "inf", "nan", "soon"])
def test_scheduler_timeout_must_be_a_positive_number(tmp_path, capsys, bad):
    args = ["datagen", "--envs", "0:1", "-o", str(tmp_path / "o"), "--scheduler-timeout", bad]
    with pytest.raises(SystemExit) as exit_:  # argparse's usage error: status 2, one line
        main(args)
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--scheduler-timeout" in err[0], err
    assert not (tmp_path / "o").exists()
