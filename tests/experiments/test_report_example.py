"""The example figure picks a decision: a deviation from a state shared with myopic."""

from types import SimpleNamespace

import numpy as np

from antplan.experiments.evaluate import COLUMNS
from antplan.experiments.report import (
    Example,
    choose_example,
    example_png,
    pick_decision,
    pick_example,
    state_before,
)


def _rows(seqs):
    """Rows from {planner: {(env, seq): [(cost, deviated), ...]}} (a bare int: not deviated)."""
    cols = {k: [] for k in COLUMNS}
    for p, by_key in seqs.items():
        for (e, s), tasks in by_key.items():
            for i, t in enumerate(tasks):
                cost, dev = t if isinstance(t, tuple) else (t, False)
                values = (e, s, i, p, "A:red", cost, 0, 0.01, 0.0, 2, dev)
                for k, v in zip(cols, values, strict=True):
                    cols[k].append(v)
    return {
        k: np.array(v, dtype=object if k in ("planner", "task") else None) for k, v in cols.items()
    }


MYOPIC = [100, 200, 300, 400, 900, 50]
AP = [100, 200, 300, (450, True), 500, 60]  # deviates at 3 paying 50 more, saves 400 at 4
DECISION = {
    "myopic": {(1, 0): MYOPIC, (1, 1): MYOPIC, (2, 0): MYOPIC, (2, 1): MYOPIC},
    "ap": {
        (1, 0): AP,
        # costs differ before the deviation: the two no longer share a state
        (1, 1): [100, 210, 300, (400, True), 0, 0],
        # a deviation cheaper than myopic's plan on its own task is not a side effect avoided
        (2, 0): [100, 200, 300, (390, True), 0, 0],
        # an earlier deviation (same cost) already left myopic's state
        (2, 1): [100, (200, True), 300, (400, True), 0, 50],
    },
}


def test_the_decision_is_a_deviation_from_a_shared_state_with_the_largest_next_saving():
    rows = _rows(DECISION)
    assert pick_decision(rows, "ap") == (1, 0, 3)
    assert choose_example(rows) == Example("ap", 1, 0, 3, True)
    # (2, 1) deviates at 1 from a shared state: saves 0 at 2, less than 400 at (1, 0, 3)
    assert pick_decision(_rows({**DECISION, "ap": {(2, 1): DECISION["ap"][(2, 1)]}})) == (2, 1, 1)


def test_ties_go_to_the_smallest_environment_sequence_and_index():
    same = [100, (150, True), 100, (150, True), 100]
    myopic = [100, 100, 200, 100, 200]
    rows = _rows({"myopic": {(3, 1): myopic, (3, 0): myopic}, "ap": {(3, 1): same, (3, 0): same}})
    assert pick_decision(rows, "ap") == (3, 0, 1)


def test_without_a_deviation_the_first_two_tasks_of_the_old_choice_are_drawn():
    rows = _rows(
        {
            "myopic": {(1, 0): [100, 200, 300], (1, 1): [100, 200, 300]},
            "ap": {(1, 0): [100, 200, 300], (1, 1): [150, 100, 300]},
        }
    )
    assert pick_decision(rows, "ap") is None
    assert pick_example(rows, "ap") == (1, 1)
    assert choose_example(rows) == Example("ap", 1, 1, 0, False)


def test_oracle_ap_is_asked_when_ap_has_no_decision():
    rows = _rows({**DECISION, "ap": {(1, 0): MYOPIC}, "oracle-ap": {(1, 0): AP}})
    assert choose_example(rows) == Example("oracle-ap", 1, 0, 3, True)


# -- the replay ------------------------------------------------------------------------------
class FakeEnv:
    """States are strings; settling marks them with a quote (as the restaurant consumes)."""

    def settle(self, state):
        return state + "'"


def _run(costs, ends, start="s0"):
    pairs = enumerate(zip(costs, ends, strict=True))
    decisions = [SimpleNamespace(cost=c, actions=(f"a{j}",), end_state=e) for j, (c, e) in pairs]
    tasks = [f"t{j}" for j in range(len(costs))]
    return SimpleNamespace(start=start, preparation=None, tasks=tasks, decisions=decisions)


def _replay_runs(shared=True):
    ends = ["x0", "x1", "x2", "m3", "m4", "m5"]
    other = ["x0", "x1", "x2" if shared else "y2", "o3", "o4", "o5"]
    costs = [c if isinstance(c, int) else c[0] for c in AP]
    return {"myopic": _run(MYOPIC, ends), "ap": _run(costs, other)}


def _patch(monkeypatch, runs):
    import antplan.domains
    from antplan.experiments import evaluate

    drawn = {}

    def render_sequence(path, env, panels, columns, title):
        drawn.update(panels=panels, title=title, columns=columns)

    env = FakeEnv()
    monkeypatch.setattr(evaluate, "load_config", lambda folder: None)
    monkeypatch.setattr(evaluate, "replay", lambda cfg, e, s, names: (env, runs))
    fake = SimpleNamespace(render_sequence=render_sequence)
    monkeypatch.setattr(antplan.domains, "domain_of", lambda env: fake)
    return drawn


def test_the_replay_draws_both_tasks_from_the_settled_shared_state(monkeypatch, tmp_path):
    drawn = _patch(monkeypatch, _replay_runs())
    text = example_png(tmp_path, _rows(DECISION), tmp_path / "example.png")
    assert text.startswith("ap vs myopic, environment 1, sequence 0, task index 3:")
    assert "saves 400 on task index 4" in text
    states = [p.state for p in drawn["panels"]]
    assert states == ["x2'", "m3'", "m4'", "x2'", "o3'", "o4'"]
    assert [p.actions for p in drawn["panels"]] == [("a3",), ("a4",), (), ("a3",), ("a4",), ()]
    assert "task 4 't3', cost 400" in drawn["panels"][0].title
    assert "tasks 4-5 (task index 3)" in drawn["title"] and drawn["columns"] == 3


def test_a_replay_without_a_shared_state_falls_back_to_the_first_tasks(monkeypatch, tmp_path):
    drawn = _patch(monkeypatch, _replay_runs(shared=False))
    text = example_png(tmp_path, _rows(DECISION), tmp_path / "example.png")
    assert "task index 0 (tasks 1-2" in text
    assert [p.state for p in drawn["panels"]][:3] == ["s0", "x0'", "x1'"]


def test_state_before_the_first_task_is_the_start_or_the_prepared_state():
    run = _run([1, 2], ["e0", "e1"])
    assert state_before(FakeEnv(), run, 0) == "s0"
    assert state_before(FakeEnv(), run, 1) == "e0'"
    run.preparation = SimpleNamespace(state="p")
    assert state_before(FakeEnv(), run, 0) == "p"


def test_the_saving_is_on_the_task_after_the_deviation():
    """The saving compared is task i + 1's: (1, 0) saves 400 there, (1, 1) only 100 (though
    myopic's task i - 1 was dearer there)."""
    seqs = {
        "myopic": {(1, 0): [100, 100, 600], (1, 1): [900, 100, 300]},
        "ap": {(1, 0): [100, (100, True), 200], (1, 1): [900, (100, True), 200]},
    }
    assert pick_decision(_rows(seqs), "ap") == (1, 0, 1)


def test_paying_more_on_task_1_comes_before_a_larger_gain():
    """The side effect avoided (ap dearer on task 1, 50 gained over tasks 1-2) is preferred
    to a sequence gaining more (110) without it."""
    seqs = {
        "myopic": {(1, 0): [100, 300], (1, 1): [100, 300]},
        "ap": {(1, 0): [150, 200], (1, 1): [90, 200]},
    }
    assert pick_example(_rows(seqs), "ap") == (1, 0)


def test_the_last_panel_names_both_tasks_and_their_total():
    from antplan.experiments.report import LABELS, _run_panels

    run = _replay_runs()["myopic"]
    panels = _run_panels(FakeEnv(), run, "myopic", 3)
    total = run.decisions[3].cost + run.decisions[4].cost
    assert panels[-1].title == f"{LABELS['myopic']}: after tasks 4-5, total {total}"
    assert panels[-1].state == "m4'" and panels[-1].actions == ()
