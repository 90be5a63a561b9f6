"""``antplan datagen --domain restaurant``: every label is Eq. 3 of independently planned task
costs, weighted by the P(tau) stored with the shard; runs and resumes give the same bytes."""

import json
import shutil

import numpy as np
import pytest

from antplan.anticipation import labels
from antplan.cli import main
from antplan.core.io import shard_path
from antplan.domains import get_domain
from antplan.domains.restaurant.planners.reference import ReferencePlanner
from antplan.experiments import datagen as dg
from antplan.planning import get_planner

from .test_datagen import files

pytest.importorskip("antplan._restaurant")

ENVS, STATES = (0, 2), 5
DOMAIN = get_domain("restaurant")
REFERENCE_FAMILIES = ("cleaning", "clear", "organising")
"""Tasks the pure-Python reference finishes within a small node limit (service and solid ones
need tens of thousands of expansions)."""


def datagen(out, *extra):
    return main(
        ["datagen", "--domain", "restaurant", "--envs", f"{ENVS[0]}:{ENVS[1]}",
         "--states", str(STATES), "-o", str(out), "--backend", "native", "--workers", "1",
         *extra]
    )  # fmt: skip


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("datagen-restaurant") / "train"
    assert datagen(out) == 0
    return out


@pytest.fixture(scope="module")
def native():
    return get_planner("native", domain="restaurant")


def _probabilities(path):
    """P(tau) by task name, as the env JSON in the shard's metadata holds them."""
    doc = labels.read_shard_env_json(path)
    return [item["task"] for item in doc["tasks"]], [item["probability"] for item in doc["tasks"]]


def test_manifest_and_shards_record_the_restaurant(made):
    manifest = json.loads((made / "manifest.json").read_text())
    config = manifest["config"]
    assert config["domain"] == "restaurant" and config["planner"] == "native"
    assert config["envs"] == list(ENVS) and config["states"] == STATES
    assert [s["seed"] for s in manifest["shards"]] == list(range(*ENVS))
    assert all(s["states"] == STATES and s["tasks"] == 41 for s in manifest["shards"])
    assert manifest["plans"] == (ENVS[1] - ENVS[0]) * STATES * 41
    for seed in range(*ENVS):
        meta = labels.shard_metadata(shard_path(made, seed))
        assert meta["domain"] == "restaurant" and meta["seed"] == seed
        assert meta["world"] == DOMAIN.default_config().to_json()


def test_every_label_is_the_weighted_mean_of_independent_native_solves(made, native):
    data = labels.load_dataset(made)
    assert [d.seed for d in data] == list(range(*ENVS))
    for d in data:
        path = shard_path(made, d.seed)
        names, probs = _probabilities(path)
        env = DOMAIN.generate(d.seed, DOMAIN.default_config())  # regenerated from the seed
        assert labels.read_shard_env_json(path) == env.to_json()
        assert names == [str(t) for t, _ in env.tasks]
        assert probs == [p for _, p in env.tasks]
        assert max(probs) / min(probs) > 2  # not uniform: a plain mean would differ
        assert d.states == env.sample_states(STATES)
        assert d.v_ap.shape == (STATES,) and d.task_costs.shape == (STATES, len(names))
        for i, state in enumerate(d.states):
            costs = []
            for task, _ in env.tasks:
                r = native.solve(env, state, task.goal())
                assert r.solved, (d.seed, i, str(task))
                costs.append(int(r.cost))
            assert d.task_costs[i].tolist() == costs, (d.seed, i)
            want = sum(p * c for p, c in zip(probs, costs, strict=True))
            assert d.v_ap[i] == pytest.approx(want, rel=1e-12, abs=1e-9), (d.seed, i)
            assert d.v_ap[i] != pytest.approx(np.mean(costs), rel=1e-6)
            assert min(costs) >= 0 and max(costs) > 0


def test_task_costs_agree_with_the_python_reference_where_it_finishes(made):
    """Three states of the first environment, every cleaning, clear and organising task, with
    the pure-Python A* (no code shared with the native planner) under a node limit."""
    reference = ReferencePlanner(max_nodes=500)
    d = labels.load_dataset(made)[0]
    solved = positive = tried = 0
    for i in range(3):
        for j, (task, _) in enumerate(d.env.tasks):
            if task.family not in REFERENCE_FAMILIES:
                continue
            tried += 1
            r = reference.solve(d.env, d.states[i], task.goal())
            if not r.solved:
                continue
            solved += 1
            positive += r.cost > 0
            assert r.cost == d.task_costs[i, j], (i, str(task))
    assert tried == 3 * 23
    assert solved >= tried * 2 // 3 and positive >= solved // 2, (solved, positive)


def test_a_second_run_and_the_library_give_identical_bytes(made, tmp_path):
    again = tmp_path / "again"
    assert datagen(again) == 0
    assert files(again) == files(made)
    library = tmp_path / "train"
    cfg = dg.DatagenConfig(range(*ENVS), STATES, "native", domain="restaurant")
    dg.run_datagen(cfg, library, workers=1)
    assert files(library) == files(made)


@pytest.mark.parametrize("drop_manifest", [False, True])
def test_resume_after_losing_a_shard_gives_identical_bytes(made, tmp_path, capsys, drop_manifest):
    folder = shutil.copytree(made, tmp_path / "train")
    reference = files(made)
    shard_path(folder, 1).unlink()
    if drop_manifest:
        (folder / "manifest.json").unlink()
    capsys.readouterr()
    assert datagen(folder) == 0
    assert "1 shards already done, 1 to make" in capsys.readouterr().err
    assert files(folder) == reference
