"""The restaurant as a :class:`~antplan.core.domain.Domain` (registered as ``restaurant``)."""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import Any

from antplan.core.domain import PlannerSpec
from antplan.core.io import Fields
from antplan.core.types import Action
from antplan.domains.restaurant.candidates import GENERATORS as CANDIDATE_GENERATORS
from antplan.domains.restaurant.config import RestaurantConfig
from antplan.domains.restaurant.generate import generate
from antplan.domains.restaurant.state import State
from antplan.domains.restaurant.tasks import Task
from antplan.domains.restaurant.world import GROUND_ACTIONS, Env

PLANNERS: dict[str, PlannerSpec] = {
    "native": PlannerSpec(
        "antplan.domains.restaurant.planners.native",
        "NativePlanner",
        "C++ exact A* (extension)",
    ),
    "weighted": PlannerSpec(
        "antplan.domains.restaurant.planners.native",
        "WeightedNativePlanner",
        "C++ weighted A*, w = 2 (satisficing: cost at most 2x optimal)",
    ),
    "python": PlannerSpec(
        "antplan.domains.restaurant.planners.reference",
        "ReferencePlanner",
        "pure-Python exact search (reference)",
    ),
}


class _Graph:
    """The graph encoder of :mod:`antplan.domains.restaurant.graph`, imported on first use."""

    _NAMES = {
        "feature_schema_version": "FEATURE_SCHEMA_VERSION",
        "n_features": "N_FEATURES",
        "state_graph": "state_graph",
        "state_graphs": "state_graphs",
        "single_state_graph": "single_state_graph",
    }

    def __getattr__(self, name: str) -> Any:
        if name not in self._NAMES:
            raise AttributeError(name)
        module = importlib.import_module("antplan.domains.restaurant.graph")
        return getattr(module, self._NAMES[name])


_RESTAURANT_RUN = {
    "task_mix": "family",
    "prep_method": "anneal",
    "candidates": "followup:1",  # the follow-up's; Alg. 1's leave nothing to gain (docs)
    "ap_weight": 5.0,  # the follow-up's cost + 5 V; the paper's weight 1 stays as ap@w1
    "policies": ("myopic", "ap", "prep-myopic", "prep-ap", "oracle-ap", "oracle-prep", "ap@w1"),
}  # fmt: skip
REPRODUCE_SCALES = {
    "smoke": {
        **_RESTAURANT_RUN,
        "train_envs": (0, 6), "test_envs": (10000, 10002), "states": 30, "epochs": 2,
        "eval_envs": (20000, 20002), "sequences": 2, "length": 8, "prep_iterations": 100,
        "oracle_envs": 1, "decision_envs": 1, "decision_sequences": 1, "decision_length": 5,
        "budget_s": 60, "workers": 1,
    },
    "small": {
        **_RESTAURANT_RUN,
        "train_envs": (0, 20), "test_envs": (10000, 10004), "states": 200, "epochs": 5,
        "eval_envs": (20000, 20004), "sequences": 10, "length": 40, "prep_iterations": 1000,
        "oracle_envs": 2, "decision_envs": 2, "decision_sequences": 2, "decision_length": 10,
        "budget_s": 300,
    },
    "paper": {
        **_RESTAURANT_RUN,
        "train_envs": (0, 20), "test_envs": (10000, 10004), "states": 500, "epochs": 10,
        "eval_envs": (20000, 20016), "sequences": 50, "length": 40, "prep_iterations": 5000,
        "oracle_envs": 8, "decision_envs": 4, "decision_sequences": 2, "decision_length": 10,
        "budget_s": 1800,
    },
}  # fmt: skip
"""``antplan reproduce --domain restaurant`` sizes (overrides of
``antplan.experiments.reproduce.Scale``): the follow-up's 20 training maps x 500 states, its
40-task sequences with the family mix, its candidates (``followup:1``), its weight (cost + 5 V,
the oracles too; the paper's weight 1 as the ``ap@w1`` row: ``prep-ap@w1`` is left to
``--policies``, since after annealing the weight changes little and it costs a minute) and 5000
annealing steps at paper scale."""
PUBLISHED = {
    "label": "Follow-up",
    "source": "Talukder, Arnob, Stein, ICRA 2025, restaurant (no intervals; not optimal plans)",
    "improvement_pct": {"ap": 31.5, "prep-ap": 42.5},
}
"""The follow-up's reported cost reduction against myopic, in percent (its -31.5 % and
-42.5 %), shown beside ours by the report."""


class Restaurant:
    """A kitchen and a serving room, 13 containers, 12 objects (the ICRA 2025 follow-up)."""

    name = "restaurant"
    candidate_generators = CANDIDATE_GENERATORS
    """Name -> (default K, description) of the candidate generators (``--candidates``)."""
    graph = _Graph()
    fd_search = "astar(max([lmcut(),ipdb()]))"
    """hmax cannot finish the coffee tasks in time and LM-cut alone some solid ones; the max of
    two admissible heuristics is admissible, and iPDB without a time bound is deterministic."""
    max_ground_actions = len(GROUND_ACTIONS)  # 641, the same in every restaurant
    reproduce_scales = REPRODUCE_SCALES
    published = PUBLISHED

    def default_config(self) -> RestaurantConfig:
        return RestaurantConfig()

    def config_from_json(self, data: dict) -> RestaurantConfig:
        return RestaurantConfig.from_json(data)

    def generate(self, seed: int, config: RestaurantConfig | None = None) -> Env:
        return generate(seed, config)

    def env_from_json(self, data: dict) -> Env:
        return Env.from_json(data)

    def parse_task(self, text: str) -> Task:
        return Task.parse(text)

    def task_from_json(self, data: dict) -> Task:
        Fields(data)  # a non-object gets the usual one-line error
        return Task.from_json(data)

    def planners(self) -> Mapping[str, PlannerSpec]:
        return PLANNERS

    def render_png(
        self, path, env: Env, state: State, actions: Sequence[Action] = (), title: str = "auto"
    ) -> Any:
        from antplan.domains.restaurant.render import render_png

        return render_png(path, env, state, actions, title=title)

    def render_sequence(
        self, path, env: Env, panels: Sequence, title: str | None = None, columns: int = 4
    ) -> None:
        from antplan.domains.restaurant.render import render_sequence

        render_sequence(path, env, panels, columns=columns, title=title)


DOMAIN = Restaurant()
