"""Hypothesis fuzzing of every numeric command-line option (issue 11).

Each option gets hostile spellings (huge, negative, zero, non-finite, not a number) and, for
the options whose valid values are cheap to run, small valid ones too. Property
(:func:`contract.run_cli`): exit 0, or exit 2 with one ``antplan: error:`` line, no traceback
and nothing new left behind. Values beyond an option's stated maximum must give exit 2 at
once (before any work): e.g. ``datagen --states 10000000000`` or ``--envs 0:1000000000000``.
"""

from __future__ import annotations

import json
import shutil

import pytest
from hypothesis import given
from hypothesis import strategies as st

from antplan.domains.blockworld import generate
from fuzz.contract import SLOW_FACTOR, fuzz_settings, numbers, run_cli
from markers import HAS_NATIVE

BACKEND = "native" if HAS_NATIVE else "python"
MODES = [pytest.param(1, id="ci"), pytest.param(SLOW_FACTOR, id="slow", marks=pytest.mark.slow)]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """An env file and a tiny labelled data set (2 + 1 environments x 3 states)."""
    d = tmp_path_factory.mktemp("fuzz-num")
    (d / "env.json").write_text(json.dumps(generate(0).to_json()))
    for name, envs in (("train", "0:2"), ("test", "10000:10001")):
        argv = ["datagen", "--envs", envs, "--states", "3", "--backend", BACKEND,
                "--workers", "1", "-o", d / name]  # fmt: skip
        assert run_cli(argv, d)[0] == 0
    return d


def _base(inputs, out):
    """(command, option) -> argv without the option: cheap when the value is accepted."""
    env, task = inputs / "env.json", str(generate(0).tasks[0][0])
    return {
        ("env new", "--seed"): ["env", "new", "-o", out / "e.json"],
        ("plan", "--time-limit"): ["plan", env, "--task", task, "--backend", "fd"],
        ("demo", "--seed"): ["demo", "--tasks", "1", "--backend", BACKEND, "-o", out / "demo"],
        ("demo", "--tasks"): ["demo", "--seed", "0", "--backend", BACKEND, "-o", out / "demo"],
        **{
            ("datagen", opt): [
                "datagen",
                "--backend",
                BACKEND,
                "-o",
                out / "data",
                *_unless(opt, "--envs", "0:1"),
                *_unless(opt, "--states", "2"),
                *_unless(opt, "--workers", "1"),
            ]  # fmt: skip
            for opt in ("--envs", "--states", "--workers", "--scheduler-timeout")
        },
        **{
            ("train", opt): [
                "train",
                inputs / "train",
                "-o",
                out / "m.pt",
                "--hidden",
                "4",
                *_unless(opt, "--epochs", "1"),
            ]  # fmt: skip
            for opt in ("--epochs", "--batch-size", "--lr", "--hidden", "--seed", "--threads")
        },
        **{
            ("evaluate", opt): [
                "evaluate",
                "--policies",
                "myopic",
                "--backend",
                BACKEND,
                "-o",
                out / "res",
                *_unless(opt, "--envs", "20000:20001"),
                *_unless(opt, "--sequences", "1"),
                *_unless(opt, "--length", "1"),
                *_unless(opt, "--workers", "1"),
            ]  # fmt: skip
            for opt in (
                "--envs",
                "--sequences",
                "--length",
                "--seed",
                "--oracle-envs",
                "--prep-iterations",
                "--workers",
            )  # fmt: skip
        },
        ("reproduce", "--seed"): ["reproduce", "--scale", "smoke", "-o", out / "run"],
        ("reproduce", "--workers"): ["reproduce", "--scale", "smoke", "-o", out / "run"],
    }


def _unless(option: str, flag: str, value: str) -> list[str]:
    return [] if option == flag else [flag, value]


#: Cheap valid values per option (accepted values beyond these would run for long).
CHEAP = {
    "--seed": st.integers(0, 3).map(str),
    "--tasks": st.just("1"),
    "--time-limit": st.sampled_from(["5", "30.5"]),
    "--states": st.integers(1, 3).map(str),
    "--workers": st.just("1"),
    "--epochs": st.just("1"),
    "--batch-size": st.integers(1, 16).map(str),
    "--lr": st.sampled_from(["0.01", "1e-4"]),
    "--hidden": st.integers(1, 8).map(str),
    "--threads": st.just("1"),
    "--sequences": st.just("1"),
    "--length": st.integers(1, 2).map(str),
    "--prep-iterations": st.integers(0, 2).map(str),
    "--oracle-envs": st.integers(0, 2).map(str),
    "--scheduler-timeout": st.sampled_from(["1", "0.5"]),
    "--envs": st.sampled_from(["0:1", "20000:20001"]),
}
RANGES = st.one_of(
    numbers().map(lambda a: f"0:{a}"),
    numbers().map(lambda a: f"{a}:5"),
    st.sampled_from(
        [
            "0:1000000000000",
            "0:1000001",
            "5:5",
            "3:1",
            "-1:2",
            "0:99999999999999999999",
            "a:b",
            ":",
            "0:",
            "1e3:2e3",
            "0:1:2",
        ]
    ),  # fmt: skip
)
#: Options that never run cheaply: only hostile values are drawn for them.
HOSTILE_ONLY = {("reproduce", "--seed"), ("reproduce", "--workers"), ("demo", "--seed")}
CASES = sorted(_base(__import__("pathlib").Path("."), __import__("pathlib").Path(".")))
EXAMPLES = 6
"""Examples per (command, option) in the default run (x SLOW_FACTOR under -m slow)."""


def _accepted_int(text: str) -> bool:
    """Whether argparse's ``int`` takes ``text`` as a seed or worker count that would run."""
    try:
        return 0 <= int(text) < 2**63
    except ValueError:
        return False


def _values(case):
    _, option = case
    hostile = RANGES if option == "--envs" else numbers()
    if case in HOSTILE_ONLY:
        return hostile.filter(lambda v: not _accepted_int(v))
    return st.one_of(hostile, CHEAP[option])


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]} {c[1]}")
def test_numeric_option(inputs, tmp_path_factory, case, mode):
    @fuzz_settings(EXAMPLES * mode)
    @given(value=_values(case))
    def check(value):
        out = tmp_path_factory.mktemp("o")
        argv = [*_base(inputs, out)[case], case[1], value]
        # "--opt=VALUE" keeps a value starting with "-" a value, not an option
        argv = [*argv[:-2], f"{case[1]}={value}"]
        run_cli(argv, out)
        shutil.rmtree(out)

    check()


LIMITS = [
    (["datagen", "--envs", "0:1000000000000", "--states", "2"], "at most 1,000,000"),
    (["datagen", "--envs", "0:2", "--states", "10000000000"], "--states 10000000000"),
    (["evaluate", "--policies", "myopic", "--sequences", "10000000000"], "--sequences"),
    (["evaluate", "--policies", "myopic", "--length", "-1"], "--length -1"),
    (["train", "DATA", "--epochs", "0"], "--epochs 0"),
    (["train", "DATA", "--lr", "nan"], "--lr nan"),
    (["train", "DATA", "--lr", "inf"], "--lr inf"),
    (["plan", "ENV", "--task", "A:red", "--backend", "fd", "--time-limit", "1e300"], "1e+300"),
    (["env", "new", "--seed", str(2**64)], "--seed"),
]


@pytest.mark.parametrize("argv, message", LIMITS, ids=[" ".join(a[:3]) for a, _ in LIMITS])
def test_limits_refused_at_once(inputs, tmp_path, argv, message):
    """Beyond a stated maximum: exit 2 naming the option, before any output exists."""
    argv = [str(inputs / "train") if a == "DATA" else a for a in argv]
    argv = [str(inputs / "env.json") if a == "ENV" else a for a in argv]
    code, _, err = run_cli([*argv, "-o", tmp_path / "out"], tmp_path)
    assert code == 2 and message in err, err
    assert not (tmp_path / "out").exists()
