"""core.io under hostile files (issue 11, classes 1, 2, 7): strict JSON reading, output paths
that are not regular files, NaN refused on write, messages cut at word boundaries."""

from __future__ import annotations

import json
import os

import pytest

from antplan.core.errors import AntplanError, first_line, plural, shorten
from antplan.core.io import (
    atomic_path,
    check_output_file,
    check_output_folder,
    read_json,
    write_json_atomic,
)


@pytest.mark.parametrize(
    "data, message",
    [
        (b"\xff\xfe{}", "not UTF-8 text (byte 0xff at offset 0)"),
        (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
        (b'{"x": NaN}', "NaN is not a JSON number"),
        (b'{"x": -Infinity}', "-Infinity is not a JSON number"),
        (b'{"x": 1e999}', "too large"),
        (b'{"x": ' + b"9" * 5000 + b"}", "not valid JSON"),
    ],
)
def test_read_json_refuses_in_one_line(tmp_path, data, message):
    path = tmp_path / "in.json"
    path.write_bytes(data)
    with pytest.raises(AntplanError) as exc:
        read_json(path)
    text = str(exc.value)
    assert message in text and "\n" not in text and text.startswith(str(path))


def test_write_json_refuses_nan_and_leaves_nothing(tmp_path):
    for bad in (float("nan"), float("inf"), {"a": [1.0, float("-inf")]}):
        with pytest.raises(AntplanError, match="non-finite"):
            write_json_atomic(tmp_path / "out.json", {"v": bad})
    assert list(tmp_path.iterdir()) == []
    write_json_atomic(tmp_path / "ok.json", {"v": 1.5})
    assert json.loads((tmp_path / "ok.json").read_text()) == {"v": 1.5}


@pytest.fixture
def specials(tmp_path):
    """A FIFO, a symlink to a regular file, a folder and a dangling symlink."""
    (tmp_path / "target.json").write_text("keep")
    os.mkfifo(tmp_path / "fifo")
    os.symlink(tmp_path / "target.json", tmp_path / "link.json")
    os.symlink(tmp_path / "nowhere", tmp_path / "dangling")
    (tmp_path / "dir").mkdir()
    return tmp_path


SPECIAL = [("fifo", "a FIFO"), ("link.json", "a symbolic link"), ("dir", "a folder"),
           ("dangling", "a symbolic link")]  # fmt: skip


@pytest.mark.parametrize("name, kind", SPECIAL)
def test_non_regular_outputs_are_refused_and_untouched(specials, name, kind):
    path = specials / name
    before = os.lstat(path)
    with pytest.raises(AntplanError, match=kind):
        check_output_file(path)
    with pytest.raises(AntplanError, match="refusing to replace"):
        write_json_atomic(path, {"a": 1})
    after = os.lstat(path)
    assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)
    assert (specials / "target.json").read_text() == "keep"
    assert not [p for p in os.listdir(specials) if p.endswith(".tmp")]


def test_atomic_path_refuses_a_path_that_became_special(tmp_path):
    path = tmp_path / "out.json"
    with pytest.raises(AntplanError, match="became a FIFO"):
        with atomic_path(path) as tmp:
            tmp.write_text("x")
            os.mkfifo(path)
    assert os.listdir(tmp_path) == ["out.json"]


def test_output_folder_checks(specials):
    check_output_folder(specials / "dir")
    check_output_folder(specials / "new" / "deeper")  # absent: creatable
    assert not (specials / "new").exists()
    os.symlink(specials / "dir", specials / "dirlink")
    check_output_folder(specials / "dirlink")  # written into: a link to a folder is fine
    with pytest.raises(AntplanError, match="symbolic link"):
        check_output_folder(specials / "dirlink", replaced=True)  # swapped as a whole: not
    for name, kind in (("fifo", "a FIFO"), ("target.json", "a file")):
        with pytest.raises(AntplanError, match=f"is {kind}, not a folder"):
            check_output_folder(specials / name)
    with pytest.raises(AntplanError, match="cannot write here"):
        check_output_folder(specials / "target.json" / "sub")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_parent(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(AntplanError, match="not writable"):
            check_output_file(ro / "x.json")
        with pytest.raises(AntplanError, match="not writable"):
            check_output_folder(ro / "sub")
    finally:
        ro.chmod(0o755)


def test_messages_are_cut_at_word_boundaries():
    text = "Weights only load failed. Re-running `torch.load` with `weights_only` set " * 5
    cut = shorten(text, 60)
    assert len(cut) <= 60 and cut.endswith(" ...")
    assert text.startswith(cut[:-4]) and text[len(cut) - 4] == " "  # whole words only
    assert first_line(ValueError("a\nb")) == "a"
    assert shorten("x" * 300, 50) == "x" * 46 + " ..."  # one long word: cut, but marked
    for n in range(40, 60):  # a cut that falls on a space still fits the limit (was limit + 1)
        words = "a" * (n - 4) + " " + "b" * 30
        assert len(shorten(words, n)) <= n and shorten(words, n).endswith(" ...")
    assert plural(1, "environment") == "1 environment" and plural(2, "worker") == "2 workers"


def test_a_fifo_as_input_is_refused_without_blocking(tmp_path):
    import os

    from antplan.core.errors import AntplanError
    from antplan.core.io import read_json

    fifo = tmp_path / "in.json"
    os.mkfifo(fifo)
    with pytest.raises(AntplanError, match="not a regular file"):
        read_json(fifo)
