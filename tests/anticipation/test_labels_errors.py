"""Data set read errors name the file and what was expected: a manifest of another schema,
and a shard that disappears between its verification and its read. A manifest's sha256
entries as ``dataset_checksums`` gives them: a string is the shard's checksum, anything else
(a number, null, missing) is none (None), so the shard's own record vouches for it."""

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


def test_a_non_string_sha256_in_the_manifest_is_no_checksum(tmp_path, envs):
    folder = tmp_path / "ds"
    paths = {s: _shard(folder, envs[s]) for s in (1, 2, 3, 4)}
    entries = {1: {"sha256": 12345}, 2: {"sha256": None}, 3: {}, 4: {"sha256": "ab" * 32}}
    manifest = {
        "schema": labels.MANIFEST_SCHEMA,
        "shards": [
            {"seed": s, "file": f"shards/{paths[s].name}", **extra}
            for s, extra in reversed(entries.items())
        ],
    }
    (folder / labels.MANIFEST).write_text(json.dumps(manifest))
    got = labels.dataset_checksums(folder)
    assert got == [(paths[1], None), (paths[2], None), (paths[3], None), (paths[4], "ab" * 32)]
    assert all(sha is None or isinstance(sha, str) for _, sha in got)
    # without a usable manifest checksum, the shard's own record vouches: it reads
    assert [labels.read_shard(p, sha).seed for p, sha in got[:3]] == [1, 2, 3]
