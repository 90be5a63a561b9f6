"""Pictures of blockworld scenes: regions, locations, blocks, obstacles, the robot and a plan.

:func:`draw_scene` draws one state (and optionally a plan from it, as numbered arrows of the
robot's moves) on a Matplotlib axes; :func:`render_png` writes one scene, :func:`render_sequence`
several side by side (e.g. the states a task sequence passes through). Matplotlib is used
through :class:`~matplotlib.figure.Figure` only (no pyplot state, no display needed).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

from antplan.core.domain import Panel
from antplan.core.errors import AntplanError
from antplan.core.io import atomic_path
from antplan.core.types import Action, InvalidAction
from antplan.domains.blockworld.world import Env, Region, State

EMPTY_MOVE = "#777777"
"""Colour of moves with an empty hand (drawn dashed)."""
ROBOT = "#111111"


def _darker(rgba, f: float = 0.6):
    return tuple(c * f for c in rgba[:3]) + (1.0,)


def _text_colour(rgba) -> str:
    r, g, b = rgba[:3]
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.55 else "white"


def _short(env: Env, location: int) -> str:
    """A location's name without its region prefix (``red_0`` -> ``0``) when it has one."""
    name = env.locations[location].name
    prefix = env.regions[env.locations[location].region].name + "_"
    return name[len(prefix) :] if name.startswith(prefix) else name


def _place_xy(env: Env, place: int) -> tuple[float, float]:
    return env.start if place == env.start_place else env.locations[place].xy


def _moves(env: Env, state: State, actions: Sequence[Action]):
    """Replay ``actions``: the robot's moves ``(from, to, held block or -1)``, end state, cost."""
    moves = []
    cost = 0
    for i, action in enumerate(actions):
        if action and str(action[0]).lower() == "move" and len(action) == 3:
            a, b = env.place(action[1]), env.place(action[2])
            if a != b:
                moves.append((a, b, state.held))
        try:
            state, c = env.apply(state, tuple(action))
        except InvalidAction as exc:
            raise AntplanError(f"plan action {i} {list(action)}: {exc}") from None
        cost += c
    return moves, state, cost


def draw_scene(
    ax,
    env: Env,
    state: State | None = None,
    actions: Sequence[Action] = (),
    title: str = "",
    legend: bool = True,
    legend_moves: bool | None = None,
) -> State:
    """Draw ``state`` (default: the initial state) and ``actions`` from it; return the end state.

    Blocks are filled squares in their colour with their letter, the robot a black ring around
    its place, the start a star. Empty-hand moves are dashed grey arrows, carrying moves
    solid arrows in the carried block's colour; arrows are numbered in plan order.
    """
    state = env.initial_state if state is None else state
    env.check_state(state)
    moves, end, cost = _moves(env, state, actions)
    if title == "auto":
        title = f"environment {env.seed}"
        if actions:
            title += f": plan of {len(actions)} actions, cost {cost}"
    # Artists are added in a fixed order: equal z-orders are drawn in insertion order.
    _draw_frame(ax, env)
    for region in env.regions:
        _draw_region(ax, env, region)
    _draw_slots(ax, env)
    for i, block in enumerate(env.blocks):
        loc = state.blocks[i]
        if loc >= 0:
            _block_square(ax, env, block.name, block.colour, env.locations[loc].xy)
    _draw_robot(ax, env, state)
    _draw_moves(ax, env, moves)
    if title:
        ax.set_title(title, fontsize=9)
    if legend:
        _draw_legend(ax, bool(moves) if legend_moves is None else legend_moves)
    return end


def _draw_frame(ax, env: Env) -> None:
    """Axes limits, the world's border and the hatched obstacles."""
    from matplotlib.patches import Rectangle

    size = env.config.size
    ax.set_xlim(-5, size + 5)
    ax.set_ylim(-5, size + 5)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.add_patch(Rectangle((0, 0), size, size, fill=False, ec="#999999", lw=1))
    for x0, y0, x1, y1 in env.obstacles:
        ax.add_patch(
            Rectangle(
                (x0, y0), x1 - x0, y1 - y0, fc="#d0d0d0", ec="#606060", hatch="///", lw=1, zorder=1
            )
        )


def _draw_region(ax, env: Env, region: Region) -> None:
    """A region's tinted rectangle, its name and the short names of its slots."""
    from matplotlib.patches import Rectangle

    size = env.config.size
    rgba = env.rgba(region.colour)
    x0, y0, x1, y1 = region.rect
    white = region.colour == "white"
    ax.add_patch(
        Rectangle(
            (x0, y0),
            x1 - x0,
            y1 - y0,
            zorder=2,
            lw=1.5,
            fc="#f4f4f4" if white else rgba[:3] + (0.22,),
            ec="#555555" if white else _darker(rgba, 0.8),
        )
    )
    above = y1 + 14 < size
    ax.text(
        (x0 + x1) / 2,
        y1 + 2 if above else y0 - 2,
        region.name,
        zorder=6,
        ha="center",
        va="bottom" if above else "top",
        fontsize=7,
        fontweight="bold",
        color="#333333" if white else _darker(rgba, 0.75),
    )
    # Slot names beside the region, off the blocks: below a row, beside a column.
    horizontal = (x1 - x0) >= (y1 - y0)
    low = y0 - 12 > 0 and above
    right = x1 + 16 < size
    for li in region.locations:
        x, y = env.locations[li].xy
        if horizontal:
            xy, ha, va = (x, y0 - 1.5 if low else y1 + 1.5), "center", "top" if low else "bottom"
        else:
            xy, ha, va = (
                (x1 + 1.5 if right else x0 - 1.5, y),
                "left" if right else "right",
                "center",
            )
        ax.text(*xy, _short(env, li), zorder=6, ha=ha, va=va, fontsize=5.5, color="#444444")


def _draw_slots(ax, env: Env) -> None:
    """Every location as a dashed square."""
    from matplotlib.patches import Rectangle

    half = env.config.slot_spacing * 0.43
    for loc in env.locations:
        x, y = loc.xy
        ax.add_patch(
            Rectangle(
                (x - half, y - half),
                2 * half,
                2 * half,
                fill=False,
                ec="#666666",
                lw=0.6,
                ls=(0, (2, 1.5)),
                zorder=3,
            )
        )


def _block_square(ax, env: Env, name: str, colour: str, xy, scale: float = 1.0) -> None:
    """A block: a square in its colour centred at ``xy`` with its name."""
    from matplotlib.patches import Rectangle

    rgba = env.rgba(colour)
    s = env.config.slot_spacing * 0.52 * scale
    white = colour == "white"
    ax.add_patch(
        Rectangle(
            (xy[0] - s / 2, xy[1] - s / 2),
            s,
            s,
            fc=rgba,
            zorder=5,
            ec="black" if white else _darker(rgba, 0.7),
            lw=1.0,
        )
    )
    ax.text(
        xy[0],
        xy[1] - 1,
        name,
        ha="center",
        va="center",
        fontsize=8 * scale,
        fontweight="bold",
        color=_text_colour(rgba),
        zorder=6,
    )


def _draw_robot(ax, env: Env, state: State) -> None:
    """The start (a star), the robot (a ring at its place) and the block it holds."""
    from matplotlib.patches import Circle

    slot = env.config.slot_spacing
    sx, sy = env.start
    ax.plot([sx], [sy], marker="*", ms=10, mfc="white", mec="black", mew=1.0, zorder=6)
    ax.text(sx, sy - 9, "start", ha="center", va="top", fontsize=6, zorder=6)
    rx, ry = _place_xy(env, state.robot)
    ax.add_patch(Circle((rx, ry), slot * 0.62, fill=False, ec=ROBOT, lw=2.2, zorder=7))
    if state.held >= 0:
        held = env.blocks[state.held]
        xy = (rx + slot * 0.55, ry + slot * 0.55)
        _block_square(ax, env, held.name, held.colour, xy, scale=0.7)


def _draw_moves(ax, env: Env, moves: Sequence[tuple[int, int, int]]) -> None:
    """The robot's moves as numbered arcs: dashed grey when empty-handed, else coloured."""
    counts: dict[tuple[int, int], int] = {}
    avoid = [loc.xy for loc in env.locations] + [env.start]
    for n, (a, b, held) in enumerate(moves, start=1):
        p, q = _place_xy(env, a), _place_xy(env, b)
        key = (min(a, b), max(a, b))
        k = counts.get(key, 0)
        counts[key] = k + 1
        rad = 0.12 + 0.12 * k
        if a > b:
            rad = -rad  # the two directions of one pair bend to opposite sides
        colour = EMPTY_MOVE if held < 0 else _darker(env.rgba(env.blocks[held].colour), 0.85)
        if held >= 0 and env.blocks[held].colour == "white":
            colour = "#000000"
        ax.annotate(
            "",
            xy=q,
            xytext=p,
            zorder=4.5,
            arrowprops=dict(
                arrowstyle="-|>",
                mutation_scale=11,
                shrinkA=10,
                shrinkB=13,
                connectionstyle=f"arc3,rad={rad}",
                color=colour,
                lw=1.1 if held < 0 else 2.0,
                ls=(0, (4, 2.5)) if held < 0 else "-",
            ),
        )
        mx, my = _label_spot(p, q, rad, avoid)
        avoid.append((mx, my))
        label = str(n) if held < 0 else f"{n}:{env.blocks[held].name}"
        box = dict(boxstyle="round,pad=0.2", fc="white", ec=colour, lw=0.8)
        ax.text(mx, my, label, ha="center", va="center", fontsize=6, zorder=9, bbox=box)


def _draw_legend(ax, with_moves: bool) -> None:
    """The legend below the scene (the two kinds of move only when ``with_moves``)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [
        Line2D([], [], color=ROBOT, marker="o", ls="", mfc="none", mew=2, ms=9, label="robot"),
        Line2D([], [], color="black", marker="*", ls="", mfc="white", ms=9, label="start"),
        Patch(fc="#d0d0d0", ec="#606060", hatch="///", label="obstacle"),
        Patch(fill=False, ec="#666666", ls=(0, (2, 1.5)), label="slot k: location REGION_k"),
    ]
    if with_moves:
        handles += [
            Line2D([], [], color=EMPTY_MOVE, ls=(0, (4, 2.5)), lw=1.1, label="move, hand empty"),
            Line2D([], [], color="black", lw=2.0, label="move carrying block (N:block)"),
        ]
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.01),
        ncol=min(len(handles), 3),
        fontsize=6,
        frameon=False,
    )


def _label_spot(p, q, rad: float, avoid: list, clearance: float = 16.0) -> tuple[float, float]:
    """A point on the arc3 curve from ``p`` to ``q`` away from blocks and earlier labels."""
    cx = (p[0] + q[0]) / 2 + rad * (q[1] - p[1])
    cy = (p[1] + q[1]) / 2 - rad * (q[0] - p[0])
    best, best_d = None, -1.0
    for t in (0.5, 0.4, 0.6, 0.3, 0.7, 0.22, 0.78):
        x = (1 - t) ** 2 * p[0] + 2 * t * (1 - t) * cx + t**2 * q[0]
        y = (1 - t) ** 2 * p[1] + 2 * t * (1 - t) * cy + t**2 * q[1]
        d = min((math.hypot(x - a, y - b) for a, b in avoid), default=math.inf)
        if d >= clearance:
            return x, y
        if d > best_d:
            best, best_d = (x, y), d
    return best


def _save(fig, path: str | os.PathLike) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=150, bbox_inches="tight")


def render_png(
    path: str | os.PathLike,
    env: Env,
    state: State | None = None,
    actions: Sequence[Action] = (),
    title: str = "auto",
) -> State:
    """Write one scene as a PNG (atomically); return the state at the end of ``actions``.

    ``title="auto"`` names the seed and, with a plan, its length and cost.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 7.4))
    ax = fig.add_subplot()
    end = draw_scene(ax, env, state, actions, title)
    _save(fig, path)
    return end


def render_sequence(
    path: str | os.PathLike,
    env: Env,
    panels: Sequence[Panel],
    columns: int = 4,
    title: str | None = None,
) -> None:
    """Write several scenes of one environment side by side (rows of ``columns``) as a PNG."""
    from matplotlib.figure import Figure

    if not panels:
        raise AntplanError("render_sequence: needs at least one panel")
    cols = min(columns, len(panels))
    rows = math.ceil(len(panels) / cols)
    fig = Figure(figsize=(5.0 * cols, 5.4 * rows))
    for i, panel in enumerate(panels):
        ax = fig.add_subplot(rows, cols, i + 1)
        draw_scene(
            ax,
            env,
            panel.state,
            panel.actions,
            panel.title,
            legend=i == len(panels) - 1,
            legend_moves=any(p.actions for p in panels),
        )
    if title:
        fig.suptitle(title, fontsize=11)
    _save(fig, path)
