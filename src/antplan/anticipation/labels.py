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

Integrity. Whoever writes a shard certifies it: beside ``env-<seed>.parquet`` goes
``env-<seed>.parquet.sha256`` (``sha256sum`` format, so ``sha256sum -c`` checks it too), written
after the shard. Every read verifies the shard's bytes against the data set manifest's
``sha256`` when it lists the shard, else against that record; a shard with neither (left by an
interrupted run) or with other bytes is refused by name (:class:`DamagedShard`).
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
from antplan.core.io import SHARDS, atomic_path, file_sha256, read_json, write_text_atomic
from antplan.core.io import shard_path as shard_path  # re-export: tests/learning still use it
from antplan.domains import env_from_json

FORMAT_VERSION = 1
"""Version of the shard layout; bump when columns or metadata change meaning."""
MANIFEST = "manifest.json"
MANIFEST_SCHEMA = "antplan.dataset"
ROW_GROUP_SIZE = 4096
KEY_ENV, KEY_SEED, KEY_LABELS = b"antplan.env", b"antplan.seed", b"antplan.labels"
_SHARD_NAME = re.compile(r"^env-(\d{6,})\.parquet$")


CHECKSUM_SUFFIX = ".sha256"


class DamagedShard(AntplanError):
    """A shard whose bytes differ from its checksum record, or that has no record at all."""


def checksum_path(path: str | os.PathLike) -> Path:
    """``.../env-000007.parquet`` -> ``.../env-000007.parquet.sha256``: the shard's record."""
    path = Path(path)
    return path.with_name(path.name + CHECKSUM_SUFFIX)


def recorded_sha256(path: str | os.PathLike) -> str | None:
    """The SHA-256 the shard's checksum record holds, or None without a (well-formed) record."""
    try:
        text = checksum_path(path).read_text(encoding="ascii")
    except (OSError, UnicodeDecodeError):
        return None
    m = re.fullmatch(r"([0-9a-f]{64})  (\S+)\n", text)
    return m.group(1) if m and m.group(2) == Path(path).name else None


def certify(path: str | os.PathLike, sha256: str | None = None) -> str:
    """Write the checksum record of the shard at ``path`` (``sha256``: of the bytes the caller
    wrote, else hashed now); return the digest. Only the writer of a shard calls this."""
    digest = sha256 or file_sha256(path)
    write_text_atomic(checksum_path(path), f"{digest}  {Path(path).name}\n")
    return digest


def verify_shard(path: str | os.PathLike, sha256: str | None = None) -> str:
    """Check the shard's bytes against ``sha256`` (e.g. from a manifest) or else its checksum
    record; return the digest. Raises :class:`DamagedShard` naming the file."""
    path = Path(path)
    if not path.is_file():
        raise AntplanError(f"{path}: no such shard")
    want = sha256 or recorded_sha256(path)
    if want is None:
        raise DamagedShard(
            f"{path}: no checksum record ({checksum_path(path).name} is missing: an "
            "interrupted write, or a folder from antplan 0.1, which kept none); re-run the "
            "command that made it to redo it"
        )
    got = file_sha256(path)
    if got != want:
        raise DamagedShard(
            f"{path}: damaged (its sha256 {got[:12]}... differs from the recorded {want[:12]}...)"
        )
    return got


def write_certified(path: str | os.PathLike, write: Any) -> str:
    """Write a shard atomically with ``write(tmp_path)`` and certify it; return its sha256.

    The old record goes first, so an interruption leaves an uncertified shard (redone by the
    next run), never a certified wrong one."""
    path = Path(path)
    with atomic_path(path) as tmp:
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; data sets are shared (e.g. Dask workers)
        write(tmp)
        digest = file_sha256(tmp)
        checksum_path(path).unlink(missing_ok=True)
    return certify(path, digest)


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
    values: np.ndarray | None = None,
) -> str:
    """Write the shard of ``env`` atomically and certify it (return its sha256); V_AP is
    computed here as ``task_costs @ P`` (Eq. 3) unless ``values`` (N,) gives the ``v_ap``
    column (the horizon labels of :mod:`antplan.anticipation.horizon`; ``meta`` says so).

    ``task_costs`` is (len(states), len(env.tasks)). ``meta`` (JSON-serialisable) is the
    configuration that produced the labels; it is stored under ``antplan.labels`` so that a
    re-run can recognise a shard of another configuration.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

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
            pa.array(_values(path, env, costs, values)),
            _list_array(costs, n, n_tasks),
        ],
        schema=_schema(env, metadata),
    )
    return write_certified(
        path,
        lambda tmp: pq.write_table(
            table,
            tmp,
            row_group_size=ROW_GROUP_SIZE,
            compression="zstd",
            compression_level=3,
            use_dictionary=False,
            write_statistics=False,
            store_schema=True,
        ),
    )


def _values(path, env: Env, costs: np.ndarray, values: np.ndarray | None) -> np.ndarray:
    """The ``v_ap`` column: ``values`` if given (checked), else Eq. 3 of ``costs``."""
    from antplan.anticipation.cost import expected_cost

    if values is None:
        return expected_cost(env, costs)
    values = np.asarray(values, dtype=np.float64)
    if values.shape != (len(costs),) or not np.isfinite(values).all():
        raise AntplanError(f"{path}: values must be {len(costs)} finite numbers")
    return values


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


def read_shard(path: str | os.PathLike, sha256: str | None = None) -> EnvLabels:
    """Read a shard back, verified (:func:`verify_shard`): the environment, its states and
    labels, without planning again."""
    path = Path(path)
    verify_shard(path, sha256)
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
    return [read_shard(p, sha) for p, sha in dataset_checksums(folder)]


def dataset_shards(folder: str | os.PathLike, verify: bool = True) -> list[Path]:
    """Paths of a data set's shards, sorted by seed (see :func:`load_dataset`); with
    ``verify`` each is checked against its manifest sha256 or checksum record first."""
    pairs = dataset_checksums(folder)
    if verify:
        for p, sha in pairs:
            verify_shard(p, sha)
    return [p for p, _ in pairs]


def dataset_checksums(folder: str | os.PathLike) -> list[tuple[Path, str | None]]:
    """(path, manifest sha256 or None) of a data set's shards, sorted by seed, unverified."""
    folder = Path(folder)
    if not folder.is_dir():
        raise AntplanError(f"{folder}: no such data set folder")
    manifest = folder / MANIFEST
    if manifest.exists():
        data = read_manifest(folder)
        listed = sorted(
            (int(s["seed"]), folder / s["file"], s.get("sha256")) for s in data["shards"]
        )
        for _, p, _ in listed:
            if not p.is_file():
                raise AntplanError(f"{manifest}: lists shard {p}, which does not exist")
        return [(p, sha if isinstance(sha, str) else None) for _, p, sha in listed]
    found = []
    for p in (folder / SHARDS).glob("env-*.parquet"):
        m = _SHARD_NAME.match(p.name)
        if m:
            found.append((int(m.group(1)), p))
    if not found:
        raise AntplanError(f"{folder}: no manifest.json and no shards/env-*.parquet")
    return [(p, None) for _, p in sorted(found)]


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
