"""A data set folder is resumed only under the world configuration it was labelled with: a
re-run with another world config (from the command line or the library, with or without the
manifest of a finished run) is refused naming the field, and nothing in the folder changes."""

import json
import shutil

import pytest

from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.experiments import datagen as dg

from .test_datagen import FAST, datagen, files, one_line_error

OTHER_WORLDS = [({"colour_match": 1.0}, "colour_match"), ({"tasks": [3, 3]}, "tasks")]


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A finished 2-environment data set of the default world."""
    root = tmp_path_factory.mktemp("datagen-world")
    out = root / "done"
    cfg = dg.DatagenConfig(range(0, 2), 3, FAST)
    dg.run_datagen(cfg, out, workers=1)
    return out


@pytest.mark.parametrize("world,field", OTHER_WORLDS, ids=[f for _, f in OTHER_WORLDS])
def test_cli_resume_with_another_world_is_refused_naming_the_field(
    made, tmp_path, capsys, world, field
):
    config = tmp_path / "world.json"
    config.write_text(json.dumps(world))
    before = files(made)
    assert datagen(made, "0:2", 3, "--config", str(config)) == 2
    line = one_line_error(capsys)
    assert f"world.{field} is" in line and "env-000000.parquet" in line, line
    assert files(made) == before


@pytest.mark.parametrize("world,field", OTHER_WORLDS, ids=[f for _, f in OTHER_WORLDS])
def test_library_resume_without_manifest_is_refused_naming_the_field(made, tmp_path, world, field):
    folder = shutil.copytree(made, tmp_path / "killed")
    (folder / "manifest.json").unlink()  # only the shards say how they were made
    before = files(folder)
    cfg = dg.DatagenConfig(range(0, 2), 3, FAST, get_domain("blockworld").config_from_json(world))
    with pytest.raises(
        AntplanError,
        match=rf"world\.{field} is .*this run needs .*; use another output folder, or "
        r"force=True to replace it$",
    ):
        dg.run_datagen(cfg, folder, workers=1)
    assert files(folder) == before
    # the same world resumes: nothing to make, same shards
    dg.run_datagen(dg.DatagenConfig(range(0, 2), 3, FAST), folder, workers=1)
    shards = {k: v for k, v in files(folder).items() if k.startswith("shards/")}
    assert shards == {k: v for k, v in before.items() if k.startswith("shards/")}


def test_a_world_that_is_not_an_object_is_named_not_recursed_into():
    assert (
        dg._mismatch({"world": "x"}, {"world": {"a": 1}}) == "world is 'x', this run needs {'a': 1}"
    )
    assert dg._mismatch({"world": {"a": 1}}, {"world": 2}) == "world is {'a': 1}, this run needs 2"
    assert (
        dg._mismatch({"world": {"a": 1}}, {"world": {"a": 2}}) == "world.a is 1, this run needs 2"
    )
