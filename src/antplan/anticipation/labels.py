"""Labelled data sets of anticipatory costs: one Parquet shard per environment (paper V-B).

A data set folder holds ``manifest.json`` and ``shards/env-<seed:06d>.parquet``
(:func:`antplan.core.io.shard_path`). A shard has one row per state with the columns

``state`` (int32, 0..N-1), then the env's state columns
(:meth:`~antplan.core.domain.Env.state_columns`; in the blockworld ``blocks``, list<int16>: the
location index of every block in ``env.blocks`` order, -1 while held, and ``robot``, int16: the
place index), then ``v_ap`` (float64: the anticipatory cost V_AP(s) of Eq. 3) and ``task_costs``
(list<int64>: V*_tau(s) in ``env.tasks`` order).

The environment's compact JSON is stored in the Parquet schema metadata under ``antplan.env``
(read back through :func:`antplan.domains.env_from_json`, which recognises its domain), its seed
under ``antplan.seed`` and the configuration that produced the shard under ``antplan.labels``.
Files are written deterministically (fixed row groups, zstd, no timestamps, sorted metadata)
and atomically, so the same inputs give the same bytes.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from antplan.core.domain import Column, Env, State
from antplan.core.errors import AntplanError, first_line
from antplan.core.io import SHARDS, atomic_path, read_json
from antplan.core.io import shard_path as shard_path  # re-export: tests/learning still use it
from antplan.domains import env_from_json

FORMAT_VERSION = 1
"""Version of the shard layout; bump when columns or metadata change meaning."""
MANIFEST = "manifest.json"
MANIFEST_SCHEMA = "antplan.dataset"
ROW_GROUP_SIZE = 4096
KEY_ENV, KEY_SEED, KEY_LABELS = b"antplan.env", b"antplan.seed", b"antplan.labels"
_SHARD_NAME = re.compile(r"^env-(\d{6,})\.parquet$")


@dataclass
class EnvLabels:
    """One environment's labelled states: ``v_ap[i]`` = V_AP(states[i]) = task_costs[i] @ P."""

    env: Env
    states: list[State]
    v_ap: np.ndarray
    task_costs: np.ndarray

    @property
    def seed(self) -> int:
        return self.env.seed

    def __len__(self) -> int:
        return len(self.states)


def columns(env: Env) -> tuple[str, ...]:
    """The column names of a shard of ``env``, in file order."""
    return ("state", *(c.name for c in env.state_columns()), "v_ap", "task_costs")


def _dumps(obj: Any) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()


def _arrow_type(column: Column):
    import pyarrow as pa

    if column.kind == "int16":
        return pa.int16()
    if column.kind == "list<int16>":
        return pa.list_(pa.int16())
    raise AntplanError(
        f"state column '{column.name}': kind '{column.kind}', expected int16 or list<int16>"
    )


def _schema(env: Env, metadata: dict[bytes, bytes]):
    import pyarrow as pa

    return pa.schema(
        [
            pa.field("state", pa.int32(), nullable=False),
            *(pa.field(c.name, _arrow_type(c), nullable=False) for c in env.state_columns()),
            pa.field("v_ap", pa.float64(), nullable=False),
            pa.field("task_costs", pa.list_(pa.int64()), nullable=False),
        ],
        metadata=dict(sorted(metadata.items())),
    )


def _list_array(values: np.ndarray, n: int, width: int):
    """A list Arrow array: ``n`` rows of ``width`` entries from ``values`` (n, width)."""
    import pyarrow as pa

    offsets = pa.array(np.arange(0, n * width + 1, width, dtype=np.int32))
    return pa.ListArray.from_arrays(offsets, pa.array(values.ravel()))


def _state_arrays(path, env: Env, states: Sequence[State]) -> list:
    """The Arrow arrays of the env's state columns, each checked for its shape."""
    import pyarrow as pa

    n = len(states)
    encoded = env.encode_states(states)
    out = []
    for c in env.state_columns():
        values = np.asarray(encoded.get(c.name))
        want = (n,) if c.kind == "int16" else (n, c.width)
        if values.shape != want:
            raise AntplanError(
                f"{path}: state column '{c.name}' has shape {values.shape}, expected {want}"
            )
        out.append(pa.array(values) if c.kind == "int16" else _list_array(values, n, c.width))
    return out


def write_shard(
    path: str | os.PathLike,
    env: Env,
    states: Sequence[State],
    task_costs: np.ndarray,
    meta: dict[str, Any] | None = None,
) -> None:
    """Write the shard of ``env`` atomically; V_AP is computed here as ``task_costs @ P`` (Eq. 3).

    ``task_costs`` is (len(states), len(env.tasks)). ``meta`` (JSON-serialisable) is the
    configuration that produced the labels; it is stored under ``antplan.labels`` so that a
    re-run can recognise a shard of another configuration.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    from antplan.anticipation.cost import expected_cost

    costs = np.asarray(task_costs)
    n, n_tasks = len(states), len(env.tasks)
    if costs.shape != (n, n_tasks):
        raise AntplanError(
            f"{path}: task_costs has shape {costs.shape}, expected ({n}, {n_tasks}) (states, tasks)"
        )
    if (costs < 0).any():
        raise AntplanError(
            f"{path}: negative task cost (unsolvable task?) in environment {env.seed}"
        )
    costs = costs.astype(np.int64)
    metadata = {
        KEY_ENV: _dumps(env.to_json()),
        KEY_SEED: str(int(env.seed)).encode(),
        KEY_LABELS: _dumps({"format": FORMAT_VERSION, **(meta or {})}),
    }
    table = pa.Table.from_arrays(
        [
            pa.array(np.arange(n, dtype=np.int32)),
            *_state_arrays(path, env, states),
            pa.array(expected_cost(env, costs)),
            _list_array(costs, n, n_tasks),
        ],
        schema=_schema(env, metadata),
    )
    with atomic_path(path) as tmp:
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; data sets are shared (e.g. Dask workers)
        pq.write_table(
            table,
            tmp,
            row_group_size=ROW_GROUP_SIZE,
            compression="zstd",
            compression_level=3,
            use_dictionary=False,
            write_statistics=False,
            store_schema=True,
        )


def shard_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The shard's ``antplan.labels`` configuration plus ``seed``, read without the data."""
    import pyarrow.parquet as pq

    try:
        meta = pq.read_schema(path).metadata or {}
    except FileNotFoundError:
        raise AntplanError(f"{path}: no such shard") from None
    except Exception as exc:  # pyarrow raises ArrowInvalid/OSError for damaged files
        raise AntplanError(f"{path}: not a readable Parquet shard ({first_line(exc)})") from None
    if KEY_LABELS not in meta or KEY_SEED not in meta or KEY_ENV not in meta:
        raise AntplanError(f"{path}: not an antplan shard (no antplan.* schema metadata)")
    try:
        labels = json.loads(meta[KEY_LABELS])
        seed = int(meta[KEY_SEED])
    except ValueError:
        raise AntplanError(f"{path}: damaged antplan.labels/antplan.seed metadata") from None
    return {**labels, "seed": seed}


def read_shard_env_json(path: str | os.PathLike) -> dict[str, Any]:
    """The environment JSON stored in a shard's metadata (without reading the rows)."""
    import pyarrow.parquet as pq

    shard_metadata(path)
    return json.loads(pq.read_schema(path).metadata[KEY_ENV])


def _read_table(path: Path):
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path)
    except FileNotFoundError:
        raise AntplanError(f"{path}: no such shard") from None
    except Exception as exc:
        raise AntplanError(f"{path}: not a readable Parquet shard ({first_line(exc)})") from None


def _table_env(table, path: Path) -> Env:
    """The env of a shard's ``antplan.env`` metadata, checked against ``antplan.seed``."""
    meta = table.schema.metadata or {}
    if KEY_ENV not in meta:
        raise AntplanError(f"{path}: not an antplan shard (no antplan.env schema metadata)")
    try:
        env = env_from_json(json.loads(meta[KEY_ENV]))
    except (AntplanError, ValueError) as exc:
        raise AntplanError(f"{path}: antplan.env metadata: {exc}") from None
    if KEY_SEED in meta and int(meta[KEY_SEED]) != env.seed:
        raise AntplanError(
            f"{path}: antplan.seed {int(meta[KEY_SEED])} != environment seed {env.seed}"
        )
    return env


def read_shard(path: str | os.PathLike) -> EnvLabels:
    """Read a shard back: the environment, its states and labels, without planning again."""
    path = Path(path)
    table = _read_table(path)
    env = _table_env(table, path)
    want = columns(env)
    missing = [c for c in want if c not in table.column_names]
    if missing:
        raise AntplanError(f"{path}: missing column '{missing[0]}' (expected {', '.join(want)})")
    n = table.num_rows
    order = table.column("state").to_numpy()
    if not np.array_equal(order, np.arange(n)):
        raise AntplanError(f"{path}: column 'state' must be 0..{n - 1} in order")
    state_columns = {
        c.name: (
            table.column(c.name).to_numpy()
            if c.kind == "int16"
            else _fixed_lists(table, c.name, c.width, path)
        )
        for c in env.state_columns()
    }
    try:
        states = env.decode_states(state_columns)
    except AntplanError as exc:
        raise AntplanError(f"{path}: {exc}") from None
    costs = _fixed_lists(table, "task_costs", len(env.tasks), path).astype(np.int64)
    v_ap = table.column("v_ap").to_numpy().astype(np.float64)
    return EnvLabels(env=env, states=states, v_ap=v_ap, task_costs=costs)


def _fixed_lists(table, column: str, width: int, path: Path) -> np.ndarray:
    col = table.column(column).combine_chunks()
    lengths = col.value_lengths().to_numpy(zero_copy_only=False)
    if len(lengths) and not (lengths == width).all():
        raise AntplanError(f"{path}: column '{column}': every row must have {width} entries")
    return col.flatten().to_numpy().reshape(len(col), width)


def load_dataset(folder: str | os.PathLike) -> list[EnvLabels]:
    """Every shard of a data set folder, read in full and sorted by seed.

    With a ``manifest.json`` exactly the shards it lists are read, sorted by the manifest's
    ``seed`` fields (a listed file that is missing is an error; other files are ignored).
    Without one, every ``shards/env-<seed>.parquet`` (six or more digits) is, sorted by the
    seed in its name; none at all is an error.
    """
    return [read_shard(p) for p in dataset_shards(folder)]


def dataset_shards(folder: str | os.PathLike) -> list[Path]:
    """Paths of a data set's shards, sorted by seed (see :func:`load_dataset`)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise AntplanError(f"{folder}: no such data set folder")
    manifest = folder / MANIFEST
    if manifest.exists():
        data = read_manifest(folder)
        paths = [folder / s["file"] for s in data["shards"]]
        for p in paths:
            if not p.is_file():
                raise AntplanError(f"{manifest}: lists shard {p}, which does not exist")
        seeds = [int(s["seed"]) for s in data["shards"]]
        return [p for _, p in sorted(zip(seeds, paths, strict=True))]
    found = []
    for p in (folder / SHARDS).glob("env-*.parquet"):
        m = _SHARD_NAME.match(p.name)
        if m:
            found.append((int(m.group(1)), p))
    if not found:
        raise AntplanError(f"{folder}: no manifest.json and no shards/env-*.parquet")
    return [p for _, p in sorted(found)]


def read_manifest(folder: str | os.PathLike) -> dict[str, Any]:
    """The data set's manifest, checked for its schema and shard list."""
    path = Path(folder) / MANIFEST
    data = read_json(path)
    if not isinstance(data, dict) or data.get("schema") != MANIFEST_SCHEMA:
        raise AntplanError(f"{path}: field 'schema': expected '{MANIFEST_SCHEMA}'")
    shards = data.get("shards")
    if not isinstance(shards, list) or not all(
        isinstance(s, dict) and isinstance(s.get("file"), str) and isinstance(s.get("seed"), int)
        for s in shards
    ):
        raise AntplanError(f"{path}: field 'shards': expected a list of {{'seed', 'file', ...}}")
    return data
