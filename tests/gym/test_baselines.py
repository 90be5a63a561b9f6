"""Baselines through the env pay exactly what ``antplan evaluate`` charges them: myopic and
A.P. (a tiny checkpoint trained here) on the same (env seed, sequence, experiment seed)."""

import numpy as np
import pytest

import antplan.gym as ag
from antplan.anticipation.labels import shard_path, write_shard
from antplan.domains import get_domain
from antplan.experiments.evaluate import ExperimentConfig, load_rows, run_evaluation
from antplan.learning.train import TrainConfig, train
from markers import requires_native

pytestmark = requires_native
ENVS, SEQUENCES, LENGTH, SEED = (20000, 20004), 4, 6, 4


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A GNN trained for one epoch on exact labels of 3 x 60 states (10 epochs)."""
    from antplan.anticipation.cost import task_costs

    root = tmp_path_factory.mktemp("gym-model")
    for seed in (0, 1, 2):
        env = get_domain().generate(seed)
        states = env.sample_states(60)
        write_shard(shard_path(root / "train", seed), env, states, task_costs(env, states))
    out = root / "model.pt"
    train(TrainConfig(train=str(root / "train"), output=str(out), epochs=10, hidden=16), log=None)
    return str(out)


@pytest.fixture(scope="module")
def evaluated(checkpoint, tmp_path_factory):
    cfg = ExperimentConfig(
        envs=ENVS,
        sequences=SEQUENCES,
        length=LENGTH,
        policies=("myopic", "ap"),
        model=checkpoint,
        seed=SEED,
    )
    folder = tmp_path_factory.mktemp("gym-eval")
    run_evaluation(cfg, folder, workers=1)
    return load_rows(folder)


def _evaluate_costs(rows, policy, env_seed, sequence):
    sel = (rows["planner"] == policy) & (rows["env"] == env_seed) & (rows["sequence"] == sequence)
    order = np.argsort(rows["index"][sel])
    return rows["cost"][sel][order].tolist(), rows["task"][sel][order].tolist()


@pytest.mark.parametrize("name", ["myopic", "ap"])
def test_baseline_through_env_equals_evaluate(name, checkpoint, evaluated):
    env = ag.AntplanEnv(seeds="evaluation", length=LENGTH, experiment_seed=SEED)
    policy = (
        ag.MyopicPolicy() if name == "myopic" else ag.AnticipatoryPolicy.from_checkpoint(checkpoint)
    )
    if name == "ap":  # the check means something only if A.P. left the myopic choice
        assert evaluated["deviated"][evaluated["planner"] == "ap"].any()
    for env_seed in range(*ENVS):
        for sequence in range(SEQUENCES):
            run = ag.run_episode(env, policy, options={"env_seed": env_seed, "sequence": sequence})
            costs, tasks = _evaluate_costs(evaluated, name, env_seed, sequence)
            assert run["tasks"] == tasks
            assert run["costs"] == costs  # to the unit
            if name == "myopic":
                assert run["myopic_costs"] == costs


def test_myopic_primitive_equals_myopic_decision():
    a = ag.AntplanEnv(seeds="evaluation", length=LENGTH, experiment_seed=SEED)
    b = ag.AntplanEnv(mode="primitive", seeds="evaluation", length=LENGTH, experiment_seed=SEED)
    for sequence in range(2):
        opts = {"env_seed": ENVS[0], "sequence": sequence}
        ra = ag.run_episode(a, ag.MyopicPolicy(), options=opts)
        rb = ag.run_episode(b, ag.MyopicPolicy(), options=opts)
        assert ra["costs"] == rb["costs"] and -rb["return"] == sum(rb["costs"])
