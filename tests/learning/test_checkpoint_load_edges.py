"""Edge cases of :func:`load_checkpoint`: a checkpoint written on a GPU machine loads on the CPU,
non-finite weights are refused naming the tensor, and an unreadable file is refused in one
short line (the underlying reason cut to 120 characters)."""

from pathlib import Path

import pytest
import torch
import torch.serialization

from antplan.core.errors import AntplanError
from antplan.learning.checkpoint import load_checkpoint, save_checkpoint
from antplan.learning.model import AntModel, ModelConfig


def _model():
    torch.manual_seed(0)
    return AntModel(ModelConfig(in_features=10, hidden=4, layers=3))


def _save(path, model):
    save_checkpoint(path, model, domain="blockworld", target_scale=2.0, robot=False, train={})
    return path


def _refusal(path):
    with pytest.raises(AntplanError) as exc:
        load_checkpoint(path)
    return str(exc.value)


def test_a_checkpoint_saved_on_a_gpu_loads_on_the_cpu(tmp_path, monkeypatch):
    """The storages of a checkpoint trained on CUDA are tagged ``cuda:0``; loading maps them
    to the CPU, so a machine without a GPU reads it (torch.load alone would refuse it)."""
    net = _model()
    with monkeypatch.context() as m:  # what torch.save records for tensors on a GPU
        m.setattr(torch.serialization, "location_tag", lambda storage: "cuda:0")
        path = _save(tmp_path / "gpu.pt", net)
    assert b"cuda:0" in path.read_bytes()
    ck = load_checkpoint(path)
    assert ck.target_scale == 2.0
    for key, value in net.state_dict().items():
        got = ck.model.state_dict()[key]
        assert got.device.type == "cpu" and torch.equal(got, value), key


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_weights_are_refused_naming_the_tensor(tmp_path, bad):
    path = _save(tmp_path / "m.pt", _model())
    data = torch.load(path, weights_only=True)
    key = next(k for k, v in data["state_dict"].items() if v.is_floating_point())
    data["state_dict"][key] = data["state_dict"][key].clone()
    data["state_dict"][key].view(-1)[0] = bad
    torch.save(data, path)
    want = f"{path}: damaged checkpoint (field 'state_dict.{key}': holds NaN or infinite weights)"
    assert _refusal(path) == want


def test_an_unreadable_file_is_refused_in_one_short_line(tmp_path, monkeypatch):
    """A folder where the checkpoint should be: the OS error quotes the (long, many-word)
    path; the refusal names the path once and quotes at most 120 characters of the reason."""
    monkeypatch.chdir(tmp_path)  # a relative path: the message does not depend on tmp_path
    path = Path("the checkpoint of run " * 10 + "final.pt")
    path.mkdir()
    msg = _refusal(path)
    prefix = f"{path}: not a readable antplan checkpoint ("
    assert msg.startswith(prefix) and msg.endswith(")") and "\n" not in msg
    why = msg[len(prefix) : -1]
    assert why.startswith("[Errno 21] Is a directory: 'the checkpoint of run") and why.endswith(
        "..."
    )
    assert len(str(path)) > 200 and 100 < len(why) <= 120
