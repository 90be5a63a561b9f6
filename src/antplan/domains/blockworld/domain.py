"""The blockworld as a :class:`~antplan.core.domain.Domain` (registered as ``blockworld``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import SimpleNamespace

from antplan.core.domain import PlannerSpec
from antplan.core.io import Fields
from antplan.core.types import Action
from antplan.domains.blockworld import graph
from antplan.domains.blockworld.candidates import GENERATORS as CANDIDATE_GENERATORS
from antplan.domains.blockworld.config import WorldConfig
from antplan.domains.blockworld.generate import generate
from antplan.domains.blockworld.tasks import Task
from antplan.domains.blockworld.world import Env, State

PLANNERS: dict[str, PlannerSpec] = {
    "native": PlannerSpec(
        "antplan.domains.blockworld.planners.native",
        "NativePlanner",
        "C++ exact macro A* (extension)",
    ),
    "python": PlannerSpec(
        "antplan.domains.blockworld.planners.macro",
        "MacroPlanner",
        "pure-Python macro A* (reference)",
    ),
}
PUBLISHED = {
    "label": "Paper",
    "source": "Dhakal, Talukder, Stein, Anticipatory Planning, paper Table I, 32 envs x 100 "
    "sequences x 10 tasks",
    "avg_cost": {"myopic": 827.8, "ap": 785.1, "prep-myopic": 779.0, "prep-ap": 735.9},
}
"""The paper's Table I: average cost per task, shown beside ours by the report (its
improvements over myopic are derived from these)."""


class Blockworld:
    """Regions, locations, blocks and roadmap move costs (paper section VI)."""

    name = "blockworld"
    candidate_generators = CANDIDATE_GENERATORS
    """Name -> (default K, description) of the candidate generators (``--candidates``)."""
    ablation_axis = ("cost_scale", (0.25, 1.0, 5.0, 25.0))
    """The world field ``antplan ablation`` varies by default, and its values: how much of
    a task's cost is travel (issue 15)."""
    fd_search = None  # the paper's astar(hmax())
    max_ground_actions = 512  # the default world needs at most 468 (the gym's Discrete size)
    published = PUBLISHED
    graph = SimpleNamespace(
        feature_schema_version=graph.FEATURE_SCHEMA_VERSION,
        n_features=graph.N_FEATURES,
        state_graph=graph.state_graph,
        state_graphs=graph.state_graphs,
        single_state_graph=graph.single_state_graph,
    )

    def default_config(self) -> WorldConfig:
        return WorldConfig()

    def config_from_json(self, data: dict) -> WorldConfig:
        return WorldConfig.from_json(data)

    def generate(self, seed: int, config: WorldConfig | None = None) -> Env:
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
    ) -> State:
        from antplan.domains.blockworld.render import render_png

        return render_png(path, env, state, actions, title=title)

    def render_sequence(
        self, path, env: Env, panels: Sequence, title: str | None = None, columns: int = 4
    ) -> None:
        from antplan.domains.blockworld.render import render_sequence

        render_sequence(path, env, panels, columns=columns, title=title)


DOMAIN = Blockworld()
