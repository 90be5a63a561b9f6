"""scripts/mutation_credit.py: a test is credited with the mutated functions its shared
fixtures called, as mutmut's stats run would credit a test that called them itself."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mutmut")

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"

TESTS = """
import pytest
from mutmut.state import state

@pytest.fixture(scope="module")
def shared():
    state()._stats.add("called_by_the_fixture")

def test_first(shared):
    state()._stats.add("called_by_the_first")

def test_second(shared):
    pass

def test_without_it():
    pass
"""

RECORDER = """
import pytest
from mutmut.state import state

@pytest.hookimpl(trylast=True)  # where mutmut's stats collector reads and clears the hits
def pytest_runtest_teardown(item, nextitem):
    print(f"CREDIT {item.name} {sorted(state()._stats)}")
    state()._stats.clear()
"""


def _credits(tmp_path: Path, *plugins: str) -> dict[str, str]:
    (tmp_path / "test_shared.py").write_text(TESTS)
    (tmp_path / "recorder.py").write_text(RECORDER)
    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    args = [sys.executable, "-m", "pytest", "-s", "-q", "-p", "no:cacheprovider"]
    for plugin in (*plugins, "recorder"):
        args += ["-p", plugin]
    env = {"PYTHONPATH": f"{SCRIPTS}:{tmp_path}", "PATH": "/usr/bin:/bin"}
    out = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    return dict(re.findall(r"CREDIT (\S+) (.*)", out.stdout))  # lines may start with "."


def test_every_user_of_a_module_fixture_is_credited_with_its_calls(tmp_path):
    credits = _credits(tmp_path, "mutation_credit")
    assert credits == {
        "test_first": "['called_by_the_first', 'called_by_the_fixture']",
        "test_second": "['called_by_the_fixture']",
        "test_without_it": "[]",
    }


def test_without_the_plugin_only_the_first_user_is_credited(tmp_path):
    credits = _credits(tmp_path)  # the gap the plugin fills
    assert credits["test_second"] == "[]"
    assert "called_by_the_fixture" in credits["test_first"]
