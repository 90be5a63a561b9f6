"""Restaurant tasks: the follow-up's 41 tasks and their weights, the compact form, JSON."""

import json
from fractions import Fraction

import pytest

from antplan.core.errors import AntplanError
from antplan.core.types import Goal
from antplan.domains.restaurant.tasks import FAMILIES, TASKS, Task, describe, task_distribution

TABLES = ("servingtable1", "servingtable2", "servingtable3")
# the spec's list, written out by hand
SPEC = (
    [f"serve-water {c} {t}" for c in ("cup1", "cup2") for t in TABLES]
    + [f"serve-coffee {c} {t}" for c in ("mug1", "mug2") for t in TABLES]
    + [f"serve-sandwich {t}" for t in TABLES]
    + [f"serve-fruit {t}" for t in TABLES]
    + [f"clean {o}" for o in ("mug1", "mug2", "bowl1", "cup1", "cup2", "knife1")]
    + [f"clear {c}" for c in (*TABLES, "countertop", "coffeemachine", "dishwasher")]
    + [
        "place orangespread spreadshelf",
        "place knife1 cutleryshelf",
        "place cup1 cupshelf",
        "place cup2 cupshelf",
        "place mug1 cupshelf",
        "place mug2 cupshelf",
        "place bowl1 cutleryshelf",
        "place bowl1 dishshelf",
        "place jar1 cupshelf",
        "place jar2 cupshelf",
        "place bread breadshelf",
    ]
)


def test_the_41_tasks_in_the_spec_order():
    assert [str(t) for t in TASKS] == SPEC
    assert len(set(TASKS)) == 41
    counts = {f: sum(t.family == f for t in TASKS) for f in FAMILIES}
    assert counts == {"service": 12, "solid": 6, "cleaning": 6, "clear": 6, "organising": 11}


def test_distribution_follows_the_label_weights():
    dist = task_distribution()
    assert [t for t, _ in dist] == list(TASKS)
    want = {
        "service": Fraction(10, 14 * 12),
        "solid": Fraction(3, 14 * 6),
        "cleaning": Fraction(1, 14 * 23),
        "clear": Fraction(1, 14 * 23),
        "organising": Fraction(1, 14 * 23),
    }
    for task, p in dist:
        assert p == pytest.approx(float(want[task.family]), rel=1e-15)
    assert sum(p for _, p in dist) == pytest.approx(1.0, abs=1e-12)
    by_family = {f: sum(p for t, p in dist if t.family == f) for f in FAMILIES}
    assert by_family["service"] == pytest.approx(10 / 14)
    assert by_family["solid"] == pytest.approx(3 / 14)


def test_goals_per_family():
    def goal(text):
        return set(Task.parse(text).goal().atoms)

    hand = ("hand-free",)
    assert goal("serve-water cup2 servingtable3") == {
        hand,
        ("has-water", "cup2"),
        ("at", "cup2", "servingtable3"),
    }
    assert goal("serve-coffee mug1 servingtable1") == {
        hand,
        ("has-coffee", "mug1"),
        ("at", "mug1", "servingtable1"),
    }
    assert goal("serve-sandwich servingtable2") == {
        hand,
        ("spread-applied", "bread"),
        ("at", "bread", "servingtable2"),
    }
    assert goal("serve-fruit servingtable1") == {
        hand,
        ("in-bowl", "apple", "bowl1"),
        ("at", "bowl1", "servingtable1"),
    }
    assert goal("clean knife1") == {hand, ("clean", "knife1")}
    assert goal("clear dishwasher") == {hand, ("clear", "dishwasher")}
    assert goal("place jar1 cupshelf") == {hand, ("at", "jar1", "cupshelf")}
    for task in TASKS:
        assert isinstance(task.goal(), Goal) and hand in task.goal().atoms


def test_compact_form_and_json_round_trip():
    for task in TASKS:
        assert Task.parse(str(task)) == task
        assert Task.from_json(json.loads(json.dumps(task.to_json()))) == task
        assert task.to_json()["schema"] == "antplan.restaurant.task"
        assert describe(task).endswith(f"({task.family})")
    assert Task.parse("  Serve-Water   CUP1 servingTable2 ") == Task(
        "serve-water", ("cup1", "servingtable2")
    )
    assert len({hash(t) for t in TASKS}) == 41 and sorted(TASKS)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "expected 'KIND ARG...'"),
        ("   ", "expected 'KIND ARG...'"),
        ("serve-tea cup1 servingtable1", "unknown kind 'serve-tea'"),
        ("serve-water cup1", "expected 'serve-water CUP TABLE'"),
        ("clean", "expected 'clean OBJECT'"),
        ("clean mug1 mug2", "expected 'clean OBJECT'"),
        ("serve-water jar1 servingtable1", "CUP 'jar1' is not one of"),
        ("serve-water cup1 countertop", "TABLE 'countertop' is not one of"),
        ("clean apple", "OBJECT 'apple' is not one of"),
        ("clear start", "CONTAINER 'start' is not one of"),
        ("place spoon cupshelf", "OBJECT 'spoon'"),
    ],
)
def test_malformed_task_strings_say_what_was_expected(text, expected):
    with pytest.raises(AntplanError, match=expected) as err:
        Task.parse(text)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ([], "expected a JSON object"),
        ({"schema": "antplan.blockworld.task", "version": 1}, "field 'schema'"),
        ({"schema": "antplan.restaurant.task", "version": 2}, "field 'version'"),
        ({"schema": "antplan.restaurant.task", "version": 1, "args": []}, "field 'kind'"),
        ({"schema": "antplan.restaurant.task", "version": 1, "kind": "clean"}, "field 'args'"),
        (
            {"schema": "antplan.restaurant.task", "version": 1, "kind": "clean", "args": [3]},
            r"field 'args\[0\]'",
        ),
        (
            {"schema": "antplan.restaurant.task", "version": 1, "kind": "cook", "args": []},
            "unknown kind 'cook'",
        ),
    ],
)
def test_malformed_task_json_names_the_field(data, field):
    with pytest.raises(AntplanError, match=field):
        Task.from_json(data)
