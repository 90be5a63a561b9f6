"""Resume details of datagen's shard scan: a shard the manifest certifies needs no record of its
own; without a manifest a damaged shard is made again (with a warning) and the scan goes on to
the next seeds; the new manifest lists the sha256 of every shard as it is."""

import hashlib
import json
import logging
import shutil

import pytest

from antplan.anticipation import labels
from antplan.core.io import shard_path
from antplan.experiments import datagen as dg

from .test_datagen import FAST

CFG = dg.DatagenConfig(range(0, 3), 3, FAST)


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("datagen-resume") / "done"
    dg.run_datagen(CFG, out, workers=1)
    return out


def _listed(folder):
    doc = json.loads((folder / labels.MANIFEST).read_text())
    return {s["file"].split("/")[-1]: s["sha256"] for s in doc["shards"]}


def test_the_manifest_certifies_a_shard_without_its_record(made, tmp_path, caplog):
    folder = shutil.copytree(made, tmp_path / "d")
    labels.checksum_path(shard_path(folder, 1)).unlink()
    before = shard_path(folder, 1).stat().st_mtime_ns
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.datagen"):
        assert dg.scan_shards(folder, CFG)[0] == []
        dg.run_datagen(CFG, folder, workers=1)
    assert shard_path(folder, 1).stat().st_mtime_ns == before
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING]


def test_without_a_manifest_a_damaged_shard_is_made_again_and_the_scan_goes_on(
    made, tmp_path, caplog
):
    folder = shutil.copytree(made, tmp_path / "d")
    (folder / labels.MANIFEST).unlink()
    first = shard_path(folder, 0)
    first.write_bytes(first.read_bytes()[:-10])  # damaged
    shard_path(folder, 2).unlink()  # never made
    labels.checksum_path(shard_path(folder, 2)).unlink()
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.datagen"):
        assert dg.scan_shards(folder, CFG)[0] == [0, 2]
    assert any(r.getMessage().endswith("; making it again") for r in caplog.records)
    dg.run_datagen(CFG, folder, workers=1)
    assert first.read_bytes() == shard_path(made, 0).read_bytes()
    actual = {
        shard_path(folder, s).name: hashlib.sha256(shard_path(folder, s).read_bytes()).hexdigest()
        for s in CFG.seeds
    }
    assert _listed(folder) == actual == _listed(made)


def test_pending_seeds_are_the_missing_ones_and_another_config_needs_force(made, tmp_path):
    from antplan.domains import get_domain
    from antplan.experiments.execution import FolderConflict

    folder = shutil.copytree(made, tmp_path / "d")
    shard_path(folder, 1).unlink()  # never made: the only seed to do
    assert dg.pending_seeds(folder, CFG) == [1] == dg.scan_shards(folder, CFG)[0]
    world = get_domain("blockworld").config_from_json({"colour_match": 1.0})
    other = dg.DatagenConfig(CFG.seeds, 3, FAST, world)
    with pytest.raises(FolderConflict, match="colour_match"):
        dg.pending_seeds(folder, other)  # not forced by default
    assert (folder / labels.MANIFEST).exists()
    assert dg.pending_seeds(folder, other, force=True) == list(CFG.seeds)  # all made again
    assert not (folder / labels.MANIFEST).exists()


def test_an_unreadable_manifest_is_ignored_with_a_warning_naming_it(made, tmp_path, caplog):
    folder = shutil.copytree(made, tmp_path / "d")
    (folder / labels.MANIFEST).write_text("{")
    with caplog.at_level(logging.WARNING, logger="antplan.experiments.datagen"):
        assert dg.scan_shards(folder, CFG)[0] == []  # the shards' own records vouch for them
    (line,) = [r.getMessage() for r in caplog.records]
    assert line.startswith(str(folder / labels.MANIFEST)) and "; ignoring it (" in line


def test_a_finished_rerun_logs_the_run_and_that_nothing_is_left(made, tmp_path, caplog):
    folder = shutil.copytree(made, tmp_path / "d")
    with caplog.at_level(logging.INFO, logger="antplan.experiments.datagen"):
        dg.run_datagen(CFG, folder, workers=1)
    n = len(CFG.seeds)
    head = f"{n} environments x {CFG.states} {CFG.state_source} states, planner {CFG.backend}; "
    assert f"{head}{n} shards already done, nothing to make" in [
        r.getMessage() for r in caplog.records
    ]
