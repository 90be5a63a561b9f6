"""Process helpers of the fault tests: children found by a /proc scan (no psutil)."""

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

ANTPLAN = [sys.executable, "-m", "antplan.cli"]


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
    deadline = time.monotonic() + timeout
    while not predicate():
        assert proc is None or proc.poll() is None, "the run ended before the fault"
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def shards(folder: Path) -> int:
    return len(list((folder / "shards").glob("env-*.parquet")))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(cmd: list[str]) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        start_new_session=True,
    )  # fmt: skip


def error_lines(stderr: str) -> list[str]:
    assert "Traceback" not in stderr, stderr
    return [ln for ln in stderr.splitlines() if ln.startswith("antplan: error:")]
