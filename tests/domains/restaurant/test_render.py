"""Restaurant pictures: valid PNGs of a sensible size, byte-identical repeats, the plan's route,
stops and notes drawn, several panels, bad input refused without output."""

import struct
from dataclasses import replace

import pytest

from antplan.core.domain import Panel
from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.render import draw_scene, render_png, render_sequence


@pytest.fixture(scope="module")
def restaurant():
    return get_domain("restaurant").generate(2)


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def _serve_water(env, state):
    """A valid hand-written plan: fetch cup1, wash it if dirty, fill it, put it on table 2."""
    plan = []

    def do(*action):
        nonlocal state
        state, _ = env.apply(state, action)
        plan.append(action)

    def goto(c):
        if state.robot != c:
            do("move", m.PLACES[state.robot], m.CONTAINERS[c])

    cup = m.OBJECT_INDEX["cup1"]
    goto(state.where[cup])
    do("pick", "cup1", m.CONTAINERS[state.where[cup]])
    if state.dirty >> cup & 1:
        goto(m.DISHWASHER)
        do("place", "cup1", "dishwasher")
        do("wash", "cup1")
        do("pick", "cup1", "dishwasher")
    goto(m.FOUNTAIN)
    do("fill", "cup1")
    goto(m.TABLES[1])
    do("place", "cup1", "servingtable2")
    return plan, state


def test_png_is_written_sized_and_repeatable(restaurant, tmp_path):
    env = restaurant
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    render_png(a, env, env.initial_state)
    render_png(b, env, env.initial_state)
    w, h = png_size(a)
    assert 900 < w < 3000 and 600 < h < 2500
    assert a.read_bytes() == b.read_bytes()
    assert b"Software" not in a.read_bytes()[:200]  # no version stamp in the file


def test_a_plan_is_drawn_with_numbered_stops_and_notes(restaurant, tmp_path):
    from matplotlib.figure import Figure

    env = restaurant
    state = env.initial_state
    plan, end = _serve_water(env, state)
    ax = Figure(figsize=(9, 6.6)).add_subplot()
    assert draw_scene(ax, env, state, plan, title="auto") == end
    n_moves = sum(a[0] == "move" for a in plan)
    boxed = [t.get_text() for t in ax.texts if t.get_bbox_patch() is not None]
    numbers = sorted(int(n) for label in boxed for n in label.split(","))
    assert numbers == list(range(1, n_moves + 1))
    text = "\n".join(t.get_text() for t in ax.texts)
    assert "pick cup1" in text and "fill cup1" in text and "servingtable2: place cup1" in text
    assert f"plan of {len(plan)} actions" in ax.get_title()
    bare = Figure(figsize=(9, 6.6)).add_subplot()
    draw_scene(bare, env, state)
    assert len(ax.lines) == len(bare.lines) + n_moves  # one route line per move
    with_plan, without = tmp_path / "plan.png", tmp_path / "state.png"
    assert render_png(with_plan, env, state, plan) == end
    render_png(without, env, state)
    assert with_plan.read_bytes() != without.read_bytes()
    again = tmp_path / "again.png"
    render_png(again, env, state, plan)
    assert again.read_bytes() == with_plan.read_bytes()


def test_every_mark_of_a_busy_state(restaurant, tmp_path):
    env = restaurant
    plan, end = _serve_water(env, env.initial_state)
    o = m.OBJECT_INDEX
    where = list(end.where)
    where[o["mug1"]] = -1
    busy = replace(
        end,
        where=tuple(where),
        held=o["mug1"],
        robot=end.where[o["mug1"]],
        coffee=1 << o["mug1"],
        water=end.water | 1 << o["jar2"],
        machine_water=True,
        sandwich=True,
        fruit=True,
    )
    env.check_state(busy)
    plain, marked = tmp_path / "plain.png", tmp_path / "busy.png"
    render_png(plain, env, replace(busy, coffee=0, water=0, sandwich=False, fruit=False))
    render_png(marked, env, busy)
    assert png_size(marked) and plain.read_bytes() != marked.read_bytes()


def test_sequence_of_three_panels(restaurant, tmp_path):
    env = restaurant
    s = env.initial_state
    plan, end = _serve_water(env, s)
    panels = [Panel(s, plan, "plan"), Panel(end, (), "after"), Panel(s, (), "before")]
    row, grid = tmp_path / "row.png", tmp_path / "grid.png"
    render_sequence(row, env, panels, columns=3, title="three")
    w, h = png_size(row)
    assert w > 2 * h
    render_sequence(grid, env, panels, columns=2)
    w2, h2 = png_size(grid)
    assert h2 > 1.5 * h and w2 < w
    with pytest.raises(AntplanError):
        render_sequence(tmp_path / "none.png", env, [])
    get_domain("restaurant").render_sequence(tmp_path / "dom.png", env, panels, columns=3)
    assert png_size(tmp_path / "dom.png")[0] > 1000


def test_invalid_plan_or_state_writes_nothing(restaurant, tmp_path):
    env = restaurant
    out = tmp_path / "bad.png"
    with pytest.raises(AntplanError, match="plan action 0"):
        render_png(out, env, env.initial_state, [("move", "fountain", "dishwasher")])
    bad = replace(env.initial_state, held=0)
    with pytest.raises(AntplanError):
        render_png(out, env, bad)
    assert list(tmp_path.iterdir()) == []
