"""Procedural generation of restaurant environments from an integer seed."""

from __future__ import annotations

import numpy as np

from antplan.core.errors import AntplanError
from antplan.core.io import MAX_SEED
from antplan.domains.restaurant.config import RestaurantConfig
from antplan.domains.restaurant.layout import Layout, draw_layout, move_costs
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.tasks import task_distribution
from antplan.domains.restaurant.world import Env

_LAYOUT_TAG = 0x12E57
_INITIAL_TAG = 0x12E58
"""Mixed into the seed of the floor plan's and the initial state's streams (kept apart, so a
change to the plan's draws does not change the initial state, and the reverse)."""


def generate(seed: int, config: RestaurantConfig | None = None) -> Env:
    """The environment of ``seed``: floor plan, move costs, initial state, the 41 tasks.

    The same seed and configuration give the same bytes (``env.to_json()``).
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or not 0 <= seed:
        raise AntplanError(f"seed: expected a non-negative integer, got {seed!r}")
    if seed > MAX_SEED:
        raise AntplanError(f"seed: expected at most 2^63 - 1, got {seed}")
    seed = int(seed)
    config = config or RestaurantConfig()
    layout, _ = floor_plan(seed, config)
    env = Env(seed, config, layout, move_costs(layout, config.cost_scale), State(()))
    start = np.random.default_rng(np.random.SeedSequence([seed, _INITIAL_TAG]))
    env.initial_state = env.random_state(start)
    env.tasks = task_distribution()
    return env


def floor_plan(seed: int, config: RestaurantConfig) -> tuple[Layout, int]:
    """The floor plan of ``seed`` (as :func:`generate` draws it) and the attempts it took."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), _LAYOUT_TAG]))
    try:
        return draw_layout(config, rng)
    except AntplanError as exc:
        raise AntplanError(f"seed {seed}: {exc}") from None
