"""The shared skip markers of the test suite (``tests/`` is on ``sys.path``: ``from markers
import requires_fd``).

``requires_fd``: skip when the Fast Downward driver cannot be found; ``requires_native``: skip
without the C++ extension ``antplan._native``. ``HAS_FD`` / ``HAS_NATIVE`` for tests that
branch on it. Tests marked ``fd`` are skipped without Fast Downward too (``tests/conftest.py``).
"""

import pytest

from antplan.core.errors import AntplanError
from antplan.planning import get_planner


def _builds(backend: str) -> bool:
    try:
        get_planner(backend)
    except AntplanError:
        return False
    return True


HAS_FD = _builds("fd")
HAS_NATIVE = _builds("native")

requires_fd = pytest.mark.skipif(
    not HAS_FD, reason="Fast Downward driver not found (set ANTPLAN_FAST_DOWNWARD)"
)
requires_native = pytest.mark.skipif(
    not HAS_NATIVE, reason="native planner extension antplan._native not built"
)
