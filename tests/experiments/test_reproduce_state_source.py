"""``reproduce --state-source`` reaches both data sets and scale.json (issue 10)."""

import json

import pytest

from antplan.cli import main
from antplan.experiments import datagen, reproduce


class Stop(Exception):
    pass


@pytest.mark.parametrize("source", ["random", "mixed"])
def test_the_state_source_goes_to_datagen_and_scale_json(tmp_path, monkeypatch, source):
    seen = []

    def fake_run_datagen(cfg, folder, **kwargs):
        seen.append((cfg.state_source, folder.name))
        if len(seen) == 2:
            raise Stop

    monkeypatch.setattr(datagen, "run_datagen", fake_run_datagen)
    with pytest.raises(Stop):
        reproduce.reproduce(reproduce.SCALES["smoke"], tmp_path, state_source=source)
    assert seen == [(source, "train"), (source, "test")]
    scale = json.loads((tmp_path / "scale.json").read_text())
    assert scale.get("state_source", "random") == source
    assert ("state_source" in scale) == (source != "random")  # old folders keep their bytes


def test_the_flag_is_checked_by_the_command_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["reproduce", "--scale", "smoke", "-o", str(tmp_path / "r"), "--state-source", "x"])
    assert exit_.value.code == 2 and "--state-source" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
