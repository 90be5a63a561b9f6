"""Labelled data generation (paper section V-B): states and their anticipatory costs, per seed.

For every environment seed of a range: the environment (``generate(seed, config)``), N random
states (:func:`sample_states`), the optimal cost of every task from every state and
V_AP = sum_tau P(tau) V*_tau(s) (Eq. 3), written as one shard (:mod:`antplan.anticipation.labels`).
Shards are independent of each other and of the worker that computes them, so a run can be
resumed after any interruption and gives the same bytes as an uninterrupted one.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from antplan import __version__
from antplan.anticipation import labels
from antplan.core.errors import AntplanError
from antplan.core.io import atomic_path
from antplan.domains.blockworld.config import WorldConfig
from antplan.domains.blockworld.generate import generate
from antplan.domains.blockworld.world import Env, State

#: Disjoint environment-seed ranges of the three splits (``stop`` exclusive, None = open).
SPLITS: dict[str, tuple[int, int | None]] = {
    "train": (0, 10_000),
    "test": (10_000, 20_000),
    "evaluation": (20_000, None),
}
ROBOT_POLICY = "random-block"
"""Where a sampled state's robot stands: at the location of a uniformly random block."""
_STATE_TAG = 0x5747E5
_RANGE = re.compile(r"^\s*(-?\d+)\s*:\s*(-?\d+)\s*$")
_TEMP = re.compile(r"^\..+\.tmp$")


def parse_range(text: str) -> range:
    """Parse ``START:STOP`` (STOP exclusive, 0 <= START < STOP) into a range of seeds."""
    m = _RANGE.match(text or "")
    if not m:
        raise AntplanError(f"--envs '{text}': expected START:STOP with integers, e.g. 0:250")
    start, stop = int(m.group(1)), int(m.group(2))
    if start < 0 or stop < 0:
        raise AntplanError(f"--envs '{text}': seeds must be non-negative")
    if stop <= start:
        raise AntplanError(f"--envs '{text}': STOP must be greater than START (STOP is exclusive)")
    return range(start, stop)


def split_of(seed: int) -> str:
    """The split whose seed range holds ``seed``."""
    for name, (lo, hi) in SPLITS.items():
        if seed >= lo and (hi is None or seed < hi):
            return name
    raise AntplanError(f"seed {seed}: in no split")


def _overlaps(seeds: range, name: str) -> bool:
    lo, hi = SPLITS[name]
    return seeds.start < (hi if hi is not None else seeds.stop + 1) and lo < seeds.stop


def intended_split(seeds: range, output: str | os.PathLike | None = None) -> str:
    """The split a run is for: named by the output folder (``train``/``test``/``eval``) or
    else the split of the first seed."""
    if output is not None:
        name = Path(output).name.lower()
        for split in SPLITS:
            if split[:4] in name:
                return split
    return split_of(seeds.start)


def split_warnings(seeds: range, output: str | os.PathLike | None = None) -> list[str]:
    """Warnings for a seed range that reaches into another split than the intended one."""
    split = intended_split(seeds, output)
    out = []
    for name, (lo, hi) in SPLITS.items():
        if name != split and _overlaps(seeds, name):
            span = f"{lo}-{hi - 1}" if hi is not None else f"{lo}+"
            out.append(
                f"warning: --envs {seeds.start}:{seeds.stop} overlaps the {name} split "
                f"(seeds {span}); {split} environments should come from "
                f"{_span(split)} so that the splits stay disjoint"
            )
    return out


def _span(split: str) -> str:
    lo, hi = SPLITS[split]
    return f"{lo}-{hi - 1}" if hi is not None else f"{lo}+"


def sample_states(env: Env, n: int) -> list[State]:
    """N random states of ``env`` (paper V-B): a uniformly random injective placement of the
    blocks, the hand empty and the robot at the location of a uniformly random block.

    After any task the robot stands where it placed the last block, so states the anticipatory
    cost is evaluated at (end states of tasks) look like this. State ``i`` is row ``i`` of an
    (N, L + 1) uniform matrix from a stream seeded by ``env.seed`` alone: the rank order of its
    first L entries is a uniform permutation of the locations (the first B hold the blocks),
    the last entry picks the robot's block. So state ``i`` depends on ``(env.seed, i)`` only,
    not on N, the order of the work or the worker.
    """
    n_loc, n_blocks = env.n_locations, len(env.blocks)
    rng = np.random.default_rng(np.random.SeedSequence([int(env.seed), _STATE_TAG]))
    u = rng.random((n, n_loc + 1))
    blocks = np.argsort(u[:, :n_loc], axis=1, kind="stable")[:, :n_blocks]
    robot = blocks[
        np.arange(n), np.minimum((u[:, n_loc] * n_blocks).astype(np.int64), n_blocks - 1)
    ]
    return [
        State(tuple(row), r, -1) for row, r in zip(blocks.tolist(), robot.tolist(), strict=True)
    ]


@dataclass(frozen=True)
class DatagenConfig:
    """Everything that determines a data set's bytes (plus the planner, recorded only)."""

    seeds: range
    states: int
    planner: str
    world: WorldConfig = field(default_factory=WorldConfig)

    def shard_meta(self) -> dict[str, Any]:
        """What a shard records about its making and a re-run must match (planner excluded:
        every planner is exact, so the labels do not depend on it)."""
        return {
            "antplan": __version__,
            "states": self.states,
            "robot": ROBOT_POLICY,
            "world": self.world.to_json(),
        }


@dataclass(frozen=True)
class ShardJob:
    """One unit of work: label environment ``seed`` and write its shard under ``folder``."""

    folder: str
    seed: int
    states: int
    planner: str
    world: dict
    meta: dict


def resolve_planner(name: str | None) -> str:
    """The planner name a run uses: ``native`` when the extension imports, else ``python``."""
    if name in (None, "", "default"):
        try:
            return resolve_planner("native")
        except AntplanError:
            return resolve_planner("python")
    if name not in ("native", "fd", "python"):
        raise AntplanError(f"--planner '{name}': expected native, fd or python")
    if name == "native":
        from antplan.anticipation.cost import _native_cost_matrix

        if _native_cost_matrix() is None:
            try:
                from antplan.domains.blockworld.planners.native import native_module

                native_module()
                why = "antplan.domains.blockworld.planners.native has no cost_matrix"
            except (ImportError, AntplanError) as exc:
                why = str(exc)
            raise AntplanError(f"--planner native: not available ({why}); or use --planner python")
    else:
        from antplan.planning import get_planner

        get_planner(name)  # fails here, before any work, if the backend is missing
    return name


def label_shard(job: ShardJob) -> dict[str, Any]:
    """Generate, label and write one environment's shard; return a small summary (picklable,
    top-level: this runs in worker processes and on Dask workers)."""
    from antplan.anticipation.cost import task_costs

    t0 = time.perf_counter()
    env = generate(job.seed, WorldConfig.from_json(job.world))
    states = sample_states(env, job.states)
    t1 = time.perf_counter()
    if job.planner == "native":
        costs = task_costs(env, states)
    else:
        from antplan.planning import get_planner

        costs = task_costs(env, states, get_planner(job.planner))
    t2 = time.perf_counter()
    labels.write_shard(labels.shard_path(job.folder, job.seed), env, states, costs, job.meta)
    t3 = time.perf_counter()
    return {
        "seed": job.seed,
        "plans": int(costs.size),
        "generate_s": t1 - t0,
        "plan_s": t2 - t1,
        "write_s": t3 - t2,
    }


def git_revision() -> str:
    """``git rev-parse HEAD`` of the source tree antplan runs from, or ``unknown``."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    rev = out.stdout.strip()
    return rev if out.returncode == 0 and re.fullmatch(r"[0-9a-f]{40}", rev) else "unknown"


def prepare_folder(folder: Path) -> None:
    """Create ``folder/shards`` and prove it writable; remove temp files a killed run left."""
    shards = folder / labels.SHARDS
    try:
        shards.mkdir(parents=True, exist_ok=True)
        probe = shards / f".probe-{os.getpid()}.tmp"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise AntplanError(f"-o {folder}: cannot write here ({exc.strerror or exc})") from None
    for d in (folder, shards):
        for p in d.iterdir():
            if _TEMP.match(p.name) and p.is_file():
                p.unlink(missing_ok=True)


def pending_seeds(folder: Path, cfg: DatagenConfig, force: bool = False) -> list[int]:
    """Seeds whose shard is still to be made. A finished shard of another configuration or
    version (or a damaged file in its place) is an error before any work is done, or with
    ``force`` is redone; then the manifest, which describes the old shards, is removed first."""
    todo, replaced = [], []
    expected = {"format": labels.FORMAT_VERSION, **cfg.shard_meta()}
    for seed in cfg.seeds:
        path = labels.shard_path(folder, seed)
        if not path.exists():
            todo.append(seed)
            continue
        try:
            meta = labels.shard_metadata(path)
        except AntplanError as exc:
            problem = f"{exc}; use --force to replace it"
        else:
            diff = _mismatch(meta, {**expected, "seed": seed})
            if diff is None:
                continue
            problem = (
                f"{path}: made by another configuration or version ({diff}); "
                "use another -o folder, or --force to replace it"
            )
        if not force:
            raise AntplanError(problem)
        todo.append(seed)
        replaced.append(seed)
    if replaced:
        (folder / labels.MANIFEST).unlink(missing_ok=True)
    return todo


def _mismatch(got: dict, expected: dict) -> str | None:
    for key in sorted(set(got) | set(expected)):
        if got.get(key) != expected.get(key):
            if isinstance(expected.get(key), dict) and isinstance(got.get(key), dict):
                sub = _mismatch(got[key], expected[key])
                return f"{key}.{sub}"
            return f"{key} is {got.get(key)!r}, this run needs {expected.get(key)!r}"
    return None


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def manifest(folder: Path, cfg: DatagenConfig, split: str) -> dict[str, Any]:
    """The data set's manifest: configuration, version, git revision and the shard list
    (no timestamps or timings, so it is as reproducible as the shards)."""
    import pyarrow.parquet as pq

    shards = []
    for seed in cfg.seeds:
        path = labels.shard_path(folder, seed)
        meta = pq.read_metadata(path)
        n_tasks = len(labels.read_shard_env_json(path)["tasks"])
        shards.append(
            {
                "seed": seed,
                "file": f"{labels.SHARDS}/{labels.shard_name(seed)}",
                "states": meta.num_rows,
                "tasks": n_tasks,
                "sha256": file_sha256(path),
            }
        )
    return {
        "schema": labels.MANIFEST_SCHEMA,
        "version": 1,
        "antplan": __version__,
        "git": git_revision(),
        "format": labels.FORMAT_VERSION,
        "config": {
            "envs": [cfg.seeds.start, cfg.seeds.stop],
            "split": split,
            "states": cfg.states,
            "planner": cfg.planner,
            "robot": ROBOT_POLICY,
            "world": cfg.world.to_json(),
        },
        "environments": len(shards),
        "plans": sum(s["states"] * s["tasks"] for s in shards),
        "shards": shards,
    }


def write_manifest(folder: Path, cfg: DatagenConfig, split: str) -> dict[str, Any]:
    data = manifest(folder, cfg, split)
    with atomic_path(folder / labels.MANIFEST) as tmp:
        os.chmod(tmp, 0o644)
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return data


def jobs(folder: Path, cfg: DatagenConfig, seeds: Iterable[int]) -> list[ShardJob]:
    world, meta = cfg.world.to_json(), cfg.shard_meta()
    root = str(folder.resolve())
    return [ShardJob(root, s, cfg.states, cfg.planner, world, meta) for s in seeds]
