"""scripts/hand_mutations.py: issue 16's eight hand-made wrong results stay applicable to the
code (each edit's text occurs exactly once), and under ``-m slow`` each fails its test."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

import hand_mutations  # noqa: E402


@pytest.mark.parametrize("m", hand_mutations.MUTATIONS, ids=lambda m: m.what.split(".")[0])
def test_each_mutation_applies_once_and_names_an_existing_test(m):
    text = (ROOT / "src" / "antplan" / m.path).read_text()
    assert text.count(m.old) == 1 and m.old != m.new
    assert (ROOT / m.test.split("::")[0]).is_file()


@pytest.mark.slow
def test_every_hand_made_mutation_is_killed(capsys):
    assert hand_mutations.main([]) == 0
    assert "8 of 8 hand-made mutations killed" in capsys.readouterr().out
