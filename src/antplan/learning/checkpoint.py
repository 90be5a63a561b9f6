"""Model checkpoints: a plain dict saved atomically, loaded with ``weights_only=True``.

Contents: ``format``/``format_version``, ``domain`` (the registered domain of the training
data), ``feature_schema_version`` (of that domain's graphs when the model was trained; loading
checks it against the domain's encoder now), ``graph`` (graph options, e.g. the robot node),
``model`` (:class:`~antplan.learning.model.ModelConfig`), ``train`` (the TrainConfig as JSON),
``target_scale`` (the model predicts V_AP / target_scale), ``world`` (the world configuration
JSON of the training data; absent in checkpoints made before antplan recorded it) and
``state_dict``.

The bytes depend only on what was trained, never on where or when: the training record leaves
out the TrainConfig's paths (:data:`PATH_FIELDS`; ``model.config.json`` beside the checkpoint
keeps them), and the archive is written from memory under the fixed inner name ``archive``
(``torch.save`` to a path would name it after the temporary file). Two identical trainings
give identical ``model.pt`` files.
"""

from __future__ import annotations

import functools
import io
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from antplan.anticipation.labels import MANIFEST, dataset_checksums, read_manifest, shard_metadata
from antplan.core.errors import AntplanError, first_line
from antplan.core.io import atomic_path
from antplan.domains import get_domain
from antplan.learning.model import AntModel, ModelConfig

FORMAT = "antplan.checkpoint"
FORMAT_VERSION = 1
PATH_FIELDS = ("train", "val", "output", "cache_dir")
"""TrainConfig fields naming files or folders: left out of the checkpoint's training record."""


@dataclass
class Checkpoint:
    """A loaded checkpoint: the model's shape and weights and what it needs at inference.

    :attr:`model` (eval mode) is built on first use: the weights of the paper's architecture
    are checked against its parameter shapes at load (:func:`sage_shapes`), so a process that
    only runs the native inference kernel never imports PyTorch Geometric."""

    config: ModelConfig
    state_dict: dict[str, torch.Tensor]
    domain: str
    target_scale: float
    robot: bool
    train: dict[str, Any]
    world: dict[str, Any] | None = None
    """World configuration JSON of the training data (None: an older checkpoint, unknown)."""

    @functools.cached_property
    def model(self) -> AntModel:
        model = AntModel(self.config)
        model.load_state_dict(self.state_dict, strict=True)
        return model.eval()


def sage_shapes(config: ModelConfig) -> dict[str, tuple[int, ...]]:
    """The parameter names and shapes of the paper's architecture (PyG's ``SAGEConv``:
    ``lin_l`` with a bias, ``lin_r`` without; tests/learning compare them with the model's)."""
    widths = [config.in_features, *config.layer_widths]
    out: dict[str, tuple[int, ...]] = {}
    for k, (a, b) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
        out[f"convs.{k}.lin_l.weight"] = (b, a)
        out[f"convs.{k}.lin_l.bias"] = (b,)
        out[f"convs.{k}.lin_r.weight"] = (b, a)
    out["head.weight"] = (1, widths[-1] * (2 if config.pool == "mean+add" else 1))
    out["head.bias"] = (1,)
    return out


def save_checkpoint(
    path: str | os.PathLike,
    model: AntModel,
    *,
    domain: str,
    target_scale: float,
    robot: bool,
    train: dict[str, Any],
    world: dict[str, Any] | None = None,
    data: str | os.PathLike | None = None,
) -> None:
    """Write the checkpoint of a model trained on ``domain``'s graphs, atomically (a reader
    never sees half a file), byte-identical for identical trainings.

    ``world`` is the training data's world configuration JSON; given the training data set
    folder ``data`` instead, it is read from there (:func:`dataset_world`). ``train`` is the
    training record, stored without its :data:`PATH_FIELDS`.
    """
    if world is None and data is not None:
        world = dataset_world(data)
    contents = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "domain": domain,
        "feature_schema_version": get_domain(domain).graph.feature_schema_version,
        "graph": {"robot": bool(robot)},
        "model": model.config.to_json(),
        "train": {k: v for k, v in train.items() if k not in PATH_FIELDS},
        "target_scale": float(target_scale),
        **({"world": dict(world)} if world is not None else {}),
        "state_dict": {k: v.detach().clone() for k, v in model.state_dict().items()},
    }
    buffer = io.BytesIO()  # a buffer, not a path: the archive's inner name is then fixed
    torch.save(contents, buffer)
    with atomic_path(path) as tmp:
        tmp.write_bytes(buffer.getvalue())


def dataset_world(folder: str | os.PathLike) -> dict[str, Any] | None:
    """The world configuration JSON a data set was labelled under: its manifest's
    ``config.world``, which every shard's metadata must repeat (without a manifest: the
    shards', which must agree). None when nothing records it."""
    folder = Path(folder)
    pairs = dataset_checksums(folder)
    world = None
    if (folder / MANIFEST).exists():
        config = read_manifest(folder).get("config")
        world = config.get("world") if isinstance(config, dict) else None
    for shard, _ in pairs:
        meta = shard_metadata(shard).get("world")
        if world is None:
            world = meta
        elif meta is not None and meta != world:
            field = next(k for k in sorted({*meta, *world}) if meta.get(k) != world.get(k))
            raise AntplanError(
                f"{shard}: labelled under another world config than the rest of {folder} "
                f"(field '{field}')"
            )
    if world is not None and not isinstance(world, dict):
        raise AntplanError(f"{folder}: world config is {world!r}, expected a JSON object")
    return world


def load_checkpoint(path: str | os.PathLike) -> Checkpoint:
    """Load and check a checkpoint; any problem is a one-line :class:`AntplanError`."""
    path = Path(path)
    try:
        with warnings.catch_warnings():  # torch warns about pickle protocols on stderr
            warnings.simplefilter("ignore")
            data = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise AntplanError(f"{path}: no such checkpoint") from None
    except Exception as exc:
        why = first_line(exc, 120)
        if "Weights only load failed" in str(exc):
            why = "it holds objects other than tensors and plain data"
        raise AntplanError(f"{path}: not a readable antplan checkpoint ({why})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise AntplanError(f"{path}: not an antplan checkpoint (field 'format' != '{FORMAT}')")
    if data.get("format_version") != FORMAT_VERSION:
        raise AntplanError(
            f"{path}: checkpoint format version {data.get('format_version')}, "
            f"this antplan reads {FORMAT_VERSION}"
        )
    domain = _check_domain(path, data)
    try:
        config, scale, robot, train = _check_fields(data)
        world = data.get("world")
        if world is not None and not isinstance(world, dict):
            raise AntplanError("field 'world': expected an object")
        state = data["state_dict"]
        ck = Checkpoint(config, state, domain, scale, robot, train, world)
        if config.arch == "sage":
            _check_sage_weights(config, state)
        else:
            ck.model  # noqa: B018 - built now: a mismatch is a damaged checkpoint
    except (KeyError, TypeError, ValueError, RuntimeError, AttributeError, AntplanError) as exc:
        raise AntplanError(f"{path}: damaged checkpoint ({first_line(exc)})") from None
    return ck


def _check_sage_weights(config: ModelConfig, state: dict) -> None:
    """Raise unless ``state`` holds exactly the paper's parameters with their shapes."""
    want = sage_shapes(config)
    missing, extra = sorted(set(want) - set(state)), sorted(set(state) - set(want))
    if missing or extra:
        raise AntplanError(f"state dict keys: missing {missing}, unexpected {extra}")
    for key, shape in want.items():
        if tuple(state[key].shape) != shape:
            raise AntplanError(f"{key}: shape {tuple(state[key].shape)}, expected {shape}")


#: Inclusive bounds of the model shape a checkpoint may ask for (a hand-edited width of 10^9
#: would otherwise allocate terabytes before the state dict is compared).
MODEL_LIMITS = {"in_features": (1, 4096), "hidden": (1, 4096), "layers": (1, 64)}
OPTIONAL_MODEL_FIELDS = ("arch", "pool", "widths", "edge_dim")
"""Model fields a checkpoint holds only when they are not the paper's (see model.py)."""
TRAIN_DEFAULTS = {
    "arch": "sage",
    "pool": "mean",
    "widths": None,
    "edge_features": False,
    "engine": "pyg",
    "decision_candidates": "alg1",
    "decision_weight": 1.0,
}
"""TrainConfig fields added later, with the values an older checkpoint was trained with; the
training record holds them only when they differ (the paper's checkpoint keeps its bytes)."""


def _check_model_shape(shape: object) -> None:
    """The ``model`` field: the three sizes, and the optional architecture fields, in range."""
    if (
        not isinstance(shape, dict)
        or not set(MODEL_LIMITS) <= set(shape)
        or not set(shape)
        <= {
            *MODEL_LIMITS,
            *OPTIONAL_MODEL_FIELDS,
        }
    ):
        raise AntplanError(
            f"field 'model': expected an object with {', '.join(MODEL_LIMITS)} "
            f"(and optionally {', '.join(OPTIONAL_MODEL_FIELDS)})"
        )
    for key, (lo, hi) in MODEL_LIMITS.items():
        v = shape[key]
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise AntplanError(f"field 'model.{key}': expected an integer in [{lo}, {hi}]")
    widths = shape.get("widths", [])
    if not isinstance(widths, list) or not all(
        isinstance(w, int) and not isinstance(w, bool) and 1 <= w <= 4096 for w in widths
    ):
        raise AntplanError("field 'model.widths': expected a list of integers in [1, 4096]")
    edge_dim = shape.get("edge_dim", 0)
    if isinstance(edge_dim, bool) or not isinstance(edge_dim, int) or not 0 <= edge_dim <= 4096:
        raise AntplanError("field 'model.edge_dim': expected an integer in [0, 4096]")


def _check_fields(data: dict) -> tuple[ModelConfig, float, bool, dict]:
    """The checkpoint's model shape, target scale, robot flag and training record, each of
    the right type and range; the state dict's tensors finite."""
    shape = data.get("model")
    _check_model_shape(shape)
    scale = data.get("target_scale")
    if isinstance(scale, bool) or not isinstance(scale, (int, float)):
        raise AntplanError("field 'target_scale': expected a number")
    if not math.isfinite(scale) or scale <= 0:
        raise AntplanError(f"field 'target_scale': expected a finite number > 0, got {scale}")
    graph = data.get("graph")
    if not isinstance(graph, dict) or not isinstance(graph.get("robot"), bool):
        raise AntplanError("field 'graph.robot': expected true or false")
    train = data.get("train", {})
    if not isinstance(train, dict):
        raise AntplanError("field 'train': expected an object")
    if train:  # a training record: fields it lacks had their first (the paper's) values
        train = {**TRAIN_DEFAULTS, **train}
    state = data.get("state_dict")
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise AntplanError("field 'state_dict': expected a dict of tensors")
    for key, tensor in state.items():
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise AntplanError(f"field 'state_dict.{key}': holds NaN or infinite weights")
    return ModelConfig.from_json(shape), float(scale), graph["robot"], train


def _check_domain(path: Path, data: dict) -> str:
    """The checkpoint's domain, registered and with the feature schema its encoder builds."""
    domain = data.get("domain")
    if not isinstance(domain, str):
        raise AntplanError(f"{path}: damaged checkpoint (field 'domain' is {domain!r})")
    try:
        encoder = get_domain(domain).graph
    except AntplanError as exc:
        raise AntplanError(f"{path}: checkpoint field 'domain': {exc}") from None
    schema = data.get("feature_schema_version")
    if schema != encoder.feature_schema_version:
        raise AntplanError(
            f"{path}: trained on {domain} graph feature schema {schema}, this antplan builds "
            f"schema {encoder.feature_schema_version}; retrain with 'antplan train'"
        )
    return domain
