"""Estimator quality: MAE, relative MAE and within-environment Spearman rank correlation."""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import spearmanr


def within_env_spearman(estimate: np.ndarray, truth: np.ndarray, env: np.ndarray) -> float | None:
    """Mean over environments of Spearman's rho between estimate and truth of that env's states.

    Environments where either side is constant (rho undefined) are skipped; ``None`` if all are.
    """
    rhos = []
    for e in np.unique(env):
        m = env == e
        a, b = estimate[m], truth[m]
        if len(a) < 2 or np.ptp(a) == 0 or np.ptp(b) == 0:
            continue
        rho = spearmanr(a, b).statistic
        if not math.isnan(rho):
            rhos.append(float(rho))
    return float(np.mean(rhos)) if rhos else None


def _ratio(a: float, b: float) -> float | None:
    """``a / b``, or None where it is not a finite number (JSON has no NaN or Infinity)."""
    if b == 0 or not math.isfinite(a) or not math.isfinite(b):
        return None
    return a / b


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def quality_report(
    estimate: np.ndarray, truth: np.ndarray, env: np.ndarray, train_mean: float
) -> dict:
    """Model metrics beside the baseline that always predicts the training mean of V_AP.

    The baseline's Spearman is reported as ``None``: the rank correlation of a constant is
    undefined (it carries no ranking at all). Every figure that is not a finite number (e.g.
    a relative MAE where the mean V_AP is 0) is ``None`` too: the report is strict JSON.
    """
    estimate, truth = np.asarray(estimate, float), np.asarray(truth, float)
    mean_v = float(truth.mean())
    mae = float(np.abs(estimate - truth).mean())
    base = float(np.abs(train_mean - truth).mean())
    return {
        "states": int(len(truth)),
        "environments": int(len(np.unique(env))),
        "mean_v_ap": _finite(mean_v),
        "model": {
            "mae": _finite(mae),
            "relative_mae": _ratio(mae, mean_v),
            "spearman_within_env": within_env_spearman(estimate, truth, np.asarray(env)),
        },
        "mean_predictor": {
            "prediction": _finite(float(train_mean)),
            "mae": _finite(base),
            "relative_mae": _ratio(base, mean_v),
            "spearman_within_env": None,
        },
        "notes": "mae in cost units; relative_mae = mae / mean V_AP of these states; "
        "spearman_within_env = mean over environments of Spearman's rho (undefined, null, "
        "for the constant mean predictor)",
    }
