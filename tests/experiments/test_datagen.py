"""antplan datagen: labels, determinism, kill -9 and resume, Dask, and bad input."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from antplan.anticipation import labels
from antplan.cli import main
from antplan.core.errors import AntplanError
from antplan.domains.blockworld import generate
from antplan.experiments import datagen as dg
from antplan.planning import get_planner
from markers import HAS_NATIVE, requires_fd

FAST = "native" if HAS_NATIVE else "python"


def files(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones too) by relative path."""
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def datagen(out, envs="0:4", states=10, *extra):
    return main(
        [
            "datagen",
            "--envs",
            envs,
            "--states",
            str(states),
            "-o",
            str(out),
            "--backend",
            FAST,
            "--workers",
            "1",
            *extra,
        ]
    )


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if line.startswith("antplan: error:")]
    assert len(errors) == 1, err
    return errors[0]


# -- pure functions ---------------------------------------------------------------------------
def test_parse_range():
    assert dg.parse_range("0:250") == range(0, 250)
    assert dg.parse_range(" 10000 : 10150 ") == range(10000, 10150)
    for bad, why in [
        ("5:2", "greater"),
        ("3:3", "greater"),
        ("a:b", "integers"),
        ("-1:4", "non-negative"),
        ("7", "integers"),
        ("", "integers"),
    ]:
        with pytest.raises(AntplanError, match=why):
            dg.parse_range(bad)


def test_split_warnings_name_the_other_split():
    assert dg.split_warnings(range(0, 250), "data/train") == []
    assert dg.split_warnings(range(10000, 10150), "data/test") == []
    assert dg.split_warnings(range(20000, 20032), "runs/eval") == []
    (w,) = dg.split_warnings(range(9990, 10010), "data/train")
    assert "test split" in w
    (w,) = dg.split_warnings(range(10000, 10150), "data/train")
    assert "test split" in w and "0-9999" in w
    (w,) = dg.split_warnings(range(19990, 20010), "somewhere")  # intended: split of first seed
    assert "evaluation split" in w
    assert len(dg.split_warnings(range(5, 25000), "x")) == 2


def test_sample_states_are_injective_seeded_per_state_and_robot_at_a_block(envs):
    for env in envs[:5]:
        states = env.sample_states(30)
        assert states == env.sample_states(30)
        assert env.sample_states(7) == states[:7]  # state i depends on (seed, i) only
        assert len(set(states)) > 25
        for s in states:
            env.check_state(s)
            assert s.held == -1 and s.robot in s.blocks
    assert envs[0].sample_states(5) != envs[1].sample_states(5)


def test_sample_states_are_uniform(env):
    """Every block is equally likely at every location, the robot at every block's location."""
    n = 6000
    states = env.sample_states(n)
    where = np.array([s.blocks for s in states])
    for b in range(len(env.blocks)):
        counts = np.bincount(where[:, b], minlength=env.n_locations)
        expected = n / env.n_locations
        assert np.abs(counts - expected).max() < 5 * np.sqrt(expected)
    which = np.bincount([s.blocks.index(s.robot) for s in states], minlength=len(env.blocks))
    assert np.abs(which - n / len(env.blocks)).max() < 5 * np.sqrt(n / len(env.blocks))


# -- the command --------------------------------------------------------------------------------
def test_small_run_labels_manifest_and_planner_cross_check(tmp_path, capsys):
    out = tmp_path / "train"
    assert datagen(out) == 0
    summary = capsys.readouterr().out.strip().splitlines()[-1]
    assert "4 environments" in summary and "plans/s" in summary
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["config"]["envs"] == [0, 4] and manifest["config"]["states"] == 10
    assert manifest["config"]["planner"] == FAST and manifest["config"]["split"] == "train"
    assert [s["seed"] for s in manifest["shards"]] == [0, 1, 2, 3]
    data = labels.load_dataset(out)
    assert manifest["plans"] == sum(d.task_costs.size for d in data)
    python = get_planner("python") if FAST == "python" or _has_python() else None
    for d in data:
        assert d.env.to_json() == generate(d.seed).to_json()
        assert d.states == d.env.sample_states(10)
        p = np.array([prob for _, prob in d.env.tasks])
        assert np.allclose(d.v_ap, (d.task_costs * p).sum(axis=1), rtol=1e-12)
        if python is not None:
            for i in (0, 9):
                for j, (task, _) in enumerate(d.env.tasks):
                    assert python.solve(d.env, d.states[i], task.goal()).cost == d.task_costs[i, j]


def _has_python():
    try:
        import antplan.domains.blockworld.planners.macro  # noqa: F401
    except ImportError:
        return False
    return True


def test_deterministic_across_runs_and_worker_counts_and_resume(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    assert datagen(a) == 0
    assert (
        main(
            [
                "datagen",
                "--envs",
                "0:4",
                "--states",
                "10",
                "-o",
                str(b),
                "--backend",
                FAST,
                "--workers",
                "2",
            ]
        )
        == 0
    )
    assert files(a) == files(b)
    # Resume: a lost shard and a stale temp file of a killed run; the re-run repairs both.
    reference = files(a)
    (a / "shards" / "env-000002.parquet").unlink()
    (a / "manifest.json").unlink()
    (a / "shards" / ".env-000001.parquet.x1y2.tmp").write_bytes(b"half")
    capsys.readouterr()
    assert datagen(a) == 0
    assert "3 shards already done, 1 to make" in capsys.readouterr().err
    assert files(a) == reference


def test_sequence_states_are_labelled_deterministic_across_workers_and_resume(tmp_path, capsys):
    from antplan.anticipation.states import sequence_states

    a, b = tmp_path / "a", tmp_path / "b"
    assert datagen(a, "0:3", 12, "--state-source", "sequences") == 0
    assert datagen(b, "0:3", 12, "--state-source", "sequences", "--workers", "2") == 0
    assert files(a) == files(b)
    config = json.loads((a / "manifest.json").read_text())["config"]
    assert config["state_source"] == "sequences" and config["state_source_backend"] == FAST
    for d in labels.load_dataset(a):
        assert d.states == sequence_states(d.env, 12, get_planner(FAST))
        assert d.v_ap.shape == (12,) and len(set(d.states)) == 12
    reference = files(a)
    (a / "shards" / "env-000001.parquet").unlink()
    (a / "manifest.json").unlink()
    capsys.readouterr()
    assert datagen(a, "0:3", 12, "--state-source", "sequences") == 0
    assert "2 shards already done, 1 to make" in capsys.readouterr().err
    assert files(a) == reference
    # mixed: the first half of the random states, then the first sequence states
    m = tmp_path / "m"
    assert datagen(m, "0:1", 5, "--state-source", "mixed") == 0
    (d,) = labels.load_dataset(m)
    assert d.states == d.env.sample_states(3) + sequence_states(d.env, 2, get_planner(FAST))


def test_resume_with_another_state_source_is_refused_naming_it(tmp_path, capsys):
    out = tmp_path / "out"
    assert datagen(out, "0:2", 4, "--state-source", "sequences") == 0
    before = files(out)
    capsys.readouterr()
    for other, got in (("random", "None"), ("mixed", "'mixed'")):
        assert datagen(out, "0:2", 4, "--state-source", other) == 2
        line = one_line_error(capsys)
        assert f"state_source is 'sequences', this run needs {got}" in line, line
        assert files(out) == before
    with pytest.raises(SystemExit) as exit_:
        main(["datagen", "--envs", "0:2", "-o", str(out), "--state-source", "x"])
    assert exit_.value.code == 2 and "--state-source" in one_line_error(capsys)


def test_random_state_source_leaves_meta_and_manifest_as_they_were():
    cfg = dg.DatagenConfig(range(0, 2), 3, "fd")
    assert cfg.state_source == "random"
    assert sorted(cfg.shard_meta()) == ["antplan", "robot", "states", "world"]
    seq = dg.DatagenConfig(range(0, 2), 3, "fd", state_source="sequences").shard_meta()
    assert {k: v for k, v in seq.items() if not k.startswith("state_source")} == cfg.shard_meta()
    with pytest.raises(AntplanError, match="state_source 'x': expected one of random"):
        dg.DatagenConfig(range(0, 2), 3, "fd", state_source="x")


def _live_group_members(pgid: int) -> list[int]:
    """Processes of process group ``pgid`` that are still running (zombies excluded)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


@pytest.mark.fault
@pytest.mark.parametrize("source", ["random", "sequences"])
def test_kill_9_midway_then_resume_is_byte_identical(tmp_path, source):
    """A real SIGKILL of the running command; pool workers notice and exit; the re-run gives
    the same bytes as a clean run."""
    envs, states = "0:12", (50 if FAST == "native" else 10)
    clean, killed = tmp_path / "clean", tmp_path / "killed"
    cmd = [sys.executable, "-m", "antplan.cli", "datagen", "--envs", envs, "--states",
           str(states), "--backend", FAST, "--workers", "2", "--state-source", source,
           "-o"]  # fmt: skip
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [*cmd, str(killed)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while len(list((killed / "shards").glob("env-*.parquet"))) < 2:
            assert proc.poll() is None, "datagen ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.monotonic() + 60  # a loaded machine (the suite runs in parallel)
        while _live_group_members(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _live_group_members(proc.pid) == [], "worker processes outlived the kill"
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    done = len(list((killed / "shards").glob("env-*.parquet")))
    assert proc.returncode == -signal.SIGKILL
    assert not (killed / "manifest.json").exists() and 2 <= done < 12, done
    subprocess.run([*cmd, str(killed)], check=True, capture_output=True, env=env)
    assert datagen(clean, envs, states, "--state-source", source) == 0  # here, one worker
    assert files(killed) == files(clean)
    assert len(files(clean)) == 25  # 12 shards, their 12 checksum records, the manifest


@pytest.mark.dask
def test_dask_path_equals_local_run(tmp_path):
    from dask.distributed import LocalCluster

    local, remote = tmp_path / "local", tmp_path / "dask"
    assert datagen(local, "10000:10003", 8) == 0
    with LocalCluster(  # ports (0: no 8787) and files of its own (docs/testing.md)
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
        scheduler_port=0, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        local_directory=str(tmp_path / "scratch"),
    ) as cluster:  # fmt: skip
        assert (
            main(
                [
                    "datagen",
                    "--envs",
                    "10000:10003",
                    "--states",
                    "8",
                    "-o",
                    str(remote),
                    "--backend",
                    FAST,
                    "--scheduler",
                    cluster.scheduler_address,
                ]
            )
            == 0
        )
    assert files(local) == files(remote)
    assert json.loads((remote / "manifest.json").read_text())["config"]["split"] == "test"


@pytest.mark.fd
def test_fast_downward_gives_the_same_shard_bytes(tmp_path):
    config = tmp_path / "world.json"
    config.write_text(json.dumps({"tasks": [3, 3]}))
    a, b = tmp_path / "fast", tmp_path / "fd"
    assert datagen(a, "5:6", 1, "--config", str(config)) == 0
    argv = ["datagen", "--envs", "5:6", "--states", "1", "--config", str(config)]
    assert main([*argv, "-o", str(b), "--backend", "fd", "--workers", "1"]) == 0
    shard = "shards/env-000005.parquet"
    assert files(a)[shard] == files(b)[shard]
    assert labels.read_shard(b / shard).task_costs.shape == (1, 3)


# -- bad input: one line, nothing lost -----------------------------------------------------------
@pytest.mark.parametrize("bad", ["5:2", "a:b", "-3:4", "1:1"])
def test_bad_ranges(tmp_path, capsys, bad):
    out = tmp_path / "out"
    assert main(["datagen", f"--envs={bad}", "-o", str(out)]) == 2
    assert f"--envs '{bad}'" in one_line_error(capsys)
    assert not out.exists()


@requires_fd
def test_unwritable_output_folder(tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("keep me")
    argv = ["datagen", "--envs", "0:2", "--states", "3", "--backend", "fd"]
    assert main([*argv, "-o", str(blocker / "sub")]) == 2
    assert "cannot write here" in one_line_error(capsys)
    assert blocker.read_text() == "keep me"


def test_bad_config_and_states(tmp_path, capsys):
    config = tmp_path / "c.json"
    config.write_text(json.dumps({"sizee": 3}))
    assert (
        main(["datagen", "--envs", "0:2", "-o", str(tmp_path / "o"), "--config", str(config)]) == 2
    )
    assert "unknown field 'sizee'" in one_line_error(capsys)
    assert main(["datagen", "--envs", "0:2", "-o", str(tmp_path / "o"), "--states", "0"]) == 2
    assert "--states 0" in one_line_error(capsys)


def test_foreign_shard_refused_unless_force(tmp_path, capsys):
    out, clean = tmp_path / "out", tmp_path / "clean"
    assert datagen(out, "0:3", 6) == 0
    before = files(out)
    capsys.readouterr()
    # Another configuration (more states per environment).
    assert datagen(out, "0:3", 7) == 2
    line = one_line_error(capsys)
    assert "env-000000.parquet" in line and "states is 6, this run needs 7" in line
    assert files(out) == before
    # Another version: the metadata of one shard says so.
    shard = out / "shards" / "env-000001.parquet"
    d = labels.read_shard(shard)
    meta = {**labels.shard_metadata(shard), "antplan": "0.0.1"}
    del meta["seed"], meta["format"]
    labels.write_shard(shard, d.env, d.states, d.task_costs, meta)
    edited = files(out)
    assert datagen(out, "0:3", 6) == 2
    line = one_line_error(capsys)
    assert "env-000001.parquet" in line and "antplan is '0.0.1'" in line
    assert files(out) == edited
    # --force replaces it: the result equals a clean run.
    assert datagen(out, "0:3", 6, "--force") == 0
    assert files(out) == before
    # Not a shard at all in a shard's place: its bytes are not what was certified, so it is
    # made again (with a warning), --force or not.
    (out / "shards" / "env-000000.parquet").write_bytes(b"something else")
    capsys.readouterr()
    assert datagen(out, "0:3", 6) == 0
    assert "env-000000.parquet: damaged" in capsys.readouterr().err
    assert files(out) == before
    assert datagen(out, "0:3", 7, "--force") == 0
    assert datagen(clean, "0:3", 7) == 0
    assert files(out) == files(clean)


def test_backend_resolution(monkeypatch):
    from antplan.domains.blockworld.planners import native
    from antplan.planning.registry import default_planner_name

    with pytest.raises(
        AntplanError, match="planner backend 'ff': expected one of native, python, fd"
    ):
        dg.resolve_backend("ff")
    monkeypatch.setattr(native, "_native", None)
    default_planner_name.cache_clear()
    try:
        with pytest.raises(AntplanError, match="planner backend native: not available"):
            dg.resolve_backend("native")
        if _has_python():
            assert dg.resolve_backend(None) == "python"
    finally:
        default_planner_name.cache_clear()


def test_bad_backend_on_the_command_line_names_the_flag(tmp_path, capsys):
    argv = ["datagen", "--envs", "0:2", "--states", "3", "-o", str(tmp_path / "o")]
    assert main([*argv, "--backend", "ff"]) == 2
    assert "--backend 'ff': expected one of" in one_line_error(capsys)
    assert not (tmp_path / "o").exists()


def test_library_errors_name_fields_not_flags():
    with pytest.raises(AntplanError, match=r"^environment seeds '5:2': STOP must be greater"):
        dg.parse_range("5:2")
    with pytest.raises(AntplanError, match=r"^states per environment 0: expected a positive"):
        dg.DatagenConfig(range(0, 2), 0, "fd")


def test_deprecated_planner_flag_warns_and_gives_the_same_data(tmp_path, capsys):
    new, old = tmp_path / "new", tmp_path / "old"
    assert datagen(new, "0:2", 3) == 0
    capsys.readouterr()
    argv = ["datagen", "--envs", "0:2", "--states", "3", "--workers", "1"]
    assert main([*argv, "-o", str(old), "--planner", FAST]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "antplan: warning: --planner is deprecated; use --backend"
    assert sum("deprecated" in line for line in err) == 1
    assert files(old)["shards/env-000001.parquet"] == files(new)["shards/env-000001.parquet"]


def test_unknown_domain_is_one_line(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["datagen", "--envs", "0:2", "--domain", "kitchen", "-o", str(out)]) == 2
    line = one_line_error(capsys)
    assert "--domain kitchen: unknown domain (known: blockworld, restaurant)" in line
    assert not out.exists()


def test_default_domain_is_left_out_of_the_shard_meta():
    cfg = dg.DatagenConfig(range(0, 2), 3, "fd")
    assert "domain" not in cfg.shard_meta() and cfg.domain == "blockworld"
    assert cfg.world.to_json() == dg.DatagenConfig(range(0, 2), 3, "fd", None).world.to_json()


def test_git_revision_is_the_checkout_s_head():
    import shutil

    root = Path(dg.__file__).resolve().parent
    if shutil.which("git") is None:
        pytest.skip("no git")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip("antplan does not run from a git checkout")
    assert dg.git_revision() == head.stdout.strip()


def test_summary_line_gives_the_plan_rate():
    manifest = {"environments": 4, "plans": 12000}
    worker = {"generate_s": 1.0, "plan_s": 2.0, "write_s": 0.5}
    line = str(dg.DatagenSummary(Path("out"), 2, 3000, 4.0, worker, manifest))
    assert line.startswith("2 environments, 3,000 plans in 4.0 s (750 plans/s; ")
    assert line.endswith("data set of 4 environments, 12,000 labels in out")
    assert "(0 plans/s; " in str(dg.DatagenSummary(Path("out"), 0, 0, 0.0, worker, manifest))
