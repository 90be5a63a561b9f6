"""Labelled data generation (paper section V-B): states and their anticipatory costs, per seed.

For every environment seed of a range: the environment (``domain.generate(seed, config)``), N
states to label (``env.sample_states(N)``, or with ``state_source`` ``sequences``/``mixed`` the
states task sequences meet, :mod:`antplan.anticipation.states`), the optimal cost of every
task from every state and V_AP = sum_tau P(tau) V*_tau(s) (Eq. 3), written as one shard
(:mod:`antplan.anticipation.labels`). Shards are independent of each other and of the worker
that computes them, so a run can be resumed after any interruption and gives the same bytes as
an uninterrupted one.
:func:`run_datagen` is the whole stage (what ``antplan datagen`` and ``reproduce`` call).
"""

from __future__ import annotations

import json
import logging
import os
import re
import subprocess
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from antplan import __version__
from antplan.anticipation import labels
from antplan.anticipation.states import STATE_SOURCES, states_to_label
from antplan.core.errors import AntplanError, first_line, plural
from antplan.core.io import MAX_SEED, SHARDS, atomic_path, shard_path
from antplan.domains import DEFAULT_DOMAIN, get_domain
from antplan.experiments.execution import (
    ConfigError,
    FolderConflict,
    Progress,
    check_workers,
    local_workers,
    run_stage,
)

log = logging.getLogger(__name__)

#: Disjoint environment-seed ranges of the three splits (``stop`` exclusive, None = open).
SPLITS: dict[str, tuple[int, int | None]] = {
    "train": (0, 10_000),
    "test": (10_000, 20_000),
    "evaluation": (20_000, None),
}
ROBOT_POLICY = "random-block"
"""Where a sampled state's robot stands: at the location of a uniformly random block."""
_RANGE = re.compile(r"^\s*(-?\d+)\s*:\s*(-?\d+)\s*$")
_TEMP = re.compile(r"^\..+\.tmp$")


MAX_ENVS = 1_000_000
"""Most environments one seed range may name: the up-front checks visit every seed, and a
million environments is already weeks of work at the paper's sizes."""


def parse_range(text: str) -> range:
    """Parse ``START:STOP`` (STOP exclusive, 0 <= START < STOP, STOP - 1 <= MAX_SEED, at most
    :data:`MAX_ENVS` seeds) into a range of seeds."""
    m = _RANGE.match(text or "")
    value = f"'{text}'"
    if not m:
        raise ConfigError("envs", value, "expected START:STOP with integers, e.g. 0:250")
    start, stop = int(m.group(1)), int(m.group(2))
    if start < 0 or stop < 0:
        raise ConfigError("envs", value, "seeds must be non-negative")
    if stop <= start:
        raise ConfigError("envs", value, "STOP must be greater than START (STOP is exclusive)")
    if stop - 1 > MAX_SEED:
        raise ConfigError("envs", value, "seeds must be below 2^63")
    if stop - start > MAX_ENVS:
        raise ConfigError(
            "envs",
            value,
            f"{stop - start:,} environments; at most {MAX_ENVS:,} in one run "
            "(split the range into several runs)",
        )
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
    return [
        f"warning: environment seeds {seeds.start}:{seeds.stop} overlap the {name} split "
        f"(seeds {_span(name)}); {split} environments should come from "
        f"{_span(split)} so that the splits stay disjoint"
        for name in SPLITS
        if name != split and _overlaps(seeds, name)
    ]


def _span(split: str) -> str:
    lo, hi = SPLITS[split]
    return f"{lo}-{hi - 1}" if hi is not None else f"{lo}+"


@dataclass(frozen=True)
class DatagenConfig:
    """Everything that determines a data set's bytes (plus the backend, recorded only).

    ``world`` is the domain's world configuration (``None``: the domain's default).
    ``domain`` is left out of :meth:`shard_meta` and the manifest while it is the default
    (``blockworld``), so that folders made before domains existed stay valid and byte-identical;
    any other domain is recorded.

    ``state_source`` is where the states to label come from (``random``, ``sequences`` or
    ``mixed``, :func:`antplan.anticipation.states.states_to_label`). ``random`` is left out of
    :meth:`shard_meta` and the manifest, like the default domain, so existing data sets stay
    valid; the others are recorded with the backend, because the states then follow the plans
    the backend returns (every backend is exact, but ties between optimal plans may differ).
    """

    seeds: range
    states: int
    backend: str
    world: Any = None
    domain: str = DEFAULT_DOMAIN
    state_source: str = "random"
    horizon: int = 1
    """Tasks ahead the ``v_ap`` labels cover (1: V_AP, Eq. 3; H > 1: the myopic H-task cost
    V_H of :mod:`antplan.anticipation.horizon`, recorded in the shard metadata)."""
    horizon_samples: int = 64
    """Monte Carlo task sequences per state for H > 1 (common to the states of an env)."""

    def __post_init__(self) -> None:
        from antplan.anticipation.horizon import check_horizon

        try:
            check_horizon(self.horizon, self.horizon_samples)
        except AntplanError as exc:
            raise ConfigError("horizon", "", str(exc)) from None
        if self.world is None:
            object.__setattr__(self, "world", get_domain(self.domain).default_config())
        if self.states < 1:
            raise ConfigError("states", self.states, "expected a positive number")
        if self.state_source not in STATE_SOURCES:
            expected = f"expected one of {', '.join(STATE_SOURCES)}"
            raise ConfigError("state_source", f"'{self.state_source}'", expected)

    def _domain_field(self) -> dict[str, str]:
        return {} if self.domain == DEFAULT_DOMAIN else {"domain": self.domain}

    def _source_fields(self) -> dict[str, str]:
        if self.state_source == "random":
            return {}
        return {"state_source": self.state_source, "state_source_backend": self.backend}

    def _horizon_fields(self) -> dict[str, int]:
        if self.horizon == 1:
            return {}
        return {"horizon": self.horizon, "horizon_samples": self.horizon_samples}

    def shard_meta(self) -> dict[str, Any]:
        """What a shard records about its making and a re-run must match (backend excluded:
        every backend is exact, so the labels do not depend on it)."""
        return {
            "antplan": __version__,
            **self._domain_field(),
            "states": self.states,
            **self._source_fields(),
            **self._horizon_fields(),
            "robot": ROBOT_POLICY,
            "world": self.world.to_json(),
        }


@dataclass(frozen=True)
class LabelJob:
    """One unit of work: label environment ``seed`` and write its shard under ``folder``."""

    folder: str
    seed: int
    states: int
    backend: str
    world: dict
    meta: dict
    domain: str = DEFAULT_DOMAIN
    state_source: str = "random"


def resolve_backend(name: str | None, domain: str = DEFAULT_DOMAIN) -> str:
    """The backend a run uses: ``name``, or the domain's default (the fastest that is built:
    the blockworld's ``native``, else ``python``); a missing backend fails here, before any
    work."""
    from antplan.planning import default_planner_name, get_planner
    from antplan.planning.registry import planner_specs

    if name in (None, "", "default"):
        return default_planner_name(domain)
    known = list(planner_specs(domain))
    if name not in known:
        raise ConfigError("backend", f"'{name}'", f"expected one of {', '.join(known)}")
    try:
        get_planner(name, domain=domain)
    except AntplanError as exc:
        raise ConfigError("backend", name, f"not available ({first_line(exc)})") from None
    return name


def label_shard(job: LabelJob) -> dict[str, Any]:
    """Generate, label and write one environment's shard; return a small summary (picklable,
    top-level: this runs in worker processes and on Dask workers)."""
    from antplan.anticipation.cost import task_costs
    from antplan.planning import get_planner

    t0 = time.perf_counter()
    domain = get_domain(job.domain)
    env = domain.generate(job.seed, domain.config_from_json(job.world))
    planner = get_planner(job.backend, domain=job.domain)
    states = states_to_label(env, job.states, job.state_source, planner)
    t1 = time.perf_counter()
    costs = task_costs(env, states, planner)
    values = None
    if job.meta.get("horizon", 1) > 1:  # V_H labels; the task costs stay those of one step
        from antplan.anticipation.horizon import horizon_cost

        h, m = job.meta["horizon"], job.meta["horizon_samples"]
        values = horizon_cost(env, states, h, m, seed=job.seed, planner=planner)
    t2 = time.perf_counter()
    path = shard_path(job.folder, job.seed)
    digest = labels.write_shard(path, env, states, costs, job.meta, values=values)
    t3 = time.perf_counter()
    return {
        "seed": job.seed,
        "sha256": digest,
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


def prepare_data_folder(folder: Path) -> None:
    """Create ``folder/shards`` and prove it writable; remove temp files a killed run left."""
    shards = folder / SHARDS
    try:
        shards.mkdir(parents=True, exist_ok=True)
        probe = shards / f".probe-{os.getpid()}.tmp"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise AntplanError(f"{folder}: cannot write here ({exc.strerror or exc})") from None
    for d in (folder, shards):
        for p in d.iterdir():
            if _TEMP.match(p.name) and p.is_file():
                p.unlink(missing_ok=True)


def pending_seeds(folder: Path, cfg: DatagenConfig, force: bool = False) -> list[int]:
    """Seeds whose shard is still to be made (see :func:`scan_shards`)."""
    return scan_shards(folder, cfg, force)[0]


def scan_shards(
    folder: Path, cfg: DatagenConfig, force: bool = False
) -> tuple[list[int], dict[int, str]]:
    """(seeds still to make, sha256 of every verified finished shard).

    Every existing shard is verified against the manifest's sha256 (when it lists it) or its
    checksum record; a damaged or uncertified one is redone, with a warning. A verified shard
    of another configuration or version is a :class:`FolderConflict` before any work is done,
    or with ``force`` is redone. When anything is redone the manifest, which describes the old
    shards, is removed first."""
    todo, replaced, digests = [], [], {}
    expected = {"format": labels.FORMAT_VERSION, **cfg.shard_meta()}
    listed = _manifest_digests(folder)
    for seed in cfg.seeds:
        path = shard_path(folder, seed)
        if not path.exists():
            todo.append(seed)
            continue
        try:
            # its own record first: a certified shard rewritten since the manifest is intact
            record = labels.recorded_sha256(path)
            digest = labels.verify_shard(path, record or listed.get(path.name))
            meta = labels.shard_metadata(path)
        except AntplanError as exc:  # damaged, uncertified or unreadable: ours to redo
            log.warning("%s; making it again", exc)
            todo.append(seed)
            replaced.append(seed)
            continue
        diff = _mismatch(meta, {**expected, "seed": seed})
        if diff is None:
            digests[seed] = digest
            continue
        conflict = FolderConflict(
            f"{path}: made by another configuration or version ({diff})", "replace it"
        )
        if not force:
            raise conflict
        todo.append(seed)
        replaced.append(seed)
    if replaced:
        (folder / labels.MANIFEST).unlink(missing_ok=True)
    return todo, digests


def _manifest_digests(folder: Path) -> dict[str, str]:
    """Shard file name -> sha256 as the folder's manifest lists them ({} without a usable one)."""
    if not (folder / labels.MANIFEST).is_file():
        return {}
    try:
        data = labels.read_manifest(folder)
    except AntplanError as exc:
        log.warning("%s; ignoring it (it is written again at the end)", exc)
        return {}
    return {
        Path(s["file"]).name: s["sha256"]
        for s in data["shards"]
        if isinstance(s.get("sha256"), str)
    }


def _mismatch(got: dict, expected: dict) -> str | None:
    for key in sorted(set(got) | set(expected)):
        if got.get(key) != expected.get(key):
            if isinstance(expected.get(key), dict) and isinstance(got.get(key), dict):
                sub = _mismatch(got[key], expected[key])
                return f"{key}.{sub}"
            return f"{key} is {got.get(key)!r}, this run needs {expected.get(key)!r}"
    return None


def manifest(
    folder: Path, cfg: DatagenConfig, split: str, digests: dict[int, str] | None = None
) -> dict[str, Any]:
    """The data set's manifest: configuration, version, git revision and the shard list
    (no timestamps or timings, so it is as reproducible as the shards). Each shard is verified
    against ``digests[seed]`` (what this run verified or wrote) or else its checksum record."""
    import pyarrow.parquet as pq

    shards = []
    digests = digests or {}
    for seed in cfg.seeds:
        path = shard_path(folder, seed)
        digest = labels.verify_shard(path, digests.get(seed))
        n_tasks = len(labels.read_shard_env_json(path)["tasks"])
        shards.append(
            {
                "seed": seed,
                "file": path.relative_to(folder).as_posix(),
                "states": pq.read_metadata(path).num_rows,
                "tasks": n_tasks,
                "sha256": digest,
            }
        )
    config = {
        "envs": [cfg.seeds.start, cfg.seeds.stop],
        **cfg._domain_field(),
        "split": split,
        "states": cfg.states,
        **cfg._source_fields(),
        **cfg._horizon_fields(),
        "planner": cfg.backend,  # the key predates the backend/policy names
        "robot": ROBOT_POLICY,
        "world": cfg.world.to_json(),
    }
    return {
        "schema": labels.MANIFEST_SCHEMA,
        "version": 1,
        "antplan": __version__,
        "git": git_revision(),
        "format": labels.FORMAT_VERSION,
        "config": config,
        "environments": len(shards),
        "plans": sum(s["states"] * s["tasks"] for s in shards),
        "shards": shards,
    }


def write_manifest(
    folder: Path, cfg: DatagenConfig, split: str, digests: dict[int, str] | None = None
) -> dict[str, Any]:
    """Write ``folder/manifest.json`` (mode 0644) and return it."""
    data = manifest(folder, cfg, split, digests)
    with atomic_path(folder / labels.MANIFEST) as tmp:
        os.chmod(tmp, 0o644)
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return data


def label_jobs(folder: Path, cfg: DatagenConfig, seeds: Iterable[int]) -> list[LabelJob]:
    """One :class:`LabelJob` per seed (absolute folder: workers may run elsewhere)."""
    world, meta = cfg.world.to_json(), cfg.shard_meta()
    root = str(folder.resolve())
    return [
        LabelJob(root, s, cfg.states, cfg.backend, world, meta, cfg.domain, cfg.state_source)
        for s in seeds
    ]


@dataclass(frozen=True)
class DatagenSummary:
    """What :func:`run_datagen` did: shards made, plans, wall and worker time, the manifest."""

    folder: Path
    made: int
    plans: int
    wall: float
    worker: dict[str, float]
    manifest: dict[str, Any]

    def __str__(self) -> str:
        rate = self.plans / self.wall if self.wall > 0 else 0.0
        w = self.worker
        return (
            f"{plural(self.made, 'environment')}, {self.plans:,} plans in {self.wall:.1f} s "
            f"({rate:,.0f} plans/s; worker time: generate {w['generate_s']:.1f} s, "
            f"plan {w['plan_s']:.1f} s, write {w['write_s']:.1f} s); data set of "
            f"{plural(self.manifest['environments'], 'environment')}, "
            f"{self.manifest['plans']:,} labels "
            f"in {self.folder}"
        )


def run_datagen(
    cfg: DatagenConfig,
    folder: str | os.PathLike,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: Progress | None = None,
    scheduler_timeout: float | None = None,
) -> DatagenSummary:
    """Make (or resume) the data set of ``cfg`` in ``folder``: every missing (or damaged)
    shard, then the manifest. ``workers`` local processes or the Dask ``scheduler`` (see
    :func:`~antplan.experiments.execution.run_shards`; ``scheduler_timeout`` bounds the wait
    for its first worker); ``progress`` hears of every shard (stage ``datagen``). Messages go
    to the ``antplan.experiments.datagen`` logger."""
    folder = Path(folder)
    check_workers(workers)
    for warning in split_warnings(cfg.seeds, folder):
        log.warning("%s", warning)
    prepare_data_folder(folder)
    todo, digests = scan_shards(folder, cfg, force=force)
    where = (
        f"scheduler {scheduler}"
        if scheduler
        else plural(local_workers(workers, len(todo)), "local worker")
    )
    log.info(
        "%s x %d %s states, planner %s; %d shards already done, %s",
        plural(len(cfg.seeds), "environment"),
        cfg.states,
        cfg.state_source,
        cfg.backend,
        len(cfg.seeds) - len(todo),
        f"{len(todo)} to make on {where}" if todo else "nothing to make",
    )
    t0 = time.perf_counter()
    jobs = label_jobs(folder, cfg, todo)
    results = run_stage(
        "datagen", label_shard, jobs, workers, scheduler, progress, scheduler_timeout
    )
    worker = {k: float(sum(r[k] for r in results)) for k in ("generate_s", "plan_s", "write_s")}
    digests.update({r["seed"]: r["sha256"] for r in results})
    data = write_manifest(folder, cfg, intended_split(cfg.seeds, folder), digests)
    wall = time.perf_counter() - t0
    plans = sum(r["plans"] for r in results)
    return DatagenSummary(folder, len(todo), plans, wall, worker, data)
