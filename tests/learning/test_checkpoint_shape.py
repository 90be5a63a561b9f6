"""A checkpoint whose ``model`` sizes are not plain integers in range is refused by
:func:`load_checkpoint` in one line naming the field and the range it expects."""

import pytest
import torch

from antplan.core.errors import AntplanError
from antplan.learning.checkpoint import load_checkpoint, save_checkpoint
from antplan.learning.model import AntModel, ModelConfig


def _edited(tmp_path, **model):
    """A sound checkpoint with ``model`` fields overridden, saved again; its path."""
    torch.manual_seed(0)
    path = tmp_path / "m.pt"
    net = AntModel(ModelConfig(in_features=10, hidden=4, layers=3))
    save_checkpoint(path, net, domain="blockworld", target_scale=1.0, robot=False, train={})
    data = torch.load(path, weights_only=True)
    data["model"] = {**data["model"], **model}
    torch.save(data, path)
    return path


def _refusal(path):
    with pytest.raises(AntplanError) as exc:
        load_checkpoint(path)
    return str(exc.value)


def test_the_sound_checkpoint_loads(tmp_path):
    assert load_checkpoint(_edited(tmp_path)).model.config.hidden == 4


@pytest.mark.parametrize("value", [4.0, "4", True])
def test_a_size_that_is_not_an_integer_is_refused_naming_the_field(tmp_path, value):
    path = _edited(tmp_path, hidden=value)
    want = f"{path}: damaged checkpoint (field 'model.hidden': expected an integer in [1, 4096])"
    assert _refusal(path) == want


@pytest.mark.parametrize("value", [-1, 4097, True, "0"])
def test_a_bad_edge_dim_is_refused_naming_the_field(tmp_path, value):
    path = _edited(tmp_path, edge_dim=value)
    want = f"{path}: damaged checkpoint (field 'model.edge_dim': expected an integer in [0, 4096])"
    assert _refusal(path) == want
