"""Atomic file output and JSON input with errors that name the file and the field."""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from antplan.core.errors import AntplanError, first_line

_UMASK = os.umask(0o022)
os.umask(_UMASK)
"""The process umask, read once at import (os.umask cannot be read without setting it)."""


def _kind_of(mode: int) -> str:
    """What a non-regular file is, in words."""
    for test, name in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a device"),
        (stat.S_ISBLK, "a device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _lstat(path: Path) -> os.stat_result | None:
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise AntplanError(f"{path}: cannot write here ({exc.strerror or exc})") from None


def _check_parent(path: Path) -> None:
    """The nearest existing ancestor of ``path`` must be a folder we may create files in."""
    parent = path.parent if str(path.parent) else Path(".")
    while not os.path.lexists(parent) and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise AntplanError(f"{path}: cannot write here ({parent} is not a folder)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise AntplanError(f"{path}: cannot write here ({parent} is not writable)")


def check_output_file(path: str | os.PathLike) -> Path:
    """Refuse ``path`` as an output file unless it is absent or a regular file (never a
    folder, symbolic link, FIFO or device: those are never replaced) in a writable folder.

    Creates nothing: commands call it for every output before any work starts.
    """
    path = Path(path)
    st = _lstat(path)
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise AntplanError(
            f"{path}: exists and is {_kind_of(st.st_mode)}, not a regular file; "
            "refusing to replace it"
        )
    _check_parent(path)
    return path


def check_output_folder(path: str | os.PathLike, replaced: bool = False) -> Path:
    """Refuse ``path`` as an output folder unless it is absent (and could be created) or a
    writable folder. ``replaced``: the command swaps the whole folder for a new one, so a
    symbolic link is refused too and the parent must be writable. Creates nothing."""
    path = Path(path)
    st = _lstat(path)
    if st is None:
        _check_parent(path)
        return path
    if stat.S_ISLNK(st.st_mode) and (replaced or not path.is_dir()):
        raise AntplanError(
            f"{path}: exists and is a symbolic link, not a folder; refusing to replace it"
        )
    if not path.is_dir():
        what = _kind_of(st.st_mode) if not stat.S_ISREG(st.st_mode) else "a file"
        raise AntplanError(f"{path}: exists and is {what}, not a folder")
    if not os.access(path, os.W_OK | os.X_OK):
        raise AntplanError(f"{path}: cannot write here (the folder is not writable)")
    if replaced:
        _check_parent(path)
    return path


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    Readers never see a half-written file, and a failure leaves no output behind. An existing
    ``path`` that is not a regular file (a folder, symbolic link, FIFO, device) is refused,
    before and again just before the rename: it is never replaced.
    """
    path = Path(path)
    check_output_file(path)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    except OSError as exc:
        raise AntplanError(f"{path}: cannot write here ({exc.strerror or exc})") from None
    os.close(fd)
    tmp_path = Path(tmp)
    os.chmod(tmp_path, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file the usual mode
    try:
        yield tmp_path
        st = _lstat(path)
        if st is not None and not stat.S_ISREG(st.st_mode):
            raise AntplanError(
                f"{path}: became {_kind_of(st.st_mode)} while being written; refusing to replace it"
            )
        try:
            os.replace(tmp_path, path)
        except OSError as exc:
            raise AntplanError(f"{path}: cannot write here ({exc.strerror or exc})") from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def json_text(obj: Any, where: str | os.PathLike) -> str:
    """``obj`` as indented JSON in its own key order; NaN or Infinity (not JSON) is an
    :class:`AntplanError` naming ``where``."""
    try:
        return json.dumps(obj, indent=2, sort_keys=False, allow_nan=False) + "\n"
    except ValueError as exc:
        raise AntplanError(f"{where}: refusing to write a non-finite number ({exc})") from None


def write_json_atomic(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as indented JSON in its own key order, atomically (same object, same
    bytes). NaN and Infinity are refused (they are not JSON) before anything is written."""
    write_text_atomic(path, json_text(obj, path))


MAX_SEED = 2**63 - 1
"""Largest seed anything takes (seeds are int64 in shards and random streams)."""
MAX_JSON_BYTES = 512 * 1024 * 1024
"""Largest JSON input read (a bigger file is refused rather than filling the memory)."""


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"number {text[:40]} is too large")
    return value


def parse_json_text(data: bytes, where: str | os.PathLike) -> Any:
    """Parse JSON bytes strictly: UTF-8 only, finite numbers only (no NaN or Infinity), and
    nesting within the parser's depth; every failure is one :class:`AntplanError` line."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise AntplanError(
            f"{where}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from None
    try:
        return json.loads(text, parse_constant=_no_constant, parse_float=_finite_float)
    except json.JSONDecodeError as exc:
        raise AntplanError(f"{where}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    except RecursionError:
        raise AntplanError(f"{where}: not valid JSON (nested too deeply)") from None
    except ValueError as exc:  # NaN/Infinity, an overflowing float, an int of > 4300 digits
        raise AntplanError(f"{where}: not valid JSON ({first_line(exc, 120)})") from None


def read_json(path: str | os.PathLike) -> Any:
    """Read a JSON file (see :func:`parse_json_text`); a missing, unreadable or malformed
    file raises :class:`AntplanError`."""
    path = Path(path)
    if path.exists() and not path.is_file() and not path.is_dir():
        # a FIFO or device would block or never end; a folder gets the OSError below
        raise AntplanError(f"{path}: not a regular file; expected a JSON file")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_JSON_BYTES + 1)
    except FileNotFoundError:
        raise AntplanError(f"{path}: no such file") from None
    except OSError as exc:
        raise AntplanError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) > MAX_JSON_BYTES:
        raise AntplanError(f"{path}: larger than {MAX_JSON_BYTES >> 20} MiB; not read")
    return parse_json_text(data, path)


def load_with(path: str | os.PathLike, parse: Callable[[Any], Any]) -> Any:
    """Read JSON from ``path`` and parse it, prefixing any :class:`AntplanError` with the file."""
    data = read_json(path)
    try:
        return parse(data)
    except AntplanError as exc:
        raise AntplanError(f"{path}: {exc}") from None
    except (ValueError, TypeError, KeyError, IndexError, OverflowError, RecursionError) as exc:
        # a value the parser's checks let through; the file is still what is wrong
        raise AntplanError(f"{path}: invalid content ({first_line(exc)})") from None


class Fields:
    """Typed access to a JSON object that names the offending field in its errors."""

    def __init__(self, data: Any, where: str = ""):
        if not isinstance(data, dict):
            raise AntplanError(f"{where or 'document'}: expected a JSON object, got {_kind(data)}")
        self.data = data
        self.where = where

    def _name(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def get(self, key: str, kind: type | tuple[type, ...], default: Any = ...) -> Any:
        if key not in self.data:
            if default is ...:
                raise AntplanError(f"field '{self._name(key)}' is missing")
            return default
        value = self.data[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        if isinstance(value, bool) and bool not in kinds:
            ok = False
        else:
            ok = isinstance(value, kinds)
        if not ok:
            names = " or ".join(k.__name__ for k in kinds)
            raise AntplanError(f"field '{self._name(key)}': expected {names}, got {_kind(value)}")
        return value

    def sub(self, key: str) -> Fields:
        return Fields(self.get(key, dict), self._name(key))

    def check_schema(self, schema: str, version: int) -> None:
        got = self.get("schema", str)
        if got != schema:
            raise AntplanError(f"field 'schema': expected '{schema}', got '{got}'")
        v = self.get("version", int)
        if v != version:
            raise AntplanError(f"field 'version': this antplan reads version {version}, got {v}")


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    return {dict: "object", list: "array", str: "string", bool: "boolean"}.get(
        type(value), type(value).__name__
    )


SHARDS = "shards"
"""The folder of per-environment shards inside a data set or results folder."""


def shard_path(folder: str | os.PathLike, seed: int) -> Path:
    """``folder/shards/env-<seed:06d>.parquet``: where environment ``seed``'s shard lives."""
    return Path(folder) / SHARDS / f"env-{int(seed):06d}.parquet"


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes (hex); an unreadable file raises :class:`AntplanError`."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
    except OSError as exc:
        raise AntplanError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return h.hexdigest()
