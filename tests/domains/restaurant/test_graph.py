"""Restaurant scene graphs: node layout, static and containment edges, the held-object rule,
the robot node, every fact visible in the graph, and the vectorised builder against the
one-state reference."""

from dataclasses import replace

import numpy as np
import pytest

from antplan.domains import get_domain
from antplan.domains.restaurant import graph as g
from antplan.domains.restaurant import model as m
from antplan.domains.restaurant.state import State

N_STATIC = 2 * (2 + m.N_CONTAINERS)
WASHABLE_NAMES = {"bowl1", "mug1", "mug2", "cup1", "cup2", "knife1"}  # the follow-up's movables


@pytest.fixture(scope="module")
def restaurant():
    return get_domain("restaurant").generate(5)


def _pairs(ei):
    return sorted(map(tuple, ei.T.tolist()))


def _random_state(rng, robot_places=m.N_PLACES) -> State:
    """Any valid state: objects anywhere, maybe one held, any masks, any transients."""
    where = [int(c) for c in rng.integers(0, m.N_CONTAINERS, m.N_OBJECTS)]
    robot, held = int(rng.integers(robot_places)), -1
    if rng.random() < 0.4:
        held = int(rng.integers(m.N_OBJECTS))
        robot = where[held]
        where[held] = -1
    full = (1 << m.N_OBJECTS) - 1
    water = int(rng.integers(full + 1)) & m.FILLABLE
    coffee = int(rng.integers(full + 1)) & m.DRINKWARE & ~water
    return State(
        tuple(where),
        robot,
        held,
        int(rng.integers(full + 1)) & m.WASHABLE,
        water,
        coffee,
        bool(rng.integers(2)),
        bool(rng.integers(2)),
        bool(rng.integers(2)),
    )


def _states(env, n=120, seed=11):
    rng = np.random.default_rng(seed)
    out = list(env.sample_states(40))
    out += [env.random_state(np.random.default_rng([seed, i])) for i in range(20)]
    out += [_random_state(rng) for _ in range(n)]
    for s in out:
        env.check_state(s)
    return out


def _norm_xy(env, xy):
    rects = np.array([r.rect for r in env.layout.rooms])
    x0, y0 = rects[:, 0].min(), rects[:, 1].min()
    s = max(rects[:, 2].max() - x0, rects[:, 3].max() - y0)
    return np.array([(xy[0] - x0) / s, (xy[1] - y0) / s])


def test_the_feature_columns_are_named_once():
    assert len(g.FEATURES) == len(set(g.FEATURES)) == g.N_FEATURES
    assert g.FEATURES[g.XY] == ("x", "y")
    n_types = len(set(m.OBJECT_TYPE.values()))
    assert g.N_FEATURES == 5 + m.N_CONTAINERS + n_types + len(m.ATTRIBUTES) + 8 + 2


@pytest.mark.parametrize("robot", [False, True])
def test_nodes_kinds_names_types_and_positions(restaurant, robot):
    env = restaurant
    state = env.initial_state
    x, ei = g.state_graph(env, state, robot)
    n = 1 + 2 + m.N_CONTAINERS + m.N_OBJECTS + int(robot)
    assert x.shape == (n, g.N_FEATURES) and x.dtype == np.float32 and ei.dtype == np.int64
    assert g.n_nodes(robot) == n
    kinds = x[:, :5]
    assert (kinds.sum(1) == 1).all()
    expected = [0] + [1] * 2 + [2] * m.N_CONTAINERS + [3] * m.N_OBJECTS + [4] * int(robot)
    assert kinds.argmax(1).tolist() == expected
    names = x[:, g.NAME0 : g.NAME0 + m.N_CONTAINERS]
    assert np.array_equal(names[3 : 3 + m.N_CONTAINERS], np.eye(m.N_CONTAINERS))
    assert names.sum() == m.N_CONTAINERS
    for o, name in enumerate(m.OBJECTS):
        row = x[g.FIRST_OBJECT + o]
        types = [t for t in m.OBJECT_TYPES if row[g.FEATURES.index(f"type:{t}")] == 1]
        assert types == [m.OBJECT_TYPE[name]]
        assert row[g.FEATURES.index("attribute:washable")] == (name in WASHABLE_NAMES)
        assert row[g.FEATURES.index("attribute:jar")] == name.startswith("jar")
        place = state.where[o] if state.where[o] >= 0 else state.robot
        assert np.allclose(row[g.XY], _norm_xy(env, env.layout.access[place]))
    for c in range(m.N_CONTAINERS):
        assert np.allclose(x[3 + c, g.XY], _norm_xy(env, env.layout.access[c]))
    for r, room in enumerate(env.layout.rooms):
        x0, y0, x1, y1 = room.rect
        assert np.allclose(x[1 + r, g.XY], _norm_xy(env, ((x0 + x1) / 2, (y0 + y1) / 2)))
    assert ((x[:, g.XY] >= 0) & (x[:, g.XY] <= 1)).all()
    rects = np.array([r.rect for r in env.layout.rooms])
    centre = (
        (rects[:, 0].min() + rects[:, 2].max()) / 2,
        (rects[:, 1].min() + rects[:, 3].max()) / 2,
    )
    assert np.allclose(x[0, g.XY], _norm_xy(env, centre))
    assert max(x[0, g.XY]) == pytest.approx(0.5)  # the longer side spans [0, 1]


def test_static_edges_link_root_rooms_and_containers(restaurant):
    env = restaurant
    x, ei = g.state_graph(env, env.initial_state)
    static = _pairs(ei[:, :N_STATIC])
    want = {(0, 1), (0, 2)} | {(1 + env.room_of(c), 3 + c) for c in range(m.N_CONTAINERS)}
    want |= {(b, a) for a, b in want}
    assert static == sorted(want)
    assert [env.room_of(c) for c in m.TABLES] == [1, 1, 1]
    assert all(env.room_of(c) == 0 for c in range(m.N_CONTAINERS) if c not in m.TABLES)
    batch = g.state_graphs(env, [env.initial_state])
    assert _pairs(batch.static_edges) == sorted(want)


@pytest.mark.parametrize("robot", [False, True])
def test_each_object_has_one_parent_and_edges_are_symmetric(restaurant, robot):
    env = restaurant
    for state in _states(env, n=60):
        x, ei = g.state_graph(env, state, robot)
        pairs = _pairs(ei)
        assert len(pairs) == len(set(pairs)) and all((b, a) in set(pairs) for a, b in pairs)
        here = 3 + state.robot if state.robot < m.N_CONTAINERS else 1 + env.room_of(state.robot)
        for o in range(m.N_OBJECTS):
            node = g.FIRST_OBJECT + o
            nbrs = [b for a, b in pairs if a == node]
            c = state.where[o]
            if c >= 0:
                assert nbrs == [3 + c]
            else:
                assert nbrs == [g.ROBOT_NODE if robot else here]
                assert x[node, g.FEATURES.index("state:held")] == 1
        assert [i for i in range(len(x)) if x[i, g.ROBOT_HERE] == 1] == [here]
        if robot:
            held = [g.FIRST_OBJECT + state.held] if state.held >= 0 else []
            assert sorted(b for a, b in pairs if a == g.ROBOT_NODE) == sorted([here, *held])
            assert np.allclose(x[g.ROBOT_NODE, g.XY], _norm_xy(env, env.layout.access[state.robot]))
        assert len(pairs) == N_STATIC + 2 * m.N_OBJECTS + 2 * int(robot)


def test_robot_node_adds_one_node_and_one_edge_pair(restaurant):
    env = restaurant
    state = env.sample_states(1)[0]
    x0, e0 = g.state_graph(env, state)
    x1, e1 = g.state_graph(env, state, robot=True)
    assert x1.shape[0] == x0.shape[0] + 1 and e1.shape[1] == e0.shape[1] + 2
    assert np.array_equal(x1[:-1], x0)
    assert x1[-1, g.ROBOT_T] == 1 and x1[-1, : g.XY.start].sum() == 1


def _variants(env, base: State) -> list[tuple[str, State]]:
    """``base`` with one fact changed, for every fact (valid states only)."""
    out = []
    for o in range(m.N_OBJECTS):
        c = base.where[o]
        w = list(base.where)
        w[o] = (c + 1) % m.N_CONTAINERS
        out.append((f"where {m.OBJECTS[o]}", replace(base, where=tuple(w))))
        w[o] = -1
        out.append((f"hold {m.OBJECTS[o]}", replace(base, where=tuple(w), held=o, robot=c)))
    for p in range(m.N_PLACES):
        if p != base.robot:
            out.append((f"robot at {m.PLACES[p]}", replace(base, robot=p)))
    for field, mask in (("dirty", m.WASHABLE), ("water", m.FILLABLE), ("coffee", m.DRINKWARE)):
        for o in m.bits(mask):
            flipped = replace(base, **{field: getattr(base, field) ^ (1 << o)})
            if not flipped.water & flipped.coffee:
                out.append((f"{field} {m.OBJECTS[o]}", flipped))
    for field in ("machine_water", "sandwich", "fruit"):
        out.append((field, replace(base, **{field: not getattr(base, field)})))
    return out


@pytest.mark.parametrize("robot", [False, True])
def test_changing_any_one_fact_changes_the_graph(restaurant, robot):
    env = restaurant
    base = env.sample_states(3)[2]
    base = replace(base, water=1 << m.OBJECT_INDEX["jar1"], coffee=0)
    env.check_state(base)
    x0, e0 = g.state_graph(env, base, robot)
    variants = _variants(env, base)
    assert len(variants) > 50
    for what, state in variants:
        env.check_state(state)
        x, e = g.state_graph(env, state, robot)
        assert not (np.array_equal(x, x0) and _pairs(e) == _pairs(e0)), what


def test_distinct_states_have_distinct_graphs(restaurant):
    env = restaurant
    states = list(dict.fromkeys(_states(env, n=300)))
    batch = g.state_graphs(env, states)
    keys = {(batch.x[b].tobytes(), batch.dynamic_edges[b].tobytes()) for b in range(len(states))}
    assert len(keys) == len(states)


@pytest.mark.parametrize("robot", [False, True])
def test_batch_equals_one_state_at_a_time(restaurant, robot):
    env = restaurant
    states = _states(env)
    assert any(s.held >= 0 for s in states) and any(s.coffee for s in states)
    assert any(s.sandwich or s.fruit for s in states) and any(s.water for s in states)
    batch = g.state_graphs(env, states, robot)
    n = g.n_nodes(robot)
    assert batch.x.shape == (len(states), n, g.N_FEATURES) and batch.x.dtype == np.float32
    assert batch.n_nodes == n and batch.static_edges.shape == (2, N_STATIC)
    assert batch.dynamic_edges.shape == (len(states), 2, 2 * m.N_OBJECTS + 2 * int(robot))
    assert batch.dynamic_edges.dtype == np.int64 and (batch.dynamic_edges < n).all()
    for b, state in enumerate(states):
        x, ei = g.state_graph(env, state, robot)
        bx, bei = batch.graph(b)
        assert np.array_equal(x, bx) and np.array_equal(ei, bei)
        sx, links, n_static = g.single_state_graph(env, state, robot)
        assert np.array_equal(sx, x) and np.array_equal(links.T, ei) and n_static == N_STATIC
    empty = g.state_graphs(env, [], robot)
    assert empty.x.shape == (0, n, g.N_FEATURES) and empty.dynamic_edges.shape[0] == 0


def test_the_domain_encoder_is_this_module(restaurant):
    from antplan.core.domain import GraphBatch, GraphEncoder

    enc = get_domain("restaurant").graph
    assert isinstance(enc, GraphEncoder)
    assert enc.feature_schema_version == g.FEATURE_SCHEMA_VERSION
    assert enc.n_features == g.N_FEATURES
    batch = enc.state_graphs(restaurant, [restaurant.initial_state])
    assert isinstance(batch, GraphBatch)


# -- edge features (issue 13: the transformer estimator's input) ---------------------------------


def _slow_edge_features(env, state, edges, robot):
    """Per edge, from the layout (not the node features): the Euclidean distance of the
    endpoints' positions, the kind one-hot and the parent -> child flag."""
    frame = np.array([r.rect for r in env.layout.rooms], dtype=float)
    x0, y0 = frame[:, 0].min(), frame[:, 1].min()
    centre = ((x0 + frame[:, 2].max()) / 2, (y0 + frame[:, 3].max()) / 2)
    access = env.layout.access
    first_obj, robot_node = 3 + m.N_CONTAINERS, 3 + m.N_CONTAINERS + m.N_OBJECTS

    def pos(node):
        if node == 0:
            return _norm_xy(env, centre)
        if node < 3:
            rx0, ry0, rx1, ry1 = env.layout.rooms[node - 1].rect
            return _norm_xy(env, ((rx0 + rx1) / 2, (ry0 + ry1) / 2))
        if node < first_obj:
            return _norm_xy(env, access[node - 3])
        if node < robot_node:
            c = state.where[node - first_obj]
            return _norm_xy(env, access[state.robot if c < 0 else c])
        return _norm_xy(env, access[state.robot])

    depth = lambda v: 0 if v == 0 else 1 if v < 3 else 2  # noqa: E731  (root, room, container)
    rows = []
    for a, b in edges.T.tolist():
        (ax, ay), (bx, by) = pos(a), pos(b)
        obj = next((v for v in (a, b) if first_obj <= v < robot_node), None)
        if obj is not None:
            kind = 3 if state.where[obj - first_obj] < 0 else 2
            down = b == obj
        elif robot_node in (a, b) and robot:
            kind, down = 4, a == robot_node
        else:
            kind, down = 1, depth(a) < depth(b)
        onehot = [0.0] * 4
        onehot[kind - 1] = 1.0
        rows.append([np.hypot(ax - bx, ay - by), *onehot, float(down)])
    return np.array(rows, dtype=np.float32)


@pytest.mark.parametrize("robot", [False, True])
def test_edge_features_equal_a_plain_per_edge_computation(restaurant, robot):
    states = _states(restaurant, n=60)
    batch = g.state_graphs(restaurant, states, robot)
    assert batch.edge_attr.shape == (
        len(states),
        batch.static_edges.shape[1] + batch.dynamic_edges.shape[2],
        6,
    )
    assert g.EDGE_FEATURES[0] == "distance" and g.N_EDGE_FEATURES == 6
    held_seen = False
    for b, s in enumerate(states):
        _, edges = batch.graph(b)
        want = _slow_edge_features(restaurant, s, edges, robot)
        np.testing.assert_allclose(batch.edge_attr[b], want, atol=1e-6)
        np.testing.assert_allclose(g.edge_features(restaurant, s, robot), want, atol=1e-6)
        held_seen |= s.held >= 0
    assert held_seen  # the holds kind was exercised
    assert batch.edge_attr[:, :, 0].max() > 0.1  # distances are not all zero


def test_edge_features_carry_the_layout(restaurant):
    other = get_domain("restaurant").generate(6)
    s = restaurant.sample_states(1)[0]
    a = g.state_graphs(restaurant, [s]).edge_attr[0]
    b = g.state_graphs(other, [s]).edge_attr[0]
    assert not np.allclose(a[:, 0], b[:, 0])  # another floor plan, other distances
    np.testing.assert_array_equal(a[:, 1:], b[:, 1:])  # same state, same kinds
