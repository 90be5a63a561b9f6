"""Graph data set: items equal the one-state graphs, the epoch layout equals PyG's Batch, and
the cache is reused when nothing changed but rebuilt for changed data, schema or options."""

import torch
from torch_geometric.data import Batch

from antplan.anticipation.labels import load_dataset, shard_path, write_shard
from antplan.domains import get_domain
from antplan.domains.blockworld import graph as bw_graph
from antplan.learning import dataset
from antplan.learning.dataset import load_graphs

from .conftest import make_dataset, sample, synthetic_costs


def test_items_equal_state_graphs(tiny_data):
    train, _ = tiny_data
    gs, _ = load_graphs(train, use_cache=False)
    labels = load_dataset(train)
    assert len(gs) == sum(len(el) for el in labels) and gs.domain == "blockworld"
    g = 0
    for el in labels:
        for i in (0, len(el) - 1):
            d = gs[g + i]
            x, ei = bw_graph.state_graph(el.env, el.states[i])
            assert torch.equal(d.x, torch.from_numpy(x))
            assert sorted(map(tuple, d.edge_index.T.tolist())) == sorted(map(tuple, ei.T.tolist()))
            assert float(d.y) == el.v_ap[i]
            assert int(gs.env_seed[g + i]) == el.env.seed and int(gs.state_index[g + i]) == i
        g += len(el)


def test_epoch_batches_equal_pyg_batch(tiny_data):
    train, _ = tiny_data
    gs, _ = load_graphs(train, robot=True, use_cache=False)
    order = torch.randperm(len(gs), generator=torch.Generator().manual_seed(0))
    layout = gs.epoch(order, 8)
    assert len(layout) == -(-len(gs) // 8)
    for k in (0, 3, len(layout) - 1):
        x, ei, batch, y = layout[k]
        ref = Batch.from_data_list([gs[int(i)] for i in order[8 * k : 8 * k + 8]])
        assert torch.equal(x, ref.x) and torch.equal(ei, ref.edge_index)
        assert torch.equal(batch, ref.batch) and torch.equal(y, ref.y)


def test_cache_reused_and_rebuilt(tmp_path, monkeypatch):
    data = make_dataset(tmp_path / "d", [4, 5], 10)
    g1, built = load_graphs(data)
    assert built and list((data / "cache").glob("graphs-*.pt"))
    g2, built = load_graphs(data)
    assert not built and torch.equal(g1.x, g2.x) and torch.equal(g1.y, g2.y)
    assert g2.domain == g1.domain == "blockworld"
    _, built = load_graphs(data, robot=True)  # other graph options: another cache entry
    assert built
    _, built = load_graphs(data, robot=True)
    assert not built
    # changed data: rewrite one shard with other states
    from antplan.domains.blockworld import generate

    env = generate(5)
    states = sample(env, 10, 99)
    write_shard(shard_path(data, 5), env, states, synthetic_costs(env, states))
    g3, built = load_graphs(data)
    assert built and not torch.equal(g3.y, g1.y)
    _, built = load_graphs(data)
    assert not built
    # changed feature schema
    encoder = get_domain("blockworld").graph
    monkeypatch.setattr(encoder, "feature_schema_version", encoder.feature_schema_version + 1)
    _, built = load_graphs(data)
    assert built


def test_corrupted_cache_is_rebuilt(tmp_path):
    data = make_dataset(tmp_path / "d", [6], 5)
    load_graphs(data)
    (cache,) = (data / "cache").glob("graphs-*.pt")
    cache.write_bytes(b"garbage")
    gs, built = load_graphs(data)
    assert built and len(gs) == 5
    assert dataset.CACHE_VERSION >= 1


def test_held_block_states_drop_the_padding():
    import numpy as np

    from antplan.anticipation.labels import EnvLabels
    from antplan.domains.blockworld import State, generate
    from antplan.learning.dataset import build_graphs

    env = generate(8)
    states = sample(env, 3, 8)
    b = list(states[1].blocks)
    b[0], where = -1, b[0]
    states[1] = State(tuple(b), where, 0)
    el = EnvLabels(env, states, np.array([1.0, 2.0, 3.0]), np.zeros((3, len(env.tasks))))
    gs = build_graphs([el])
    for i, s in enumerate(states):
        x, ei = bw_graph.state_graph(env, s)
        assert torch.equal(gs[i].x, torch.from_numpy(x))
        assert sorted(map(tuple, gs[i].edge_index.T.tolist())) == sorted(map(tuple, ei.T.tolist()))
    assert gs[1].edge_index.shape[1] == gs[0].edge_index.shape[1] - 2


def test_unwritable_cache_is_a_logged_warning(tmp_path, caplog):
    data = make_dataset(tmp_path / "d", [7], 4)
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    with caplog.at_level("WARNING", logger="antplan.learning.dataset"):
        gs, built = load_graphs(data, cache_dir=blocker / "cache")
    assert built and len(gs) == 4
    assert any("graph cache not written" in r.getMessage() for r in caplog.records)
