"""The evaluation harness: paired sequences, rows, resumability, foreign configs, the report."""

import numpy as np
import pytest

from antplan.anticipation.planners import Myopic
from antplan.core.errors import AntplanError
from antplan.core.io import shard_path
from antplan.domains.blockworld import generate
from antplan.experiments import evaluate as ev
from antplan.experiments.evaluate import run_evaluation
from antplan.experiments.report import write_report
from markers import requires_native


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("results")
    cfg = ev.ExperimentConfig(
        envs=(20000, 20002),
        sequences=2,
        length=3,
        policies=("myopic", "oracle-ap", "oracle-prep"),
        oracle_envs=1,
        prep_iterations=10,
        backend="native",
    )
    run_evaluation(cfg, folder, workers=1)
    return cfg, folder


@requires_native
def test_rows_are_paired_and_complete(results):
    cfg, folder = results
    rows = ev.load_rows(folder)
    n = len(rows["cost"])
    # env 20000 runs all three planners, env 20001 (beyond --oracle-envs 1) only myopic
    assert n == 2 * 3 * 3 + 2 * 3
    assert set(rows["planner"][rows["env"] == 20001]) == {"myopic"}
    tasks = {}
    for e, s, i, _p, t in zip(
        rows["env"], rows["sequence"], rows["index"], rows["planner"], rows["task"], strict=True
    ):
        tasks.setdefault((e, s, i), set()).add(t)
    assert all(len(v) == 1 for v in tasks.values())  # every planner saw the same task
    prep = rows["prep_cost"][(rows["planner"] == "oracle-prep")]
    assert prep[0] > 0 and (rows["prep_cost"][rows["planner"] != "oracle-prep"] == 0).all()


@requires_native
def test_myopic_rows_equal_an_independent_replay(results):
    cfg, folder = results
    rows = ev.load_rows(folder)
    from antplan.planning import get_planner

    myopic = Myopic(get_planner("native"))
    for seed in (20000, 20001):
        env = generate(seed)
        for s in range(cfg.sequences):
            start, tasks = ev.sequence_setup(cfg, env, s)
            assert start.robot == env.start_place
            state, costs = start, []
            for task in tasks:
                d = myopic(env, state, task)
                costs.append(d.cost)
                state = d.end_state
            m = (rows["env"] == seed) & (rows["sequence"] == s) & (rows["planner"] == "myopic")
            got = rows["cost"][m][np.argsort(rows["index"][m])]
            assert list(got) == costs


@requires_native
def test_rerun_skips_finished_shards_and_refuses_other_configs(results):
    cfg, folder = results
    shard = shard_path(folder, 20000)
    before = shard.stat().st_mtime_ns
    assert ev.prepare_results_folder(folder, cfg) == []
    run_evaluation(cfg, folder, workers=1)
    assert shard.stat().st_mtime_ns == before
    other = ev.ExperimentConfig.from_json({**cfg.to_json(), "sequences": 3})
    with pytest.raises(AntplanError, match="another configuration"):
        ev.prepare_results_folder(folder, other)


def test_config_validation():
    with pytest.raises(AntplanError, match="needed by"):
        ev.ExperimentConfig(policies=("myopic", "ap"))
    with pytest.raises(AntplanError, match="expected distinct names"):
        ev.ExperimentConfig(policies=("myopic", "bogus"))


def test_config_json_keeps_its_keys_and_fingerprint():
    cfg = ev.ExperimentConfig(envs=(20000, 20002), policies=("myopic", "oracle-ap"))
    data = cfg.to_json()
    assert data["planners"] == ["myopic", "oracle-ap"] and "policies" not in data
    assert "domain" not in data
    again = ev.ExperimentConfig.from_json(data)
    assert again == cfg and again.fingerprint() == cfg.fingerprint()


@requires_native
def test_report_from_results(results, tmp_path):
    _, folder = results
    summary = write_report(folder, tmp_path)
    for name in ("table.md", "table.csv", "cost_by_index.png", "example.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0
    planners = [e["planner"] for e in summary["table"]]
    assert planners == ["myopic", "oracle-ap", "oracle-prep"]


def test_cli_errors_are_one_line(tmp_path, capsys):
    from antplan.cli import main

    out = str(tmp_path / "r")
    assert main(["evaluate", "--envs", "9:3", "-o", out]) == 2
    assert main(["evaluate", "--envs", "20000:20001", "--policies", "myopic,nope", "-o", out]) == 2
    assert main(["evaluate", "--envs", "20000:20001", "--policies", "myopic,ap", "-o", out]) == 2
    assert main(["report", str(tmp_path / "missing"), "-o", str(tmp_path / "rep")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 4 and all(line.startswith("antplan: error: ") for line in err)


@requires_native
def test_deprecated_planners_flag_warns_and_runs_the_same(results, tmp_path, capsys):
    from antplan.cli import main

    cfg, folder = results
    argv = ["evaluate", "--envs", "20000:20002", "--sequences", "2", "--length", "3"]
    argv += ["--planners", "myopic,oracle-ap,oracle-prep", "--oracle-envs", "1"]
    argv += ["--prep-iterations", "10", "--planner", "native", "--workers", "1"]
    assert main([*argv, "-o", str(tmp_path / "old")]) == 0
    err = capsys.readouterr().err
    assert "antplan: warning: --planners is deprecated; use --policies" in err
    assert "antplan: warning: --planner is deprecated; use --backend" in err
    assert ev.load_config(tmp_path / "old").fingerprint() == cfg.fingerprint()
    a, b = ev.load_rows(folder), ev.load_rows(tmp_path / "old")
    assert list(a["cost"]) == list(b["cost"]) and list(a["planner"]) == list(b["planner"])


@pytest.mark.dask
@requires_native
def test_dask_scheduler_gives_the_same_rows(results, tmp_path):
    from dask.distributed import LocalCluster

    cfg, folder = results
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        run_evaluation(cfg, tmp_path, scheduler=cluster.scheduler_address)
    a, b = ev.load_rows(folder), ev.load_rows(tmp_path)
    for col in ("env", "sequence", "index", "planner", "task", "cost", "prep_cost", "candidates"):
        assert list(a[col]) == list(b[col]), col


@pytest.mark.parametrize(
    "config, message",
    [
        ({"envs": "x"}, "field 'config.envs': expected list"),
        ({"envs": ["a", 2]}, "field 'config.envs': expected [START, STOP] integers"),
        ({"envs": [1, 2], "sequences": "a"}, "field 'config.sequences': expected int"),
        ({"envs": [1, 2], "planners": [1]}, "field 'config.planners': expected a list"),
        ({"envs": [1, 2], "seed": True}, "field 'config.seed': expected int"),
    ],
)
def test_hand_edited_results_config_is_one_line(tmp_path, capsys, config, message):
    import json

    from antplan.cli import main

    folder = tmp_path / "results"
    (folder / "shards").mkdir(parents=True)
    doc = {"schema": ev.CONFIG_SCHEMA, "version": 1, "config": config}
    (folder / "config.json").write_text(json.dumps(doc))
    assert main(["report", str(folder), "-o", str(tmp_path / "rep")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("antplan: error:") and message in err[0]
    assert not (tmp_path / "rep").exists()


# -- the model's world config against the evaluation's ---------------------------------------
def _checkpoint(path, world):
    """An untrained (but finite) model saved as if trained under ``world`` (None: not recorded)."""
    import torch

    from antplan.domains import get_domain
    from antplan.learning.checkpoint import save_checkpoint
    from antplan.learning.model import AntModel, ModelConfig

    torch.manual_seed(0)
    n = get_domain("blockworld").graph.n_features
    model = AntModel(ModelConfig(in_features=n, hidden=4, layers=3))
    save_checkpoint(
        path, model, domain="blockworld", target_scale=1.0, robot=False, train={}, world=world
    )
    return str(path)


def _ap_config(model, world):
    return ev.ExperimentConfig(
        envs=(20000, 20001),
        sequences=1,
        length=2,
        policies=("myopic", "ap"),
        model=model,
        world=world,
        backend="native",
    )


def test_a_model_of_another_world_is_refused_naming_the_field(tmp_path):
    from antplan.domains.blockworld import WorldConfig

    default = WorldConfig().to_json()
    model = _checkpoint(tmp_path / "m.pt", default)
    ev.check_model_world(_ap_config(model, None))  # the default world: the same
    ev.check_model_world(_ap_config(model, WorldConfig(colour_match=0.5).to_json()))
    other = {**default, "colour_match": 1.0, "tasks": [5, 6]}
    with pytest.raises(ev.WorldMismatch) as exc:
        run_evaluation(_ap_config(model, other), tmp_path / "out", workers=1)
    message = str(exc.value)
    assert "\n" not in message and "field 'colour_match': model 0.5, evaluation 1.0" in message
    assert "1 more field" in message and "force_world=True" in message
    assert not (tmp_path / "out").exists()  # refused before anything was written


@requires_native
def test_forced_or_unrecorded_worlds_run_with_a_warning(tmp_path, caplog):
    import logging

    from antplan.domains.blockworld import WorldConfig

    other = WorldConfig(colour_match=1.0).to_json()
    forced = _checkpoint(tmp_path / "forced.pt", WorldConfig().to_json())
    old = _checkpoint(tmp_path / "old.pt", None)
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.evaluate"):
        run_evaluation(_ap_config(forced, other), tmp_path / "a", workers=1, force_world=True)
        run_evaluation(_ap_config(old, other), tmp_path / "b", workers=1)
    text = caplog.text
    assert "evaluating anyway, as forced" in text and "records no world config" in text
    assert len(ev.load_rows(tmp_path / "a")["cost"]) == len(ev.load_rows(tmp_path / "b")["cost"])


def test_cli_world_mismatch_is_one_line_naming_force(tmp_path, capsys):
    import json

    from antplan.cli import main
    from antplan.domains.blockworld import WorldConfig

    model = _checkpoint(tmp_path / "m.pt", WorldConfig().to_json())
    (tmp_path / "w.json").write_text(json.dumps({"colour_match": 1.0}))
    argv = ["evaluate", "--model", model, "--config", str(tmp_path / "w.json")]
    argv += ["--envs", "20000:20001", "--policies", "myopic,ap", "-o", str(tmp_path / "r")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("antplan: error: ") and "--force" in err[0]
    assert "colour_match" in err[0] and not (tmp_path / "r").exists()


@requires_native
@pytest.mark.reproduce
def test_reproduce_config_reaches_every_stage_and_retraining_is_byte_identical(tmp_path, capsys):
    import json

    from antplan.cli import main
    from antplan.learning.checkpoint import load_checkpoint

    (tmp_path / "w.json").write_text(json.dumps({"colour_match": 1.0}))
    out = tmp_path / "run"
    argv = ["reproduce", "--scale", "smoke", "--config", str(tmp_path / "w.json"), "-o", str(out)]
    assert main(argv) == 0
    recorded = [
        json.loads((out / "scale.json").read_text())["world"],
        json.loads((out / "data" / "train" / "manifest.json").read_text())["config"]["world"],
        json.loads((out / "data" / "test" / "manifest.json").read_text())["config"]["world"],
        load_checkpoint(out / "model.pt").world,
        json.loads((out / "results" / "config.json").read_text())["config"]["world"],
    ]
    assert (
        all(w["colour_match"] == 1.0 for w in recorded)
        and len({json.dumps(w) for w in recorded}) == 1
    )
    first = (out / "model.pt").read_bytes()
    (out / "model.pt").unlink()  # retrained identically, so the results folder accepts it
    assert main(argv) == 0
    assert (out / "model.pt").read_bytes() == first
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"colour_match": 2}))
    capsys.readouterr()
    assert (
        main(["reproduce", "--scale", "smoke", "--config", str(bad), "-o", str(tmp_path / "x")])
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "colour_match" in err[0] and not (tmp_path / "x").exists()


def test_a_family_mix_in_a_domain_without_one_is_refused_before_any_work(tmp_path):
    from antplan.cli import main

    out = tmp_path / "r"
    args = ["evaluate", "--task-mix", "family", "--policies", "myopic"]
    assert main([*args, "--envs", "20000:20001", "--sequences", "1", "-o", str(out)]) == 2
    assert not out.exists()
