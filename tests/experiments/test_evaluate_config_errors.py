"""Evaluation configuration errors name the field, the value and what was expected; the
config.json document, the warnings of a forced world or a redone shard, and torch threads."""

import json
import logging
import re

import pytest
import torch

from antplan import __version__
from antplan.anticipation.horizon import MAX_HORIZON
from antplan.anticipation.labels import verify_shard
from antplan.core.errors import AntplanError
from antplan.core.io import shard_path
from antplan.experiments import evaluate as ev
from antplan.experiments.datagen import git_revision
from antplan.experiments.execution import ConfigError

BASE = dict(envs=(20000, 20001), policies=("myopic",))


def test_an_empty_envs_range_names_the_range_and_what_is_expected():
    with pytest.raises(ConfigError) as exc:
        ev.ExperimentConfig(envs=(5, 5), policies=("myopic",))
    assert (exc.value.field, exc.value.value) == ("envs", "5:5")
    assert str(exc.value) == "environment seeds 5:5: expected 0 <= START < STOP"


@pytest.mark.parametrize("weight", [True, "5", "1e3"])
def test_an_ap_weight_that_is_not_a_number_is_refused_naming_it(weight):
    with pytest.raises(ConfigError) as exc:
        ev.ExperimentConfig(**BASE, ap_weight=weight)
    assert (exc.value.field, exc.value.value) == ("ap_weight", weight)
    assert str(exc.value) == f"ap_weight {weight}: expected a number above 0 (at most 1e6)"


def test_a_family_mix_the_domain_lacks_names_task_mix_its_value_and_the_domain():
    with pytest.raises(ConfigError) as exc:
        ev.ExperimentConfig(**BASE, task_mix="family")
    assert (exc.value.field, exc.value.value) == ("task_mix", "family")
    assert exc.value.problem == "task mix 'family': the blockworld domain has no family mix"
    assert str(exc.value) == f"task_mix family: {exc.value.problem}"


@pytest.mark.parametrize(
    ("options", "problem"),
    [
        ({"horizon": 0}, f"horizon 0: expected an integer from 1 to {MAX_HORIZON}"),
        ({"horizon_samples": 0}, "horizon samples 0: expected 1 to "),
    ],
)
def test_a_bad_horizon_or_sample_count_is_a_horizon_field_error(options, problem):
    with pytest.raises(ConfigError) as exc:
        ev.ExperimentConfig(**BASE, **options)
    assert exc.value.field == "horizon" and exc.value.problem.startswith(problem)
    assert str(exc.value).startswith(f"horizon: {problem}")


def test_config_json_records_version_package_git_revision_and_config(tmp_path):
    cfg = ev.ExperimentConfig(**BASE, sequences=2)
    ev.prepare_results_folder(tmp_path, cfg)
    doc = json.loads((tmp_path / ev.CONFIG).read_text())
    assert doc["schema"] == ev.CONFIG_SCHEMA and doc["version"] == 1
    assert doc["antplan"] == __version__ and doc["git"] == git_revision()
    assert doc["git"] == "unknown" or re.fullmatch(r"[0-9a-f]{40}", doc["git"])
    assert doc["fingerprint"] == cfg.fingerprint()
    assert ev.load_config(tmp_path) == cfg


def test_a_damaged_shard_is_redone_with_a_warning_naming_it(tmp_path, caplog):
    cfg = ev.ExperimentConfig(envs=(20000, 20002), policies=("myopic",))
    ev.prepare_results_folder(tmp_path, cfg)
    shard = shard_path(tmp_path, 20001)
    shard.write_bytes(b"not a parquet file")
    with pytest.raises(AntplanError) as why:
        verify_shard(shard)
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.evaluate"):
        assert ev.prepare_results_folder(tmp_path, cfg) == [20000, 20001]
    (record,) = caplog.records
    assert record.getMessage() == f"{why.value}; running it again"


def test_a_forced_world_mismatch_logs_the_mismatch_and_goes_on(monkeypatch, caplog):
    """A checkpoint (a stand-in: only its domain and world are read) trained under the default
    world, evaluated under another: refused, or with ``force`` one warning that names it."""
    import sys
    from types import SimpleNamespace

    from antplan.domains.blockworld import WorldConfig

    ck = SimpleNamespace(domain="blockworld", world=WorldConfig().to_json())
    loader = SimpleNamespace(load_checkpoint=lambda path: ck)
    monkeypatch.setitem(sys.modules, "antplan.learning.checkpoint", loader)
    cfg = ev.ExperimentConfig(
        envs=(20000, 20001),
        policies=("myopic", "ap"),
        model="m.pt",
        world=WorldConfig(colour_match=1.0).to_json(),
    )
    with pytest.raises(ev.WorldMismatch) as refused:
        ev.check_model_world(cfg)
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.evaluate"):
        ev.check_model_world(cfg, force=True)
    (record,) = caplog.records
    message = record.getMessage()
    assert message == f"{refused.value.problem}; evaluating anyway, as forced"
    assert message.startswith("m.pt: trained on another world config") and "colour_match" in message


def test_a_single_local_worker_leaves_the_caller_s_torch_threads_alone(tmp_path):
    """One local worker runs in this process: its torch thread count stays the caller's
    (only several workers, or a Dask cluster, are limited to one thread each)."""
    before = torch.get_num_threads()
    cfg = ev.ExperimentConfig(**BASE, sequences=1, length=1, backend="python")
    try:
        torch.set_num_threads(3)
        summary = ev.run_evaluation(cfg, tmp_path, workers=1)
        assert torch.get_num_threads() == 3
    finally:
        torch.set_num_threads(before)
    assert summary.environments == 1 and summary.rows == 1
