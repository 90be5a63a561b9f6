"""Data integrity (issue 11, class 4): one flipped byte in a shard is caught by every reader.

datagen and evaluate make a damaged shard again (saying so on stderr) and never certify one
they did not write; train and report refuse a damaged or foreign shard by name; report reads
exactly the shards its ``config.json`` lists.
"""

import json
import shutil
from pathlib import Path

import pytest

from antplan.cli import main
from markers import requires_native

pytestmark = [pytest.mark.fault, requires_native]

DATAGEN = ["--envs", "0:3", "--states", "12", "--backend", "native", "--workers", "1"]
EVAL = ["--policies", "myopic", "--sequences", "2", "--length", "2", "--backend", "native",
        "--workers", "1"]  # fmt: skip


def files(folder: Path) -> dict[str, bytes]:
    """Every file of a folder but train's graph cache, by relative path."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and "cache" not in p.relative_to(folder).parts
    }


def one_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if line.startswith("antplan: error:")]
    assert len(errors) == 1, err
    assert "Traceback" not in "\n".join(err)
    return errors[0]


def flip(path: Path, where: float = 0.5) -> None:
    """Flip one bit of the file, ``where`` of the way in (inside the column data)."""
    data = bytearray(path.read_bytes())
    data[int(len(data) * where)] ^= 0x01
    path.write_bytes(bytes(data))


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    folder = tmp_path_factory.mktemp("integrity") / "data"
    assert main(["datagen", *DATAGEN, "-o", str(folder)]) == 0
    return folder, files(folder)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    root = tmp_path_factory.mktemp("integrity-results")
    folder = root / "results"
    assert main(["evaluate", "--envs", "20000:20002", *EVAL, "-o", str(folder)]) == 0
    return folder, files(folder)


def _copy(folder: Path, tmp_path: Path) -> Path:
    out = tmp_path / folder.name
    shutil.copytree(folder, out)
    return out


def test_flipped_datagen_shard_is_refused_by_train_and_redone_by_datagen(dataset, tmp_path, capsys):
    data = _copy(dataset[0], tmp_path)
    shard = data / "shards" / "env-000001.parquet"
    flip(shard)
    capsys.readouterr()
    model = tmp_path / "m.pt"
    assert main(["train", str(data), "-o", str(model), "--epochs", "1"]) == 2
    line = one_error(capsys)
    assert "env-000001.parquet: damaged" in line, line
    assert not list(tmp_path.glob("m.*"))
    # datagen's re-run finds it, says so, and makes it again: the folder equals the clean run.
    assert main(["datagen", *DATAGEN, "-o", str(data)]) == 0
    assert "env-000001.parquet: damaged" in capsys.readouterr().err
    assert files(data) == dataset[1]
    # So does --force (which used to say "nothing to make").
    flip(shard, 0.3)
    assert main(["datagen", *DATAGEN, "-o", str(data), "--force"]) == 0
    assert files(data) == dataset[1]


def test_shard_and_its_record_damaged_together_are_caught_by_the_manifest(
    dataset, tmp_path, capsys
):
    """Replacing a shard *and* its checksum record (a foreign, self-consistent shard) still
    differs from the manifest: train refuses it by name."""
    data = _copy(dataset[0], tmp_path)
    other = tmp_path / "other"
    assert main(["datagen", "--envs", "1:2", "--states", "13", "-o", str(other)]) == 0
    for name in ("env-000001.parquet", "env-000001.parquet.sha256"):
        shutil.copy(other / "shards" / name, data / "shards" / name)
    capsys.readouterr()
    assert main(["train", str(data), "-o", str(tmp_path / "m.pt"), "--epochs", "1"]) == 2
    assert "env-000001.parquet: damaged" in one_error(capsys)


def test_uncertified_shard_is_made_again(dataset, tmp_path, capsys):
    """A shard without its checksum record (left by a killed run) is not certified after the
    fact: it is made again."""
    data = _copy(dataset[0], tmp_path)
    (data / "shards" / "env-000002.parquet.sha256").unlink()
    (data / "manifest.json").unlink()
    flip(data / "shards" / "env-000002.parquet")
    capsys.readouterr()
    assert main(["datagen", *DATAGEN, "-o", str(data)]) == 0
    assert "env-000002.parquet: no checksum record" in capsys.readouterr().err
    assert files(data) == dataset[1]


def _avg_costs(report: Path) -> dict[str, float]:
    summary = json.loads((report / "summary.json").read_text())
    return {e["planner"]: (e["tasks"], e["avg_cost"]) for e in summary["table"]}


def test_flipped_result_shard_is_refused_by_report_and_redone_by_evaluate(
    results, tmp_path, capsys
):
    folder = _copy(results[0], tmp_path)
    assert main(["report", str(folder), "-o", str(tmp_path / "r0"), "--no-example"]) == 0
    want = _avg_costs(tmp_path / "r0")
    flip(folder / "shards" / "env-020001.parquet")
    capsys.readouterr()
    report = tmp_path / "r1"
    assert main(["report", str(folder), "-o", str(report), "--no-example"]) == 2
    assert "env-020001.parquet: damaged" in one_error(capsys)
    assert not report.exists()
    assert main(["evaluate", "--envs", "20000:20002", *EVAL, "-o", str(folder)]) == 0
    assert "env-020001.parquet: damaged" in capsys.readouterr().err
    assert main(["report", str(folder), "-o", str(report), "--no-example"]) == 0
    assert _avg_costs(report) == want


def test_report_reads_only_the_shards_of_its_config(results, tmp_path, capsys):
    folder = _copy(results[0], tmp_path)
    assert main(["report", str(folder), "-o", str(tmp_path / "r0"), "--no-example"]) == 0
    want = _avg_costs(tmp_path / "r0")
    # A stale shard (another environment, certified, even of the same configuration otherwise)
    stale = tmp_path / "stale"
    assert main(["evaluate", "--envs", "20002:20003", *EVAL, "-o", str(stale)]) == 0
    for name in ("env-020002.parquet", "env-020002.parquet.sha256"):
        shutil.copy(stale / "shards" / name, folder / "shards" / name)
    assert main(["report", str(folder), "-o", str(tmp_path / "r1"), "--no-example"]) == 0
    assert _avg_costs(tmp_path / "r1") == want
    # A missing shard of the configuration is an error, not a smaller table.
    (folder / "shards" / "env-020000.parquet").unlink()
    capsys.readouterr()
    assert main(["report", str(folder), "-o", str(tmp_path / "r2"), "--no-example"]) == 2
    assert "1 of 2 result shards missing (first: env-020000.parquet)" in one_error(capsys)
