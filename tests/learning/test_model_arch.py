"""Estimator architectures as a choice (issue 13 item 2): the paper's SAGE model stays the default
and keeps its checkpoint fields; the follow-up's TransformerConv + BatchNorm model with edge
features and mean+add pooling trains, round-trips through a checkpoint, and its batched
estimates equal one-at-a-time calls."""

import hashlib
import json

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch, Data

from antplan.anticipation.labels import load_dataset
from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.domains.blockworld import generate
from antplan.learning import checkpoint
from antplan.learning.dataset import fingerprint, load_graphs
from antplan.learning.estimator import Estimator
from antplan.learning.model import AntModel, ModelConfig
from antplan.learning.train import TrainConfig, predict, train

from .conftest import sample

ARCHS = [
    dict(arch="sage", pool="mean"),
    dict(arch="sage", pool="mean+add"),
    dict(arch="transformer", pool="mean"),
    dict(arch="transformer", pool="mean+add", edge_dim=6),
]
IDS = ["sage-mean", "sage-mean+add", "tf-mean", "tf-mean+add-edges"]


def _perturbed(config: ModelConfig, seed: int = 3) -> AntModel:
    """A model in eval mode with non-trivial biases and BatchNorm statistics."""
    torch.manual_seed(seed)
    model = AntModel(config)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(0.1 * torch.randn_like(p))
        for name, buf in model.named_buffers():
            if name.endswith("running_mean"):
                buf.normal_(0.0, 0.2)
            elif name.endswith("running_var"):
                buf.uniform_(0.5, 2.0)
    return model.eval()


def _random_graphs(n_graphs: int, f: int, d: int, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    data = []
    for k in range(n_graphs):
        n = 4 + k
        ei = torch.randint(0, n, (2, 3 * n), generator=g)
        data.append(
            Data(x=torch.randn(n, f, generator=g), edge_index=ei, edge_attr=torch.rand(3 * n, d))
        )
    return Batch.from_data_list(data)


# -- shapes, determinism, config --------------------------------------------------------------


@pytest.mark.parametrize("kw", ARCHS, ids=IDS)
def test_shapes_and_determinism(kw):
    config = ModelConfig(in_features=5, hidden=8, layers=3, **kw)
    b = _random_graphs(3, 5, 6)
    outs = []
    for _ in range(2):
        model = _perturbed(config, seed=11)
        with torch.inference_mode():
            outs.append(model(b.x, b.edge_index, b.batch, 3, b.edge_attr))
        assert model.head.in_features == 8 * (2 if kw["pool"] == "mean+add" else 1)
    assert outs[0].shape == (3,) and torch.equal(outs[0], outs[1])
    other = _perturbed(config, seed=12)
    with torch.inference_mode():
        assert not torch.allclose(other(b.x, b.edge_index, b.batch, 3, b.edge_attr), outs[0])


def test_edge_features_change_the_transformer_output():
    model = _perturbed(ModelConfig(in_features=5, hidden=8, arch="transformer", edge_dim=6))
    b = _random_graphs(2, 5, 6)
    with torch.inference_mode():
        a = model(b.x, b.edge_index, b.batch, 2, b.edge_attr)
        z = model(b.x, b.edge_index, b.batch, 2, b.edge_attr * 0.0)
    assert not torch.allclose(a, z)
    with pytest.raises(AntplanError, match="edge feature"):
        model(b.x, b.edge_index, b.batch, 2)


def test_widths_give_the_follow_up_layers():
    config = ModelConfig(
        in_features=47, hidden=8, layers=4, widths=(256, 128, 32, 8), arch="transformer"
    )
    model = AntModel(config)
    assert [c.out_channels for c in model.convs] == [256, 128, 32, 8]
    assert [n.num_features for n in model.norms] == [256, 128, 32, 8]


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(arch="gat"), "arch"),
        (dict(pool="max"), "pool"),
        (dict(edge_dim=3), "edge_dim"),
        (dict(widths=(16, 8)), "widths"),
        (dict(widths=(8, 0, 32), hidden=32), "widths"),
    ],
)
def test_bad_model_config_is_a_one_line_error_naming_the_field(kw, field):
    with pytest.raises(AntplanError, match=field) as e:
        ModelConfig(**kw)
    assert "\n" not in str(e.value)


def test_the_papers_config_writes_only_the_old_fields():
    assert ModelConfig().to_json() == {"in_features": 11, "hidden": 32, "layers": 3}
    tf = ModelConfig(
        in_features=47, hidden=8, layers=2, arch="transformer", pool="mean+add", widths=(16, 8)
    )
    assert tf.to_json()["widths"] == [16, 8] and "edge_dim" not in tf.to_json()
    assert ModelConfig.from_json(tf.to_json()) == tf
    assert ModelConfig.from_json(ModelConfig().to_json()) == ModelConfig()


# -- checkpoints ---------------------------------------------------------------------------------


def test_an_old_checkpoint_loads_as_the_papers_model(tmp_path):
    path = tmp_path / "m.pt"
    model = _perturbed(ModelConfig(hidden=8))
    old_train = {"epochs": 2, "hidden": 8, "seed": 0}  # a training record of before the fields
    checkpoint.save_checkpoint(
        path, model, domain="blockworld", target_scale=2.0, robot=False, train=old_train
    )
    data = torch.load(path, weights_only=True)
    assert set(data["model"]) == {"in_features", "hidden", "layers"}
    ck = checkpoint.load_checkpoint(path)
    assert ck.model.config == ModelConfig(hidden=8)
    assert ck.model.config.arch == "sage" and ck.model.config.pool == "mean"
    paper = {"arch": "sage", "pool": "mean", "widths": None, "edge_features": False}
    later = {"engine": "pyg", "decision_candidates": "alg1", "decision_weight": 1.0}
    assert ck.train == {**old_train, **paper, **later}  # trained before those fields
    for k, v in model.state_dict().items():
        assert torch.equal(ck.model.state_dict()[k], v)


@pytest.mark.parametrize(
    "field, value",
    [("arch", "gat"), ("pool", 3), ("widths", [8, -1]), ("edge_dim", True), ("heads", 2)],
)
def test_a_damaged_architecture_field_is_a_one_line_error(tmp_path, field, value):
    path = tmp_path / "m.pt"
    model = AntModel(ModelConfig(hidden=8))
    checkpoint.save_checkpoint(
        path, model, domain="blockworld", target_scale=1.0, robot=False, train={}
    )
    data = torch.load(path, weights_only=True)
    data["model"][field] = value
    torch.save(data, path)
    with pytest.raises(AntplanError, match="damaged checkpoint") as e:
        checkpoint.load_checkpoint(path)
    assert "\n" not in str(e.value)


TRAINED = [
    dict(arch="transformer", pool="mean+add", widths=(16, 8), edge_features=True, seed=4),
    dict(arch="transformer", pool="mean", hidden=12, seed=2),
    dict(arch="sage", pool="mean+add", hidden=12, seed=1),
]


@pytest.mark.parametrize("flags", TRAINED, ids=["tf-edges", "tf-plain", "sage-mean+add"])
def test_every_architecture_flag_survives_the_round_trip(restaurant_data, tmp_path, flags):
    train_dir, val_dir = restaurant_data
    cfg = TrainConfig(
        train=str(train_dir),
        val=str(val_dir),
        output=str(tmp_path / "m.pt"),
        epochs=2,
        decision_envs=0,
        **flags,
    )
    train(cfg, log=lambda m: None)
    raw = torch.load(cfg.output, weights_only=True)
    for key in ("arch", "pool", "widths", "edge_features"):
        want = flags.get(key, checkpoint.TRAIN_DEFAULTS[key])
        want = list(want) if isinstance(want, tuple) else want
        assert raw["train"].get(key, checkpoint.TRAIN_DEFAULTS[key]) == want
    ck = checkpoint.load_checkpoint(cfg.output)
    c = ck.model.config
    assert (c.arch, c.pool) == (flags["arch"], flags["pool"])
    assert c.layer_widths == flags.get("widths", (flags.get("hidden", 32),) * 3)
    assert c.edge_dim == (6 if flags.get("edge_features") else 0)
    assert c.in_features == get_domain("restaurant").graph.n_features
    val, _ = load_graphs(val_dir, edge_features=bool(flags.get("edge_features")))
    ref = predict(ck.model, val, ck.target_scale)
    est = Estimator.load(cfg.output)
    got = np.concatenate([est(el.env, el.states) for el in load_dataset(val_dir)])
    assert np.abs(got - ref).max() <= 1e-4 * np.abs(ref).max()


def test_edge_features_where_the_domain_has_none_are_refused(tiny_data, tmp_path):
    train_dir, _ = tiny_data
    cfg = TrainConfig(
        train=str(train_dir),
        output=str(tmp_path / "m.pt"),
        epochs=1,
        arch="transformer",
        edge_features=True,
        decision_envs=0,
    )
    with pytest.raises(AntplanError, match="--edge-features: the blockworld") as e:
        train(cfg, log=lambda m: None)
    assert "\n" not in str(e.value)
    with pytest.raises(AntplanError, match="edge_features needs arch 'transformer'"):
        TrainConfig(train="x", output="y", edge_features=True)


def test_the_default_cache_key_is_the_old_one(tiny_data):
    """The fingerprint without edge features is the formula of before the option, derived here."""
    from antplan.anticipation.labels import dataset_checksums

    train_dir, _ = tiny_data
    shards = [p for p, _ in dataset_checksums(train_dir)]
    enc = get_domain("blockworld").graph
    h = hashlib.sha256()
    h.update(json.dumps({"schema": 1, "robot": False, "cache": 1}, sort_keys=True).encode())
    for p in shards:
        h.update(p.name.encode() + b"\0")
        h.update(hashlib.sha256(p.read_bytes()).digest())
    assert fingerprint(shards, False, enc) == h.hexdigest()
    assert fingerprint(shards, False, enc, edge_features=True) != h.hexdigest()


# -- batched equals one at a time ------------------------------------------------------------


@pytest.mark.parametrize("kw", ARCHS, ids=IDS)
@pytest.mark.parametrize("robot", [False, True])
def test_restaurant_batched_equals_one_at_a_time(kw, robot):
    env = get_domain("restaurant").generate(7)
    states = env.sample_states(12) + [
        env.random_state(np.random.default_rng([7, i])) for i in range(4)
    ]
    enc = get_domain("restaurant").graph
    est = Estimator(
        _perturbed(ModelConfig(in_features=enc.n_features, hidden=8, **kw)), 1000.0, robot
    )
    one = est.naive(env, states)
    assert np.ptp(one) > 0
    for chunk in (512, 5):
        np.testing.assert_allclose(est(env, states, chunk=chunk), one, rtol=1e-5, atol=1e-3)
    np.testing.assert_allclose(est(env, states[3:4]), one[3:4], rtol=1e-5, atol=1e-3)


@pytest.mark.parametrize("kw", ARCHS[:3], ids=IDS[:3])
def test_blockworld_batched_equals_one_at_a_time_with_padding(kw):
    from antplan.domains.blockworld import State

    env = generate(3)
    states = sample(env, 10, 3)
    b = list(states[0].blocks)
    b[1], where = -1, b[1]
    states.append(State(tuple(b), where, 1))  # a held block: padded dynamic slots
    est = Estimator(_perturbed(ModelConfig(hidden=8, **kw)), 1000.0, robot=True)
    np.testing.assert_allclose(
        est(env, states, chunk=4), est.naive(env, states), rtol=1e-5, atol=1e-3
    )


# -- training reduces the error ------------------------------------------------------------------


@pytest.mark.parametrize(
    "flags",
    [
        dict(arch="sage"),
        dict(arch="transformer", pool="mean+add", widths=(32, 16, 8), edge_features=True),
    ],
    ids=["sage", "transformer"],
)
def test_a_tiny_training_run_reduces_the_training_error(restaurant_data, tmp_path, flags):
    train_dir, _ = restaurant_data
    cfg = TrainConfig(
        train=str(train_dir),
        output=str(tmp_path / "m.pt"),
        epochs=25,
        decision_envs=0,
        **flags,
    )
    train(cfg, log=lambda m: None)
    gs, _ = load_graphs(train_dir, edge_features=bool(flags.get("edge_features")))
    base = float((gs.y - gs.y.mean()).abs().mean())  # the training-mean predictor
    ck = checkpoint.load_checkpoint(cfg.output)
    mae = float(np.abs(predict(ck.model, gs, ck.target_scale) - gs.y.numpy()).mean())
    assert mae < 0.8 * base


# -- the command line ----------------------------------------------------------------------------


def test_train_help_shows_the_architecture_flags(capsys):
    from antplan.cli import main

    with pytest.raises(SystemExit):
        main(["train", "--help"])
    out = capsys.readouterr().out
    for flag in ("--arch", "--pool", "--widths", "--edge-features", "--arch transformer"):
        assert flag in out


@pytest.mark.parametrize(
    "extra, flag",
    [
        (["--edge-features"], "--edge-features"),
        (["--widths", "64,x"], "--widths"),
        (["--widths", "64,0"], "--widths"),
        (["--arch", "gat"], "--arch"),
        (["--decision-envs", "-1"], "--decision-envs"),
    ],
)
def test_bad_architecture_flags_are_one_line_errors(tiny_data, tmp_path, capsys, extra, flag):
    from antplan.cli import main

    out = tmp_path / "m.pt"
    try:
        code = main(["train", str(tiny_data[0]), "-o", str(out), *extra])
    except SystemExit as exc:  # argparse's choices
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert flag in err[-1] and not out.exists()


def test_cli_trains_the_follow_up_model(restaurant_data, tmp_path, capsys):
    from antplan.cli import main

    out = tmp_path / "m.pt"
    flags = ["--arch", "transformer", "--pool", "mean+add", "--widths", "16,8", "--edge-features"]
    assert main(["train", str(restaurant_data[0]), "-o", str(out), "--epochs", "1", *flags]) == 0
    c = checkpoint.load_checkpoint(out).model.config
    assert (c.arch, c.pool, c.widths, c.edge_dim) == ("transformer", "mean+add", (16, 8), 6)
    saved = json.loads((tmp_path / "m.config.json").read_text())
    assert saved["widths"] == [16, 8] and saved["edge_features"] is True
    capsys.readouterr()
