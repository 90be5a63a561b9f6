"""The paper's evaluation (section VII): task sequences solved by each policy, paired.

For every environment seed, ``sequences`` task sequences of ``length`` tasks; every policy sees
the same environments, start states (a random placement, robot at the start) and task sequences,
all drawn from streams seeded by ``(seed, env seed, sequence index)``. One row per executed task
is written to ``OUT/shards/env-<seed:06d>.parquet`` (one shard per environment, atomically);
``OUT/config.json`` holds the :class:`ExperimentConfig`. A re-run skips finished shards and
refuses a folder made with another configuration. Every shard is certified by its writer (a
``.sha256`` record beside it, :func:`antplan.anticipation.labels.write_certified`); a re-run redoes
a damaged or uncertified shard, and :func:`load_rows` reads exactly the shards of the folder's
configuration, verified. :func:`run_evaluation` is the whole stage.

Row columns: ``env`` (int32), ``sequence`` (int32), ``index`` (int16, 0-based task index),
``planner`` (string: the policy), ``task`` (string), ``cost`` (int64, the executed plan's cost),
``prep_cost`` (int64: the preparation cost of the sequence on its first row, else 0; not charged
to ``cost``), ``seconds`` (float64: wall time of the decision), ``prep_seconds`` (float64, first
row only), ``candidates`` (int32: |G_tau| for A.P. policies, 1 for myopic), ``deviated`` (bool:
the A.P. policy chose another state than the myopic plan's end state).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from antplan import __version__
from antplan.anticipation.cost import MIXES, draw_sequence
from antplan.anticipation.labels import verify_shard, write_certified
from antplan.anticipation.planners import (
    ACCEPT_RULES,
    ALL_POLICIES,
    LEARNED,
    MAX_CANDIDATES,
    ORACLES,
    candidate_generator,
    parse_policy,
)
from antplan.anticipation.prepare import METHODS as PREP_METHODS
from antplan.core.candidates import ALG1, GeneratorError
from antplan.core.domain import Env, State, Task
from antplan.core.errors import AntplanError, first_line, plural
from antplan.core.io import SHARDS, Fields, read_json, shard_path, write_json_atomic
from antplan.domains import DEFAULT_DOMAIN, get_domain
from antplan.experiments.execution import (
    ConfigError,
    FolderConflict,
    Progress,
    check_workers,
    local_workers,
    run_stage,
)
from antplan.planning.simulate import simulate, validate

log = logging.getLogger(__name__)

CONFIG = "config.json"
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
_JSON_KEYS = {"policies": "planners"}
"""Fields whose JSON key is older than their name (config.json and fingerprints keep it)."""
_NONE = type(None)
#: JSON kind of every ExperimentConfig field, checked when a config.json is read back.
_JSON_KINDS: dict[str, type | tuple[type, ...]] = {
    "envs": list,
    "sequences": int,
    "length": int,
    "policies": list,
    "model": (str, _NONE),
    "model_sha256": (str, _NONE),
    "seed": int,
    "oracle_envs": (int, _NONE),
    "prep_iterations": int,
    "max_candidates": int,
    "backend": str,
    "world": (dict, _NONE),
    "domain": str,
    "candidates": str,
    "horizon": int,
    "horizon_samples": int,
    "task_mix": str,
    "prep_method": str,
    "ap_weight": (int, float),
    "accept": str,
}
_DEFAULTS_LEFT_OUT = {
    "domain": DEFAULT_DOMAIN,
    "candidates": ALG1,
    "horizon": 1,
    "horizon_samples": 64,
    "task_mix": "ptau",
    "prep_method": "hill-climb",
    "ap_weight": 1.0,
    "accept": "all",
}
"""Fields left out of :meth:`ExperimentConfig.to_json` at these values (older folders stay
byte-identical and resumable)."""


@dataclass(frozen=True)
class ExperimentConfig:
    """Everything that determines an evaluation's rows (except the timings).

    ``domain`` is left out of :meth:`to_json` (so of ``config.json`` and the fingerprint) while
    it is the default (``blockworld``): folders made before domains existed stay resumable and
    byte-identical; so are ``candidates``, ``horizon`` and ``horizon_samples`` at their
    defaults (``alg1``, 1, 64). ``policies`` is written under its old JSON key ``planners``.
    """

    envs: tuple[int, int] = (20000, 20032)
    """Environment seeds ``[start, stop)`` (evaluation seeds are 20000+)."""
    sequences: int = 100
    """Task sequences per environment (the paper: 100)."""
    length: int = 10
    """Tasks per sequence (the paper: 10)."""
    policies: tuple[str, ...] = ("myopic", "ap", "prep-myopic", "prep-ap", "oracle-ap")
    """Sequence policies to run, from ``antplan.anticipation.planners.POLICY_NAMES``."""
    model: str | None = None
    """Path of the estimator checkpoint (needed by ap, prep-myopic and prep-ap)."""
    model_sha256: str | None = None
    """SHA-256 of the checkpoint file: a different model makes a different experiment."""
    seed: int = 0
    """Experiment seed, mixed with (env seed, sequence index) into every random stream."""
    oracle_envs: int | None = None
    """Run the oracle policies on the first K environments only (None: on all)."""
    prep_iterations: int = 200
    """Hill-climbing rounds of preparation (the paper: 200)."""
    max_candidates: int = MAX_CANDIDATES
    """Cap on alternate goal states per decision."""
    backend: str = "native"
    """Planner backend of every policy (blockworld: ``native``, ``python`` or ``fd``, all exact;
    the restaurant's ``weighted`` is satisficing, for the protocol comparison)."""
    world: dict | None = None
    """World configuration JSON of the environments (None: the domain's default)."""
    domain: str = DEFAULT_DOMAIN
    """The registered domain of the environments."""
    candidates: str = ALG1
    """Candidate generator of the A.P. policies (``alg1``; the blockworld adds ``wide:K`` and
    ``clear:K``): :func:`~antplan.anticipation.planners.candidate_generator` spells it."""
    horizon: int = 1
    """Tasks ahead that ``oracle-h`` scores (:mod:`antplan.anticipation.horizon`)."""
    horizon_samples: int = 64
    """Monte Carlo task sequences per ``oracle-h`` decision (H > 1)."""
    task_mix: str = "ptau"
    """How a sequence's tasks are drawn: ``ptau`` (i.i.d. from P(tau), the paper's) or
    ``family`` (the domain's fixed family mix per sequence, shuffled: the restaurant follow-up's
    20 service, 3 solid, 5 cleaning, 3 clear, 9 organising per 40 tasks)."""
    prep_method: str = "hill-climb"
    """Preparation of the prep policies: ``hill-climb`` (the paper's, ``prep_iterations``
    rounds) or ``anneal`` (the restaurant follow-up's simulated annealing, ``prep_iterations``
    steps; it needs the domain's ``relocate``)."""
    ap_weight: float = 1.0
    """w of every A.P. policy's choice, argmin of plan cost + w V (the paper: 1; the restaurant
    follow-up: 5); a policy named ``NAME@wW`` uses W instead."""
    accept: str = "all"
    """Which candidates the A.P. policies may choose: ``all`` (Alg. 1) or ``below-myopic``
    (only those whose V is below the myopic end state's: the restaurant follow-up's rule)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "envs", tuple(int(x) for x in self.envs))
        object.__setattr__(self, "policies", tuple(self.policies))
        if self.world is None:
            default = get_domain(self.domain).default_config().to_json()
            object.__setattr__(self, "world", default)
        lo, hi = self.envs
        if not 0 <= lo < hi:
            raise ConfigError("envs", f"{lo}:{hi}", "expected 0 <= START < STOP")
        for name in ("sequences", "length"):
            if getattr(self, name) < 1:
                raise ConfigError(name, getattr(self, name), "expected a positive number")
        for name in ("prep_iterations", "oracle_envs"):
            if (getattr(self, name) or 0) < 0:
                raise ConfigError(name, getattr(self, name), "expected a non-negative number")
        self._check_beyond_alg1()
        if self.prep_method not in PREP_METHODS:
            known = ", ".join(PREP_METHODS)
            raise ConfigError("prep_method", self.prep_method, f"expected one of {known}")
        w = self.ap_weight
        if isinstance(w, bool) or not isinstance(w, int | float) or not 0 < w < 1e6:
            raise ConfigError("ap_weight", w, "expected a number above 0 (at most 1e6)")
        object.__setattr__(self, "ap_weight", float(w))  # 5 and 5.0: one experiment
        if self.task_mix not in MIXES:
            raise ConfigError("task_mix", self.task_mix, f"expected one of {', '.join(MIXES)}")
        if self.task_mix != "ptau":  # draw_sequence's own check, before any work starts
            try:
                draw_sequence(self.generate(lo), np.random.default_rng(0), 1, self.task_mix)
            except AntplanError as exc:
                raise ConfigError("task_mix", self.task_mix, str(exc)) from None
        listed = ",".join(self.policies)
        unknown = [p for p in self.policies if not _known_policy(p)]
        if unknown or not self.policies or len(set(self.policies)) != len(self.policies):
            problem = f"expected distinct names from {', '.join(ALL_POLICIES)} (or NAME@wW)"
            raise ConfigError("policies", listed, problem)
        if self.accept not in ACCEPT_RULES:
            known = ", ".join(ACCEPT_RULES)
            raise ConfigError("accept", self.accept, f"expected one of {known}")
        if self.needs_model and not self.model:
            learned = f"{', '.join(LEARNED[:-1])} and {LEARNED[-1]}"
            raise ConfigError("model", "", f"needed by {learned} (policies {listed})")

    def _check_beyond_alg1(self) -> None:
        """The candidate generator (spelt canonically) and the horizon options."""
        from antplan.anticipation.horizon import check_horizon

        try:
            canonical = candidate_generator(self.domain, self.candidates)
        except GeneratorError as exc:
            raise ConfigError("candidates", exc.text, exc.problem) from None
        object.__setattr__(self, "candidates", canonical)
        try:
            check_horizon(self.horizon, self.horizon_samples)
        except AntplanError as exc:
            raise ConfigError("horizon", "", str(exc)) from None  # names horizon or samples

    @property
    def needs_model(self) -> bool:
        return any(parse_policy(p)[0] in LEARNED for p in self.policies)

    @property
    def seeds(self) -> range:
        return range(*self.envs)

    def runs_oracles(self, env_seed: int) -> bool:
        return self.oracle_envs is None or env_seed - self.envs[0] < self.oracle_envs

    def policies_for(self, env_seed: int) -> tuple[str, ...]:
        """The policies that run on environment ``env_seed``."""
        return tuple(
            p
            for p in self.policies
            if parse_policy(p)[0] not in ORACLES or self.runs_oracles(env_seed)
        )

    def to_json(self) -> dict[str, Any]:
        data = {_JSON_KEYS.get(k, k): v for k, v in asdict(self).items()}
        data["envs"], data["planners"] = list(self.envs), list(self.policies)
        for key, default in _DEFAULTS_LEFT_OUT.items():
            if data[key] == default:
                del data[key]
        return data

    @classmethod
    def from_json(cls, data: dict) -> ExperimentConfig:
        if not isinstance(data, dict):
            raise AntplanError(f"{CONFIG}: field 'config' must be an object")
        names = {_JSON_KEYS.get(f.name, f.name): f.name for f in fields(cls)}
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise AntplanError(f"{CONFIG}: field 'config' has unknown fields {unknown}")
        f = Fields(data, "config")
        for key in data:
            f.get(key, _JSON_KINDS[names[key]])
        for key in ("envs", "planners"):
            items = data.get(key, [])
            want = int if key == "envs" else str
            if not all(isinstance(x, want) and not isinstance(x, bool) for x in items) or (
                key == "envs" and len(items) != 2
            ):
                what = "[START, STOP] integers" if key == "envs" else "a list of policy names"
                raise AntplanError(f"field 'config.{key}': expected {what}")
        return cls(**{names[k]: v for k, v in data.items()})

    def fingerprint(self) -> str:
        """Hash of everything that determines the rows (the model path itself excluded)."""
        data = self.to_json()
        data.pop("model")
        return hashlib.sha256(repr(sorted(data.items())).encode()).hexdigest()[:16]

    def generate(self, env_seed: int) -> Env:
        """The environment of ``env_seed`` under this configuration's domain and world."""
        domain = get_domain(self.domain)
        return domain.generate(env_seed, domain.config_from_json(self.world))


def _known_policy(name: str) -> bool:
    try:
        parse_policy(name)
    except AntplanError:
        return False
    return True


# -- seeds ------------------------------------------------------------------------------------
def sequence_streams(cfg: ExperimentConfig, env_seed: int, sequence: int):
    """(start-state, task, preparation) generators of one sequence (the same for all policies)."""
    ss = np.random.SeedSequence([int(cfg.seed), int(env_seed), int(sequence), _TAG])
    return tuple(np.random.default_rng(s) for s in ss.spawn(3))


def sequence_setup(cfg: ExperimentConfig, env: Env, sequence: int) -> tuple[State, list[Task]]:
    """The start state (random placement, robot at start) and the task sequence."""
    r_state, r_tasks, _ = sequence_streams(cfg, env.seed, sequence)
    start = env.random_state(r_state)
    picks = draw_sequence(env, r_tasks, cfg.length, cfg.task_mix)
    return start, [env.tasks[int(k)][0] for k in picks]


# -- running policies -------------------------------------------------------------------------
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


def build_policies(cfg: ExperimentConfig, names: tuple[str, ...]) -> dict[str, Any]:
    """The policies ``names`` on the configured backend (the estimator loaded if needed)."""
    from antplan.anticipation.planners import make_planner
    from antplan.planning import get_planner

    backend = get_planner(cfg.backend, domain=cfg.domain)
    est = load_estimator(cfg.model) if any(parse_policy(n)[0] in LEARNED for n in names) else None
    opts = {
        "prep_iterations": cfg.prep_iterations,
        "max_candidates": cfg.max_candidates,
        "generator": cfg.candidates,
        "horizon": cfg.horizon,
        "horizon_samples": cfg.horizon_samples,
        "prep_method": cfg.prep_method,
        "ap_weight": cfg.ap_weight,
        "accept": cfg.accept,
    }
    return {n: make_planner(n, est, backend, **opts) for n in names}


@dataclass
class SequenceRun:
    """One policy on one sequence: the preparation (or None) and each task's decision."""

    start: State
    tasks: list[Task]
    preparation: Any
    prep_seconds: float
    decisions: list
    seconds: list[float]


def _prepare(env: Env, policy, start: State, prep_rng, prep_cache: dict | None):
    """The policy's preparation from ``start`` and its seconds, shared through ``prep_cache``
    by policies with the same ``prep_key`` (they would compute the same one)."""
    key = getattr(policy, "prep_key", policy.name)
    if prep_cache is not None and key in prep_cache:
        return prep_cache[key]
    t0 = time.perf_counter()
    prep = policy.prepare(env, start, prep_rng)
    prep_s = time.perf_counter() - t0
    validate_trace(env, start, prep.actions, prep.state, prep.cost)
    if prep_cache is not None:
        prep_cache[key] = (prep, prep_s)
    return prep, prep_s


def run_sequence(
    env: Env,
    policy,
    start: State,
    tasks: list[Task],
    prep_rng,
    prep_cache: dict | None = None,
    sequence: int | None = None,
) -> SequenceRun:
    """Prepare (if the policy does), then solve the tasks in order, validating every plan; an
    error names the environment, ``sequence`` (its index, when given), policy and task."""
    at = f"environment {env.seed}" + (f", sequence {sequence}" if sequence is not None else "")
    state, prep, prep_s = start, None, 0.0
    if policy.prepare is not None:
        prep, prep_s = _prepare(env, policy, start, prep_rng, prep_cache)
        state = prep.state
    decisions, seconds = [], []
    for index, task in enumerate(tasks):
        t0 = time.perf_counter()
        try:
            d = policy(env, state, task)
        except AntplanError as exc:  # name the decision: which map, policy and task failed
            msg = f"{at}: policy {policy.name}, task index {index} ({task}): {exc}"
            raise AntplanError(msg) from None
        seconds.append(time.perf_counter() - t0)
        trace = validate(env, state, d.actions, task.goal())
        if trace.cost != d.cost or trace.end != d.end_state:
            raise AntplanError(
                f"{at}: policy {policy.name} reported cost {d.cost}, its plan costs {trace.cost}"
            )
        decisions.append(d)
        state = env.settle(d.end_state)  # what happens between tasks (restaurant: consumption)
    return SequenceRun(start, tasks, prep, prep_s, decisions, seconds)


def validate_trace(env: Env, state: State, actions, end: State, cost: int) -> None:
    """Raise unless ``actions`` lead from ``state`` to ``end`` at ``cost``."""
    trace = simulate(env, state, actions)
    if trace.end != end or trace.cost != cost:
        raise AntplanError(f"environment {env.seed}: preparation plan does not reach its state")


def run_policies(cfg: ExperimentConfig, env: Env, sequence: int, policies: dict[str, Any]):
    """Every policy of ``policies`` (name -> policy) on one sequence: {name: SequenceRun}."""
    start, tasks = sequence_setup(cfg, env, sequence)
    cache: dict = {}
    out = {}
    for name, policy in policies.items():
        prep_rng = sequence_streams(cfg, env.seed, sequence)[2]
        out[name] = run_sequence(env, policy, start, tasks, prep_rng, cache, sequence)
    return out


def replay(cfg: ExperimentConfig, env_seed: int, sequence: int, names: tuple[str, ...]):
    """Re-run ``names`` on one sequence of the experiment (same seeds): (env, {name: run})."""
    env = cfg.generate(env_seed)
    return env, run_policies(cfg, env, sequence, build_policies(cfg, names))


# -- rows and shards ---------------------------------------------------------------------------
def add_rows(cols: dict[str, list], env_seed: int, sequence: int, name: str, run: SequenceRun):
    """Append one row per task of ``run`` to the column lists ``cols``."""
    prep_cost = run.preparation.cost if run.preparation is not None else 0
    for i, (task, d, sec) in enumerate(zip(run.tasks, run.decisions, run.seconds, strict=True)):
        cols["env"].append(env_seed)
        cols["sequence"].append(sequence)
        cols["index"].append(i)
        cols["planner"].append(name)
        cols["task"].append(str(task))
        cols["cost"].append(d.cost)
        cols["prep_cost"].append(prep_cost if i == 0 else 0)
        cols["seconds"].append(sec)
        cols["prep_seconds"].append(run.prep_seconds if i == 0 else 0.0)
        cols["candidates"].append(int(d.stats.get("candidates", 1)))
        cols["deviated"].append(bool(d.stats.get("chosen", 0)))


def rows_table(cols: dict[str, list], fingerprint: str):
    """The rows as a pyarrow table of the documented column types, tagged with ``fingerprint``."""
    import pyarrow as pa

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
    return table.replace_schema_metadata({META_KEY: fingerprint.encode()})


@dataclass(frozen=True)
class EvalJob:
    """One environment's evaluation (picklable: runs in worker processes and on Dask)."""

    folder: str
    env_seed: int
    config: dict
    torch_threads: int | None = None


def _set_torch_threads(n: int | None) -> None:
    if n:
        try:
            import torch

            torch.set_num_threads(n)
        except ImportError:
            pass


def evaluate_shard(job: EvalJob) -> dict[str, Any]:
    """Run every policy on every sequence of one environment; write its shard atomically."""
    import pyarrow.parquet as pq

    _set_torch_threads(job.torch_threads)
    cfg = ExperimentConfig.from_json(job.config)
    t0 = time.perf_counter()
    env = cfg.generate(job.env_seed)
    names = cfg.policies_for(job.env_seed)
    policies = build_policies(cfg, names)
    cols: dict[str, list] = {c: [] for c in COLUMNS}
    per_policy = dict.fromkeys(names, 0.0)
    for s in range(cfg.sequences):
        for name, run in run_policies(cfg, env, s, policies).items():
            add_rows(cols, job.env_seed, s, name, run)
            per_policy[name] += sum(run.seconds) + run.prep_seconds
    table = rows_table(cols, cfg.fingerprint())
    path = shard_path(job.folder, job.env_seed)
    digest = write_certified(path, lambda tmp: pq.write_table(table, tmp, compression="zstd"))
    return {
        "env": job.env_seed,
        "sha256": digest,
        "rows": table.num_rows,
        "seconds": time.perf_counter() - t0,
        "planner_seconds": per_policy,
    }


# -- the run folder ---------------------------------------------------------------------------
def config_document(cfg: ExperimentConfig) -> dict[str, Any]:
    """The ``config.json`` document of a results folder."""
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
    except KeyError:
        raise AntplanError(f"{path}: field 'config' is missing") from None
    except AntplanError as exc:
        raise AntplanError(f"{path}: {exc}") from None


def _check_config(folder: Path, cfg: ExperimentConfig) -> None:
    """Raise :class:`FolderConflict` if ``folder`` was made with another configuration."""
    old = load_config(folder)
    if old.fingerprint() != cfg.fingerprint():
        was, new = old.to_json(), cfg.to_json()  # a field at its default is left out of either
        diff = [k for k in dict.fromkeys([*was, *new]) if k != "model" and was.get(k) != new.get(k)]
        problem = f"{folder / CONFIG}: made by another configuration (differs in {', '.join(diff)})"
        raise FolderConflict(problem, "start over")


def prepare_results_folder(folder: Path, cfg: ExperimentConfig, force: bool = False) -> list[int]:
    """Write/check ``config.json``; return the environment seeds still to evaluate.

    A folder or a (verified) shard of another configuration is a :class:`FolderConflict`
    (with ``force``: redone); a damaged or uncertified shard is redone, with a warning.
    """
    if (folder / CONFIG).exists() and not force:
        _check_config(folder, cfg)
    try:
        (folder / SHARDS).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AntplanError(f"{folder}: cannot write here ({exc.strerror or exc})") from None
    todo = []
    for seed in cfg.seeds:
        shard = shard_path(folder, seed)
        if not shard.exists():
            todo.append(seed)
            continue
        try:
            verify_shard(shard)
            fingerprint = _shard_fingerprint(shard)
        except AntplanError as exc:  # damaged, uncertified or unreadable: ours to redo
            log.warning("%s; running it again", exc)
            todo.append(seed)
            continue
        if fingerprint != cfg.fingerprint():
            if not force:
                raise FolderConflict(
                    f"{shard}: made by another configuration", "replace it", other_folder=False
                )
            todo.append(seed)
    write_json_atomic(folder / CONFIG, config_document(cfg))
    return todo


def _shard_fingerprint(shard: Path) -> str | None:
    """The configuration fingerprint a result shard was tagged with (None: no tag)."""
    import pyarrow.parquet as pq

    try:
        meta = pq.read_schema(shard).metadata or {}
    except Exception as exc:  # noqa: BLE001 - any reader failure: the shard is damaged
        raise AntplanError(f"{shard}: unreadable ({first_line(exc)})") from None
    tag = meta.get(META_KEY)
    return tag.decode(errors="replace") if tag is not None else None


def result_shards(folder: str | Path) -> list[Path]:
    """The shards of the folder's ``config.json`` (one per environment seed), each verified
    against its checksum record and the configuration's fingerprint."""
    folder = Path(folder)
    cfg = load_config(folder)
    paths = [shard_path(folder, seed) for seed in cfg.seeds]
    missing = [p for p in paths if not p.exists()]
    if missing:
        raise AntplanError(
            f"{folder}: {len(missing)} of {len(paths)} result shards missing (first: "
            f"{missing[0].name}); run the evaluation (again) to finish it"
        )
    for p in paths:
        verify_shard(p)
        if _shard_fingerprint(p) != cfg.fingerprint():
            raise AntplanError(f"{p}: made by another configuration than {folder / CONFIG}")
    return paths


def load_rows(folder: str | Path) -> dict[str, np.ndarray]:
    """The rows of a results folder as numpy columns (planner and task as object arrays):
    exactly the verified shards of its configuration (:func:`result_shards`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = result_shards(folder)
    try:
        table = pa.concat_tables([pq.read_table(f) for f in files])
    except Exception as exc:  # noqa: BLE001 - verified bytes that pyarrow still refuses
        raise AntplanError(f"{folder}: unreadable result shards ({first_line(exc)})") from None
    out = {}
    for c in COLUMNS:
        col = table.column(c)
        if c in ("planner", "task"):
            out[c] = np.array(col.to_pylist(), dtype=object)
        else:
            out[c] = col.to_numpy(zero_copy_only=False)
    return out


def check_model(path: str) -> None:
    """Refuse a checkpoint that does not load or whose weights are not all finite (before
    any output is made: such a model would silently rank every state the same)."""
    import torch

    est = load_estimator(path)
    bad = [n for n, w in est.parameters() if not bool(torch.isfinite(w).all())]
    if bad or not np.isfinite(est.target_scale):
        what = f"weights '{bad[0]}'" if bad else "target_scale"
        raise AntplanError(f"{path}: model {what} are not finite (NaN or infinite); retrain it")


class WorldMismatch(AntplanError):
    """The model was trained under another world configuration than the evaluation's.

    ``problem`` names the checkpoint and the first differing field; :meth:`advice` adds the
    remedy with the caller's name for going on anyway (e.g. a command-line flag).
    """

    def __init__(self, problem: str):
        self.problem = problem
        super().__init__(self.advice("force_world=True"))

    def advice(self, force: str) -> str:
        """The message with ``force`` named as the way to evaluate anyway."""
        return f"{self.problem}; use the model's world config, or {force} to evaluate anyway"


def check_model_world(cfg: ExperimentConfig, force: bool = False) -> None:
    """Refuse (:class:`WorldMismatch`) a model whose training data had another world
    configuration than ``cfg.world``; with ``force`` log a warning instead. A checkpoint that
    records no world (made before antplan recorded it) is accepted with a warning."""
    from antplan.learning.checkpoint import load_checkpoint

    ck = load_checkpoint(cfg.model)
    if ck.domain != cfg.domain:
        raise AntplanError(f"{cfg.model}: trained on domain {ck.domain}, evaluating {cfg.domain}")
    if ck.world is None:
        log.warning(
            "%s records no world config (made before antplan recorded it); "
            "not checked against the evaluation's",
            cfg.model,
        )
        return
    domain = get_domain(cfg.domain)
    try:
        trained = domain.config_from_json(ck.world).to_json()
    except AntplanError as exc:
        raise AntplanError(f"{cfg.model}: checkpoint field 'world': {exc}") from None
    wanted = domain.config_from_json(cfg.world).to_json()
    diff = [k for k in sorted({*trained, *wanted}) if trained.get(k) != wanted.get(k)]
    if not diff:
        return
    more = f", and {plural(len(diff) - 1, 'more field')}" if len(diff) > 1 else ""
    problem = (
        f"{cfg.model}: trained on another world config than this evaluation's (field "
        f"'{diff[0]}': model {json.dumps(trained.get(diff[0]))}, evaluation "
        f"{json.dumps(wanted.get(diff[0]))}{more})"
    )
    if not force:
        raise WorldMismatch(problem)
    log.warning("%s; evaluating anyway, as forced", problem)


# -- the stage --------------------------------------------------------------------------------
@dataclass(frozen=True)
class EvaluationSummary:
    """What :func:`run_evaluation` did: environments run, rows, wall and per-policy time."""

    folder: Path
    environments: int
    rows: int
    wall: float
    planner_seconds: dict[str, float]

    def __str__(self) -> str:
        per = ", ".join(f"{k} {v:.1f} s" for k, v in self.planner_seconds.items())
        return (
            f"{plural(self.environments, 'environment')}, {self.rows:,} task executions in "
            f"{self.wall:.1f} s (worker time per planner: {per or 'none'}); "
            f"results in {self.folder}"
        )


def run_evaluation(
    cfg: ExperimentConfig,
    folder: str | os.PathLike,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: Progress | None = None,
    scheduler_timeout: float | None = None,
    force_world: bool = False,
) -> EvaluationSummary:
    """Evaluate ``cfg`` into ``folder`` (resumable: finished environments are skipped).

    ``workers`` local processes or the Dask ``scheduler`` (waiting at most
    ``scheduler_timeout`` s for a worker); ``progress`` hears of every
    environment (stage ``evaluate``). Messages go to the ``antplan.experiments.evaluate`` logger.
    ``force`` redoes a folder made by another configuration; ``force_world`` evaluates a model
    trained under another world configuration (:func:`check_model_world`) instead of refusing.
    """
    folder = Path(folder)
    check_workers(workers)
    if cfg.needs_model:
        check_model(cfg.model)
        check_model_world(cfg, force=force_world)
    todo = prepare_results_folder(folder, cfg, force=force)
    n_workers = 1 if scheduler else local_workers(workers, len(todo))
    log.info(
        "%s x %d sequences x %d tasks, planners %s; %d done, %d to run on %s",
        plural(len(cfg.seeds), "environment"),
        cfg.sequences,
        cfg.length,
        ",".join(cfg.policies),
        len(cfg.seeds) - len(todo),
        len(todo),
        f"scheduler {scheduler}" if scheduler else plural(n_workers, "local worker"),
    )
    threads = 1 if (scheduler or n_workers > 1) else None
    jobs = [EvalJob(str(folder.resolve()), s, cfg.to_json(), threads) for s in todo]
    t0 = time.perf_counter()
    results = run_stage(
        "evaluate", evaluate_shard, jobs, n_workers, scheduler, progress, scheduler_timeout
    )
    totals: dict[str, float] = {}
    for result in results:
        for k, v in result["planner_seconds"].items():
            totals[k] = totals.get(k, 0.0) + v
    wall = time.perf_counter() - t0
    return EvaluationSummary(folder, len(jobs), sum(r["rows"] for r in results), wall, totals)
