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
