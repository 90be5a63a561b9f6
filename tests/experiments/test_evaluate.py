"""The evaluation harness: paired sequences, rows, resumability, foreign configs, the report."""

import json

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
    # the example figure's choice, in words, is in the summary and its summary.json
    assert isinstance(summary["example"], str) and summary["example"]
    assert json.loads((tmp_path / "summary.json").read_text())["example"] == summary["example"]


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
    with LocalCluster(  # ports (0: no 8787) and files of its own (docs/testing.md)
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None,
        scheduler_port=0, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        local_directory=str(tmp_path / "scratch"),
    ) as cluster:  # fmt: skip
        run_evaluation(cfg, tmp_path / "out", scheduler=cluster.scheduler_address)
    a, b = ev.load_rows(folder), ev.load_rows(tmp_path / "out")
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


# -- the checks before any work: results folder, model weights, model world ------------------
def test_a_results_folder_of_another_config_names_the_differing_fields(tmp_path):
    base = dict(envs=(20000, 20001), policies=("myopic",))
    ev.prepare_results_folder(tmp_path, ev.ExperimentConfig(**base, model="a.pt"))
    ev._check_config(tmp_path, ev.ExperimentConfig(**base, model="b.pt"))  # model path: the same
    other = ev.ExperimentConfig(**base, model="b.pt", sequences=3, length=4)
    with pytest.raises(ev.FolderConflict) as exc:
        ev._check_config(tmp_path, other)
    message = str(exc.value)
    # the changed fields, in config order, and not the model path (not part of the rows)
    assert f"{tmp_path / ev.CONFIG}: made by another configuration" in message
    assert "(differs in sequences, length);" in message and "model" not in message
    assert message.endswith("; use another output folder, or force=True to start over")


def test_a_field_left_out_at_its_default_is_named_when_the_other_sets_it(tmp_path):
    base = dict(envs=(20000, 20001), policies=("myopic",), model="a.pt")
    ev.prepare_results_folder(tmp_path, ev.ExperimentConfig(**base))  # ap_weight left out: 1
    for field, value in (("ap_weight", 2.0), ("horizon", 2)):
        with pytest.raises(ev.FolderConflict, match=rf"\(differs in {field}\);"):
            ev._check_config(tmp_path, ev.ExperimentConfig(**base, **{field: value}))


def _loaded(monkeypatch, path, nan=(), target_scale=1.0):
    """``path`` as if loaded (in load_estimator's cache): a small model with the parameters
    ``nan`` set to NaN, and ``target_scale``. A checkpoint file cannot hold these (load_checkpoint
    refuses it as damaged): check_model is the guard for an estimator that got past it."""
    import torch

    from antplan.domains import get_domain
    from antplan.learning.estimator import Estimator
    from antplan.learning.model import AntModel, ModelConfig

    model = AntModel(ModelConfig(in_features=get_domain("blockworld").graph.n_features, hidden=4))
    with torch.no_grad():
        for n, w in model.named_parameters():
            if n in nan:
                w.fill_(float("nan"))
    monkeypatch.setitem(ev._ESTIMATORS, path, Estimator(model, target_scale=target_scale))
    return [n for n, _ in model.named_parameters() if n in nan]


def test_a_model_with_non_finite_weights_is_refused_naming_the_first(monkeypatch):
    _loaded(monkeypatch, "ok.pt")
    ev.check_model("ok.pt")  # finite: accepted
    bad = _loaded(monkeypatch, "nan.pt", nan={"head.bias", "convs.0.lin_l.weight"})
    with pytest.raises(AntplanError) as exc:
        ev.check_model("nan.pt")
    message = str(exc.value)
    assert (
        message == f"nan.pt: model weights '{bad[0]}' are not finite (NaN or infinite); retrain it"
    )
    assert len(bad) == 2 and bad[1] not in message


@pytest.mark.parametrize("scale", [float("nan"), float("inf")])
def test_a_model_with_a_non_finite_target_scale_is_refused(monkeypatch, scale):
    _loaded(monkeypatch, "scale.pt", target_scale=scale)
    with pytest.raises(AntplanError) as exc:
        ev.check_model("scale.pt")
    assert str(exc.value).startswith("scale.pt: model target_scale are not finite")


def test_check_model_world_refuses_by_default_and_names_the_force(tmp_path):
    from antplan.domains.blockworld import WorldConfig

    model = _checkpoint(tmp_path / "m.pt", WorldConfig().to_json())
    with pytest.raises(ev.WorldMismatch) as exc:
        ev.check_model_world(_ap_config(model, WorldConfig(colour_match=1.0).to_json()))
    assert str(exc.value).endswith(
        "; use the model's world config, or force_world=True to evaluate anyway"
    )


def test_check_model_world_refuses_another_domain_or_a_bad_recorded_world(tmp_path):
    import dataclasses

    cfg = _ap_config(_checkpoint(tmp_path / "m.pt", {"colour_match": "x"}), None)
    with pytest.raises(AntplanError) as exc:
        ev.check_model_world(dataclasses.replace(cfg, domain="restaurant"))
    assert str(exc.value) == f"{cfg.model}: trained on domain blockworld, evaluating restaurant"
    with pytest.raises(AntplanError) as exc:
        ev.check_model_world(cfg)
    message = str(exc.value)
    assert message.startswith(f"{cfg.model}: checkpoint field 'world': ")
    assert "colour_match" in message and "'x'" in message


def test_check_model_world_warns_naming_a_model_without_a_world(tmp_path, caplog):
    import logging

    model = _checkpoint(tmp_path / "old.pt", None)
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.evaluate"):
        ev.check_model_world(_ap_config(model, {"colour_match": 1.0}))
    (record,) = caplog.records
    text = record.getMessage()
    assert text.startswith(f"{model} records no world config (made before antplan recorded it); ")
    assert text.endswith("; not checked against the evaluation's")


def test_config_errors_name_the_field_and_its_value():
    from antplan.experiments.execution import ConfigError

    with pytest.raises(ConfigError) as exc:
        ev.ExperimentConfig(envs=(1, 2), policies=("myopic", "bogus"))
    assert exc.value.field == "policies" and exc.value.value == "myopic,bogus"
    assert str(exc.value).startswith("policies myopic,bogus: expected distinct names from myopic, ")
    ev.ExperimentConfig(envs=(1, 2), policies=("myopic",), prep_iterations=0)  # the boundary
    with pytest.raises(ConfigError) as exc:
        ev.ExperimentConfig(envs=(1, 2), policies=("myopic",), prep_iterations=-1)
    assert (exc.value.field, exc.value.value) == ("prep_iterations", -1)
    assert str(exc.value).endswith(" -1: expected a non-negative number")


def test_hand_edited_config_fields_are_named():
    with pytest.raises(AntplanError, match=r"has unknown fields \['bogus'\]$"):
        ev.ExperimentConfig.from_json({"envs": [1, 2], "bogus": 1})
    with pytest.raises(AntplanError, match=r"^field 'config.envs': expected \[START, STOP\]"):
        ev.ExperimentConfig.from_json({"envs": [1, 2, 3]})


@requires_native
def test_rerun_logs_what_is_done_and_the_rows_are_typed(results, caplog):
    import logging

    import pyarrow.parquet as pq

    cfg, folder = results
    with caplog.at_level(logging.INFO, logger="antplan.experiments.evaluate"):
        run_evaluation(cfg, folder, workers=1)
    n = len(cfg.seeds)
    head = f"{n} environments x {cfg.sequences} sequences x {cfg.length} tasks, planners "
    line = next(r.getMessage() for r in caplog.records if r.getMessage().startswith(head))
    assert line == f"{head}{','.join(cfg.policies)}; {n} done, 0 to run on 1 local worker"
    rows = ev.load_rows(folder)
    assert (
        rows["deviated"].dtype == bool and not rows["deviated"][rows["planner"] == "myopic"].any()
    )
    meta = pq.ParquetFile(shard_path(folder, 20000)).metadata
    assert meta.row_group(0).column(0).compression == "ZSTD"


@requires_native
def test_forced_rerun_redoes_every_shard_of_another_config(results, tmp_path):
    import shutil

    cfg, folder = results
    copy = shutil.copytree(folder, tmp_path / "r")
    other = ev.ExperimentConfig.from_json({**cfg.to_json(), "sequences": 3})
    assert ev.prepare_results_folder(copy, other, force=True) == list(other.seeds)
    # config.json is now the other configuration's, the shards still the old one's
    first = shard_path(copy, other.seeds[0])
    with pytest.raises(AntplanError) as exc:
        ev.result_shards(copy)
    assert str(exc.value) == f"{first}: made by another configuration than {copy / ev.CONFIG}"


def test_policies_use_the_configured_backend_and_load_no_unneeded_model():
    from antplan.planning import get_planner

    cfg = ev.ExperimentConfig(
        envs=(1, 2), policies=("myopic",), model="no-such-model.pt", backend="python"
    )
    policies = ev.build_policies(cfg, cfg.policies)  # myopic needs no model: not loaded
    assert type(policies["myopic"].planner) is type(get_planner("python"))


@requires_native
def test_a_planner_limit_names_the_decision_and_keeps_the_finished_maps(tmp_path, monkeypatch):
    """A search that reaches its memory limit on the second map stops the evaluation with
    one line naming the map, sequence, policy, task and the limit; the first map's shard stays,
    and the re-run plans only the second."""
    from antplan.core.types import PlanResult, Status
    from antplan.domains.restaurant.planners import native

    cfg = ev.ExperimentConfig(
        envs=(20000, 20002), sequences=1, length=2, policies=("myopic",), backend="native",
        domain="restaurant", task_mix="family",
    )  # fmt: skip
    solve = native.NativePlanner.solve

    def limited(self, env, state, goal):
        if env.seed == 20001:
            return PlanResult(Status.OUT_OF_MEMORY, stats={"message": self.limit_message(-2)})
        return solve(self, env, state, goal)

    monkeypatch.setattr(native.NativePlanner, "solve", limited)
    want = (r"^environment 20001, sequence 0: policy myopic, task index 0 \(.*\): .*returned "
            r"out-of-memory .*\(native planner: memory limit \(2048 MB\) reached\)$")  # fmt: skip
    with pytest.raises(AntplanError, match=want):
        run_evaluation(cfg, tmp_path, workers=1)
    kept = shard_path(tmp_path, 20000)
    before = kept.stat().st_mtime_ns
    assert ev.prepare_results_folder(tmp_path, cfg) == [20001]
    monkeypatch.setattr(native.NativePlanner, "solve", solve)
    run_evaluation(cfg, tmp_path, workers=1)
    assert kept.stat().st_mtime_ns == before and shard_path(tmp_path, 20001).is_file()
