"""Data set read errors name the file and what was expected: a manifest of another schema,
and a shard that disappears between its verification and its read."""

import json

import numpy as np
import pytest

from antplan.anticipation import labels
from antplan.core.errors import AntplanError
from antplan.core.io import shard_path


def _shard(folder, env):
    rng = np.random.default_rng(0)
    states = [env.random_state(rng) for _ in range(3)]
    costs = rng.integers(200, 3000, size=(3, len(env.tasks)))
    path = shard_path(folder, env.seed)
    labels.write_shard(path, env, states, costs)
    return path


def test_a_manifest_of_another_schema_names_the_file_and_the_field(tmp_path, env):
    folder = tmp_path / "ds"
    _shard(folder, env)
    manifest = folder / labels.MANIFEST
    manifest.write_text(json.dumps({"schema": "something.else", "shards": []}))
    want = f"{manifest}: field 'schema': expected '{labels.MANIFEST_SCHEMA}'"
    with pytest.raises(AntplanError) as exc:
        labels.load_dataset(folder)
    assert str(exc.value) == want
    with pytest.raises(AntplanError) as exc:
        labels.read_manifest(folder)
    assert str(exc.value) == want


def test_a_shard_removed_after_its_check_is_named_as_missing(tmp_path, env, monkeypatch):
    path = _shard(tmp_path, env)
    verify = labels.verify_shard

    def verify_then_lose(p, sha256=None):  # another process deletes it in between
        digest = verify(p, sha256)
        p.unlink()
        return digest

    monkeypatch.setattr(labels, "verify_shard", verify_then_lose)
    with pytest.raises(AntplanError) as exc:
        labels.read_shard(path)
    assert str(exc.value) == f"{path}: no such shard"
