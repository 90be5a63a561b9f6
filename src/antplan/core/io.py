"""Atomic file output and JSON input with errors that name the file and the field."""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from antplan.core.errors import AntplanError

_UMASK = os.umask(0o022)
os.umask(_UMASK)
"""The process umask, read once at import (os.umask cannot be read without setting it)."""


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    Readers never see a half-written file, and a failure leaves no output behind.
    """
    path = Path(path)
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
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json_atomic(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as indented JSON in its own key order, atomically (same object, same bytes)."""
    write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def read_json(path: str | os.PathLike) -> Any:
    """Read a JSON file; a missing or malformed file raises :class:`AntplanError`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise AntplanError(f"{path}: no such file") from None
    except OSError as exc:
        raise AntplanError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise AntplanError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None


def load_with(path: str | os.PathLike, parse: Callable[[Any], Any]) -> Any:
    """Read JSON from ``path`` and parse it, prefixing any :class:`AntplanError` with the file."""
    data = read_json(path)
    try:
        return parse(data)
    except AntplanError as exc:
        raise AntplanError(f"{path}: {exc}") from None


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
