"""Fast Downward as an optimal planner backend (paper section IV: A* with the max heuristic).

Each :meth:`FastDownward.solve` writes the environment's PDDL into its own temporary directory and
runs the ``fast-downward.py`` driver shipped in the ``up-fast-downward`` wheel as a separate
process (Fast Downward is GPL-3.0; antplan only talks to it through files and exit codes). The
plan file is parsed back into ground actions spelled as the environment spells its objects, and
the driver's exit code becomes a :class:`~antplan.core.types.Status`.
"""

from __future__ import annotations

import ast
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Hashable
from importlib import util as importlib_util
from pathlib import Path

from antplan.core.errors import AntplanError, shorten
from antplan.core.types import Action, Capability, Goal, PlanningEnv, PlanResult, Status

DRIVER_ENV_VAR = "ANTPLAN_FAST_DOWNWARD"
"""Environment variable overriding the path of ``fast-downward.py``."""

HMAX = "astar(hmax())"
"""The paper's configuration: A* with the admissible max heuristic (optimal plans)."""
LMCUT = "astar(lmcut())"
"""A* with the admissible LM-cut heuristic: the same optimal costs, usually fewer expansions."""

INSTALL_HINT = "install it with: pip install up-fast-downward"

MAX_ACTION_COST = (2**31 - 1) // 1024
"""Largest action cost (a move's included) a problem may hold for Fast Downward: it adds costs
in 32-bit integers, so with this bound a plan (and an A* value) of up to 1,024 actions cannot
overflow; a larger one is refused by name rather than solved wrongly."""
_COST_NUMBER = re.compile(r"\(\s*(?:=\s*\([^()]*\)|increase\s*\(\s*total-cost\s*\))\s*(\d+)\s*\)")

# Fast Downward exit codes (driver/returncodes.py of the shipped driver).
_SOLVED = {0, 1, 2, 3}  # 1-3: a plan was found, then a limit was hit (portfolios only)
_UNSOLVABLE = {10, 11, 12, 13}
_OUT_OF_MEMORY = {20, 22}
_TIMEOUT = {21, 23, 24}
_UNSUPPORTED = {34, 37}
# A component killed by the CPU limit (SIGXCPU soft, SIGKILL hard), seen raw or as 256 - signal.
_CPU_SIGNALS = {-signal.SIGXCPU, -signal.SIGKILL, 256 - signal.SIGXCPU, 256 - signal.SIGKILL}
_EXIT_NAMES = {
    10: "translator proved the task unsolvable",
    11: "search proved the task unsolvable",
    12: "search ended without a plan (incomplete)",
    13: "no plan within the cost bound",
    20: "translator out of memory",
    21: "translator out of time",
    22: "search out of memory",
    23: "search out of time",
    24: "search out of memory and time",
    30: "translator critical error",
    31: "translator input error",
    32: "search critical error",
    33: "search input error",
    34: "search configuration unsupported",
    35: "driver critical error",
    36: "driver input error",
    37: "driver configuration unsupported",
}

_CHATTER = re.compile(
    r"^(\[t=|INFO|WARNING|Peak memory|search exit code|translate exit code|Driver aborting"
    r"|Usage error occurred|Remaining time|Traceback|->|\^$)"
)
_COST_LINE = re.compile(r"^;\s*cost\s*=\s*(\d+)")
_STAT_LINES = {
    "expanded": re.compile(r"Expanded (\d+) state\(s\)\.$"),
    "evaluated": re.compile(r"Evaluated (\d+) state\(s\)\.$"),
    "generated": re.compile(r"Generated (\d+) state\(s\)\.$"),
    "search_seconds": re.compile(r"\] Search time: ([0-9.]+)s$"),
}


def find_driver() -> Path:
    """The path of ``fast-downward.py``: ``$ANTPLAN_FAST_DOWNWARD``, else up_fast_downward's."""
    override = os.environ.get(DRIVER_ENV_VAR)
    if override:
        path = Path(override)
        if not path.is_file():
            raise AntplanError(
                f"Fast Downward driver not found at {path} (from ${DRIVER_ENV_VAR});"
                f" unset it to use the installed one, or {INSTALL_HINT}"
            )
        return path
    spec = importlib_util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise AntplanError(
            f"Fast Downward is not installed (no module up_fast_downward); {INSTALL_HINT}"
        )
    for root in spec.submodule_search_locations:
        path = Path(root) / "downward" / "fast-downward.py"
        if path.is_file():
            return path
    raise AntplanError(
        "Fast Downward driver downward/fast-downward.py missing from up_fast_downward;"
        f" {INSTALL_HINT}"
    )


class FastDownward:
    """Optimal planning with Fast Downward: ``solve(env, state, goal) -> PlanResult``.

    ``search`` is a Fast Downward search configuration (default :data:`HMAX`; :data:`LMCUT` as an
    option). ``time_limit`` is wall-clock seconds per call: at that point the whole process group
    is killed and the result is TIMEOUT. The driver also gets ``--overall-time-limit`` (CPU
    seconds, whole seconds only: the limit rounded up plus one, so the wall clock decides) and
    ``--overall-memory-limit`` (address space; exceeding it gives OUT_OF_MEMORY).
    ``keep_pddl`` names a folder into which each call copies its ``domain.pddl``,
    ``problem.pddl``, ``sas_plan`` and ``fd.log`` (overwritten by the next call).
    """

    name = "fd"
    capabilities = Capability.SOLVE

    def __init__(
        self,
        search: str = HMAX,
        time_limit: float = 60.0,
        memory_limit_mb: int = 4096,
        keep_pddl: str | os.PathLike | None = None,
    ):
        if not isinstance(search, str) or not search.strip():
            raise AntplanError(f"fd option 'search': expected a search string like '{HMAX}'")
        if not isinstance(time_limit, (int, float)) or not time_limit > 0:
            raise AntplanError(f"fd option 'time_limit': expected seconds > 0, got {time_limit!r}")
        if not isinstance(memory_limit_mb, int) or memory_limit_mb < 16:
            raise AntplanError(
                f"fd option 'memory_limit_mb': expected an integer >= 16, got {memory_limit_mb!r}"
            )
        self.search = search
        self.time_limit = float(time_limit)
        self.memory_limit_mb = memory_limit_mb
        self.keep_pddl = Path(keep_pddl) if keep_pddl is not None else None
        self.driver = find_driver()

    def __repr__(self) -> str:
        return f"FastDownward(search={self.search!r}, time_limit={self.time_limit})"

    def command(self, workdir: Path) -> list[str]:
        """The driver command line for the files in ``workdir``."""
        return [
            sys.executable,
            str(self.driver),
            "--plan-file",
            str(workdir / "sas_plan"),
            "--sas-file",
            str(workdir / "output.sas"),
            "--overall-time-limit",
            f"{math.ceil(self.time_limit) + 1}s",
            "--overall-memory-limit",
            f"{self.memory_limit_mb}M",
            str(workdir / "domain.pddl"),
            str(workdir / "problem.pddl"),
            "--search",
            self.search,
        ]

    def solve(self, env: PlanningEnv, state: Hashable, goal: Goal) -> PlanResult:
        """Plan optimally from ``state`` to ``goal``; the status says how the call ended."""
        domain = env.pddl_domain()
        problem = env.pddl_problem(state, goal)
        check_costs(env, domain, problem)
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="antplan-fd-") as tmp:
            work = Path(tmp)
            (work / "domain.pddl").write_text(domain)
            (work / "problem.pddl").write_text(problem)
            returncode, log, timed_out = self._run(work)
            seconds = time.perf_counter() - t0
            plan_path = work / "sas_plan"
            plan_text = plan_path.read_text() if plan_path.is_file() else None
            (work / "fd.log").write_text(log)
            if self.keep_pddl is not None:
                self._keep(work)
        stats = {"seconds": seconds, "returncode": returncode, "search": self.search}
        stats.update(_log_stats(log))
        if timed_out:
            stats["message"] = f"time limit of {self.time_limit:g} s reached"
            return PlanResult(Status.TIMEOUT, stats=stats)
        status = _status(returncode)
        if status is Status.ERROR and "MemoryError" in log:
            status = Status.OUT_OF_MEMORY  # the translator ran out of address space
        if status is not Status.SOLVED or plan_text is None:
            if status is Status.SOLVED:
                status = Status.ERROR
            stats["message"] = _message(returncode, log, self.time_limit, self.memory_limit_mb)
            return PlanResult(status, stats=stats)
        actions, cost = parse_plan(plan_text, _object_names(problem))
        return PlanResult(Status.SOLVED, cost, actions, stats)

    def _run(self, work: Path) -> tuple[int, str, bool]:
        proc = subprocess.Popen(
            self.command(work),
            cwd=work,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        try:
            out, _ = proc.communicate(timeout=self.time_limit)
        except subprocess.TimeoutExpired:
            _kill_group(proc)
            out, _ = proc.communicate()
            return proc.returncode, out or "", True
        except BaseException:
            _kill_group(proc)
            proc.communicate()
            raise
        return proc.returncode, out or "", False

    def _keep(self, work: Path) -> None:
        try:
            self.keep_pddl.mkdir(parents=True, exist_ok=True)
            for name in ("domain.pddl", "problem.pddl", "sas_plan", "fd.log"):
                if (work / name).is_file():
                    shutil.copyfile(work / name, self.keep_pddl / name)
        except OSError as exc:
            raise AntplanError(
                f"{self.keep_pddl}: cannot keep the PDDL files here ({exc})"
            ) from None


def check_costs(env: PlanningEnv, domain: str, problem: str) -> None:
    """Raise :class:`AntplanError` if an action cost of the PDDL exceeds
    :data:`MAX_ACTION_COST` (the environment's move costs, in practice)."""
    largest = max((int(n) for n in _COST_NUMBER.findall(domain + problem)), default=0)
    if largest > MAX_ACTION_COST:
        raise AntplanError(
            f"environment {getattr(env, 'seed', '?')}: move costs too large for Fast Downward "
            f"(largest {largest:,}; it adds costs in 32 bits, so at most {MAX_ACTION_COST:,} "
            "per action); use another backend"
        )


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()


def _status(returncode: int) -> Status:
    if returncode in _SOLVED:
        return Status.SOLVED
    if returncode in _UNSOLVABLE:
        return Status.UNSOLVABLE
    if returncode in _OUT_OF_MEMORY:
        return Status.OUT_OF_MEMORY
    if returncode in _TIMEOUT or returncode in _CPU_SIGNALS:
        return Status.TIMEOUT
    if returncode in _UNSUPPORTED:
        return Status.UNSUPPORTED
    return Status.ERROR


def _message(returncode: int, log: str, time_limit: float, memory_mb: int) -> str:
    what = _EXIT_NAMES.get(returncode, f"exit code {returncode}")
    if returncode in _TIMEOUT:
        what += f" (limit {time_limit:g} s)"
    elif returncode in _OUT_OF_MEMORY:
        what += f" (limit {memory_mb} MB)"
    detail = _last_line(log)
    return f"Fast Downward: {what}" + (f": {detail}" if detail and returncode >= 30 else "")


def _last_line(log: str) -> str:
    """The last informative line of a driver log (a component's captured stderr unpacked)."""
    lines = [ln.strip() for ln in log.splitlines() if ln.strip() and not _CHATTER.match(ln.strip())]
    if not lines:
        return ""
    last = lines[-1]
    if last[:2] in ("b'", 'b"'):  # the driver prints a failed component's stderr as bytes
        try:
            inner = ast.literal_eval(last).decode(errors="replace")
            last = next((ln.strip() for ln in reversed(inner.splitlines()) if ln.strip()), last)
        except (ValueError, SyntaxError):
            pass
    return shorten(last)


def _log_stats(log: str) -> dict:
    stats: dict = {}
    for line in log.splitlines():
        for key, pattern in _STAT_LINES.items():
            m = pattern.search(line.strip())
            if m:
                stats[key] = float(m.group(1)) if key.endswith("seconds") else int(m.group(1))
    return stats


def _object_names(problem: str) -> dict[str, str]:
    """Lower-case name -> the problem's spelling, for every object and constant of ``problem``."""
    m = re.search(r"\(:objects(.*?)\)", problem, re.S | re.I)
    names: dict[str, str] = {}
    if m:
        for token in m.group(1).split():
            if token != "-":
                names.setdefault(token.lower(), token)
    return names


def parse_plan(text: str, names: dict[str, str] | None = None) -> tuple[tuple[Action, ...], int]:
    """Parse a Fast Downward plan file: its actions (names re-spelled via ``names``) and cost."""
    names = names or {}
    actions: list[Action] = []
    cost = None
    for line in text.splitlines():
        line = line.strip()
        if not line:
            continue
        if line.startswith(";"):
            m = _COST_LINE.match(line)
            if m:
                cost = int(m.group(1))
            continue
        if not (line.startswith("(") and line.endswith(")")):
            raise AntplanError(f"Fast Downward plan: unexpected line '{line}'")
        head, *args = line[1:-1].split()
        actions.append((head.lower(), *(names.get(a.lower(), a) for a in args)))
    if cost is None:
        raise AntplanError("Fast Downward plan: no '; cost = N' line")
    return tuple(actions), cost
