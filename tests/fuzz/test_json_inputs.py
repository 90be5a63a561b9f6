"""Hypothesis fuzzing of every JSON input of the CLI (issue 11): env, state, task file, world
config, plan and checkpoint metadata, each mutated (values replaced by hostile ones, keys
deleted, bytes truncated or flipped, non-UTF-8, nested 100,000 deep) and given to the command
that reads it. Property (:func:`contract.run_cli`): exit 0, or exit 2 with one
``antplan: error:`` line, no traceback and nothing new left behind.

Example counts: the ``BUDGET`` per input in the default run, ``SLOW_FACTOR`` times as many
under ``pytest -m slow``.
"""

from __future__ import annotations

import json
import shutil

import pytest
from hypothesis import given
from hypothesis import strategies as st

from antplan.domains.blockworld import generate
from fuzz.contract import SLOW_FACTOR, fuzz_settings, mutated_bytes, run_cli
from markers import HAS_NATIVE

BACKEND = "native" if HAS_NATIVE else "python"
BUDGET = {"env": 80, "state": 50, "task": 50, "config": 80, "plan": 25, "checkpoint": 25}

MODES = [pytest.param(1, id="ci"), pytest.param(SLOW_FACTOR, id="slow", marks=pytest.mark.slow)]


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """A valid env file and the documents to mutate."""
    d = tmp_path_factory.mktemp("fuzz-json")
    env = generate(0)
    (d / "env.json").write_text(json.dumps(env.to_json()))
    task = env.tasks[0][0]
    return {
        "dir": d,
        "env": env.to_json(),
        "state": env.state_to_json(env.initial_state),
        "task": task.to_json(),
        "config": env.config.to_json(),
        "plan": {"status": "solved", "cost": 1, "actions": [["move", "start", "red_0"]]},
    }


def _case(world, tmp_path_factory, name: str, data: bytes):
    """A fresh folder holding the mutated file; returns (folder, file)."""
    d = tmp_path_factory.mktemp(name)
    shutil.copy(world["dir"] / "env.json", d / "env.json")
    path = d / f"{name}.json"
    path.write_bytes(data)
    return d, path


def _fuzz(world, tmp_path_factory, name: str, mode: int, argv_of) -> None:
    @fuzz_settings(BUDGET[name] * mode)
    @given(data=st.data())
    def check(data):
        raw = data.draw(mutated_bytes(world[name]))
        d, path = _case(world, tmp_path_factory, name, raw)
        run_cli(argv_of(d, path), d)
        shutil.rmtree(d)

    check()


@pytest.mark.parametrize("mode", MODES)
def test_env_file(world, tmp_path_factory, mode):
    _fuzz(world, tmp_path_factory, "env", mode, lambda d, p: ["tasks", p, "--json"])


@pytest.mark.parametrize("mode", MODES)
def test_state_file(world, tmp_path_factory, mode):
    task = str(generate(0).tasks[0][0])
    _fuzz(world, tmp_path_factory, "state", mode, lambda d, p: [
        "plan", d / "env.json", "--state", p, "--task", task, "--backend", BACKEND
    ])  # fmt: skip


@pytest.mark.parametrize("mode", MODES)
def test_task_file(world, tmp_path_factory, mode):
    _fuzz(world, tmp_path_factory, "task", mode, lambda d, p: [
        "plan", d / "env.json", "--task-file", p, "--backend", BACKEND, "-o", d / "plan.json"
    ])  # fmt: skip


@pytest.mark.parametrize("mode", MODES)
def test_world_config(world, tmp_path_factory, mode):
    _fuzz(world, tmp_path_factory, "config", mode, lambda d, p: [
        "env", "new", "--seed", "3", "--config", p, "-o", d / "out.json"
    ])  # fmt: skip


@pytest.mark.parametrize("mode", MODES)
def test_plan_file(world, tmp_path_factory, mode):
    _fuzz(world, tmp_path_factory, "plan", mode, lambda d, p: [
        "env", "show", d / "env.json", "--plan", p, "-o", d / "out.png"
    ])  # fmt: skip


# -- checkpoints: torch.save of mutated dicts --------------------------------------------
TENSORS = st.sampled_from(["wrong-shape", "nan", "inf", "int", "scalar", "empty"])


@pytest.fixture(scope="module")
def checkpoint_dict():
    import torch

    from antplan.domains import get_domain
    from antplan.learning.checkpoint import FORMAT, FORMAT_VERSION
    from antplan.learning.model import AntModel, ModelConfig

    encoder = get_domain("blockworld").graph
    torch.manual_seed(0)
    model = AntModel(ModelConfig(in_features=encoder.n_features, hidden=4))
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "domain": "blockworld",
        "feature_schema_version": encoder.feature_schema_version,
        "graph": {"robot": False},
        "model": model.config.to_json(),
        "train": {"epochs": 1},
        "target_scale": 500.0,
        "state_dict": dict(model.state_dict()),
    }


def _bad_tensor(kind: str, like):
    import torch

    return {
        "wrong-shape": torch.zeros(like.numel() + 1),
        "nan": torch.full_like(like, float("nan")),
        "inf": torch.full_like(like, float("inf")),
        "int": torch.zeros(like.shape, dtype=torch.int64),
        "scalar": torch.tensor(1.0),
        "empty": torch.zeros(0),
    }[kind]


@st.composite
def mutated_checkpoint(draw, base: dict) -> dict:
    """``base`` with 1-2 metadata fields replaced by hostile plain values (or deleted), or a
    state-dict tensor replaced by one of the wrong shape, type or value."""
    from fuzz.contract import HOSTILE

    data = dict(base)
    data["state_dict"] = dict(base["state_dict"])
    for _ in range(draw(st.integers(1, 2))):
        key = draw(st.sampled_from(sorted(data)))
        what = draw(st.sampled_from(["value", "delete", "tensor", "model-field"]))
        if what == "tensor":
            name = draw(st.sampled_from(sorted(data["state_dict"])))
            like = base["state_dict"][name]
            data["state_dict"][name] = _bad_tensor(draw(TENSORS), like)
        elif what == "model-field":
            field = draw(st.sampled_from(["in_features", "hidden", "layers"]))
            data["model"] = {**base["model"], field: draw(HOSTILE)}
        elif what == "delete":
            data.pop(key, None)
        else:
            data[key] = draw(HOSTILE)
    return data


@pytest.mark.parametrize("mode", MODES)
def test_checkpoint_metadata(checkpoint_dict, tmp_path_factory, mode):
    """``evaluate --model`` on checkpoints saved with ``torch.save`` from mutated dicts."""
    import torch

    @fuzz_settings(BUDGET["checkpoint"] * mode)
    @given(data=st.data())
    def check(data):
        d = tmp_path_factory.mktemp("ckpt")
        torch.save(data.draw(mutated_checkpoint(checkpoint_dict)), d / "model.pt")
        run_cli(["evaluate", "--model", d / "model.pt", "--envs", "20000:20001",
                 "--sequences", "1", "--length", "1", "--policies", "myopic,ap",
                 "--prep-iterations", "1", "--backend", BACKEND, "--workers", "1",
                 "-o", d / "results"], d)  # fmt: skip
        shutil.rmtree(d)

    check()
