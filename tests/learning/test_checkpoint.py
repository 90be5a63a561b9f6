"""Checkpoints: the training world recorded, and bytes that depend on nothing but the training."""

import shutil
import zipfile

import pytest
import torch

from antplan.anticipation.labels import shard_path, write_shard
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import WorldConfig, generate
from antplan.learning.checkpoint import dataset_world, load_checkpoint, save_checkpoint
from antplan.learning.model import AntModel, ModelConfig
from antplan.learning.train import TrainConfig, train

from .conftest import sample, synthetic_costs

WORLD = WorldConfig().to_json()


def labelled(folder, seeds, n_states, world=WORLD):
    """Shards of ``seeds`` whose metadata records ``world`` (as datagen's do)."""
    for seed in seeds:
        env = generate(seed)
        states = sample(env, n_states, seed)
        costs = synthetic_costs(env, states)
        write_shard(shard_path(folder, seed), env, states, costs, meta={"world": world})
    return folder


def test_identical_trainings_give_identical_bytes(tmp_path):
    first = labelled(tmp_path / "one" / "data", [0, 1], 40)
    second = shutil.copytree(first, tmp_path / "elsewhere" / "copy")  # same data, other folder
    outputs = []
    for data, out in (
        (first, tmp_path / "x" / "model.pt"),
        (second, tmp_path / "y" / "z" / "m.pt"),
    ):
        cfg = TrainConfig(train=str(data), output=str(out), epochs=2, hidden=8, seed=3)
        train(cfg, log=lambda m: None)
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]
    names = zipfile.ZipFile(tmp_path / "x" / "model.pt").namelist()
    assert names and all(n.startswith("archive/") for n in names)
    ck = load_checkpoint(tmp_path / "y" / "z" / "m.pt")
    assert ck.world == WORLD
    assert not {"train", "val", "output", "cache_dir"} & set(ck.train)
    assert ck.train["seed"] == 3 and ck.train["epochs"] == 2
    # a different seed is a different model: the comparison above could fail
    cfg = TrainConfig(train=str(first), output=str(tmp_path / "w.pt"), epochs=2, hidden=8, seed=4)
    train(cfg, log=lambda m: None)
    assert (tmp_path / "w.pt").read_bytes() != outputs[0]


def _model():
    torch.manual_seed(0)
    return AntModel(ModelConfig(in_features=10, hidden=4, layers=3))


def test_checkpoint_without_world_loads_with_world_none(tmp_path):
    """Checkpoints made before the world was recorded still load (the check is skipped)."""
    path = tmp_path / "old.pt"
    save_checkpoint(path, _model(), domain="blockworld", target_scale=1.0, robot=False, train={})
    assert load_checkpoint(path).world is None
    assert "world" not in torch.load(path, weights_only=True)


def test_world_is_read_from_the_data_set(tmp_path):
    from antplan.experiments.datagen import DatagenConfig, write_manifest

    folder = labelled(tmp_path / "d", [0, 1], 5)
    assert dataset_world(folder) == WORLD  # shards only
    write_manifest(folder, DatagenConfig(seeds=range(2), states=5, backend="python"), "train")
    assert dataset_world(folder) == WORLD  # manifest, repeated by the shards
    path = tmp_path / "m.pt"
    save_checkpoint(
        path, _model(), domain="blockworld", target_scale=2.0, robot=False, train={}, data=folder
    )
    assert load_checkpoint(path).world == WORLD


def test_a_data_set_of_two_worlds_is_refused_naming_the_shard(tmp_path):
    folder = labelled(tmp_path / "d", [0], 5)
    labelled(folder, [1], 5, world={**WORLD, "colour_match": 1.0})
    with pytest.raises(AntplanError, match=r"env-0*1\.parquet.*field 'colour_match'"):
        dataset_world(folder)


def test_a_damaged_world_field_is_a_one_line_error(tmp_path):
    path = tmp_path / "m.pt"
    save_checkpoint(path, _model(), domain="blockworld", target_scale=1.0, robot=False, train={})
    data = torch.load(path, weights_only=True)
    torch.save({**data, "world": [1, 2]}, path)
    with pytest.raises(AntplanError, match="damaged checkpoint.*field 'world'"):
        load_checkpoint(path)


def test_shards_that_disagree_with_the_manifest_s_world_are_refused(tmp_path):
    from antplan.experiments.datagen import DatagenConfig, write_manifest

    folder = labelled(tmp_path / "d", [0, 1], 5)  # the shards: the default world
    other = WorldConfig(colour_match=1.0)
    write_manifest(folder, DatagenConfig(range(2), 5, "python", other), "train")
    with pytest.raises(AntplanError, match=r"env-0*0\.parquet: .*world config.*'colour_match'"):
        dataset_world(folder)


def _fields(**changes):
    """A sound checkpoint's contents (as _check_fields reads them) with ``changes``."""
    shape = {"in_features": 1, "hidden": 4, "layers": 64}
    data = {"model": shape, "target_scale": 1.0, "graph": {"robot": False}, "state_dict": {}}
    return {**data, **changes}


def test_checkpoint_fields_are_checked_naming_the_field():
    from antplan.learning.checkpoint import _check_fields

    _check_fields(_fields())  # in range: the most layers, the fewest features
    limits = "in_features, hidden, layers (and optionally arch, pool, widths, edge_dim)"
    bad = {
        "model": (
            {"in_features": 1, "hidden": 4},
            f"field 'model': expected an object with {limits}",
        ),
        "layers": (
            {"in_features": 1, "hidden": 4, "layers": 65},
            "field 'model.layers': expected an integer in [1, 64]",
        ),
        "widths": (
            {"in_features": 1, "hidden": 4, "layers": 2, "widths": [0]},
            "field 'model.widths': expected a list of integers in [1, 4096]",
        ),
    }
    for shape, message in bad.values():
        with pytest.raises(AntplanError) as exc:
            _check_fields(_fields(model=shape))
        assert str(exc.value) == message
    for changes, message in [
        ({"target_scale": "1"}, "field 'target_scale': expected a number"),
        ({"state_dict": [1]}, "field 'state_dict': expected a dict of tensors"),
    ]:
        with pytest.raises(AntplanError) as exc:
            _check_fields(_fields(**changes))
        assert str(exc.value) == message
