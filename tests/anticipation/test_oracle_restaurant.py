"""The oracle (exact A.P.) on the restaurant, against brute force.

Along short myopic task sequences (family mix, plus a serve-fruit and a serve-sandwich task in
each), for Alg. 1's candidates and ``followup:2``'s: every candidate of G_tau is planned on its
own (``native.solve`` to ``env.state_goal(c)``), simulated to its actual end, and scored with
plan cost + the exact V_AP of the *settled* end state (per-task ``solve`` weighted by P(tau));
the oracle's choice is the minimal total, the myopic end state on ties. Every plan (the
decision's and every candidate's) satisfies the task, and the oracle scores settled states:
two hand-built decisions where the settled and unsettled V_AP pick different candidates (one
each way) show that the choice follows the settled one.
"""

from dataclasses import replace

import numpy as np
import pytest

from antplan.anticipation.cost import draw_sequence
from antplan.anticipation.planners import Anticipatory, exact_estimator, make_planner
from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.tasks import Task
from antplan.planning import get_planner
from antplan.planning.simulate import simulate, validate

pytest.importorskip("antplan._restaurant")

DOMAIN = get_domain("restaurant")
GENERATORS = ("alg1", "followup:2")
EXTRA = ("serve-fruit servingtable2", "serve-sandwich servingtable1")
"""Tasks added to every sequence (a plan to an alternate goal state once skipped the recipe)."""


@pytest.fixture(scope="module")
def native():
    return get_planner("native", domain="restaurant")


class Recording:
    """The exact V_AP, remembering every batch of states it was asked about."""

    exact = True

    def __init__(self, planner):
        self.inner = exact_estimator(planner)
        self.calls = []

    def __call__(self, env, states):
        self.calls.append(list(states))
        return self.inner(env, states)


class ExactValue:
    """V_AP(s) = sum_tau P(tau) V*_tau(s) from the planner's per-state ``solve_many`` (memoised;
    :meth:`slow` is the same with one ``solve`` per task)."""

    def __init__(self, env, planner):
        self.env, self.planner, self.memo = env, planner, {}
        self.probs = [p for _, p in env.tasks]
        self.goals = [task.goal() for task, _ in env.tasks]

    def _weigh(self, costs):
        assert min(costs) >= 0  # every task solvable
        return float(sum(p * c for p, c in zip(self.probs, costs, strict=True)))

    def __call__(self, state):
        if state not in self.memo:
            costs = self.planner.solve_many(self.env, state, self.goals)
            self.memo[state] = self._weigh([int(c) for c in costs])
        return self.memo[state]

    def slow(self, state):
        return self._weigh([int(self.planner.solve(self.env, state, g).cost) for g in self.goals])


def _close(a, b):
    return abs(a - b) <= 1e-9 * (1.0 + abs(a) + abs(b))


def _sequences(native, seeds=(20000, 20001), length=4):
    """(env, state, task) along myopic sequences: family mix tasks, then the EXTRA tasks."""
    out = []
    for seed in seeds:
        env = DOMAIN.generate(seed, DOMAIN.default_config())
        rng = np.random.default_rng(seed)
        state = env.random_state(rng)
        tasks = [env.tasks[int(k)][0] for k in draw_sequence(env, rng, length, "family")]
        tasks += [Task.parse(t) for t in EXTRA]
        for task in tasks:
            out.append((env, state, task))
            r = native.solve(env, state, task.goal())
            state = env.settle(simulate(env, state, r.actions).end)
    return out


@pytest.fixture(scope="module")
def decisions(native):
    return _sequences(native)


@pytest.fixture(scope="module")
def values():
    """env seed -> its :class:`ExactValue` (shared: alg1's candidates start followup's)."""
    return {}


@pytest.mark.parametrize("generator", GENERATORS)
def test_oracle_choice_is_the_brute_force_argmin_of_cost_plus_settled_vap(
    native, decisions, values, generator
):
    oracle = make_planner("oracle-ap", planner=native, generator=generator)
    chosen_other = multi = recipes = unsettled = 0
    for env, state, task in decisions:
        vap = values.setdefault(env.seed, ExactValue(env, native))
        myopic, cands = oracle.candidates(env, state, task)
        assert cands[0] == myopic.end_state
        rec = Anticipatory(Recording(native), native, exact_ends=True, generator=generator)
        decision = oracle(env, state, task)
        rec_decision = rec(env, state, task)

        # the executed plan is valid and satisfies the task
        trace = validate(env, state, decision.actions, task.goal())
        assert (trace.cost, trace.end) == (decision.cost, decision.end_state)
        assert decision.stats["candidates"] == len(cands)
        assert (rec_decision.end_state, rec_decision.cost) == (decision.end_state, decision.cost)

        # brute force: every candidate planned on its own, scored at its settled actual end
        ends = [myopic.end_state]
        totals = [myopic.cost + vap(env.settle(myopic.end_state))]
        for c in cands[1:]:
            r = native.solve(env, state, env.state_goal(c))
            assert r.solved
            t = validate(env, state, r.actions, task.goal())  # the state_goal regression
            assert t.cost == r.cost and env.satisfies(t.end, env.state_goal(c))
            ends.append(t.end)
            totals.append(r.cost + vap(env.settle(t.end)))
        best = min(totals)
        chosen = decision.stats["chosen"]
        if len(cands) == 1:
            assert chosen == 0 and rec.estimator.calls == []
            assert decision.actions == myopic.actions
            continue
        multi += 1
        recipes += task.kind in ("serve-fruit", "serve-sandwich")
        # the oracle asked V_AP about exactly the settled ends, in candidate order
        assert rec.estimator.calls == [[env.settle(e) for e in ends]]
        unsettled += sum(env.settle(e) != e for e in ends)
        assert _close(totals[chosen], best), (str(task), chosen, totals[chosen], best)
        assert _close(decision.cost + vap(env.settle(decision.end_state)), best)
        if _close(totals[0], best):  # a tie keeps the myopic end state and its plan
            assert chosen == 0, (str(task), totals[0], totals[chosen])
        if chosen == 0:
            assert decision.actions == myopic.actions
            assert decision.end_state == myopic.end_state
        else:
            assert totals[0] > best and decision.end_state == ends[chosen]
            chosen_other += 1
    for vap in values.values():  # the batched V_AP is the per-task one
        for state in list(vap.memo)[:6]:
            assert _close(vap.slow(state), vap.memo[state])
    assert multi >= 4 and recipes >= 2  # real choices, the recipe tasks among them
    assert unsettled > 0  # settling changes some scored states: the check above discriminates
    if generator != "alg1":
        assert chosen_other > 0  # the oracle does deviate from the myopic plan here


def test_state_goal_pins_the_served_products():
    env = DOMAIN.generate(20000, DOMAIN.default_config())
    base = env.random_state(np.random.default_rng(0))
    spread, bowl = ("spread-applied", "bread"), ("in-bowl", "apple", "bowl1")
    assert not {spread, bowl} & set(env.state_goal(base).atoms)
    for fields, atom in (({"sandwich": True}, spread), ({"fruit": True}, bowl)):
        s = replace(base, **fields)
        atoms = set(env.state_goal(s).atoms)
        assert atom in atoms and ({spread, bowl} - {atom}).isdisjoint(atoms)
        assert env.satisfies(s, env.state_goal(s)) and not env.satisfies(base, env.state_goal(s))


@pytest.mark.parametrize("kind", ["serve-fruit", "serve-sandwich"])
def test_recipe_task_decisions_and_candidate_plans_satisfy_the_task(native, kind):
    """From several random states, each serving table: oracle-ap's plan (both generators) and
    the plan to every alternate goal state satisfy the task."""
    env = DOMAIN.generate(20003, DOMAIN.default_config())
    rng = np.random.default_rng(7)
    checked = 0
    for table in m.SERVING:
        task = Task(kind, (table,))
        state = env.random_state(rng)
        for generator in GENERATORS:
            oracle = make_planner("oracle-ap", planner=native, generator=generator)
            d = oracle(env, state, task)
            trace = validate(env, state, d.actions, task.goal())
            assert (trace.cost, trace.end) == (d.cost, d.end_state)
            _, cands = oracle.candidates(env, state, task)
            for c in cands[1:]:
                r = native.solve(env, state, env.state_goal(c))
                validate(env, state, r.actions, task.goal())
                checked += 1
    assert checked > 100


def _one_task_env(seed, task):
    """The env of ``seed`` whose distribution is ``task`` alone (P = 1)."""
    env = DOMAIN.generate(seed, DOMAIN.default_config())
    return replace(env, tasks=((task, 1.0),), memo={})


def test_the_choice_follows_the_settled_vap_not_the_unsettled(native):
    """Task: put cup1 on servingtable1; the only other candidate is the same state with water in
    cup1. The next task is always serve-water cup1 servingtable1. Unsettled, the watered cup
    makes it free and wins; settled, the customer drinks the water before the next task, so the
    fill is wasted and the myopic plan wins. The oracle keeps the myopic plan."""
    serve = Task.parse("serve-water cup1 servingtable1")
    env = _one_task_env(20000, serve)
    cup, table = m.OBJECT_INDEX["cup1"], m.CONTAINER_INDEX["servingtable1"]
    where = tuple(m.CONTAINER_INDEX["cupshelf"] if o == cup else m.CONTAINER_INDEX["dishshelf"]
                  for o in range(m.N_OBJECTS))  # fmt: skip
    start = State(where, m.START, -1, 0, 0, 0, False)
    env.check_state(start)
    task = Task.parse("place cup1 servingtable1")
    myopic = native.solve(env, start, task.goal())
    end = simulate(env, start, myopic.actions).end
    assert end.where[cup] == table and not end.water
    watered = replace(end, water=1 << cup)
    env.check_state(watered)
    assert env.settle(watered) == end

    def alternates(state, task_, plan, end_, limit, generator="alg1"):
        return [end_, watered]

    env.alternate_goal_states = alternates  # G_tau = {myopic end, the same with water}
    alt = native.solve(env, start, env.state_goal(watered))
    alt_end = validate(env, start, alt.actions, task.goal()).end
    assert alt_end == watered
    vap = ExactValue(env, native)
    unsettled = [myopic.cost + vap(end), alt.cost + vap(watered)]
    settled = [myopic.cost + vap(env.settle(end)), alt.cost + vap(env.settle(watered))]
    assert vap(watered) == 0 and vap(end) > 0
    assert unsettled[1] < unsettled[0]  # scored unsettled, the watered cup would win
    assert settled[0] < settled[1]  # settled, the myopic plan does

    est = Recording(native)
    oracle = Anticipatory(est, native, name="oracle-ap", exact_ends=True)
    d = oracle(env, start, task)
    assert est.calls == [[end, end]]  # both scored settled
    assert d.stats["candidates"] == 2 and d.stats["chosen"] == 0
    assert (d.end_state, d.cost) == (end, myopic.cost)
    assert d.stats["estimate"] == pytest.approx(vap(end))
    d2 = make_planner("oracle-ap", planner=native)(env, start, task)
    assert (d2.end_state, d2.cost, d2.stats["chosen"]) == (end, myopic.cost, 0)
    # the learned-A.P. path (no exact ends) settles too
    est2 = Recording(native)
    d3 = Anticipatory(est2, native)(env, start, task)
    assert est2.calls == [[end, end]] and d3.stats["chosen"] == 0


def test_the_oracle_deviates_when_only_the_settled_vap_says_so(native):
    """Task and next task: serve-water cup1 servingtable1. The other candidate also leaves jar1
    full of water on servingtable1. Unsettled, the served water makes the next task free from
    both and the myopic plan (cheaper) wins; settled, the cup is drunk, and refilling it from the
    jar beside it is far cheaper than a trip to the fountain: the jar candidate wins."""
    serve = Task.parse("serve-water cup1 servingtable1")
    env = _one_task_env(20000, serve)
    cup, jar = m.OBJECT_INDEX["cup1"], m.OBJECT_INDEX["jar1"]
    table = m.CONTAINER_INDEX["servingtable1"]
    where = tuple(m.CONTAINER_INDEX["cupshelf"] if o == cup else m.CONTAINER_INDEX["dishshelf"]
                  for o in range(m.N_OBJECTS))  # fmt: skip
    start = State(where, m.START, -1, 0, 0, 0, False)
    myopic = native.solve(env, start, serve.goal())
    end = simulate(env, start, myopic.actions).end
    jarred = replace(
        end,
        where=tuple(table if o == jar else c for o, c in enumerate(end.where)),
        water=end.water | 1 << jar,
    )
    env.check_state(jarred)

    def alternates(state, task_, plan, end_, limit, generator="alg1"):
        return [end_, jarred]

    env.alternate_goal_states = alternates
    alt = native.solve(env, start, env.state_goal(jarred))
    alt_end = validate(env, start, alt.actions, serve.goal()).end
    assert alt_end == jarred and env.settle(jarred) != jarred
    vap = ExactValue(env, native)
    unsettled = [myopic.cost + vap(end), alt.cost + vap(jarred)]
    settled = [myopic.cost + vap(env.settle(end)), alt.cost + vap(env.settle(jarred))]
    assert unsettled[0] < unsettled[1]  # scored unsettled, the myopic plan would be kept
    assert settled[1] < settled[0]  # settled, the jar candidate wins

    est = Recording(native)
    d = Anticipatory(est, native, name="oracle-ap", exact_ends=True)(env, start, task=serve)
    assert est.calls == [[env.settle(end), env.settle(jarred)]]
    assert d.stats["chosen"] == 1 and (d.end_state, d.cost) == (jarred, alt.cost)
    d2 = make_planner("oracle-ap", planner=native)(env, start, serve)
    assert (d2.end_state, d2.cost, d2.stats["chosen"]) == (jarred, alt.cost, 1)
    trace = validate(env, start, d2.actions, serve.goal())
    assert (trace.end, trace.cost) == (jarred, alt.cost)
