"""Every command against hostile inputs and outputs (issue 11, classes 1, 2, 3, 6, 7): one
``antplan: error:`` line, exit 2, and nothing created or replaced."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from antplan.commands import _flags
from antplan.domains.blockworld import WorldConfig, generate
from fuzz.contract import listing, run_cli
from markers import HAS_NATIVE

BACKEND = "native" if HAS_NATIVE else "python"


@pytest.fixture(scope="module")
def env_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("h") / "env.json"
    path.write_text(json.dumps(generate(0).to_json()))
    return path


def _refused(argv, watch, message):
    code, _, err = run_cli(argv, watch)
    assert code == 2 and message in err, err
    return err


def _outputs(env_file, out):
    """Every command with ``out`` as its -o (file or folder)."""
    task = str(generate(0).tasks[0][0])
    return {
        "env new": ["env", "new", "--seed", "0", "-o", out],
        "env show": ["env", "show", env_file, "-o", out],
        "plan": ["plan", env_file, "--task", task, "--backend", BACKEND, "-o", out],
        "demo": ["demo", "--tasks", "1", "--backend", BACKEND, "-o", out],
        "datagen": ["datagen", "--envs", "0:1", "--states", "2", "--backend", BACKEND, "-o", out],
        "train": ["train", env_file.parent, "-o", out],
        "evaluate": ["evaluate", "--envs", "20000:20001", "--policies", "myopic", "-o", out],
        "report": ["report", env_file.parent, "-o", out],
        "reproduce": ["reproduce", "--scale", "smoke", "-o", out],
    }


FILE_OUTPUTS = {"env new", "env show", "plan", "train"}


@pytest.mark.parametrize("command", sorted(_outputs(Path("env.json"), None)))
@pytest.mark.parametrize("kind", ["fifo", "symlink", "wrong-kind"])
def test_special_outputs_are_refused_and_left_untouched(env_file, tmp_path, command, kind):
    """A FIFO or symlink as -o, a folder where a file goes (or a file where a folder goes):
    refused before any work, and left exactly as it was."""
    out = tmp_path / "out"
    if kind == "fifo":
        os.mkfifo(out)
    elif kind == "symlink":
        (tmp_path / "target").write_text("keep")
        os.symlink(tmp_path / "target", out)
    elif command in FILE_OUTPUTS:
        out.mkdir()
    else:
        out.write_text("keep")
    before = os.lstat(out)
    _refused(_outputs(env_file, out)[command], tmp_path, str(out))
    after = os.lstat(out)
    assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)
    if kind == "symlink":
        assert (tmp_path / "target").read_text() == "keep"


def test_train_refuses_a_folder_sidecar_before_training(env_file, tmp_path):
    (tmp_path / "model.quality.json").mkdir()
    _refused(["train", env_file.parent, "-o", tmp_path / "model.pt"], tmp_path,
             "model.quality.json: exists and is a folder")  # fmt: skip


def test_unreachable_scheduler_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(_flags, "SCHEDULER_TIMEOUT", 1.0)
    for argv in (
        ["datagen", "--envs", "0:1", "--states", "2", "--backend", BACKEND],
        ["evaluate", "--envs", "20000:20001", "--policies", "myopic", "--backend", BACKEND],
    ):
        _refused([*argv, "--scheduler", "tcp://127.0.0.1:9", "-o", tmp_path / "out"],
                 tmp_path, "--scheduler tcp://127.0.0.1:9: cannot connect")  # fmt: skip
    assert listing(tmp_path) == set()


def test_evaluate_validates_the_model_before_creating_the_folder(tmp_path):
    (tmp_path / "model.pt").write_bytes(b"PK\x03\x04 truncated")
    _refused(["evaluate", "--model", tmp_path / "model.pt", "--envs", "20000:20001",
              "--policies", "myopic,ap", "-o", tmp_path / "res"], tmp_path,
             "model.pt")  # fmt: skip
    assert not (tmp_path / "res").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_parent_leaves_no_old_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    assert run_cli(["demo", "--tasks", "1", "--backend", BACKEND, "-o", ro / "demo"], ro)[0] == 0
    ro.chmod(0o555)
    try:
        for argv in (
            ["demo", "--tasks", "1", "--backend", BACKEND],
            ["reproduce", "--scale", "smoke"],
        ):
            _refused([*argv, "-o", ro / "demo"], tmp_path, "not writable")
        assert sorted(os.listdir(ro)) == ["demo"]
    finally:
        ro.chmod(0o755)


def test_demo_replace_failure_restores_and_leaves_no_old_folder(tmp_path, monkeypatch):
    """A rename that fails mid-swap (as on an unwritable parent) puts the old demo back."""
    from antplan.commands import demo

    out = tmp_path / "demo"
    assert run_cli(["demo", "--tasks", "1", "--backend", BACKEND, "-o", out], tmp_path)[0] == 0
    before = listing(tmp_path)
    real = os.replace

    def failing(src, dst):
        if str(src).startswith(str(tmp_path / ".demo.")) and "old" not in str(src):
            raise PermissionError(13, "Permission denied")
        return real(src, dst)

    monkeypatch.setattr(demo.os, "replace", failing)
    _refused(["demo", "--tasks", "1", "--backend", BACKEND, "-o", out], tmp_path,
             "cannot write here")  # fmt: skip
    assert listing(tmp_path) == before


@pytest.mark.parametrize(
    "config, field",
    [({"size": -5}, "size"), ({"size": 1e300}, "size"), ({"tasks": [0, 0]}, "tasks"),
     ({"roadmap_neighbours": 0}, "roadmap_neighbours"), ({"slot_spacing": -30}, "slot_spacing"),
     ({"cost_scale": 0}, "cost_scale"), ({"obstacle_side": [0, 0]}, "obstacle_side"),
     ({"locations_per_region": [40, 40]}, "locations_per_region"),
     ({"pick_place_cost": 10**30}, "pick_place_cost"), ({"robot_radius": -1}, "robot_radius"),
     ({"obstacles": [0, 1000]}, "obstacles"), ({"roadmap_samples": 10**9}, "roadmap_samples")],
)  # fmt: skip
def test_config_ranges(tmp_path, config, field):
    (tmp_path / "c.json").write_text(json.dumps(config))
    _refused(["env", "new", "--seed", "0", "--config", tmp_path / "c.json", "-o",
              tmp_path / "e.json"], tmp_path, f"config field '{field}'")  # fmt: skip


def test_every_config_field_has_a_range():
    from dataclasses import fields

    from antplan.domains.blockworld.config import RANGES

    assert {f.name for f in fields(WorldConfig)} == set(RANGES)
    WorldConfig()  # the defaults are inside


def test_world_too_small_for_its_regions_is_one_line(tmp_path):
    (tmp_path / "c.json").write_text(json.dumps({"size": 50, "slot_spacing": 100}))
    _refused(["env", "new", "--seed", "0", "--config", tmp_path / "c.json", "-o",
              tmp_path / "e.json"], tmp_path, "does not fit")  # fmt: skip


@pytest.mark.parametrize(
    "edit, message",
    [(lambda d: d["move_cost"][0].__setitem__(1, 10**30), "move_cost"),
     (lambda d: d["locations"][0].__setitem__("xy", [1e300, 0]), "locations[0].xy"),
     (lambda d: d.__setitem__("seed", -1), "field 'seed'"),
     (lambda d: d.__setitem__("seed", 2**64), "field 'seed'")],
)  # fmt: skip
def test_env_numbers_out_of_range(tmp_path, edit, message):
    data = generate(0).to_json()
    edit(data)
    (tmp_path / "env.json").write_text(json.dumps(data))
    _refused(["tasks", tmp_path / "env.json"], tmp_path, message)


def test_time_limit_is_an_fd_option(env_file, tmp_path):
    err = _refused(["plan", env_file, "--task", "A:red", "--backend", "native", "--time-limit",
                    "5"], tmp_path, "--time-limit applies to --backend fd only")  # fmt: skip
    assert "time_limit" not in err


def test_usage_errors_are_one_line(tmp_path):
    err = _refused(["datagen", "--envs", "0:1", "--states", "many", "-o", tmp_path / "o"],
                   tmp_path, "invalid int value: 'many'")  # fmt: skip
    assert "usage:" not in err


def test_progress_bar_width_when_the_terminal_reports_zero_columns(monkeypatch):
    monkeypatch.setattr(os, "get_terminal_size", lambda fd=None: os.terminal_size((0, 24)))
    assert _flags.bar_columns() == 80
    monkeypatch.setattr(os, "get_terminal_size", lambda fd=None: os.terminal_size((120, 24)))
    assert _flags.bar_columns() is None
