"""The scripts' error convention: an AntplanError is one line ``antplan: error: ...``, exit 2."""

from __future__ import annotations

import sys
from collections.abc import Callable

from antplan.core.errors import AntplanError


def reporting(body: Callable[[], object]) -> int:
    """Run ``body``; 0 when it returns, 2 (with the one-line error) when it raises one."""
    try:
        body()
    except AntplanError as exc:
        print(f"antplan: error: {exc}", file=sys.stderr)
        return 2
    return 0
