"""The paper's evaluation (section VII): task sequences solved by each planner, paired.

For every environment seed, ``sequences`` task sequences of ``length`` tasks; every planner sees
the same environments, start states (a random placement, robot at the start) and task sequences,
all drawn from streams seeded by ``(seed, env seed, sequence index)``. One row per executed task
is written to ``OUT/shards/env-<seed:06d>.parquet`` (one shard per environment, atomically);
``OUT/config.json`` holds the :class:`ExperimentConfig`. A re-run skips finished shards and
refuses a folder made with another configuration.

Row columns: ``env`` (int32), ``sequence`` (int32), ``index`` (int16, 0-based task index),
``planner`` (string), ``task`` (string), ``cost`` (int64, the executed plan's cost),
``prep_cost`` (int64: the preparation cost of the sequence on its first row, else 0; not charged
to ``cost``), ``seconds`` (float64: wall time of the decision), ``prep_seconds`` (float64, first
row only), ``candidates`` (int32: |G_tau| for A.P. planners, 1 for myopic), ``deviated`` (bool:
the A.P. planner chose another state than the myopic plan's end state).
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from antplan import __version__
from antplan.anticipation.planners import ORACLES, PLANNER_NAMES, make_planner
from antplan.core.errors import AntplanError
from antplan.core.io import atomic_path, read_json, write_json_atomic
from antplan.domains.blockworld.config import WorldConfig
from antplan.domains.blockworld.generate import generate
from antplan.domains.blockworld.goals import MAX_CANDIDATES
from antplan.domains.blockworld.tasks import Task
from antplan.domains.blockworld.world import Env, State
from antplan.planning.simulate import validate

CONFIG = "config.json"
SHARDS = "shards"
CONFIG_SCHEMA = "antplan.evaluation"
META_KEY = b"antplan.evaluation"
COLUMNS = (
    "env",
    "sequence",
    "index",
    "planner",
    "task",
    "cost",
    "prep_cost",
    "seconds",
    "prep_seconds",
    "candidates",
    "deviated",
)
_TAG = 0xE7A1


@dataclass(frozen=True)
class ExperimentConfig:
    """Everything that determines an evaluation's rows (except the timings)."""

    envs: tuple[int, int] = (20000, 20032)
    """Environment seeds ``[start, stop)`` (evaluation seeds are 20000+)."""
    sequences: int = 100
    """Task sequences per environment (the paper: 100)."""
    length: int = 10
    """Tasks per sequence (the paper: 10)."""
    planners: tuple[str, ...] = ("myopic", "ap", "prep-myopic", "prep-ap", "oracle-ap")
    """Sequence planners to run, from ``antplan.anticipation.planners.PLANNER_NAMES``."""
    model: str | None = None
    """Path of the estimator checkpoint (needed by ap, prep-myopic and prep-ap)."""
    model_sha256: str | None = None
    """SHA-256 of the checkpoint file: a different model makes a different experiment."""
    seed: int = 0
    """Experiment seed, mixed with (env seed, sequence index) into every random stream."""
    oracle_envs: int | None = None
    """Run the oracle planners on the first K environments only (None: on all)."""
    prep_iterations: int = 200
    """Hill-climbing rounds of preparation (the paper: 200)."""
    max_candidates: int = MAX_CANDIDATES
    """Cap on alternate goal states per decision."""
    backend: str = "native"
    """Optimal planner backend (``native``, ``python`` or ``fd``); every backend is exact."""
    world: dict = field(default_factory=lambda: WorldConfig().to_json())
    """World generator configuration (WorldConfig JSON) of the environments."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "envs", tuple(int(x) for x in self.envs))
        object.__setattr__(self, "planners", tuple(self.planners))
        lo, hi = self.envs
        if not 0 <= lo < hi:
            raise AntplanError(f"--envs {lo}:{hi}: expected 0 <= START < STOP")
        if self.sequences < 1 or self.length < 1:
            raise AntplanError("--sequences and --length: expected positive numbers")
        if self.prep_iterations < 0:
            raise AntplanError("--prep-iterations: expected a non-negative number")
        if self.oracle_envs is not None and self.oracle_envs < 0:
            raise AntplanError("--oracle-envs: expected a non-negative number")
        unknown = [p for p in self.planners if p not in PLANNER_NAMES]
        if unknown or not self.planners or len(set(self.planners)) != len(self.planners):
            raise AntplanError(
                f"--planners {','.join(self.planners)}: expected distinct names from "
                f"{', '.join(PLANNER_NAMES)}"
            )
        if self.needs_model and not self.model:
            raise AntplanError(
                f"--planners {','.join(self.planners)}: ap, prep-myopic and prep-ap need --model"
            )

    @property
    def needs_model(self) -> bool:
        return any(p not in ORACLES and p != "myopic" for p in self.planners)

    @property
    def seeds(self) -> range:
        return range(*self.envs)

    def runs_oracles(self, env_seed: int) -> bool:
        return self.oracle_envs is None or env_seed - self.envs[0] < self.oracle_envs

    def planners_for(self, env_seed: int) -> tuple[str, ...]:
        return tuple(p for p in self.planners if p not in ORACLES or self.runs_oracles(env_seed))

    def to_json(self) -> dict[str, Any]:
        data = asdict(self)
        data["envs"], data["planners"] = list(self.envs), list(self.planners)
        return data

    @classmethod
    def from_json(cls, data: dict) -> ExperimentConfig:
        if not isinstance(data, dict):
            raise AntplanError(f"{CONFIG}: field 'config' must be an object")
        unknown = sorted(set(data) - {f.name for f in fields(cls)})
        if unknown:
            raise AntplanError(f"{CONFIG}: field 'config' has unknown fields {unknown}")
        return cls(**data)

    def fingerprint(self) -> str:
        """Hash of everything that determines the rows (the model path itself excluded)."""
        data = self.to_json()
        data.pop("model")
        return hashlib.sha256(repr(sorted(data.items())).encode()).hexdigest()[:16]


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
    except OSError as exc:
        raise AntplanError(f"--model {path}: cannot read ({exc.strerror or exc})") from None
    return h.hexdigest()


# -- seeds ------------------------------------------------------------------------------------
def sequence_streams(cfg: ExperimentConfig, env_seed: int, sequence: int):
    """(start-state, task, preparation) generators of one sequence (the same for all planners)."""
    ss = np.random.SeedSequence([int(cfg.seed), int(env_seed), int(sequence), _TAG])
    return tuple(np.random.default_rng(s) for s in ss.spawn(3))


def sequence_setup(cfg: ExperimentConfig, env: Env, sequence: int) -> tuple[State, list[Task]]:
    """The start state (random placement, robot at start) and the task sequence."""
    r_state, r_tasks, _ = sequence_streams(cfg, env.seed, sequence)
    start = env.random_state(r_state)
    probs = np.array([p for _, p in env.tasks], dtype=np.float64)
    picks = r_tasks.choice(len(env.tasks), size=cfg.length, p=probs / probs.sum())
    return start, [env.tasks[int(k)][0] for k in picks]


# -- running planners -------------------------------------------------------------------------
_ESTIMATORS: dict[str, Any] = {}


def load_estimator(path: str | None):
    """The estimator checkpoint at ``path`` (cached per process), or None."""
    if not path:
        return None
    if path not in _ESTIMATORS:
        from antplan.learning.estimator import Estimator

        # one torch thread: A.P. batches are small, and workers already use every core
        _ESTIMATORS[path] = Estimator.load(path, threads=1)
    return _ESTIMATORS[path]


def build_planners(cfg: ExperimentConfig, names: tuple[str, ...]) -> dict[str, Any]:
    from antplan.planning import get_planner

    backend = get_planner(cfg.backend)
    est = (
        load_estimator(cfg.model)
        if any(n not in ORACLES and n != "myopic" for n in names)
        else None
    )
    return {
        n: make_planner(
            n, est, backend, prep_iterations=cfg.prep_iterations, max_candidates=cfg.max_candidates
        )
        for n in names
    }


@dataclass
class SequenceRun:
    """One planner on one sequence: the preparation (or None) and each task's decision."""

    start: State
    tasks: list[Task]
    preparation: Any
    prep_seconds: float
    decisions: list
    seconds: list[float]


def run_sequence(
    env: Env, planner, start: State, tasks: list[Task], prep_rng, prep_cache: dict | None = None
) -> SequenceRun:
    """Prepare (if the planner does), then solve the tasks in order, validating every plan."""
    state, prep, prep_s = start, None, 0.0
    if planner.prepare is not None:
        key = getattr(planner, "prep_key", planner.name)
        if prep_cache is not None and key in prep_cache:
            prep, prep_s = prep_cache[key]
        else:
            t0 = time.perf_counter()
            prep = planner.prepare(env, start, prep_rng)
            prep_s = time.perf_counter() - t0
            validate_trace(env, start, prep.actions, prep.state, prep.cost)
            if prep_cache is not None:
                prep_cache[key] = (prep, prep_s)
        state = prep.state
    decisions, seconds = [], []
    for task in tasks:
        t0 = time.perf_counter()
        d = planner(env, state, task)
        seconds.append(time.perf_counter() - t0)
        trace = validate(env, state, d.actions, task.goal())
        if trace.cost != d.cost or trace.end != d.end_state:
            raise AntplanError(
                f"environment {env.seed}: planner {planner.name} reported cost {d.cost}, "
                f"its plan costs {trace.cost}"
            )
        decisions.append(d)
        state = d.end_state
    return SequenceRun(start, tasks, prep, prep_s, decisions, seconds)


def validate_trace(env: Env, state: State, actions, end: State, cost: int) -> None:
    from antplan.planning.simulate import simulate

    trace = simulate(env, state, actions)
    if trace.end != end or trace.cost != cost:
        raise AntplanError(f"environment {env.seed}: preparation plan does not reach its state")


def replay(cfg: ExperimentConfig, env_seed: int, sequence: int, names: tuple[str, ...]):
    """Re-run ``names`` on one sequence of the experiment (same seeds): {name: SequenceRun}."""
    env = generate(env_seed, WorldConfig.from_json(cfg.world))
    planners = build_planners(cfg, names)
    start, tasks = sequence_setup(cfg, env, sequence)
    cache: dict = {}
    out = {}
    for name in names:
        prep_rng = sequence_streams(cfg, env_seed, sequence)[2]
        out[name] = run_sequence(env, planners[name], start, tasks, prep_rng, cache)
    return env, out


# -- shards -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ShardJob:
    """One environment's evaluation (picklable: runs in worker processes and on Dask)."""

    folder: str
    env_seed: int
    config: dict
    torch_threads: int | None = None


def shard_path(folder: str | Path, env_seed: int) -> Path:
    return Path(folder) / SHARDS / f"env-{env_seed:06d}.parquet"


def evaluate_shard(job: ShardJob) -> dict[str, Any]:
    """Run every planner on every sequence of one environment; write its shard atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if job.torch_threads:
        try:
            import torch

            torch.set_num_threads(job.torch_threads)
        except ImportError:
            pass
    cfg = ExperimentConfig.from_json(job.config)
    t0 = time.perf_counter()
    env = generate(job.env_seed, WorldConfig.from_json(cfg.world))
    names = cfg.planners_for(job.env_seed)
    planners = build_planners(cfg, names)
    cols: dict[str, list] = {c: [] for c in COLUMNS}
    per_planner = dict.fromkeys(names, 0.0)
    for s in range(cfg.sequences):
        start, tasks = sequence_setup(cfg, env, s)
        cache: dict = {}
        for name in names:
            prep_rng = sequence_streams(cfg, job.env_seed, s)[2]
            run = run_sequence(env, planners[name], start, tasks, prep_rng, cache)
            prep_cost = run.preparation.cost if run.preparation is not None else 0
            for i, (task, d, sec) in enumerate(zip(tasks, run.decisions, run.seconds, strict=True)):
                cols["env"].append(job.env_seed)
                cols["sequence"].append(s)
                cols["index"].append(i)
                cols["planner"].append(name)
                cols["task"].append(str(task))
                cols["cost"].append(d.cost)
                cols["prep_cost"].append(prep_cost if i == 0 else 0)
                cols["seconds"].append(sec)
                cols["prep_seconds"].append(run.prep_seconds if i == 0 else 0.0)
                cols["candidates"].append(int(d.stats.get("candidates", 1)))
                cols["deviated"].append(bool(d.stats.get("chosen", 0)))
            per_planner[name] += sum(run.seconds) + run.prep_seconds
    types = {
        "env": pa.int32(),
        "sequence": pa.int32(),
        "index": pa.int16(),
        "planner": pa.string(),
        "task": pa.string(),
        "cost": pa.int64(),
        "prep_cost": pa.int64(),
        "seconds": pa.float64(),
        "prep_seconds": pa.float64(),
        "candidates": pa.int32(),
        "deviated": pa.bool_(),
    }
    table = pa.table({c: pa.array(cols[c], type=types[c]) for c in COLUMNS})
    table = table.replace_schema_metadata({META_KEY: cfg.fingerprint().encode()})
    path = shard_path(job.folder, job.env_seed)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    return {
        "env": job.env_seed,
        "rows": table.num_rows,
        "seconds": time.perf_counter() - t0,
        "planner_seconds": per_planner,
    }


# -- the run folder ---------------------------------------------------------------------------
def config_document(cfg: ExperimentConfig) -> dict[str, Any]:
    from antplan.experiments.datagen import git_revision

    return {
        "schema": CONFIG_SCHEMA,
        "version": 1,
        "antplan": __version__,
        "git": git_revision(),
        "fingerprint": cfg.fingerprint(),
        "config": cfg.to_json(),
    }


def load_config(folder: str | Path) -> ExperimentConfig:
    """The :class:`ExperimentConfig` saved in a results folder."""
    path = Path(folder) / CONFIG
    doc = read_json(path)
    if not isinstance(doc, dict) or doc.get("schema") != CONFIG_SCHEMA:
        raise AntplanError(f"{path}: not an antplan evaluation config (schema {CONFIG_SCHEMA})")
    try:
        return ExperimentConfig.from_json(doc["config"])
    except (KeyError, TypeError) as exc:
        raise AntplanError(f"{path}: bad field 'config' ({exc})") from None


def prepare_folder(folder: Path, cfg: ExperimentConfig, force: bool = False) -> list[int]:
    """Write/check ``config.json``; return the environment seeds still to evaluate."""
    import pyarrow.parquet as pq

    path = folder / CONFIG
    if path.exists() and not force:
        old = load_config(folder)
        if old.fingerprint() != cfg.fingerprint():
            diff = [k for k, v in old.to_json().items() if k != "model" and cfg.to_json()[k] != v]
            raise AntplanError(
                f"{path}: made by another configuration (differs in {', '.join(diff)}); "
                "use another -o folder, or --force to start over"
            )
    try:
        (folder / SHARDS).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AntplanError(f"-o {folder}: cannot write here ({exc.strerror or exc})") from None
    todo = []
    for seed in cfg.seeds:
        shard = shard_path(folder, seed)
        if not shard.exists():
            todo.append(seed)
            continue
        try:
            meta = pq.read_schema(shard).metadata or {}
        except Exception as exc:  # noqa: BLE001 - an unreadable shard is redone
            raise AntplanError(f"{shard}: unreadable ({exc}); delete it and re-run") from None
        if meta.get(META_KEY) != cfg.fingerprint().encode():
            if not force:
                raise AntplanError(f"{shard}: made by another configuration; use --force")
            todo.append(seed)
    write_json_atomic(path, config_document(cfg))
    return todo


def load_rows(folder: str | Path) -> dict[str, np.ndarray]:
    """All rows of a results folder as numpy columns (planner and task as object arrays)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = sorted((Path(folder) / SHARDS).glob("env-*.parquet"))
    if not files:
        raise AntplanError(f"{folder}: no result shards under {SHARDS}/ (run antplan evaluate)")
    table = pa.concat_tables([pq.read_table(f) for f in files])
    out = {}
    for c in COLUMNS:
        col = table.column(c)
        if c in ("planner", "task"):
            out[c] = np.array(col.to_pylist(), dtype=object)
        else:
            out[c] = col.to_numpy(zero_copy_only=False)
    return out
