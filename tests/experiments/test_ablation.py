"""Issue 15: the ablation report on a smoke-sized run, and the configuration's new fields."""

import json
from dataclasses import replace

import pytest

from antplan.cli import main
from antplan.experiments.ablation import SIZES, AblationConfig, run_ablation, summarise_ablation
from antplan.experiments.evaluate import ExperimentConfig, load_rows
from antplan.experiments.execution import ConfigError


@pytest.fixture(scope="module")
def ablation(tmp_path_factory):
    out = tmp_path_factory.mktemp("ablation")
    small = replace(SIZES["smoke"], eval_envs=(20000, 20003), sequences=2, length=3)
    cfg = AblationConfig(small, "cost_scale", (1.0, 5.0), ("alg1", "wide:1"))
    return out, run_ablation(cfg, out)


def test_the_ablation_report_has_every_cell_with_intervals(ablation):
    out, summary = ablation
    cells = {(c["value"], c["generator"]): c for c in summary["cells"]}
    assert set(cells) == {(v, g) for v in (1.0, 5.0) for g in ("alg1", "wide:1")}
    for (value, gen), c in cells.items():
        rows = load_rows(out / f"cost_scale-{value:g}" / f"results-{gen.replace(':', '-')}")
        my, ap = (rows["cost"][rows["planner"] == p].sum() for p in ("myopic", "ap"))
        assert c["ap"]["improvement"]["point"] == pytest.approx(100 * (1 - ap / my))
        for p in ("ap", "oracle-ap"):
            imp = c[p]["improvement"]
            assert imp["lo"] <= imp["point"] <= imp["hi"]  # 3 environments: intervals defined
            mask = rows["planner"] == p
            assert c[p]["candidates_per_decision"] == pytest.approx(rows["candidates"][mask].mean())
        assert ("vs_alg1" in c) == (gen != "alg1")
    wide, alg1 = cells[(1.0, "wide:1")], cells[(1.0, "alg1")]
    assert wide["ap"]["candidates_per_decision"] > alg1["ap"]["candidates_per_decision"]
    text = (out / "report" / "ablation.md").read_text()
    assert text.count("\n| ") == 5 and "[" in text  # header + 4 cells, intervals shown
    assert (out / "report" / "ablation_gain.png").stat().st_size > 10_000
    assert json.loads((out / "report" / "ablation.json").read_text())["field"] == "cost_scale"


def test_the_report_command_redraws_it_from_the_runs(ablation, tmp_path, capsys):
    out, summary = ablation
    assert main(["report", str(out), "-o", str(tmp_path / "again")]) == 0
    assert (tmp_path / "again" / "ablation.md").read_text() == (
        out / "report" / "ablation.md"
    ).read_text()
    again = summarise_ablation(out)
    assert [c["generator"] for c in again["cells"]] == [c["generator"] for c in summary["cells"]]


def test_default_configs_keep_their_json_and_the_new_fields_round_trip():
    default = ExperimentConfig(policies=("myopic",))
    assert not {"candidates", "horizon", "horizon_samples"} & set(default.to_json())
    wide = ExperimentConfig(policies=("myopic",), candidates="WIDE", horizon=2)
    assert wide.candidates == "wide:1" and wide.to_json()["candidates"] == "wide:1"
    assert ExperimentConfig.from_json(wide.to_json()) == wide
    assert wide.fingerprint() != default.fingerprint()
    assert ExperimentConfig(policies=("myopic",), candidates="alg1").fingerprint() == (
        default.fingerprint()
    )


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--candidates", "wide:9"], "--candidates wide:9: expected one of alg1, wide[:K]"),
        (["--candidates", "deep"], "--candidates deep: expected one of"),
        (["--horizon", "0"], "--horizon 0: expected a number from 1 to 10"),
    ],
)
def test_bad_options_are_one_line_and_leave_nothing(tmp_path, capsys, flags, message):
    out = tmp_path / "res"
    args = ["evaluate", "--envs", "20000:20001", "--policies", "myopic", "-o", str(out)]
    assert main(args + flags) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and not out.exists()


def test_config_errors_name_the_field():
    with pytest.raises(ConfigError) as err:
        ExperimentConfig(policies=("myopic",), candidates="wide:x")
    assert err.value.field == "candidates"


def test_ablation_values_are_checked_before_any_work(tmp_path):
    from antplan.core.errors import AntplanError

    with pytest.raises(AntplanError, match="not a world config field"):
        AblationConfig(SIZES["smoke"], "no_such_field", (1.0,))
    with pytest.raises(AntplanError, match="cost_scale=-1"):
        AblationConfig(SIZES["smoke"], "cost_scale", (-1.0,))
    assert main(["ablation", "--vary", "cost_scale=", "-o", str(tmp_path / "a")]) == 2
    assert not (tmp_path / "a").exists()
