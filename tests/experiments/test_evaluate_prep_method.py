"""``ExperimentConfig.prep_method`` / ``antplan evaluate --prep-method``: the preparation method of
the prep policies (the paper's hill-climbing or the restaurant follow-up's annealing)."""

import json

import numpy as np
import pytest

from antplan.anticipation.planners import make_planner
from antplan.cli import main
from antplan.core.errors import AntplanError
from antplan.core.io import file_sha256
from antplan.domains import get_domain
from antplan.experiments import evaluate as ev
from antplan.experiments.execution import ConfigError
from antplan.planning.simulate import simulate

ITERATIONS = 50
BASE = {
    "envs": (20000, 20001),
    "sequences": 1,
    "length": 2,
    "policies": ("myopic", "oracle-prep"),
    "prep_iterations": ITERATIONS,
    "domain": "restaurant",
    "task_mix": "family",
}


def config(**kw):
    return ev.ExperimentConfig(**{**BASE, **kw})


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("antplan: error: "), err
    return err[0]


# -- the configuration ------------------------------------------------------------------------
def test_prep_method_round_trips_and_is_left_out_at_its_default():
    anneal = config(prep_method="anneal")
    data = anneal.to_json()
    assert data["prep_method"] == "anneal"
    again = ev.ExperimentConfig.from_json(json.loads(json.dumps(data)))
    assert again == anneal and again.prep_method == "anneal"
    assert again.fingerprint() == anneal.fingerprint()

    climb = config()
    assert climb.prep_method == "hill-climb" == config(prep_method="hill-climb").prep_method
    assert "prep_method" not in climb.to_json()
    assert {k: v for k, v in data.items() if k != "prep_method"} == climb.to_json()
    assert ev.ExperimentConfig.from_json(climb.to_json()).prep_method == "hill-climb"
    assert ev.ExperimentConfig.from_json({**climb.to_json(), "prep_method": "hill-climb"}) == climb
    assert anneal.fingerprint() != climb.fingerprint()  # another experiment


@pytest.mark.parametrize("bad", ["bogus", "Anneal", "hill_climb", ""])
def test_a_bad_prep_method_is_a_config_error_naming_the_field(bad):
    with pytest.raises(ConfigError) as caught:
        config(prep_method=bad)
    exc = caught.value
    assert exc.field == "prep_method"
    message = str(exc)
    assert "\n" not in message and "prep_method" in message
    assert "hill-climb" in message and "anneal" in message
    with pytest.raises(AntplanError, match="prep_method"):
        ev.ExperimentConfig.from_json({**config().to_json(), "prep_method": bad})


def test_a_prep_method_of_the_wrong_json_kind_is_refused_naming_it():
    with pytest.raises(AntplanError, match="prep_method"):
        ev.ExperimentConfig.from_json({**config().to_json(), "prep_method": 3})


def _constant(env, states):
    return np.zeros(len(states))


def test_make_planner_passes_the_method_to_the_prep_policies():
    for method in ("hill-climb", "anneal"):
        for name in ("prep-myopic", "prep-ap"):
            policy = make_planner(name, _constant, prep_method=method, prep_iterations=7)
            assert (policy.method, policy.iterations) == (method, 7)
    assert make_planner("prep-myopic", _constant).method == "hill-climb"
    # oracle-prep hill-climbs on the exact V_AP whatever the learned policies do
    from antplan.anticipation.planners import ORACLE_PREP_ROUNDS

    assert make_planner("oracle-prep", prep_iterations=7).method == "hill-climb"
    oracle = make_planner("oracle-prep", prep_iterations=7, prep_method="anneal")
    assert (oracle.method, oracle.iterations) == ("hill-climb", ORACLE_PREP_ROUNDS)
    with pytest.raises(AntplanError, match="hill-climb"):
        make_planner("prep-myopic", _constant, prep_method="bogus").prepare(
            get_domain("restaurant").generate(0), None, np.random.default_rng(0)
        )


# -- the command line -------------------------------------------------------------------------
def test_cli_refuses_an_unknown_prep_method_with_one_line_and_exit_2(tmp_path, capsys):
    out = tmp_path / "r"
    argv = ["evaluate", "--domain", "restaurant", "--envs", "20000:20001", "--policies",
            "myopic,oracle-prep", "-o", str(out), "--prep-method", "bogus"]  # fmt: skip
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    line = one_line_error(capsys)
    assert "--prep-method" in line and "bogus" in line, line
    assert not out.exists()


def test_cli_records_the_prep_method_in_config_json(tmp_path, capsys):
    out = tmp_path / "r"
    argv = ["evaluate", "--domain", "restaurant", "--envs", "20000:20001", "--sequences", "1",
            "--length", "2", "--policies", "myopic,oracle-prep", "--task-mix", "family",
            "--prep-iterations", str(ITERATIONS), "--prep-method", "anneal", "--workers", "1",
            "-o", str(out)]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads((out / "config.json").read_text())
    assert doc["config"]["prep_method"] == "anneal" and doc["config"]["domain"] == "restaurant"
    assert ev.load_config(out) == config(prep_method="anneal")
    rows = ev.load_rows(out)
    assert sorted(set(rows["planner"])) == ["myopic", "oracle-prep"]


# -- running it -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def model(tmp_path_factory):
    """A tiny restaurant estimator (2 environments x 8 labelled states, one epoch)."""
    from antplan.experiments.datagen import DatagenConfig, run_datagen
    from antplan.learning.train import TrainConfig, train

    root = tmp_path_factory.mktemp("prep-method-model")
    run_datagen(DatagenConfig(range(0, 2), 8, "native", domain="restaurant"), root / "train", 1)
    path = root / "model.pt"
    train(TrainConfig(train=str(root / "train"), output=str(path), epochs=1, decision_envs=0))
    return path


def learned(model, **kw):
    return config(
        policies=("myopic", "prep-myopic"), model=str(model), model_sha256=file_sha256(model), **kw
    )


@pytest.fixture(scope="module")
def evaluated(model, tmp_path_factory):
    """method -> (config, results folder) of a one-sequence restaurant evaluation."""
    root = tmp_path_factory.mktemp("prep-method")
    out = {}
    for method in ("hill-climb", "anneal"):
        cfg = learned(model, prep_method=method)
        ev.run_evaluation(cfg, root / method, workers=1)
        out[method] = (cfg, root / method)
    return out


def test_anneal_prepares_otherwise_than_hill_climbing(evaluated):
    preps, starts = {}, {}
    for method, (cfg, folder) in evaluated.items():
        assert ev.load_config(folder).prep_method == method
        env, runs = ev.replay(cfg, 20000, 0, ("myopic", "prep-myopic"))
        run = runs["prep-myopic"]
        prep = run.preparation
        assert prep is not None and prep.method == method
        assert len(prep.trace) == ITERATIONS and np.isfinite(prep.trace).all()
        trace = simulate(env, run.start, prep.actions)  # the preparation plan is executable
        assert (trace.end, trace.cost) == (prep.state, prep.cost)
        assert runs["myopic"].preparation is None
        # the rows of the evaluation are this replay's
        rows = ev.load_rows(folder)
        mine = rows["planner"] == "prep-myopic"
        first = mine & (rows["index"] == 0)
        assert rows["prep_cost"][first].tolist() == [prep.cost]
        assert (rows["prep_cost"][mine & (rows["index"] > 0)] == 0).all()
        costs = rows["cost"][mine][np.argsort(rows["index"][mine])]
        assert costs.tolist() == [d.cost for d in run.decisions]
        preps[method], starts[method] = prep, run.start
    assert starts["anneal"] == starts["hill-climb"]  # the same sequence
    a, h = preps["anneal"], preps["hill-climb"]
    assert a.initial_estimate == pytest.approx(h.initial_estimate)  # the same model, same start
    assert (a.state, a.actions, a.trace.tobytes()) != (h.state, h.actions, h.trace.tobytes())
    assert a.moves > 0  # annealing did move
    assert min(a.trace) <= a.initial_estimate or a.state != starts["anneal"]


def test_anneal_preparation_is_deterministic(evaluated):
    cfg, _ = evaluated["anneal"]
    runs = [ev.replay(cfg, 20000, 0, ("prep-myopic",))[1]["prep-myopic"] for _ in range(2)]
    p, q = (r.preparation for r in runs)
    assert (p.state, p.actions, p.cost, p.trace.tobytes()) == (
        q.state,
        q.actions,
        q.cost,
        q.trace.tobytes(),
    )
