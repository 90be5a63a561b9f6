"""The CLI's error contract as a checkable property, and hostile JSON mutations (issue 11).

``run_cli(argv, watch)`` runs ``antplan.cli.main`` in this process and checks: exit status 0,
or status 2 with exactly one stderr line starting ``antplan: error:``; no exception escapes
(a traceback); and on failure the folder ``watch`` holds exactly what it held before (no new
file or folder, no temporary left over). ``budget(n)`` is the example count of a test: ``n``
in the default run, ``SLOW_FACTOR * n`` in the ``slow`` variant.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from antplan import cli

SLOW_FACTOR = 20


def fuzz_settings(examples: int) -> settings:
    """Deterministic (derandomized, no example database) and without deadlines."""
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=list(HealthCheck),
    )


def listing(folder: Path) -> set[str]:
    """Every path under ``folder`` (hidden ones too), relative, folders marked with ``/``."""
    out = set()
    for root, dirs, files in os.walk(folder):
        rel = Path(root).relative_to(folder)
        out.update(f"{rel / d}/" for d in dirs)
        out.update(str(rel / f) for f in files)
    return out


def run_cli(argv: list, watch: Path) -> tuple[int, str, str]:
    """``antplan ARGV`` in-process, checked against the error contract (see the module)."""
    before = listing(watch)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in argv])
        except SystemExit as exc:  # argparse: usage errors (2), --help (0)
            code = exc.code
    stderr = err.getvalue()
    assert code in (0, 2), f"exit {code}: {argv}\n{stderr}"
    if code == 2:
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("antplan: error: "), (argv, stderr)
        assert "Traceback" not in stderr
        assert listing(watch) == before, f"{argv} left {listing(watch) - before}"
    return code, out.getvalue(), stderr


# -- hostile values and JSON mutations ------------------------------------------------------
EDGE = [
    None, True, False, 0, -1, 1, 2, 2**31, 2**63, -(2**63), 10**30, 10**300, 1e308, -1e308,
    0.5, -0.0, float("nan"), float("inf"), float("-inf"), "", "x", "A:red", "red_0", "start",
    "\x00", "\u00e9\u00e9", [], {}, [[]], [0, 0], [-5, 5], [1e308, 1e308], [10**30] * 4,
    {"a": 1}, [["move", "start", "red_0"]],
]  # fmt: skip
"""Values that broke or could break a reader: wrong types, overflowing and non-finite
numbers, names, empty and nested containers."""

HOSTILE = st.one_of(
    st.sampled_from(EDGE),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.one_of(st.integers(-5, 100), st.floats(-1e3, 1e3)), max_size=5),
)


def paths(doc, prefix=()) -> list[tuple]:
    """Every path (tuple of keys and indexes) into a JSON document, the root included."""
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:12]):  # a dozen items of a list are enough to aim at
            out += paths(v, (*prefix, i))
    return out


def _set(doc, path: tuple, value, delete: bool):
    if not path:
        return value
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    if delete and isinstance(parent, dict):
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return doc


RAW = ("truncate", "flip", "not-utf8", "deep", "bom", "empty")


@st.composite
def mutated_bytes(draw, doc) -> bytes:
    """The bytes of ``doc`` after 1-3 edits (a value replaced or a key deleted at a random
    path), or after a raw edit (truncated, a byte flipped, non-UTF-8, nested 100,000 deep)."""
    doc = json.loads(json.dumps(doc))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(paths(doc)))
        doc = _set(doc, path, draw(HOSTILE), delete=draw(st.booleans()))
    text = json.dumps(doc, allow_nan=True).encode()
    raw = draw(st.sampled_from((None,) * 6 + RAW))
    if raw == "truncate":
        text = text[: draw(st.integers(0, max(len(text) - 1, 0)))]
    elif raw == "flip" and text:
        k = draw(st.integers(0, len(text) - 1))
        text = text[:k] + bytes([draw(st.integers(0, 255))]) + text[k + 1 :]
    elif raw == "not-utf8":
        text = b"\xff\xfe" + text
    elif raw == "deep":
        n = draw(st.sampled_from([900, 5000, 100_000]))
        text = b"[" * n + text + b"]" * n
    elif raw == "bom":
        text = b"\xef\xbb\xbf" + text
    elif raw == "empty":
        text = b""
    return text


def numbers(invalid_ints: bool = True) -> st.SearchStrategy[str]:
    """Command-line spellings of hostile numbers: huge, negative, non-finite, not numbers."""
    texts = ["nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "0x10", "", " ", "1_000", "--"]
    return st.one_of(
        st.sampled_from(texts),
        st.integers(-(2**70), 2**70).map(str),
        st.sampled_from([-(10**30), 10**30, 2**63, 2**63 - 1, -1, 0]).map(str),
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.text(alphabet="0123456789.-e+x", max_size=8),
    )
