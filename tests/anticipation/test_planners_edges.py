"""Edges of the A.P. policies' fast paths: a zero plan cost from a batch is a cost (not an
error), the branch and bound plans tied candidates in G_tau order, the pruned oracle scores
the myopic end with its own V_AP planner, and the chosen candidate's batch plan is not
replayed in the simulator (only the myopic plan is)."""

from types import SimpleNamespace

import numpy as np

from antplan.anticipation import planners as pl
from antplan.anticipation.planners import Anticipatory, exact_estimator
from antplan.domains import get_domain
from antplan.planning import get_planner
from antplan.planning.simulate import validate
from markers import requires_native
from planner_helpers import FUSED, walk

DOMAIN = get_domain("restaurant")


class Stub:
    """A batch planner over named candidates: ``bounds[c]`` and ``costs[c]``, recording the
    order in which ``plan_ends`` is asked for them."""

    def __init__(self, bounds, costs):
        self.bounds, self.costs, self.asked = bounds, costs, []

    def target_bounds(self, env, state, cands):
        return [self.bounds[c] for c in cands]

    def plan_ends(self, env, state, cands):
        self.asked.extend(cands)
        return [(self.costs[c], c) for c in cands]


def test_a_zero_cost_from_the_batch_is_a_plan_not_an_error():
    env = SimpleNamespace(seed=7)
    batch = Stub({}, {"a": 0, "b": 3})
    assert pl._candidate_plans(batch, env, None, ["a", "b"]) == [(0, None, "a"), (3, None, "b")]


def test_a_zero_cost_in_the_branch_and_bound_is_a_plan_not_an_error():
    env = SimpleNamespace(seed=7)
    cands = ["end", "a", "b"]
    stub = Stub({"a": 0, "b": 0}, {"a": 0, "b": 3})
    costs = pl._pruned_costs(stub, env, None, cands, 5, np.zeros(3))
    # brute force: plan every candidate; the pruned costs agree where they decide the argmin
    full = np.array([5.0, 0.0, 3.0])
    assert int(np.argmin(costs)) == int(np.argmin(full)) == 1
    assert costs[1] == 0.0


def test_tied_candidates_are_planned_in_candidate_order():
    """The branch and bound asks the planner for candidates by nondecreasing key, ties in the
    order of G_tau (a reproducible sequence of planner calls)."""
    rng = np.random.default_rng(0)
    names = [f"c{i}" for i in range(1, 61)]
    bounds = {c: int(b) for c, b in zip(names, rng.integers(0, 3, len(names)), strict=True)}
    stub = Stub(bounds, dict.fromkeys(names, 10))  # every plan ties the myopic total: all planned
    wv = np.zeros(len(names) + 1)
    costs = pl._pruned_costs(stub, SimpleNamespace(seed=1), None, ["end", *names], 10, wv)
    expected = sorted(names, key=lambda c: (bounds[c], names.index(c)))
    assert stub.asked == expected
    assert costs[1:].tolist() == [10.0] * len(names)


class Recording:
    """The native planner, recording every state whose task costs it is asked for."""

    def __init__(self, inner):
        # not the fused oracle, which scores states without asking for their task costs here
        self.inner, self.name, self.capabilities = inner, inner.name, inner.capabilities & ~FUSED
        self.scored = []

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def cost_matrix(self, env, states, goals):
        self.scored.extend(states)
        return self.inner.cost_matrix(env, states, goals)


def _decisions(env, seed, n):
    rng = np.random.default_rng(seed)
    tasks = [t for t, _ in env.tasks]
    for _ in range(n):
        start = walk(env, env.random_state(rng), rng, int(rng.integers(0, 6)))
        yield start, tasks[int(rng.integers(len(tasks)))]


def _refuse_default_backend(monkeypatch):
    import antplan.planning as planning

    def refuse(*args, **kwargs):
        raise AssertionError("the domain default backend was used")

    monkeypatch.setattr(pl, "_domain_backend", refuse)
    monkeypatch.setattr(planning, "get_planner", refuse)


@requires_native
def test_pruned_oracle_scores_the_myopic_end_with_its_v_ap_planner(monkeypatch):
    native = get_planner("native", domain="restaurant")
    env = DOMAIN.generate(20001, DOMAIN.default_config())
    rec = Recording(native)
    fast = Anticipatory(exact_estimator(rec), rec, exact_ends=True, max_candidates=100)
    ref = Anticipatory(exact_estimator(native), native, exact_ends=True, max_candidates=100)
    cases = list(_decisions(env, 5, 10))
    expected = [ref(env, s, t) for s, t in cases]
    _refuse_default_backend(monkeypatch)
    pruned = 0
    for (state, task), want in zip(cases, expected, strict=True):
        rec.scored.clear()
        d = fast(env, state, task)
        assert (d.end_state, d.actions, d.cost, d.stats) == (
            want.end_state, want.actions, want.cost, want.stats)  # fmt: skip
        if d.stats["candidates"] >= 3:
            myopic_end = fast.candidates(env, state, task)[0].end_state
            assert env.settle(myopic_end) in rec.scored
            pruned += 1
    assert pruned >= 3


@requires_native
def test_the_chosen_batch_plan_is_not_replayed_in_the_simulator(monkeypatch):
    """Only the myopic plan is simulated; the chosen candidate's end comes from the env's
    unchecked ``plan_end`` (the evaluation replays every executed plan)."""
    native = get_planner("native", domain="restaurant")
    env = DOMAIN.generate(20001, DOMAIN.default_config())
    pol = Anticipatory(exact_estimator(native), native, exact_ends=True, max_candidates=100)
    calls = []
    real = pl.simulate

    def counting(env, state, actions):
        calls.append(actions)
        return real(env, state, actions)

    monkeypatch.setattr(pl, "simulate", counting)
    moved = 0
    for state, task in _decisions(env, 5, 15):
        calls.clear()
        d = pol(env, state, task)
        validate(env, state, d.actions, task.goal())
        if d.stats["chosen"] > 0:
            moved += 1
            assert len(calls) == 1 and calls[0] != d.actions  # the myopic plan only
    assert moved >= 2
