"""learning/ is domain-neutral: its modules import no domain, the estimator runs on a toy
domain registered at test time (graphs from the registry only), and checkpoints record the
domain they were trained on and refuse an unknown one with a one-line error."""

import ast
import sys
import types
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import torch

import antplan.learning
from antplan import domains
from antplan.core.domain import GraphEncoder
from antplan.core.errors import AntplanError
from antplan.domains import get_domain
from antplan.learning import checkpoint
from antplan.learning.estimator import Estimator
from antplan.learning.model import AntModel, ModelConfig


def test_learning_imports_no_domain_package():
    for path in Path(antplan.learning.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
            # the registry (antplan.domains and its functions) is allowed, a domain is not
            bad = [
                n
                for n in names
                if n.startswith("antplan.domains.") and n.split(".")[2] in domains.domain_names()
            ]
            assert not bad, f"{path.name} imports {bad}"


# -- a toy domain: a line of C cells (static chain edges) and a token node on one cell ---------
@dataclass(eq=False)
class ToyEnv:
    seed: int
    n_cells: int
    domain: str = "toy"


@dataclass(frozen=True)
class ToyGraphs:
    x: np.ndarray
    static_edges: np.ndarray
    dynamic_edges: np.ndarray

    @property
    def n_nodes(self) -> int:
        return self.x.shape[1]

    def graph(self, b):
        return self.x[b], np.concatenate([self.static_edges, self.dynamic_edges[b]], axis=1)


class ToyEncoder:
    feature_schema_version = 7
    n_features = 3

    def state_graph(self, env, state, robot=False):
        g = self.state_graphs(env, [state], robot)
        return g.graph(0)

    def state_graphs(self, env, states, robot=False):
        c = env.n_cells
        pos = np.asarray(states, dtype=np.int64)
        x = np.zeros((len(pos), c + 1, 3), dtype=np.float32)
        x[:, :c, 0] = 1.0
        x[:, :c, 1] = np.arange(c) / c
        x[:, c, 2] = 1.0
        x[:, c, 1] = pos / c
        chain = np.arange(c - 1)
        static = np.array([np.r_[chain, chain + 1], np.r_[chain + 1, chain]], dtype=np.int64)
        token = np.full(len(pos), c)
        dyn = np.stack([np.stack([token, pos], 1), np.stack([pos, token], 1)], axis=1)
        return ToyGraphs(x, static, dyn.astype(np.int64))


@pytest.fixture
def toy_domain(monkeypatch):
    module = types.ModuleType("antplan_test_toy_domain")
    module.DOMAIN = types.SimpleNamespace(name="toy", graph=ToyEncoder())
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(domains.DOMAINS, "toy", module.__name__)
    get_domain.cache_clear()
    yield module.DOMAIN
    get_domain.cache_clear()


def test_estimator_runs_on_a_toy_domain_through_the_registry(toy_domain):
    assert isinstance(toy_domain.graph, GraphEncoder)
    torch.manual_seed(0)
    model = AntModel(ModelConfig(in_features=ToyEncoder.n_features, hidden=8))
    est = Estimator(model, target_scale=10.0)
    env = ToyEnv(seed=1, n_cells=6)
    states = [0, 3, 5, 2, 3]
    fast = est(env, states)
    assert fast.shape == (5,) and np.ptp(fast) > 0  # the token's place matters
    assert np.abs(fast - est.naive(env, states)).max() <= 1e-5 * np.abs(fast).max()
    assert fast[1] == fast[4]


def test_checkpoint_records_its_domain(toy_domain, tmp_path):
    model = AntModel(ModelConfig(in_features=ToyEncoder.n_features, hidden=8))
    path = tmp_path / "toy.pt"
    checkpoint.save_checkpoint(path, model, domain="toy", target_scale=2.0, robot=False, train={})
    data = torch.load(path, weights_only=True)
    assert data["domain"] == "toy" and data["feature_schema_version"] == 7
    est = Estimator.load(path)
    assert est.domain == "toy"
    est(ToyEnv(seed=0, n_cells=4), [1, 2])
    from antplan.domains.blockworld import generate

    with pytest.raises(AntplanError, match="trained on toy") as e:
        est(generate(0), [generate(0).initial_state])
    assert "\n" not in str(e.value)


def test_unknown_domain_in_a_checkpoint_is_a_one_line_error(tmp_path):
    model = AntModel(ModelConfig(hidden=8))
    path = tmp_path / "m.pt"
    checkpoint.save_checkpoint(
        path, model, domain="blockworld", target_scale=1.0, robot=False, train={}
    )
    data = torch.load(path, weights_only=True)
    assert list(data) == [  # the keys (and their order) of every checkpoint so far
        "format",
        "format_version",
        "domain",
        "feature_schema_version",
        "graph",
        "model",
        "train",
        "target_scale",
        "state_dict",
    ]
    assert data["feature_schema_version"] == get_domain("blockworld").graph.feature_schema_version
    assert Estimator.load(path).domain == "blockworld"
    data["domain"] = "kitchen"
    torch.save(data, path)
    with pytest.raises(AntplanError) as e:
        Estimator.load(path)
    msg = str(e.value)
    assert "\n" not in msg and "m.pt" in msg and "unknown domain 'kitchen'" in msg
    del data["domain"]
    torch.save(data, path)
    with pytest.raises(AntplanError, match="'domain'"):
        Estimator.load(path)


def test_graph_set_of_a_toy_domain_and_no_mixing(toy_domain):
    from antplan.anticipation.labels import EnvLabels
    from antplan.domains.blockworld import generate
    from antplan.learning.dataset import build_graphs

    env = ToyEnv(seed=3, n_cells=5)
    el = EnvLabels(env, [0, 1, 4], np.array([1.0, 2.0, 3.0]), np.zeros((3, 1)))
    gs = build_graphs([el])
    assert gs.domain == "toy" and len(gs) == 3
    x, ei = ToyEncoder().state_graph(env, 4)
    assert torch.equal(gs[2].x, torch.from_numpy(x)) and torch.equal(
        gs[2].edge_index, torch.from_numpy(ei)
    )
    bw = generate(0)
    other = EnvLabels(bw, [bw.initial_state], np.array([1.0]), np.zeros((1, len(bw.tasks))))
    assert build_graphs([other]).domain == "blockworld"
    with pytest.raises(AntplanError, match="mixes domains blockworld, toy"):
        build_graphs([el, other])
