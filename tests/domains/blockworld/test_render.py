"""Pictures: scenes with plans are drawn, invalid plans are refused without output."""

import struct

import pytest

from antplan.core.errors import AntplanError
from antplan.domains.blockworld import State
from antplan.domains.blockworld.render import Panel, draw_scene, render_png, render_sequence


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def two_block_task(env):
    return next(t for t, _ in env.tasks if len(t.directives) == 2)


def test_scene_with_plan_labels_moves(env, greedy, tmp_path):
    from matplotlib.figure import Figure

    task = two_block_task(env)
    actions, end = greedy(env, env.initial_state, task)
    ax = Figure().add_subplot()
    got_end = draw_scene(ax, env, env.initial_state, actions)
    assert got_end == end
    labels = [t.get_text() for t in ax.texts]
    # One numbered label per move; carrying moves name the carried block.
    held, expected = -1, []
    moves = [a for a in actions if a[0] == "move"]
    n = 0
    for a in actions:
        if a[0] == "pick":
            held = a[1]
        elif a[0] == "place":
            held = -1
        elif a[1] != a[2]:
            n += 1
            expected.append(str(n) if held == -1 else f"{n}:{held}")
    assert len(expected) == len(moves)
    boxed = [t.get_text() for t in ax.texts if t.get_bbox_patch() is not None]
    assert boxed == expected
    for block in env.blocks:
        assert block.name in labels
    for region in env.regions:
        assert region.name in labels

    out = tmp_path / "plan.png"
    render_png(out, env, env.initial_state, actions)
    w, h = png_size(out)
    assert w > 600 and h > 600


def test_held_block_and_sequence(env, tmp_path):
    s = env.initial_state
    held = State((-1,) + s.blocks[1:], s.blocks[0], 0)
    render_png(tmp_path / "held.png", env, held)
    panels = [Panel(s, (), "a"), Panel(held, (), "b"), Panel(s, (), "c")]
    render_sequence(tmp_path / "row.png", env, panels, columns=3)
    w, h = png_size(tmp_path / "row.png")
    assert w > 2 * h  # one row of three panels
    render_sequence(tmp_path / "grid.png", env, panels, columns=2)
    w2, h2 = png_size(tmp_path / "grid.png")
    assert h2 > 1.5 * h  # two rows
    with pytest.raises(AntplanError):
        render_sequence(tmp_path / "none.png", env, [])


def test_invalid_plan_writes_nothing(env, tmp_path):
    out = tmp_path / "bad.png"
    with pytest.raises(AntplanError, match="plan action 0"):
        render_png(out, env, env.initial_state, [("move", "red_0", "blue_0")])
    assert list(tmp_path.iterdir()) == []


def test_invalid_state_refused(env, tmp_path):
    bad = State((0, 0) + env.initial_state.blocks[2:], env.start_place)
    with pytest.raises(AntplanError):
        render_png(tmp_path / "x.png", env, bad)
    assert not (tmp_path / "x.png").exists()
