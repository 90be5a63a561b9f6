"""Quality metrics: within-environment Spearman and the mean-predictor baseline."""

import numpy as np

from antplan.learning.metrics import quality_report, within_env_spearman


def test_within_env_spearman_is_per_environment():
    truth = np.array([1.0, 2, 3, 10, 20, 30])
    env = np.array([0, 0, 0, 1, 1, 1])
    # rankings right inside each env, even though env 1's estimates are all below env 0's
    est = np.array([100.0, 200, 300, 1, 2, 3])
    assert within_env_spearman(est, truth, env) == 1.0
    est2 = np.array([3.0, 2, 1, 1, 2, 3])
    assert within_env_spearman(est2, truth, env) == 0.0
    assert within_env_spearman(np.ones(6), truth, env) is None


def test_quality_report_has_the_baseline():
    truth = np.array([100.0, 200, 300, 400])
    rep = quality_report(truth + 10, truth, np.zeros(4), train_mean=250.0)
    assert rep["model"]["mae"] == 10 and rep["model"]["relative_mae"] == 10 / 250
    assert (
        rep["mean_predictor"]["mae"] == 100 and rep["mean_predictor"]["spearman_within_env"] is None
    )
    assert rep["model"]["spearman_within_env"] == 1.0
