"""Weighted policy variants (``NAME@wW``) and the acceptance rule through the evaluation and
the report: a variant runs on the same sequences at its own weight, its rows carry its name,
Table I labels it, and an oracle variant stays within --oracle-envs."""

import pytest

from antplan.anticipation.planners import make_planner
from antplan.core.errors import AntplanError
from antplan.experiments import evaluate as ev
from antplan.experiments.report import label, ordered, write_report
from markers import requires_native


@requires_native
def test_a_weighted_variant_is_its_policy_at_that_weight(tmp_path):
    cfg = ev.ExperimentConfig(
        envs=(20000, 20002), sequences=2, length=4, oracle_envs=1, backend="native",
        policies=("myopic", "oracle-ap@w1", "oracle-ap"), ap_weight=25.0,
    )  # fmt: skip
    ev.run_evaluation(cfg, tmp_path / "r", workers=1)
    rows = ev.load_rows(tmp_path / "r")
    assert set(rows["planner"][rows["env"] == 20001]) == {"myopic"}  # oracle-envs holds
    env = cfg.generate(20000)
    for name, weight in (("oracle-ap@w1", 1.0), ("oracle-ap", 25.0)):
        policy = make_planner(name, ap_weight=cfg.ap_weight)
        assert policy.weight == weight
        for s in range(cfg.sequences):
            run = ev.run_policies(cfg, env, s, {name: policy})[name]
            m = (rows["env"] == 20000) & (rows["sequence"] == s) & (rows["planner"] == name)
            assert list(rows["cost"][m]) == [d.cost for d in run.decisions]
    summary = write_report(tmp_path / "r", tmp_path / "report")
    entries = {e["planner"]: e["label"] for e in summary["table"]}
    assert list(entries) == ["myopic", "oracle-ap", "oracle-ap@w1"]
    assert entries["oracle-ap@w1"] == "Oracle A.P. (exact V_AP) (cost + 1 V)"


def test_labels_order_and_bad_names():
    assert label("prep-ap@w1") == "Prep + A.P. (cost + 1 V)" and label("ap") == "A.P."
    assert ordered(["prep-ap@w1", "zz", "ap@w2", "ap", "myopic", "ap@w1"]) == [
        "myopic", "ap", "ap@w1", "ap@w2", "prep-ap@w1", "zz"]  # fmt: skip
    with pytest.raises(AntplanError, match="expected distinct names"):
        ev.ExperimentConfig(policies=("myopic", "myopic@w1"))
    with pytest.raises(AntplanError, match="accept below: expected one of all, below-myopic"):
        ev.ExperimentConfig(policies=("myopic",), accept="below")
    cfg = ev.ExperimentConfig(policies=("myopic", "oracle-ap"), accept="below-myopic")
    assert cfg.to_json()["accept"] == "below-myopic"
    assert "accept" not in ev.ExperimentConfig(policies=("myopic",)).to_json()


def test_reproduce_refuses_a_bad_weight_or_rule_before_any_work(tmp_path, capsys):
    from antplan import cli

    out = tmp_path / "run"
    for argv, said in ((["--ap-weight", "0"], "--ap-weight 0.0: expected a number above 0"),
                       (["--accept", "some"], "argument --accept: invalid choice")):  # fmt: skip
        try:
            code = cli.main(["reproduce", "--scale", "smoke", *argv, "-o", str(out)])
        except SystemExit as exc:  # argparse's own refusal
            code = exc.code
        assert code == 2 and not out.exists()
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert said in err and err.startswith("antplan") and "error" in err
