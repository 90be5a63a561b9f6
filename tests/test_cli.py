"""The CLI of issue 2: env new/show, tasks, plan, demo; bad input gives one line and exit 2."""

import json

import pytest

from antplan import cli
from antplan.domains.blockworld import Env, generate
from antplan.planning.fast_downward import DRIVER_ENV_VAR
from antplan.planning.simulate import validate


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    assert cli.main(["env", "new", "--seed", "0", "-o", str(d / "env.json")]) == 0
    env = generate(0)
    data = env.to_json()
    (d / "state.json").write_text(json.dumps(env.state_to_json(env.initial_state)))
    (d / "task.json").write_text(json.dumps(env.tasks[0][0].to_json()))
    (d / "bad.json").write_text("{not json")
    broken = dict(data)
    del broken["blocks"]
    (d / "missing.json").write_text(json.dumps(broken))
    (d / "wrongtype.json").write_text(json.dumps({**data, "seed": "zero"}))
    state = env.state_to_json(env.initial_state)
    first, second = env.blocks[0].name, env.blocks[1].name
    state["blocks"][second] = state["blocks"][first]
    (d / "two.json").write_text(json.dumps(state))
    task = env.tasks[0][0].to_json()
    task["directives"][0]["block"] = 7
    (d / "badtask.json").write_text(json.dumps(task))
    return d


def test_help_has_examples(capsys):
    for argv in (["env"], ["env", "new"], ["env", "show"], ["tasks"], ["plan"], ["demo"]):
        with pytest.raises(SystemExit) as exc:
            cli.main([*argv, "--help"])
        assert exc.value.code == 0
        out = capsys.readouterr().out
        assert "examples:\n  antplan " in out, argv


def test_env_new_is_deterministic(files, capsys, tmp_path):
    code, out, _ = run(capsys, "env", "new", "--seed", 0, "-o", tmp_path / "again.json")
    assert code == 0 and "environment 0" in out
    assert (tmp_path / "again.json").read_bytes() == (files / "env.json").read_bytes()
    env = Env.from_json(json.loads((files / "env.json").read_text()))
    assert json.dumps(env.to_json()) == json.dumps(generate(0).to_json())


def test_env_new_with_config(capsys, tmp_path):
    (tmp_path / "cfg.json").write_text(json.dumps({"obstacles": [0, 0]}))
    code, _, _ = run(
        capsys,
        "env",
        "new",
        "--seed",
        4,
        "--config",
        tmp_path / "cfg.json",
        "-o",
        tmp_path / "e.json",
    )
    assert code == 0
    assert json.loads((tmp_path / "e.json").read_text())["obstacles"] == []


def test_tasks(files, capsys):
    code, out, _ = run(capsys, "tasks", files / "env.json", "--json")
    listed = json.loads(out)
    env = generate(0)
    assert code == 0 and [t["task"] for t in listed] == [str(t) for t, _ in env.tasks]
    assert sum(t["probability"] for t in listed) == pytest.approx(1.0)
    code, out, _ = run(capsys, "tasks", files / "env.json")
    assert code == 0 and str(env.tasks[0][0]) in out


@pytest.fixture(scope="module")
def planned(files):
    """One `plan --json -o` call shared by the plan and show tests."""
    import contextlib
    import io

    buf = io.StringIO()
    task = str(generate(0).tasks[1][0])
    with contextlib.redirect_stdout(buf):
        code = cli.main(
            [
                "plan",
                str(files / "env.json"),
                "--task",
                task,
                "--backend",
                "fd",
                "--json",
                "-o",
                str(files / "plan.json"),
            ]
        )
    assert code == 0
    return task, json.loads(buf.getvalue())


@pytest.mark.fd
def test_plan_json(files, planned):
    task, record = planned
    assert set(record) == {"status", "cost", "actions", "planner", "seconds"}
    assert record["status"] == "solved" and record["planner"] == "fd" and record["seconds"] > 0
    env = generate(0)
    from antplan.domains.blockworld import Task

    trace = validate(
        env, env.initial_state, [tuple(a) for a in record["actions"]], Task.parse(task).goal()
    )
    assert trace.cost == record["cost"]
    assert json.loads((files / "plan.json").read_text()) == record


@pytest.mark.fd
def test_plan_readable_from_files(files, capsys):
    code, out, _ = run(
        capsys,
        "plan",
        files / "env.json",
        "--task-file",
        files / "task.json",
        "--state",
        files / "state.json",
        "--backend",
        "fd",
        "--search",
        "astar(lmcut())",
    )
    assert code == 0 and "total cost" in out and "move start" in out


@pytest.mark.fd
def test_env_show(files, planned, capsys, tmp_path):
    for extra in ([], ["--state", files / "state.json"], ["--plan", files / "plan.json"]):
        out = tmp_path / "x.png"
        code, _, err = run(capsys, "env", "show", files / "env.json", *extra, "-o", out)
        assert code == 0, err
        assert out.read_bytes()[:4] == b"\x89PNG"
        out.unlink()
    (tmp_path / "bare.json").write_text(json.dumps(planned[1]["actions"]))
    code, _, _ = run(
        capsys, "env", "show", files / "env.json", "--plan", tmp_path / "bare.json", "-o", out
    )
    assert code == 0 and out.exists()


@pytest.mark.fd
def test_demo(capsys, tmp_path):
    out = tmp_path / "demo"
    code, stdout, err = run(capsys, "demo", "-o", out, "--seed", 1, "--tasks", 2)
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    assert names == {
        "env.json",
        "task-1.json",
        "task-2.json",
        "task-1.png",
        "task-2.png",
        "overview.png",
        "summary.json",
    }
    env = Env.from_json(json.loads((out / "env.json").read_text()))
    summary = json.loads((out / "summary.json").read_text())
    state = env.initial_state
    for k in (1, 2):
        step = json.loads((out / f"task-{k}.json").read_text())
        assert env.state_from_json(step["start_state"]) == state
        from antplan.domains.blockworld import Task

        trace = validate(
            env, state, [tuple(a) for a in step["plan"]["actions"]], Task.parse(step["task"]).goal()
        )
        assert trace.cost == step["plan"]["cost"] == summary["tasks"][k - 1]["cost"]
        state = trace.end
        assert env.state_from_json(step["end_state"]) == state
    assert f"total cost {summary['total_cost']}" in stdout
    # An unrelated non-empty folder is refused.
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "keep.txt").write_text("mine")
    code, _, err = run(capsys, "demo", "-o", tmp_path / "other", "--tasks", 1)
    assert code == 2 and "not an empty folder" in err
    assert [p.name for p in (tmp_path / "other").iterdir()] == ["keep.txt"]


BAD = {
    "unknown block": (["plan", "{env}", "--task", "Z:red"], "unknown block 'Z'"),
    "unknown region": (["plan", "{env}", "--task", "A:pink"], "unknown region 'pink'"),
    "unsatisfiable task": (["plan", "{env}", "--task", "B:red,C:red,D:red"], "holds only 2"),
    "malformed task string": (["plan", "{env}", "--task", "A-red"], "bad directive"),
    "bad JSON env": (["plan", "{d}/bad.json", "--task", "A:red"], "not valid JSON"),
    "missing env file": (["plan", "{d}/nope.json", "--task", "A:red"], "no such file"),
    "missing field": (["plan", "{d}/missing.json", "--task", "A:red"], "field 'blocks' is missing"),
    "wrong type": (["plan", "{d}/wrongtype.json", "--task", "A:red"], "field 'seed'"),
    "two blocks in one location": (
        ["plan", "{env}", "--state", "{d}/two.json", "--task", "A:red"],
        "both at",
    ),
    "state file is not a state": (
        ["plan", "{env}", "--state", "{env}", "--task", "A:red"],
        "field 'schema'",
    ),
    "bad task file": (["plan", "{env}", "--task-file", "{d}/badtask.json"], "directives[0].block"),
    "task file is bad JSON": (["plan", "{env}", "--task-file", "{d}/bad.json"], "not valid JSON"),
    "missing driver": (["plan", "{env}", "--task", "A:red", "--backend", "fd"], "driver not found"),
    "time-out": (
        ["plan", "{env}", "--task", "B:red,C:green", "--backend", "fd", "--time-limit", "0.05"],
        "timeout",
    ),
    "search for native": (
        ["plan", "{env}", "--task", "A:red", "--backend", "native", "--search", "astar(hmax())"],
        "fd only",
    ),
    "bad search string": (
        ["plan", "{env}", "--task", "A:red", "--backend", "fd", "--search", "astar(nosuch())"],
        "nosuch",
    ),
    "bad plan file": (["env", "show", "{env}", "--plan", "{d}/state.json"], "field 'actions'"),
    "inapplicable plan": (["env", "show", "{env}", "--plan", "{d}/badplan.json"], "plan action 0"),
    "bad config": (["env", "new", "--seed", "1", "--config", "{d}/badcfg.json"], "'size'"),
    "negative seed": (["env", "new", "--seed", "-3"], "--seed -3"),
    "unknown domain": (["env", "new", "--seed", "1", "--domain", "kitchen"], "--domain kitchen"),
    "unknown backend": (["plan", "{env}", "--task", "A:red", "--backend", "ff"], "'ff'"),
}


FD_CASES = {"time-out", "bad search string"}
"""The cases that run Fast Downward."""


@pytest.mark.parametrize(
    "case", [pytest.param(c, marks=pytest.mark.fd) if c in FD_CASES else c for c in sorted(BAD)]
)
def test_bad_input(case, files, capsys, monkeypatch, tmp_path):
    (files / "badplan.json").write_text(json.dumps([["move", "red_0", "blue_0"]]))
    (files / "badcfg.json").write_text(json.dumps({"size": "big"}))
    if case == "missing driver":
        monkeypatch.setenv(DRIVER_ENV_VAR, str(tmp_path / "no" / "fast-downward.py"))
    argv, message = BAD[case]
    argv = [a.format(env=files / "env.json", d=files) for a in argv]
    output = tmp_path / ("out.png" if argv[:2] == ["env", "show"] else "out.json")
    code, out, err = run(capsys, *argv, "-o", output)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("antplan: error: "), err
    assert message in lines[0]
    assert not output.exists()
    assert [p.name for p in tmp_path.iterdir()] == []  # no temporary leftovers either


@pytest.mark.fd
def test_deprecated_planner_flag_warns_once_and_plans_the_same(files, planned, capsys):
    task, record = planned
    code, out, err = run(capsys, "plan", files / "env.json", "--task", task, "--planner", "fd",
                         "--json")  # fmt: skip
    assert code == 0
    assert err.splitlines() == ["antplan: warning: --planner is deprecated; use --backend"]
    got = json.loads(out)
    assert (got["status"], got["cost"], got["actions"], got["planner"]) == (
        record["status"],
        record["cost"],
        record["actions"],
        record["planner"],
    )


def test_help_names_backend_and_policies(capsys):
    for argv, flag in ((["plan"], "--backend"), (["datagen"], "--domain"),
                       (["evaluate"], "--policies"), (["reproduce"], "--domain"),
                       (["env", "new"], "--domain")):  # fmt: skip
        with pytest.raises(SystemExit):
            cli.main([*argv, "--help"])
        assert flag in capsys.readouterr().out, argv


def test_experiments_reproduce_does_not_import_the_command_line():
    """The library's pipeline runs below the CLI: importing and running the stages' entry
    points pulls in no ``antplan.commands`` or ``antplan.cli`` module."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import antplan.experiments.reproduce as r, antplan.experiments.datagen as d\n"
        "import antplan.experiments.evaluate as e, antplan.experiments.report\n"
        "cfg = d.DatagenConfig(range(0, 1), 2, d.resolve_backend(None))\n"
        "e.ExperimentConfig(envs=(20000, 20001), policies=('myopic',))\n"
        "top = ('antplan.commands', 'antplan.cli')\n"
        "print(sorted(m for m in sys.modules if m.startswith(top)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
