"""The oracle scores the end states its plans actually reach, not the candidate states of
Alg. 1 (which may leave the robot elsewhere): every state it asks V_AP about is the simulated
end of an optimal plan to one candidate, in candidate order."""

import numpy as np

from antplan.anticipation.planners import Anticipatory, exact_estimator
from antplan.domains.blockworld import generate
from antplan.planning import get_planner
from antplan.planning.simulate import simulate


class Recording:
    """The exact V_AP, remembering every batch of states it was asked about."""

    exact = True

    def __init__(self):
        self.inner = exact_estimator()
        self.calls = []

    def __call__(self, env, states):
        self.calls.append(list(states))
        return self.inner(env, states)


def test_oracle_scores_the_simulated_end_states_of_its_plans():
    planner = get_planner()
    differ = decisions = 0
    for seed in (20000, 20001, 20002):
        env = generate(seed)
        rng = np.random.default_rng(seed)
        for _ in range(4):
            state = env.random_state(rng)
            task = env.tasks[int(rng.integers(len(env.tasks)))][0]
            est = Recording()
            oracle = Anticipatory(est, planner, name="oracle-ap", exact_ends=True)
            myopic, cands = oracle.candidates(env, state, task)
            oracle(env, state, task)
            if len(cands) == 1:
                assert est.calls == []  # nothing to choose
                continue
            ends = [myopic.end_state]
            for c in cands[1:]:
                plan = planner.solve(env, state, env.state_goal(c)).actions
                ends.append(simulate(env, state, plan).end)
            assert est.calls == [ends]
            decisions += 1
            differ += sum(e != c for e, c in zip(ends, cands, strict=True))
    assert decisions >= 3 and differ > 0  # candidates and end states do differ here
