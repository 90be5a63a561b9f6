"""Datagen edges: the backend a job names plans its labels and its horizon labels (never the
domain default); horizon > 1 shards hold V_H, not V_AP; one state per environment is allowed;
split warnings reach the log; the too-many-environments error names the seeds field; the
manifest records the package version under its documented key."""

import json
import logging

import numpy as np
import pytest

import antplan
import antplan.planning as planning
from antplan.anticipation import labels
from antplan.anticipation.horizon import horizon_cost
from antplan.cli import main
from antplan.core.io import shard_path
from antplan.experiments import datagen as dg
from markers import HAS_NATIVE
from planner_helpers import Counting, no_default_backend

FAST = "native" if HAS_NATIVE else "python"


def _label_with_recording(monkeypatch, tmp_path, cfg, seed):
    """Run one job of ``cfg`` in-process with its backend wrapped; any use of the domain
    default backend (``get_planner`` without a name) fails the test."""
    real = planning.get_planner
    rec = Counting(real(cfg.backend, domain=cfg.domain))

    def get_planner(name=None, domain="blockworld", **options):
        if name != cfg.backend:
            raise AssertionError(f"the domain default backend was used (name={name!r})")
        return rec

    folder = tmp_path / "train"
    dg.prepare_data_folder(folder)
    (job,) = dg.label_jobs(folder, cfg, [seed])
    with monkeypatch.context() as m:
        no_default_backend(m)
        m.setattr(planning, "get_planner", get_planner)  # the job's own backend, by name
        dg.label_shard(job)
    return rec, labels.read_shard(shard_path(folder, seed))


def test_one_step_labels_are_planned_by_the_jobs_backend(monkeypatch, tmp_path):
    cfg = dg.DatagenConfig(range(0, 1), 3, FAST)
    rec, d = _label_with_recording(monkeypatch, tmp_path, cfg, 0)
    assert rec.calls >= 1
    assert d.task_costs.shape == (3, len(d.env.tasks))


def test_horizon_labels_are_planned_by_the_jobs_backend_and_are_v_h(monkeypatch, tmp_path):
    cfg = dg.DatagenConfig(range(0, 1), 3, FAST, horizon=2, horizon_samples=4)
    rec, d = _label_with_recording(monkeypatch, tmp_path, cfg, 0)
    calls_task_costs_alone = 1  # one cost matrix for the one-step task costs
    assert rec.calls > calls_task_costs_alone  # the horizon rollouts used it too
    expected = horizon_cost(d.env, d.states, 2, 4, seed=0)
    assert np.allclose(d.v_ap, expected, rtol=1e-12)
    p = np.array([prob for _, prob in d.env.tasks])
    v_ap = (d.task_costs * p).sum(axis=1)
    assert not np.allclose(d.v_ap, v_ap)  # V_H (two tasks ahead) is not the one-step V_AP
    meta = labels.shard_metadata(shard_path(tmp_path / "train", 0))
    assert meta["horizon"] == 2 and meta["horizon_samples"] == 4


def test_one_state_per_environment_is_allowed(tmp_path):
    cfg = dg.DatagenConfig(range(0, 2), 1, FAST)
    summary = dg.run_datagen(cfg, tmp_path / "train", workers=1)
    data = labels.load_dataset(tmp_path / "train")
    assert [len(d.states) for d in data] == [1, 1]
    assert [s["states"] for s in summary.manifest["shards"]] == [1, 1]
    with pytest.raises(dg.ConfigError, match="states per environment 0: expected a positive"):
        dg.DatagenConfig(range(0, 2), 0, FAST)


def test_split_warnings_reach_the_log(tmp_path, caplog):
    cfg = dg.DatagenConfig(range(9999, 10001), 1, FAST)
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.datagen"):
        dg.run_datagen(cfg, tmp_path / "train", workers=1)
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert warnings == dg.split_warnings(range(9999, 10001), tmp_path / "train")
    (w,) = warnings
    assert "9999:10001" in w and "test split" in w


def test_too_many_environments_names_the_seeds_field(capsys, tmp_path):
    stop = dg.MAX_ENVS + 1
    with pytest.raises(dg.ConfigError) as err:
        dg.parse_range(f"0:{stop}")
    assert err.value.field == "envs"
    assert str(err.value).startswith(f"environment seeds '0:{stop}': {stop:,} environments")
    out = tmp_path / "train"
    assert main(["datagen", "--envs", f"0:{stop}", "--states", "1", "-o", str(out)]) != 0
    err_lines = [x for x in capsys.readouterr().err.splitlines() if "error" in x]
    assert len(err_lines) == 1 and "--envs" in err_lines[0], err_lines


def test_manifest_records_the_package_version(tmp_path):
    cfg = dg.DatagenConfig(range(0, 1), 1, FAST)
    dg.run_datagen(cfg, tmp_path / "train", workers=1)
    written = json.loads((tmp_path / "train" / labels.MANIFEST).read_text())
    assert written["antplan"] == antplan.__version__
    assert labels.read_manifest(tmp_path / "train")["antplan"] == antplan.__version__
