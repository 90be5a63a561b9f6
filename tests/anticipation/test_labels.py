"""The shard format: exact round trip, the contract's columns and metadata, deterministic bytes."""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from antplan.anticipation import labels
from antplan.core.errors import AntplanError
from antplan.core.io import shard_path
from antplan.domains.blockworld import generate
from antplan.domains.blockworld.world import State


def _fake(env, n, seed=0):
    """Random states and random (not planned) task costs: the format does not care."""
    rng = np.random.default_rng(seed)
    states = [env.random_state(rng, robot=int(rng.integers(env.n_locations + 1))) for _ in range(n)]
    costs = rng.integers(200, 3000, size=(n, len(env.tasks)))
    return states, costs


def test_round_trip_and_v_ap_is_probability_weighted_mean(tmp_path, envs):
    env = envs[3]
    states, costs = _fake(env, 37)
    path = shard_path(tmp_path, env.seed)
    labels.write_shard(path, env, states, costs, {"states": 37})
    got = labels.read_shard(path)
    assert got.seed == env.seed and len(got) == 37
    assert got.env.to_json() == env.to_json()
    assert got.states == states
    assert got.task_costs.dtype == np.int64 and np.array_equal(got.task_costs, costs)
    # Eq. 3, written out independently of expected_cost: sum over tasks of P(tau) * cost.
    for i in range(len(states)):
        v = sum(p * int(costs[i, j]) for j, (_, p) in enumerate(env.tasks))
        assert got.v_ap[i] == pytest.approx(v, rel=1e-12)
    assert got.v_ap.dtype == np.float64


def test_columns_types_and_metadata_follow_the_contract(tmp_path, env):
    states, costs = _fake(env, 5)
    path = tmp_path / "s.parquet"
    labels.write_shard(path, env, states, costs, {"b": 2, "a": 1})
    table = pq.read_table(path)
    assert table.column_names == ["state", "blocks", "robot", "v_ap", "task_costs"]
    assert list(labels.columns(env)) == table.column_names  # state, env.state_columns(), labels
    assert table.schema.field("state").type == pa.int32()
    assert table.schema.field("blocks").type == pa.list_(pa.int16())
    assert table.schema.field("robot").type == pa.int16()
    assert table.schema.field("v_ap").type == pa.float64()
    assert table.schema.field("task_costs").type == pa.list_(pa.int64())
    assert table.column("state").to_pylist() == list(range(5))
    assert table.column("blocks").to_pylist()[2] == list(states[2].blocks)
    meta = table.schema.metadata
    assert json.loads(meta[b"antplan.env"]) == env.to_json()
    assert int(meta[b"antplan.seed"]) == env.seed
    assert labels.shard_metadata(path) == {"format": 1, "a": 1, "b": 2, "seed": env.seed}


def test_same_inputs_same_bytes(tmp_path, env):
    states, costs = _fake(env, 50)
    labels.write_shard(tmp_path / "a.parquet", env, states, costs, {"x": 1})
    labels.write_shard(tmp_path / "b.parquet", env, list(states), costs.copy(), {"x": 1})
    assert (tmp_path / "a.parquet").read_bytes() == (tmp_path / "b.parquet").read_bytes()
    names = sorted(p.name for p in tmp_path.iterdir())  # no temps; each shard certified
    assert names == ["a.parquet", "a.parquet.sha256", "b.parquet", "b.parquet.sha256"]


def test_held_block_round_trips(tmp_path, env):
    state = State((-1,) + env.initial_state.blocks[1:], env.initial_state.blocks[0], 0)
    env.check_state(state)
    labels.write_shard(tmp_path / "h.parquet", env, [state], np.ones((1, len(env.tasks))))
    assert labels.read_shard(tmp_path / "h.parquet").states == [state]


def test_load_dataset_sorted_by_seed_with_and_without_manifest(tmp_path):
    folder = tmp_path / "ds"
    seeds = [7, 2, 11]
    for s in seeds:
        env = generate(s)
        states, costs = _fake(env, 4, seed=s)
        labels.write_shard(shard_path(folder, s), env, states, costs)
    assert [d.seed for d in labels.load_dataset(folder)] == [2, 7, 11]
    # With a manifest only its shards are read (an extra shard in the folder is ignored).
    manifest = {
        "schema": labels.MANIFEST_SCHEMA,
        "shards": [{"seed": s, "file": f"shards/{shard_path('', s).name}"} for s in (11, 2)],
    }
    (folder / "manifest.json").write_text(json.dumps(manifest))
    assert [d.seed for d in labels.load_dataset(folder)] == [2, 11]
    manifest["shards"].append({"seed": 5, "file": "shards/env-000005.parquet"})
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(AntplanError, match="env-000005.parquet, which does not exist"):
        labels.load_dataset(folder)


def test_bad_inputs_name_the_file(tmp_path, env):
    states, costs = _fake(env, 3)
    with pytest.raises(AntplanError, match=r"shape \(3, 2\)"):
        labels.write_shard(tmp_path / "x.parquet", env, states, costs[:, :2])
    with pytest.raises(AntplanError, match="unsolvable"):
        labels.write_shard(tmp_path / "x.parquet", env, states, -np.ones_like(costs))
    assert not list(tmp_path.iterdir())
    with pytest.raises(AntplanError, match="no such shard"):
        labels.read_shard(tmp_path / "missing.parquet")
    (tmp_path / "junk.parquet").write_bytes(b"not parquet at all")
    with pytest.raises(labels.DamagedShard, match="junk.parquet: no checksum record"):
        labels.read_shard(tmp_path / "junk.parquet")
    labels.certify(tmp_path / "junk.parquet")
    with pytest.raises(AntplanError, match="junk.parquet: not a readable Parquet shard"):
        labels.read_shard(tmp_path / "junk.parquet")
    pq.write_table(pa.table({"a": [1]}), tmp_path / "other.parquet")
    labels.certify(tmp_path / "other.parquet")
    with pytest.raises(AntplanError, match="other.parquet: not an antplan shard"):
        labels.read_shard(tmp_path / "other.parquet")
    with pytest.raises(AntplanError, match="not an antplan shard"):
        labels.shard_metadata(tmp_path / "other.parquet")
    with pytest.raises(AntplanError, match="no such data set folder"):
        labels.load_dataset(tmp_path / "nowhere")


def test_state_columns_come_from_the_env(tmp_path, env, monkeypatch):
    """The shard holds whatever ``env.encode_states`` gives for ``env.state_columns()``; a
    wrong shape, or a row the env rejects on reading, is an error naming the file."""
    states, costs = _fake(env, 4)
    good = env.encode_states
    monkeypatch.setattr(
        type(env), "encode_states", lambda self, s: {**good(s), "robot": np.zeros(2, np.int16)}
    )
    with pytest.raises(AntplanError, match=r"x.parquet: state column 'robot' has shape \(2,\)"):
        labels.write_shard(tmp_path / "x.parquet", env, states, costs)
    monkeypatch.setattr(
        type(env), "encode_states", lambda self, s: {**good(s), "robot": np.full(4, 999, np.int16)}
    )
    labels.write_shard(tmp_path / "y.parquet", env, states, costs)
    with pytest.raises(AntplanError, match=r"y.parquet: row 0: "):
        labels.read_shard(tmp_path / "y.parquet")


def test_dataset_shards_lists_by_seed_and_checks_the_manifest_sha256(tmp_path, envs):
    """Without a manifest the checksum records vouch for the shards; with one, its sha256
    does (a stale one is caught unless ``verify=False``)."""
    folder = tmp_path / "ds"
    for s in (7, 2):
        labels.write_shard(shard_path(folder, s), envs[s], *_fake(envs[s], 2, seed=s))
    paths = [shard_path(folder, 2), shard_path(folder, 7)]
    assert labels.dataset_shards(folder) == paths
    manifest = {
        "schema": labels.MANIFEST_SCHEMA,
        "shards": [
            {"seed": 7, "file": f"shards/{paths[1].name}", "sha256": "0" * 64},
            {"seed": 2, "file": f"shards/{paths[0].name}"},
        ],
    }
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(labels.DamagedShard, match=f"{paths[1].name}: damaged"):
        labels.dataset_shards(folder)
    assert labels.dataset_shards(folder, verify=False) == paths


def test_read_shard_checks_the_given_sha256_and_the_row_order(tmp_path, env):
    """A manifest's sha256 overrides the shard's own record (a stale record would vouch for
    swapped bytes), and rows out of order are refused, naming the file and the column."""
    path = tmp_path / "s.parquet"
    labels.write_shard(path, env, *_fake(env, 3))
    with pytest.raises(labels.DamagedShard, match=r"s.parquet: damaged .* the recorded 000000"):
        labels.read_shard(path, "0" * 64)
    table = pq.read_table(path)
    shuffled = table.set_column(0, "state", pa.array([2, 1, 0], pa.int32()))
    pq.write_table(shuffled, path)
    labels.certify(path)
    with pytest.raises(AntplanError, match=r"s.parquet: column 'state' must be 0..2 in order"):
        labels.read_shard(path)
