"""The Gymnasium environment: one episode is one long-lived task sequence of a domain.

An episode is the evaluation's sequence of (env seed, sequence index, experiment seed): the
world of the env seed, the start state and the tasks of
:func:`antplan.experiments.evaluate.sequence_setup`, so a policy run through the env pays what
``antplan evaluate`` charges it on the same seeds. ``mode="decision"`` asks, per task, for an
index into A.P.'s candidate goal states (G_tau of Alg. 1, the myopic end state first);
``mode="primitive"`` asks for ground actions, masked to the applicable ones. Reward is minus the
cost. See docs/gym.md.
"""

from __future__ import annotations

import os
import tempfile
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.spaces import GraphInstance

from antplan.anticipation.cost import task_probabilities
from antplan.anticipation.planners import MAX_CANDIDATES
from antplan.core.domain import Env, State, Task
from antplan.core.errors import AntplanError
from antplan.core.types import Action, Capability
from antplan.domains import get_domain
from antplan.experiments.datagen import SPLITS, parse_range
from antplan.experiments.evaluate import _TAG as _SEQUENCE_TAG
from antplan.experiments.evaluate import ExperimentConfig
from antplan.gym.encode import (
    GraphStatic,
    candidate_arrays,
    candidate_space,
    graph_space,
    pad_columns,
    state_graph,
    task_tokens,
)
from antplan.planning import get_planner
from antplan.planning.base import has
from antplan.planning.registry import default_planner_name
from antplan.planning.simulate import simulate

MODES = ("decision", "primitive")
PREP, TASK = 1, 0
"""The ``preparing`` observation: before the first task (preparation) or working on tasks."""
_WORLD_CACHE = 256


def seed_range(seeds: Any) -> tuple[int, int]:
    """``train``/``test``/``evaluation`` (as in the CLI; evaluation is ``antplan evaluate``'s
    default 20000:20032), ``"START:STOP"``, a ``range`` or a ``(start, stop)`` pair."""
    if isinstance(seeds, str) and seeds.strip().lower() in ("eval", "evaluation"):
        return ExperimentConfig(policies=("myopic",)).envs
    if isinstance(seeds, str) and seeds.strip().lower() in SPLITS:
        lo, hi = SPLITS[seeds.strip().lower()]
        return lo, hi
    if isinstance(seeds, str):
        r = parse_range(seeds)
    elif isinstance(seeds, range) and seeds.step == 1:
        r = seeds
    elif isinstance(seeds, (tuple, list)) and len(seeds) == 2:
        r = parse_range(f"{seeds[0]}:{seeds[1]}")
    else:
        raise AntplanError(
            f"option 'seeds': expected train, test, evaluation, 'START:STOP' or (start, stop), "
            f"got {seeds!r}"
        )
    return r.start, r.stop


class _Plan:
    """A plan the env executes: its cost, actions and end state (the native fast path returns
    objects with the same attributes, the actions expanded lazily)."""

    __slots__ = ("cost", "actions", "end")

    def __init__(self, cost: int, actions: tuple[Action, ...], end: State | None):
        self.cost, self.actions, self.end = cost, actions, end


def _check_options(mode: str, render_mode: str | None, **positive: Any) -> None:
    """``mode`` and ``render_mode`` known, each of ``positive`` a positive integer (one-line
    error naming the first option that is not)."""
    if mode not in MODES:
        raise AntplanError(f"option 'mode': expected one of {', '.join(MODES)}, got {mode!r}")
    if render_mode not in (None, "rgb_array"):
        raise AntplanError(f"option 'render_mode': expected rgb_array, got {render_mode!r}")
    for name, value in positive.items():
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise AntplanError(f"option '{name}': expected a positive integer, got {value!r}")


def _episodes(seeds, length: int, seed: int, world, domain: str, backend: str):
    """The experiment configuration the episodes' environments, starts and tasks come from."""
    return ExperimentConfig(
        envs=seed_range(seeds),
        sequences=1,
        length=length,
        policies=("myopic",),
        seed=seed,
        world=world,
        domain=domain,
        backend=backend,
    )


def _actions(actions) -> tuple[Action, ...]:
    """A plan as a tuple of tuples (planners may return lists)."""
    if type(actions) is tuple and (not actions or type(actions[0]) is tuple):
        return actions  # what the domains' planners return
    return tuple(tuple(a) for a in actions)


@dataclass
class _World:
    """One generated world and what the env derives from it once."""

    env: Env
    actions: tuple[Action, ...] = ()
    index: dict[Action, int] = field(default_factory=dict)
    graph: GraphStatic | None = None
    tokens: dict[Task, np.ndarray] = field(default_factory=dict)
    goals: dict[Task, Any] = field(default_factory=dict)
    names: dict[Task, str] = field(default_factory=dict)
    cdf: np.ndarray | None = None
    """P(tau)'s cumulative sums as ``Generator.choice`` computes them (the sequences' draws)."""


class AntplanEnv(gymnasium.Env):
    """Long-lived task sequences of a registered domain (``gymnasium.make("antplan/<Domain>-v0")``).

    Options: ``domain``; ``mode`` (``decision`` or ``primitive``); ``world`` (world config
    JSON, default the domain's); ``seeds`` (``train``, ``test``, ``evaluation``, ``START:STOP``);
    ``length`` (tasks per episode); ``experiment_seed`` (``antplan evaluate --seed``);
    ``prepare`` (allow preparation steps before the first task, at most ``max_prep_steps``);
    ``max_candidates`` (the decision ``Discrete`` size: G_tau truncated to its first entries);
    ``candidate_costs`` (add the optimal cost of reaching each candidate to the observation);
    ``max_actions`` (the primitive ``Discrete`` size; default the domain's
    ``max_ground_actions``: blockworld 512, restaurant 641); ``max_task_steps`` (truncate an episode
    after this many steps on one task); ``backend`` (exact planner, default the domain's);
    ``robot_node`` (the graph's robot node, as the GNN's option); ``max_goal_atoms`` and
    ``max_arity`` (the task encoding's shape); ``max_state_width`` (the candidates' row width);
    ``validate`` (replay every plan the env executes through the simulator, checking each
    action, and build decision mode's candidates in Python; by default a plan's end state comes
    from the domain's ``plan_end`` when it has one, and decision mode uses the planner's
    one-call ``decide`` when it has one: the myopic plan, its end state, Alg. 1's candidates,
    plans to them and the state graph natively, actions expanded only when asked for).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        domain: str = "blockworld",
        mode: str = "decision",
        world: dict | None = None,
        seeds: Any = "train",
        length: int = 10,
        experiment_seed: int = 0,
        prepare: bool = False,
        max_prep_steps: int = 10,
        max_candidates: int = 64,
        candidate_costs: bool = False,
        max_actions: int | None = None,
        max_task_steps: int = 100,
        backend: str | None = None,
        robot_node: bool = False,
        max_goal_atoms: int = 4,
        max_arity: int = 2,
        max_state_width: int = 16,
        render_mode: str | None = None,
        validate: bool = False,
    ):
        self.domain = get_domain(domain)
        if max_actions is None:  # the domain's bound on its ground actions (blockworld: 512)
            max_actions = int(getattr(self.domain, "max_ground_actions", 512))
        _check_options(
            mode,
            render_mode,
            max_prep_steps=max_prep_steps,
            max_candidates=max_candidates,
            max_actions=max_actions,
            max_task_steps=max_task_steps,
            max_goal_atoms=max_goal_atoms,
            max_arity=max_arity,
            max_state_width=max_state_width,
        )
        self.mode, self.render_mode = mode, render_mode
        self.prepare, self.max_prep_steps = bool(prepare), max_prep_steps
        self.max_candidates, self.candidate_costs = max_candidates, bool(candidate_costs)
        self.max_actions, self.max_task_steps = max_actions, max_task_steps
        self.robot_node, self.validate = bool(robot_node), bool(validate)
        self.max_state_width = max_state_width
        self.task_shape = (max_goal_atoms, 1 + max_arity)
        backend = backend or default_planner_name(domain)
        self.config = _episodes(seeds, length, experiment_seed, world, domain, backend)
        self.planner = get_planner(backend, domain=domain)
        # the planner's one-call decision step (myopic plan + Alg. 1), unless plans are checked
        fast = mode == "decision" and not self.validate
        fast = fast and has(self.planner, Capability.DECIDE)
        self._decide = self.planner.decide if fast else None
        self._worlds: OrderedDict[int, _World] = OrderedDict()
        probe = self._world(self.config.envs[0]).env
        self.columns = probe.state_columns()
        self.action_space = spaces.Discrete(self._n_actions())
        self.observation_space = self._observation_space()
        self.state: State | None = None
        self._masks: dict[int, np.ndarray] = {}

    # -- spaces -------------------------------------------------------------------------------
    def _n_actions(self) -> int:
        if self.mode == "decision":
            return self.max_candidates
        return self.max_actions + (1 if self.prepare else 0)

    def _observation_space(self) -> spaces.Dict:
        n = int(self.action_space.n)
        items: dict[str, spaces.Space] = {
            "graph": graph_space(self.domain.graph.n_features),
            "task": spaces.Box(0, 4095, shape=self.task_shape, dtype=np.int64),
            "action_mask": spaces.MultiBinary(n),
            "remaining": spaces.Discrete(self.config.length + 1),
            "preparing": spaces.Discrete(2),
        }
        if self.mode == "decision":
            items["candidates"] = candidate_space(self.columns, n, self.max_state_width)
            if self.candidate_costs:
                items["candidate_costs"] = spaces.Box(0, np.inf, shape=(n,), dtype=np.float32)
        return spaces.Dict(items)

    @property
    def stop_action(self) -> int | None:
        """The primitive action that ends preparation (only with ``prepare=True``)."""
        return self.max_actions if self.mode == "primitive" and self.prepare else None

    # -- worlds -------------------------------------------------------------------------------
    def _world(self, env_seed: int) -> _World:
        """The world of ``env_seed`` (generated once; the most recent ones are kept)."""
        w = self._worlds.get(env_seed)
        if w is not None:
            self._worlds.move_to_end(env_seed)
            return w
        w = _World(self.config.generate(env_seed))
        if self.mode == "primitive":
            w.actions = tuple(tuple(a) for a in w.env.ground_actions())
            if len(w.actions) > self.max_actions:
                raise AntplanError(
                    f"environment {env_seed}: {len(w.actions)} ground actions, more than "
                    f"option 'max_actions' ({self.max_actions})"
                )
            w.index = {a: i for i, a in enumerate(w.actions)}
        for task, _ in w.env.tasks:
            atoms = task.goal().atoms
            if len(atoms) > self.task_shape[0] or max(map(len, atoms)) > self.task_shape[1]:
                raise AntplanError(
                    f"environment {env_seed}: task '{task}' does not fit options "
                    f"'max_goal_atoms' and 'max_arity' {self.task_shape[0], self.task_shape[1] - 1}"
                )
            w.tokens[task] = task_tokens(task, *self.task_shape[:1], self.task_shape[1] - 1)
            w.goals[task], w.names[task] = task.goal(), str(task)
        p = task_probabilities(w.env)
        w.cdf = (p / p.sum()).cumsum()
        w.cdf /= w.cdf[-1]
        self._worlds[env_seed] = w
        if len(self._worlds) > _WORLD_CACHE:
            self._worlds.popitem(last=False)
        return w

    @property
    def world(self) -> Env:
        """The current episode's world (the domain's env)."""
        return self._w.env

    @property
    def task(self) -> Task | None:
        """The task being worked on (None while preparing or after the last task)."""
        if self._phase == PREP or self._t >= len(self._tasks):
            return None
        return self._tasks[self._t]

    @property
    def task_index(self) -> int:
        """Position of the current task in the sequence (``length`` when done)."""
        return self._t

    @property
    def myopic_plan(self) -> tuple[Action, ...]:
        """The optimal plan of the current task from where it started (its myopic plan)."""
        return self._myopic.actions

    def action_index(self, action: Action) -> int:
        """Primitive mode: the index of a ground action."""
        try:
            return self._w.index[tuple(action)]
        except KeyError:
            raise AntplanError(f"action {tuple(action)}: not a ground action") from None

    @property
    def candidates(self) -> list[State]:
        """Decision mode: the current choices (G_tau truncated, or preparation's options)."""
        if self._phase == PREP:
            return [c[0] for c in self._options]
        return self._cands if self._decision is None else self._decision.candidates

    # -- reset --------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new sequence. ``options``: ``env_seed`` (default drawn from the seed range) and
        ``sequence`` (default drawn from [0, 2^31)): the evaluation's sequence of that index."""
        super().reset(seed=seed)
        options = dict(options or {})
        lo, hi = self.config.envs
        env_seed = options.pop("env_seed", None)
        sequence = options.pop("sequence", None)
        if options:
            raise AntplanError(f"reset: unknown options {sorted(options)} (env_seed, sequence)")
        if env_seed is None:
            env_seed = int(self.np_random.integers(lo, hi))
        if sequence is None:
            sequence = int(self.np_random.integers(0, 2**31))
        if not isinstance(env_seed, (int, np.integer)) or not lo <= env_seed < hi:
            raise AntplanError(f"reset option 'env_seed': expected {lo} <= seed < {hi}")
        if not isinstance(sequence, (int, np.integer)) or sequence < 0:
            raise AntplanError("reset option 'sequence': expected a non-negative integer")
        self._w = self._world(int(env_seed))
        self.env_seed, self.sequence = int(env_seed), int(sequence)
        self.state, self._tasks = self._sequence_setup(self._w, self.sequence)
        self._t, self._steps, self._prep_steps = 0, 0, 0
        self.episode_cost, self.prep_cost = 0, 0
        self._last_actions: Any = ()
        self._decision = None
        self._phase = PREP if self.prepare else TASK
        completed = self._begin_prep() if self.prepare else self._begin_task()
        self._step_start = self.state
        info = {"cost": 0, "completed": completed, **self._acted()}
        return self._obs(), self._info(info)

    def _sequence_setup(self, w: _World, sequence: int) -> tuple[State, list[Task]]:
        """:func:`antplan.experiments.evaluate.sequence_setup`'s start state and tasks, the same
        draws from the same streams at less than half the cost: the two streams it uses, made as
        ``SeedSequence.spawn`` makes them, and ``Generator.choice(p=...)``'s inverse-CDF draw on
        the world's cached CDF (tests/gym/test_fast_path.py checks equality)."""
        entropy = [int(self.config.seed), int(w.env.seed), int(sequence), _SEQUENCE_TAG]
        r_state, r_tasks = (
            np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=(i,))) for i in (0, 1)
        )
        start = w.env.random_state(r_state)
        picks = w.cdf.searchsorted(r_tasks.random(self.config.length), side="right")
        tasks = w.env.tasks
        return start, [tasks[k][0] for k in picks.tolist()]

    # -- phases -------------------------------------------------------------------------------
    def _begin_prep(self) -> list[dict]:
        """Preparation's options from the current state (decision mode): stay (index 0), or
        stop at a waypoint of a task's optimal plan (the moves of Eq. 4's hill-climbing)."""
        if self.mode == "primitive":
            self._refresh_mask()
            return []
        world, seen = self._w.env, {self.state}
        self._options = [(self.state, 0, ())]
        for task, _ in world.tasks:
            result = self.planner.solve(world, self.state, self._w.goals[task])
            actions = tuple(tuple(a) for a in result.actions)
            for wp in world.waypoints(self.state, actions):
                if wp.state not in seen and len(self._options) < self.max_candidates:
                    seen.add(wp.state)
                    self._options.append((wp.state, wp.cost, actions[: wp.n_actions]))
        self._refresh_mask()
        return []

    def _end_prep(self) -> list[dict]:
        self._phase, self._steps = TASK, 0
        return self._begin_task()

    def _begin_task(self) -> list[dict]:
        """Plan the current task myopically (and its candidates); tasks already satisfied are
        completed at cost 0 in primitive mode. Returns those completions."""
        completed: list[dict] = []
        world = self._w.env
        if self._decide is not None:
            return self._begin_task_fast()
        while self._t < len(self._tasks):
            task = self._tasks[self._t]
            result = self.planner.solve(world, self.state, self._w.goals[task])
            if not result.solved:
                raise AntplanError(f"environment {self.env_seed}: task '{task}' is unsolvable")
            self._task_cost, self._steps = 0, 0
            actions = _actions(result.actions)
            self._myopic = _Plan(int(result.cost), actions, None)
            if self.mode == "primitive":
                if not world.satisfies(self.state, self._w.goals[task]):
                    break
                completed.append(self._complete(0))
                continue
            end = self._myopic.end = self._plan_end(self.state, actions)
            cands = world.alternate_goal_states(self.state, task, actions, end, MAX_CANDIDATES)
            self.candidates_total = len(cands)
            self._cands = cands[: self.max_candidates]
            self._n_cands, self._costs = len(self._cands), None
            break
        self._refresh_mask()
        return completed

    def _begin_task_fast(self) -> list[dict]:
        """:meth:`_begin_task` in decision mode through the planner's one-call ``decide``."""
        if self._t < len(self._tasks):
            task = self._tasks[self._t]
            d = self._decide(
                self._w.env, self.state, task, self._w.goals[task], MAX_CANDIDATES,
                self.max_candidates,
            )  # fmt: skip
            if d.cost < 0:
                raise AntplanError(f"environment {self.env_seed}: task '{task}' is unsolvable")
            self._myopic = self._decision = d
            self._task_cost, self._steps = 0, 0
            self.candidates_total, self._n_cands, self._costs = d.total, len(d.rows), None
        self._refresh_mask()
        return []

    def _complete(self, cost: int) -> dict:
        """Record the current task as done at ``cost``; move to the next (from the state the
        domain's ``settle`` leaves: a restaurant's customers consume what was served)."""
        self.state = self._w.env.settle(self.state)
        done = {
            "index": self._t,
            "task": self._w.names[self._tasks[self._t]],
            "cost": cost,
            "myopic_cost": self._myopic.cost,
        }
        self._t += 1
        return done

    # -- step ---------------------------------------------------------------------------------
    def step(self, action):
        if self.state is None:
            raise AntplanError("step before reset")
        if self._t >= len(self._tasks):
            raise AntplanError("step after the episode ended (call reset)")
        a = int(action)
        self._steps += 1
        acted = self._acted()
        self._step_start, self._last_actions = self.state, ()
        if not (0 <= a < len(self._mask) and self._mask[a]):
            info = self._info({"cost": 0, "invalid_action": True, "completed": [], **acted})
            truncated = self._steps >= self.max_task_steps
            return self._obs(), 0.0, False, truncated, info
        if self.mode == "decision":
            cost, info = self._step_decision(a)
        else:
            cost, info = self._step_primitive(a)
        self.episode_cost += cost
        terminated = self._t >= len(self._tasks)
        truncated = not terminated and self._steps >= self.max_task_steps
        return self._obs(), -float(cost), terminated, truncated, self._info({**acted, **info})

    def _acted(self) -> dict[str, Any]:
        """What a step works on: the task (index, text) and its myopic cost (preparation: none)."""
        task = self.task
        if task is None:
            return {"task_index": -1, "task": "", "myopic_cost": 0}
        return {
            "task_index": self._t,
            "task": self._w.names[task],
            "myopic_cost": self._myopic.cost,
        }

    def _step_decision(self, a: int) -> tuple[int, dict]:
        if self._phase == PREP:
            state, cost, actions = self._options[a]
            self._prep_steps += 1
            self.state, self._last_actions = state, actions
            self.prep_cost += cost
            done = a == 0 or self._prep_steps >= self.max_prep_steps
            completed = self._end_prep() if done else self._begin_prep()
            return cost, {"cost": cost, "prep_cost": cost, "completed": completed}
        if a == 0:
            plan = self._myopic
        elif self._decision is not None:
            plan = self._decision.plan_to(a)
            if plan.cost < 0:
                raise AntplanError(f"environment {self.env_seed}: a candidate is unsolvable")
        else:
            plan = self._plan_to(self._cands[a])
        cost, self.state, self._last_actions = plan.cost, plan.end, plan
        n, total = self._n_cands, self.candidates_total
        info = {"cost": cost, "chosen": a, "candidates": n, "candidates_total": total}
        info["completed"] = [self._complete(cost)]
        info["completed"] += self._begin_task()
        return cost, info

    def _plan_to(self, candidate: State) -> _Plan:
        """An optimal plan to ``candidate`` exactly, as A.P. executes it, and where it ends."""
        world = self._w.env
        result = self.planner.solve(world, self.state, world.state_goal(candidate))
        if not result.solved:
            raise AntplanError(f"environment {self.env_seed}: a candidate state is unsolvable")
        actions = _actions(result.actions)
        return _Plan(int(result.cost), actions, self._plan_end(self.state, actions))

    def _plan_end(self, state: State, actions: tuple[Action, ...]) -> State:
        """Where a planner's plan ends: replayed and checked with ``validate``, else the
        domain's unchecked ``plan_end`` when it has one."""
        world = self._w.env
        fast = None if self.validate else getattr(world, "plan_end", None)
        return simulate(world, state, actions).end if fast is None else fast(state, actions)

    def _step_primitive(self, a: int) -> tuple[int, dict]:
        world = self._w.env
        if a == self.stop_action:
            return 0, {"cost": 0, "prep_cost": 0, "completed": self._end_prep()}
        action = self._w.actions[a]
        self.state, cost = world.apply(self.state, action)
        self._last_actions = (action,)
        info: dict[str, Any] = {"cost": cost, "action": action, "completed": []}
        if self._phase == PREP:
            self._prep_steps += 1
            self.prep_cost += cost
            info["prep_cost"] = cost
            if self._prep_steps >= self.max_prep_steps:
                info["completed"] = self._end_prep()
            else:
                self._refresh_mask()
            return cost, info
        self._task_cost += cost
        if world.satisfies(self.state, self._w.goals[self._tasks[self._t]]):
            info["completed"] = [self._complete(self._task_cost)] + self._begin_task()
        else:
            self._refresh_mask()
        return cost, info

    # -- observations -------------------------------------------------------------------------
    def _refresh_mask(self) -> None:
        if self.mode == "decision":  # the first k actions: one shared, read-only array per k
            k = 0
            if self._t < len(self._tasks):
                k = len(self._options) if self._phase == PREP else self._n_cands
            mask = self._masks.get(k)
            if mask is None:
                mask = self._masks[k] = np.zeros(self.action_space.n, dtype=np.int8)
                mask[:k] = 1
                mask.flags.writeable = False
            self._mask = mask
            return
        mask = np.zeros(self.action_space.n, dtype=np.int8)
        if self._t >= len(self._tasks):
            pass
        else:
            index = self._w.index
            mask[[index[tuple(x)] for x in self._w.env.applicable_actions(self.state)]] = 1
            if self._phase == PREP:
                mask[self.stop_action] = 1
        self._mask = mask

    def action_mask(self) -> np.ndarray:
        """The valid actions now (int8, 1 = valid); also ``obs["action_mask"]``."""
        return self._mask.copy()

    def _obs(self) -> dict[str, Any]:
        task, d = self.task, self._decision
        fast = None if d is None or self.robot_node else d.graph(self.state)  # native graph
        if fast is not None:
            graph = GraphInstance(fast[0], fast[1], fast[2])
        else:
            graph, self._w.graph = state_graph(
                self.domain.graph, self._w.env, self.state, self.robot_node, self._w.graph
            )
        obs = {
            "graph": graph,
            "task": self._w.tokens[task].copy()
            if task is not None
            else np.zeros(self.task_shape, int),
            "action_mask": self._mask.copy(),
            "remaining": len(self._tasks) - self._t,
            "preparing": self._phase,
        }
        if self.mode == "decision":
            n, width = int(self.action_space.n), self.max_state_width
            if self._phase == TASK and self._decision is not None and self._t < len(self._tasks):
                enc = self._decision.columns()
                obs["candidates"] = pad_columns(self._w.env, self.columns, enc, n, width)
            else:
                cands = self.candidates if self._t < len(self._tasks) else []
                obs["candidates"] = candidate_arrays(self._w.env, self.columns, cands, n, width)
            if self.candidate_costs:
                obs["candidate_costs"] = self._candidate_costs()
        return obs

    def _candidate_costs(self) -> np.ndarray:
        """The optimal cost of reaching each candidate (preparation: of each waypoint)."""
        out = np.zeros(self.action_space.n, dtype=np.float32)
        if self._t >= len(self._tasks):
            return out
        if self._phase == PREP:
            out[: len(self._options)] = [c[1] for c in self._options]
            return out
        if self._costs is None:
            from antplan.anticipation.planners import exact_goal_costs

            world = self._w.env
            goals = [world.state_goal(c) for c in self.candidates[1:]]
            rest = exact_goal_costs(world, self.state, goals, self.planner) if goals else []
            self._costs = np.concatenate([[self._myopic.cost], rest]).astype(np.float32)
        out[: len(self._costs)] = self._costs
        return out

    def _info(self, info: dict) -> dict:
        """``info`` plus the episode's totals and what comes next."""
        task = self.task
        info.update(
            env_seed=self.env_seed,
            sequence=self.sequence,
            next_task=self._w.names[task] if task is not None else "",
            next_myopic_cost=self._myopic.cost if task is not None else 0,
            episode_cost=self.episode_cost,
            episode_prep_cost=self.prep_cost,
            preparing=self._phase == PREP,
        )
        return info

    # -- render -------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """``rgb_array``: the current state and the last step's actions, (H, W, 3) uint8."""
        if self.render_mode != "rgb_array" or self.state is None:
            return None
        import matplotlib.image

        fd, path = tempfile.mkstemp(suffix=".png", prefix="antplan-gym-")
        os.close(fd)
        try:
            title = f"environment {self.env_seed}: {self.task or 'done'}"
            world, start, actions = self._w.env, self._step_start, self._last_actions
            actions = getattr(actions, "actions", actions)  # a plan: its (lazy) actions
            self.domain.render_png(path, world, start, actions, title)
            image = matplotlib.image.imread(path)
        finally:
            os.unlink(path)
        return (np.asarray(image)[..., :3] * 255).round().astype(np.uint8)
