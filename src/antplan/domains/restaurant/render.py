"""Pictures of restaurant states: the floor plan, the containers, the objects and a plan.

:func:`draw_scene` draws one state (and optionally a plan from it) on a Matplotlib axes: rooms
as outlined rectangles with the door gap, container footprints with their names and access
points, objects as small labelled markers at their containers (fill and marks show water,
coffee, dirt, the sandwich and the fruit bowl), the robot, its start pose and the object it
holds. A plan is the robot's route along the grid (``layout.path``) with numbered stops and a
legend of what it does at each. :func:`render_png` writes one scene, :func:`render_sequence`
several. Matplotlib is used through :class:`~matplotlib.figure.Figure` only; the PNG carries
no version or time stamp, so the same call writes the same bytes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

from antplan.core.domain import Panel
from antplan.core.errors import AntplanError
from antplan.core.io import atomic_path
from antplan.core.types import Action, InvalidAction
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State

WATER = "#3b8fe0"
COFFEE = "#3b2414"
DIRT = "#9a5b22"
EMPTY_MOVE = "#7a7a7a"
ROBOT = "#1f3a93"
ROOM_FILL = ("#f7f3ea", "#eef4f8")
CELL = 0.3
"""Side of an object marker's cell (metres)."""
NAME_DEPTH = 0.2
"""Depth of a footprint kept free for the container's name while markers fit (metres)."""

_LABEL = {
    "fountain": "fountain",
    "coffeemachine": "coffee\nmachine",
    "countertop": "counter-\ntop",
    "breadshelf": "bread\nshelf",
    "coffeeshelf": "coffee\nshelf",
    "spreadshelf": "spread\nshelf",
    "cutleryshelf": "cutlery\nshelf",
    "dishshelf": "dish\nshelf",
    "cupshelf": "cup\nshelf",
    "dishwasher": "dish-\nwasher",
    "servingtable1": "table 1",
    "servingtable2": "table 2",
    "servingtable3": "table 3",
}
# Short marker labels and colours (vessels are round: their fill shows what they hold).
_SHORT = {
    "bowl1": "bw",
    "mug1": "m1",
    "mug2": "m2",
    "cup1": "c1",
    "cup2": "c2",
    "jar1": "j1",
    "jar2": "j2",
    "orangespread": "os",
    "knife1": "kn",
    "coffeegrinds": "cg",
    "bread": "br",
    "apple": "ap",
}
_SOLID = {
    "orangespread": "#f39c12",
    "knife1": "#aab4bd",
    "coffeegrinds": "#8a6a50",
    "bread": "#e8c07d",
    "apple": "#e0453a",
}
_VESSEL_EDGE = {"bowl": "#2e7d32", "mug": "#6a1b9a", "cup": "#00838f", "jar": "#37474f"}


# -- replaying a plan ----------------------------------------------------------------------------


def _replay(env: Any, state: State, actions: Sequence[Action]):
    """Replay ``actions``: moves ``(from, to, held)``, stops' action notes, end state, cost.

    Stop 0 is the robot's place before the plan, stop ``k`` the place the ``k``-th move reaches;
    ``notes[k]`` lists the non-move actions done there.
    """
    moves, notes, cost = [], [[]], 0
    for i, action in enumerate(actions):
        action = tuple(str(a).lower() for a in action)
        try:
            nxt, c = env.apply(state, action)
        except InvalidAction as exc:
            raise AntplanError(f"plan action {i} {list(action)}: {exc}") from None
        if action[0] == "move":
            moves.append((state.robot, nxt.robot, state.held))
            notes.append([])
        else:
            notes[-1].append(_note(action))
        state, cost = nxt, cost + c
    return moves, notes, state, cost


def _note(action: Action) -> str:
    """A non-move action in a few words."""
    kind, args = action[0], action[1:]
    if kind == "refill":
        return f"refill {args[0]} from {args[1]}"
    if kind == "make-coffee":
        return f"coffee into {args[0]}"
    if kind == "apply-spread":
        return "spread on bread"
    if kind == "make-fruit-bowl":
        return "apple into bowl1"
    return f"{kind} {args[0]}" if args else kind


# -- the scene -----------------------------------------------------------------------------------


def draw_scene(
    ax,
    env: Any,
    state: State | None = None,
    actions: Sequence[Action] = (),
    title: str = "",
    legend: bool = True,
    fontsize: float = 6.0,
) -> State:
    """Draw ``state`` (default: the initial state) and ``actions`` from it; return the end state.

    Artists are added in a fixed order, so equal z-orders draw the same way every time.
    """
    state = env.initial_state if state is None else state
    env.check_state(state)
    moves, notes, end, cost = _replay(env, state, actions)
    if title == "auto":
        title = f"restaurant {env.seed}"
        if actions:
            title += f": plan of {len(actions)} actions, cost {cost}"
    _draw_frame(ax, env)
    _draw_rooms(ax, env, fontsize)
    _draw_containers(ax, env, state, fontsize, _metres_per_point(ax))
    _draw_robot(ax, env, state, fontsize)
    if moves or notes[0]:
        _draw_route(ax, env, state.robot, moves, fontsize)
        _draw_notes(ax, env, state.robot, moves, notes, fontsize)
    if title:
        ax.set_title(title, fontsize=fontsize + 3)
    if legend:
        _draw_legend(ax, bool(moves), fontsize)
    return end


def _bounds(env: Any) -> tuple[float, float, float, float]:
    rects = [room.rect for room in env.layout.rooms]
    return (
        min(r[0] for r in rects),
        min(r[1] for r in rects),
        max(r[2] for r in rects),
        max(r[3] for r in rects),
    )


def _metres_per_point(ax) -> float:
    """The floor plan's scale on the page (after the equal-aspect adjustment)."""
    ax.apply_aspect()
    width_in = ax.get_position().width * ax.figure.get_figwidth()
    x0, x1 = ax.get_xlim()
    return (x1 - x0) / (width_in * 72.0)


def _draw_frame(ax, env: Any) -> None:
    x0, y0, x1, y1 = _bounds(env)
    ax.set_xlim(x0 - 0.3, x1 + 0.3)
    ax.set_ylim(y0 - 0.3, y1 + 0.3)
    ax.set_aspect("equal")
    ax.set_axis_off()


def _draw_rooms(ax, env: Any, fontsize: float) -> None:
    """Rooms as outlined rectangles with their names, and the door as a gap in the wall."""
    from matplotlib.patches import Rectangle

    for i, room in enumerate(env.layout.rooms):
        x0, y0, x1, y1 = room.rect
        fc = ROOM_FILL[i % len(ROOM_FILL)]
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc=fc, ec="#333333", lw=2.2, zorder=1))
        name = "serving room" if room.name == "servingroom" else room.name
        ax.text(
            (x0 + x1) / 2,
            (y0 + y1) / 2,
            name,
            ha="center",
            va="center",
            fontsize=fontsize + 6,
            color="#c9c2b4",
            fontweight="bold",
            zorder=1.5,
        )
    (ax0, ay0), (ax1, ay1) = env.layout.door
    ax.plot([ax0, ax1], [ay0, ay1], color="white", lw=4.0, solid_capstyle="butt", zorder=2)
    ax.plot([ax0, ax1], [ay0, ay1], color="#999999", lw=0.8, ls=(0, (2, 2)), zorder=2.1)


def _draw_containers(ax, env: Any, state: State, fontsize: float, mpp: float) -> None:
    """Footprints with names, access points, and the objects each container holds."""
    from matplotlib.patches import Rectangle

    lay = env.layout
    for c, name in enumerate(m.CONTAINERS):
        x0, y0, x1, y1 = lay.boxes[c]
        ax.add_patch(
            Rectangle((x0, y0), x1 - x0, y1 - y0, fc="#e2d5bd", ec="#6d5c43", lw=1.0, zorder=3)
        )
        if c == m.COFFEE_MACHINE and state.machine_water:  # the tank's water: a blue band
            band = min(0.12, (y1 - y0) / 4)
            ax.add_patch(Rectangle((x0, y0), x1 - x0, band, fc=WATER, lw=0, zorder=3.1))
        ax_, ay_ = lay.access[c]
        ax.plot([ax_], [ay_], marker="+", ms=5, mew=0.8, color="#6d5c43", zorder=3.2)
        here = [o for o in range(m.N_OBJECTS) if state.where[o] == c]
        spots, scale, centre, strip = _arrange(lay.boxes[c], lay.access[c], len(here))
        _name(ax, _LABEL[name], centre, strip, fontsize - 0.5, mpp)
        for o, xy in zip(here, spots, strict=True):
            _object(ax, state, o, xy, fontsize, scale)


def _name(ax, text: str, xy, strip: tuple[float, float], fontsize: float, mpp: float) -> None:
    """A container's name in the free strip of its footprint: across or along it, whichever
    fits better, shrunk (to 70 % at most) when it still does not fit."""
    lines = text.split("\n")
    w = max(map(len, lines)) * 0.6 * fontsize * mpp  # metres, at this font size
    h = len(lines) * 1.15 * fontsize * mpp
    across = min(strip[0] / w, strip[1] / h)
    along = min(strip[1] / w, strip[0] / h)
    fit = max(across, along)
    ax.text(
        *xy,
        text,
        fontsize=fontsize * min(1.0, max(0.7, fit)),
        ha="center",
        va="center",
        rotation=0 if across >= min(1.0, along) else 90,
        linespacing=0.95,
        zorder=6,
    )


def _facing(box, access) -> tuple[int, int]:
    """The side of ``box`` that faces its access point, as an axis-aligned unit step."""
    x0, y0, x1, y1 = box
    dx = access[0] - (x0 + x1) / 2
    dy = access[1] - (y0 + y1) / 2
    if abs(dx) / max(x1 - x0, 1e-9) > abs(dy) / max(y1 - y0, 1e-9):
        return (1 if dx > 0 else -1), 0
    return 0, (1 if dy > 0 else -1)


def _arrange(box, access, n: int):
    """Where ``n`` object markers and the container's name go in its footprint.

    Markers fill rows along the side facing the access point, from that side inwards while a
    strip of :data:`NAME_DEPTH` stays free for the name; a crowded footprint shrinks its
    markers (to 60 % at most), then further rows step outwards. Returns ``(marker centres,
    marker scale, name centre, (width, height) of the name's strip)``.
    """
    x0, y0, x1, y1 = box
    fx, fy = _facing(box, access)
    s = fx + fy  # +1: the access point is on the high side of the facing axis
    lo, hi = (x0, x1) if fx else (y0, y1)  # the facing axis ("depth")
    a0, a1 = (y0, y1) if fx else (x0, x1)  # the other ("along")
    near, far = (hi, lo) if s > 0 else (lo, hi)
    cell = CELL
    while True:
        per_row = max(1, int((a1 - a0 + 1e-9) // cell))
        fit = max(1, int((hi - lo - NAME_DEPTH + 1e-9) // cell))
        if per_row * fit >= n or cell < 0.65 * CELL:
            break
        cell *= 0.9
    rows = -(-n // per_row)
    inside = min(rows, fit)
    spots = []
    for k in range(n):
        row, col = divmod(k, per_row)
        in_row = min(per_row, n - row * per_row)
        v = (a0 + a1) / 2 + (col - (in_row - 1) / 2) * cell
        step = -(row + 0.5) if row < inside else row - inside + 0.5
        spots.append((near + s * step * cell, v) if fx else (v, near + s * step * cell))
    inner = near - s * inside * cell if n else near
    u, depth = (inner + far) / 2, abs(inner - far)
    if fx:
        return spots, cell / CELL, (u, (a0 + a1) / 2), (depth, a1 - a0)
    return spots, cell / CELL, ((a0 + a1) / 2, u), (a1 - a0, depth)


def _object(ax, state: State, o: int, xy, fontsize: float, scale: float = 1.0) -> None:
    """One object marker: vessels round (filled by what they hold), other objects square."""
    from matplotlib.patches import Circle, Rectangle

    name = m.OBJECTS[o]
    kind = m.OBJECT_TYPE[name]
    r = CELL * 0.42 * scale
    text_colour = "black"
    if kind in _VESSEL_EDGE:
        fc = "white"
        if state.water >> o & 1:
            fc = WATER
        elif state.coffee >> o & 1:
            fc, text_colour = COFFEE, "white"
        ax.add_patch(Circle(xy, r, fc=fc, ec=_VESSEL_EDGE[kind], lw=1.3, zorder=7))
    else:
        x, y = xy[0] - r, xy[1] - r
        ax.add_patch(
            Rectangle((x, y), 2 * r, 2 * r, fc=_SOLID[name], ec="#444444", lw=0.6, zorder=7)
        )
    if state.dirty >> o & 1:
        ax.add_patch(
            Circle(
                (xy[0] + r * 0.8, xy[1] + r * 0.8), r * 0.4, fc=DIRT, ec="white", lw=0.4, zorder=8
            )
        )
    if o == m.BREAD and state.sandwich:
        ax.add_patch(
            Rectangle(
                (xy[0] - r, xy[1] + r * 0.45), 2 * r, r * 0.55, fc="#e67e22", lw=0, zorder=7.5
            )
        )
    if o in (m.BOWL, m.APPLE) and state.fruit:
        ax.add_patch(
            Circle(
                (xy[0] - r * 0.8, xy[1] + r * 0.8),
                r * 0.34,
                fc="#c0392b",
                ec="white",
                lw=0.4,
                zorder=8,
            )
        )
    ax.text(
        *xy,
        _SHORT[name],
        ha="center",
        va="center",
        fontsize=(fontsize - 1) * scale,
        color=text_colour,
        zorder=9,
    )


def _draw_robot(ax, env: Any, state: State, fontsize: float) -> None:
    """The start pose (a star), the robot (a blue disc at its place) and what it holds."""
    from matplotlib.patches import Circle

    sx, sy = env.layout.access[m.START]
    ax.plot([sx], [sy], marker="*", ms=9, mfc="white", mec="black", mew=0.8, zorder=6)
    ax.text(sx, sy - 0.22, "start", ha="center", va="top", fontsize=fontsize - 1, zorder=6)
    rx, ry = env.layout.access[state.robot]
    ax.add_patch(Circle((rx, ry), 0.2, fc=ROBOT, ec="white", lw=1.0, alpha=0.9, zorder=10))
    ax.text(rx, ry, "R", ha="center", va="center", fontsize=fontsize, color="white", zorder=11)
    if state.held >= 0:  # beside the robot, on the side away from the footprint it serves
        fx, fy = (0.8, 0.6)
        if state.robot < m.N_CONTAINERS:
            fx, fy = _facing(env.layout.boxes[state.robot], (rx, ry))
        _object(ax, state, state.held, (rx + 0.36 * fx, ry + 0.36 * fy), fontsize, scale=0.9)


# -- a plan --------------------------------------------------------------------------------------


def _move_colour(held: int) -> str:
    if held < 0:
        return EMPTY_MOVE
    name = m.OBJECTS[held]
    return _SOLID.get(name) or _VESSEL_EDGE[m.OBJECT_TYPE[name]]


def _draw_route(ax, env: Any, start: int, moves, fontsize: float) -> None:
    """Each move along its grid path (dashed grey empty-handed, solid in the carried object's
    colour), an arrowhead half-way, and the stop numbers at the places reached."""
    stops: dict[int, list[str]] = {}
    for n, (a, b, held) in enumerate(moves, start=1):
        off = ((n - 1) % 5 - 2) * 0.04  # parallel runs of one corridor stay apart
        pts = [(x + off, y + off) for x, y in env.layout.path(a, b)]
        colour = _move_colour(held)
        style = dict(color=colour, lw=1.0 if held < 0 else 1.8, zorder=4.5)
        ax.plot(
            [p[0] for p in pts], [p[1] for p in pts], ls=(0, (3, 2)) if held < 0 else "-", **style
        )
        p, q = _midpoint(pts)
        ax.annotate(
            "",
            xy=q,
            xytext=p,
            arrowprops=dict(arrowstyle="-|>", mutation_scale=9, lw=0, color=colour),
            zorder=4.6,
        )
        stops.setdefault(b, []).append(str(n))
    for place, numbers in stops.items():
        x, y = _stop_spot(env, place)
        box = dict(boxstyle="round,pad=0.18", fc="white", ec="#333333", lw=0.6)
        ax.text(
            x,
            y,
            ",".join(numbers),
            ha="center",
            va="center",
            fontsize=fontsize - 0.5,
            zorder=12,
            bbox=box,
        )


def _midpoint(pts) -> tuple[tuple[float, float], tuple[float, float]]:
    """Two points a little before and after half-way along a polyline (for an arrowhead)."""
    legs = list(zip(pts[:-1], pts[1:], strict=True))
    rest = sum(math.dist(p, q) for p, q in legs) / 2
    for p, q in legs:
        d = math.dist(p, q)
        if d > 0 and rest <= d:
            t0, t1 = max(0.0, (rest - 0.05) / d), min(1.0, (rest + 0.05) / d)
            return _lerp(p, q, t0), _lerp(p, q, t1)
        rest -= d
    return pts[0], pts[-1]


def _lerp(p, q, t: float) -> tuple[float, float]:
    return p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])


def _stop_spot(env: Any, place: int) -> tuple[float, float]:
    """Where a place's stop numbers go: beyond its access point, away from the footprint."""
    ax_, ay_ = env.layout.access[place]
    if place >= m.N_CONTAINERS:
        return ax_ + 0.35, ay_ + 0.3
    fx, fy = _facing(env.layout.boxes[place], (ax_, ay_))
    return ax_ + 0.35 * fx + 0.28 * fy, ay_ + 0.35 * fy - 0.28 * fx


def _draw_notes(ax, env: Any, start: int, moves, notes, fontsize: float) -> None:
    """What the robot does at each stop, below the floor plan (in columns when long)."""
    places = [start] + [b for _, b, _ in moves]
    lines = [
        f"{k} {m.PLACES[p]}: " + ", ".join(done)
        for k, (p, done) in enumerate(zip(places, notes, strict=True))
        if done
    ]
    if not lines:
        return
    n_cols = min(3, math.ceil(len(lines) / 12))
    per_col = math.ceil(len(lines) / n_cols)
    cols = [lines[i : i + per_col] for i in range(0, len(lines), per_col)]
    for j, col in enumerate(cols):
        ax.text(
            j / len(cols),
            -0.02,
            "\n".join(col),
            transform=ax.transAxes,
            ha="left",
            va="top",
            fontsize=fontsize - 0.5,
            family="monospace",
        )


def _draw_legend(ax, with_moves: bool, fontsize: float) -> None:
    """The marks' key, to the right of the floor plan."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    def dot(colour: str, label: str, marker: str = "o", ms: float = 6, **kw) -> Line2D:
        return Line2D([], [], color=colour, marker=marker, ls="", ms=ms, label=label, **kw)

    handles = [
        dot(ROBOT, "robot (R), held object beside it"),
        dot("black", "start pose", "*", mfc="white"),
        dot("#6d5c43", "access point", "+"),
        dot("#777777", "empty vessel", mfc="white"),
        dot(WATER, "water"),
        dot(COFFEE, "coffee"),
        dot(DIRT, "dirty", ms=4),
        Patch(fc="#e67e22", label="sandwich (on bread)"),
        dot("#c0392b", "fruit bowl (bowl, apple)", ms=4),
        Patch(fc=WATER, label="coffee machine tank full"),
    ]
    if with_moves:
        handles += [
            Line2D([], [], color=EMPTY_MOVE, ls=(0, (3, 2)), lw=1.0, label="move, hand empty"),
            Line2D([], [], color="black", lw=1.8, label="move carrying (its colour)"),
            Patch(fc="white", ec="#333333", label="k: stop k"),
        ]
    key = [
        dot(_SOLID[n], f"{_SHORT[n]}  {n}", "s", mec="#444444")
        if n in _SOLID
        else dot(_VESSEL_EDGE[m.OBJECT_TYPE[n]], f"{_SHORT[n]}  {n}", mfc="white", mew=1.3)
        for n in m.OBJECTS
    ]
    ax.legend(
        handles=handles + key,
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        fontsize=fontsize,
        frameon=False,
        handlelength=1.4,
    )


# -- files ---------------------------------------------------------------------------------------


def _save(fig, path: str | os.PathLike) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=150, bbox_inches="tight", metadata={"Software": None})


def render_png(
    path: str | os.PathLike,
    env: Any,
    state: State | None = None,
    actions: Sequence[Action] = (),
    title: str = "auto",
) -> State:
    """Write one scene as a PNG (atomically); return the state at the end of ``actions``.

    ``title="auto"`` names the env's seed and, with a plan, its length and cost.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 6.6))
    ax = fig.add_subplot()
    end = draw_scene(ax, env, state, actions, title)
    _save(fig, path)
    return end


def render_sequence(
    path: str | os.PathLike,
    env: Any,
    panels: Sequence[Panel],
    columns: int = 4,
    title: str | None = None,
) -> None:
    """Write several scenes of one env in rows of ``columns`` as one PNG (the key once, beside
    the last panel)."""
    from matplotlib.figure import Figure

    if not panels:
        raise AntplanError("render_sequence: needs at least one panel")
    if columns < 1:
        raise AntplanError(f"render_sequence: columns: expected at least 1, got {columns}")
    cols = min(columns, len(panels))
    rows = math.ceil(len(panels) / cols)
    fig = Figure(figsize=(6.2 * cols + 1.8, 5.6 * rows))
    for i, panel in enumerate(panels):
        ax = fig.add_subplot(rows, cols, i + 1)
        draw_scene(
            ax,
            env,
            panel.state,
            panel.actions,
            panel.title,
            legend=i == len(panels) - 1,
            fontsize=5.0,
        )
    if title:
        fig.suptitle(title, fontsize=11)
    _save(fig, path)
