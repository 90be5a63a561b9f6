"""Process helpers of the fault tests: children found by a /proc scan (no psutil), and a Dask
scheduler on a port of the system's choosing (safe beside other tests and runs)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ANTPLAN = [sys.executable, "-m", "antplan.cli"]
DASK = str(Path(sys.executable).with_name("dask"))


def children(pid: int) -> list[tuple[int, str]]:
    """(pid, command line) of the live direct children of ``pid``."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            status = (d / "status").read_text()
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        ppid = next((ln.split()[1] for ln in status.splitlines() if ln.startswith("PPid:")), "")
        state = next((ln.split()[1] for ln in status.splitlines() if ln.startswith("State:")), "")
        if ppid == str(pid) and state != "Z":
            out.append((int(d.name), cmd))
    return out


def wait_for(predicate, timeout: float, proc: subprocess.Popen | None = None) -> None:
    """Poll ``predicate`` until it holds; fail after ``timeout`` s or once ``proc`` has ended."""
    deadline = time.monotonic() + timeout
    while not predicate():
        assert proc is None or proc.poll() is None, f"{proc.args[:3]} ended first"
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def shards(folder: Path) -> int:
    return len(list((folder / "shards").glob("env-*.parquet")))


def start(cmd: list[str], log: Path | None = None) -> subprocess.Popen:
    """``cmd`` in a new session (its own process group); its output piped, or into ``log``."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    out = subprocess.PIPE if log is None else log.open("w")
    try:
        return subprocess.Popen(
            cmd, stdout=out, stderr=subprocess.STDOUT if log else subprocess.PIPE, text=True,
            env=env, start_new_session=True,
        )  # fmt: skip
    finally:
        if log is not None:
            out.close()


def dask_scheduler(folder: Path, timeout: float = 120) -> tuple[subprocess.Popen, str]:
    """A ``dask scheduler`` on 127.0.0.1 and its address, once it listens.

    It binds port 0 (the system picks a free one), for the scheduler and for its HTTP server
    (which serves /health and /metrics even without the dashboard), and writes its address into
    a scheduler file in ``folder``: no port is chosen first and bound later, which another test
    running at the same time could take in between. Its log goes to ``folder / "scheduler.log"``.
    """
    info = folder / "scheduler.json"
    proc = start([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                  "--dashboard-address", "127.0.0.1:0",  # its HTTP server: 8787 otherwise
                  "--scheduler-file", str(info)], log=folder / "scheduler.log")  # fmt: skip

    def address() -> str | None:
        try:  # the file is written in place: it may be read half-written
            return json.loads(info.read_text())["address"]
        except (OSError, ValueError, KeyError):
            return None

    try:
        wait_for(lambda: address() is not None, timeout, proc)
    except BaseException:
        kill_group(proc)
        raise
    return proc, address()


def dask_worker(address: str, folder: Path) -> subprocess.Popen:
    """One single-threaded ``dask worker`` process for ``address``, its files in ``folder``."""
    return start([DASK, "worker", address, "--nworkers", "1", "--nthreads", "1",
                  "--no-dashboard", "--local-directory", str(folder / "worker")],
                 log=folder / "worker.log")  # fmt: skip


def kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the process group that ``proc`` leads (see :func:`start`) and reap ``proc``."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def error_lines(stderr: str) -> list[str]:
    assert "Traceback" not in stderr, stderr
    return [ln for ln in stderr.splitlines() if ln.startswith("antplan: error:")]
