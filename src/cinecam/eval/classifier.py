"""The movement classifier of the paper's appendix B: the feature extractor behind FID and R Prec.

Architecture (paper appendix B): ``FC`` input process to width 256, sinusoidal positional
encoding, 6 transformer encoder layers of width 256, mean pooling over frames into the
**middle features** (256 numbers: what FID, Diversity and MultiModality measure), and an
``FC + ReLU + FC`` predictor to the 6 movement classes; cross-entropy loss, 9:1 split.

cinecam's choices where the paper is silent:
- Feed-forward width 512 and 4 heads (about 3.2 M parameters); the checkpoint is stored in
  float16 (about 6.4 MB) and computed in float32.
- **Scale-free input.** The module sees a motion's shape, not its size: each frame's 5 numbers
  ``(x, y, z, px, py)`` become 11 features
  ``(log(d_n / d_0), u_n, u_n - u_0, px_n, py_n, px_n - px_0, py_n - py_0)`` with ``d = |p|``
  and ``u = p / d`` (unit direction), so a push-in from a long shot and one from a close-up look
  alike while the view direction (which separates a pan from a push-in) is kept.
- **Frame count.** The network runs on ``config.frames`` frames (60, the paper's evaluation
  length). Sequences of any other length (e.g. the 300-frame results model) are linearly
  resampled in time to that length first (:func:`resample_frames`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
from torch import nn

from cinecam.atomic import atomic_path, atomic_write_text
from cinecam.errors import InputError

#: The shipped checkpoint (trained by ``cinecam evaluate --train-classifier``).
DEFAULT_CLASSIFIER_PATH = (
    Path(__file__).resolve().parent.parent / "assets" / "classifier" / "classifier.safetensors"
)
#: Class order of the movement labels (the data package's ``MOVEMENT_CLASSES``).
DEFAULT_CLASSES = ("static", "push_in", "pull_out", "pan", "boom", "orbit")
#: Number of scale-free features computed from the 5 input numbers of a frame.
N_INPUT_FEATURES = 11
_MIN_DISTANCE = 1e-3


@dataclass(frozen=True)
class ClassifierConfig:
    """Shape of the movement classifier.

    Attributes:
        in_dim: numbers per input frame (x, y, z, px, py).
        width: model width (paper: 256); also the width of the middle features.
        layers: transformer encoder layers (paper: 6).
        heads: attention heads.
        ff: feed-forward width of each encoder layer.
        frames: frames the network runs on; other lengths are resampled to it.
        n_classes: movement classes (paper: 6).
        dropout: dropout rate in the encoder layers.
    """

    in_dim: int = 5
    width: int = 256
    layers: int = 6
    heads: int = 4
    ff: int = 512
    frames: int = 60
    n_classes: int = 6
    dropout: float = 0.1


def resample_frames(local: np.ndarray, frames: int) -> np.ndarray:
    """Linearly resample trajectories in time to ``frames`` frames (first and last kept).

    Args:
        local: (N, F, C) trajectories, F >= 2.
        frames: target frame count, >= 2.

    Returns:
        (N, frames, C) float32 array; the input itself (as float32) when F == frames.
    """
    local = np.asarray(local, dtype=np.float32)
    n, f, c = local.shape
    if f == frames:
        return local
    if f < 2 or frames < 2:
        raise InputError(f"cannot resample {f} frames to {frames}")
    t = np.linspace(0.0, f - 1.0, frames)  # (frames,) source frame positions
    i0 = np.minimum(np.floor(t).astype(np.int64), f - 2)
    w = (t - i0).astype(np.float32)[None, :, None]  # (1, frames, 1)
    return local[:, i0] * (1.0 - w) + local[:, i0 + 1] * w


def scale_free_features(local: torch.Tensor) -> torch.Tensor:
    """(B, F, 5) local frames -> (B, F, 11) scale-free features (see the module docstring)."""
    pos = local[..., :3]
    d = pos.norm(dim=-1, keepdim=True).clamp_min(_MIN_DISTANCE)  # (B, F, 1)
    u = pos / d  # (B, F, 3)
    screen = local[..., 3:5]  # (B, F, 2)
    return torch.cat(
        [
            torch.log(d / d[:, :1]),
            u,
            u - u[:, :1],
            screen,
            screen - screen[:, :1],
        ],
        dim=-1,
    )


def sinusoidal_encoding(frames: int, width: int) -> torch.Tensor:
    """(frames, width) sinusoidal positional encoding (Vaswani et al. 2017)."""
    pos = torch.arange(frames, dtype=torch.float64)[:, None]
    div = torch.exp(torch.arange(0, width, 2, dtype=torch.float64) * (-math.log(10000.0) / width))
    pe = torch.zeros(frames, width, dtype=torch.float64)
    pe[:, 0::2] = torch.sin(pos * div)
    pe[:, 1::2] = torch.cos(pos * div)
    return pe.float()


class MovementClassifier(nn.Module):
    """Transformer encoder over frames -> middle features (B, width) -> movement logits."""

    def __init__(self, config: ClassifierConfig, classes: tuple[str, ...] = DEFAULT_CLASSES):
        super().__init__()
        if len(classes) != config.n_classes:
            raise InputError(f"{len(classes)} class names for n_classes={config.n_classes}")
        self.config = config
        self.classes = tuple(classes)
        self.input_process = nn.Linear(N_INPUT_FEATURES, config.width)
        self.register_buffer(
            "positional", sinusoidal_encoding(config.frames, config.width), persistent=False
        )
        layer = nn.TransformerEncoderLayer(
            config.width,
            config.heads,
            config.ff,
            config.dropout,
            activation="gelu",
            batch_first=True,
            norm_first=True,
        )
        self.encoder = nn.TransformerEncoder(layer, config.layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(config.width)
        self.predictor = nn.Sequential(
            nn.Linear(config.width, config.width),
            nn.ReLU(),
            nn.Linear(config.width, config.n_classes),
        )

    def embed(self, local: torch.Tensor) -> torch.Tensor:
        """(B, frames, 5) local trajectories -> (B, width) middle features."""
        h = self.input_process(scale_free_features(local))  # (B, F, width)
        h = self.encoder(h + self.positional[None])  # (B, F, width)
        return self.norm(h.mean(dim=1))  # (B, width)

    def forward(self, local: torch.Tensor) -> torch.Tensor:
        """(B, frames, 5) local trajectories -> (B, n_classes) logits."""
        return self.predictor(self.embed(local))


def _check_local(local, config: ClassifierConfig) -> np.ndarray:
    arr = np.asarray(local, dtype=np.float32)
    if arr.ndim != 3 or arr.shape[-1] != config.in_dim:
        raise InputError(f"trajectories must have shape (N, F, {config.in_dim}), got {arr.shape}")
    if arr.shape[0] == 0:
        raise InputError("no trajectories to classify")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise InputError(f"trajectory {bad}: contains NaN or infinite values")
    return resample_frames(arr, config.frames)


@torch.no_grad()
def _run(model: MovementClassifier, local, batch_size: int, head: bool) -> np.ndarray:
    x = _check_local(local, model.config)
    was_training = model.training
    model.eval()
    out = []
    for i in range(0, x.shape[0], batch_size):
        batch = torch.from_numpy(x[i : i + batch_size])
        out.append((model(batch) if head else model.embed(batch)).numpy())
    model.train(was_training)
    return np.concatenate(out).astype(np.float64)


def features(model: MovementClassifier, local, batch_size: int = 256) -> np.ndarray:
    """Middle features of trajectories (the FID / Diversity space).

    Args:
        model: a trained classifier.
        local: (N, F, 5) local trajectories in character heights; any F >= 2 (resampled).
        batch_size: sequences per forward pass.

    Returns:
        (N, width) float64 features.
    """
    return _run(model, local, batch_size, head=False)


def predict_logits(model: MovementClassifier, local, batch_size: int = 256) -> np.ndarray:
    """(N, F, 5) trajectories -> (N, n_classes) float64 logits."""
    return _run(model, local, batch_size, head=True)


def predict(model: MovementClassifier, local, batch_size: int = 256) -> np.ndarray:
    """(N, F, 5) trajectories -> (N,) int64 class ids into ``model.classes``."""
    return predict_logits(model, local, batch_size).argmax(axis=1)


@torch.no_grad()
def predict_from_features(model: MovementClassifier, feats) -> np.ndarray:
    """(N, width) middle features from :func:`features` -> (N,) class ids.

    The same as :func:`predict` on the trajectories the features came from (the head reads the
    features), at a small fraction of the cost: the evaluator needs both for every set.
    """
    f = torch.as_tensor(np.asarray(feats), dtype=torch.float32)
    if f.ndim != 2 or f.shape[1] != model.config.width:
        raise InputError(
            f"features must have shape (N, {model.config.width}), got {tuple(f.shape)}"
        )
    return model.predictor(f).numpy().argmax(axis=1)


def labels_from_meta(meta: list[dict], classes: tuple[str, ...] = DEFAULT_CLASSES) -> np.ndarray:
    """(N,) class ids from per-sequence metadata.

    ``movement_class`` may be a class id (the synthetic metadata) or a class name; without it,
    a fine ``movement`` name is mapped (``boom_up`` / ``boom_down`` -> ``boom``).
    """
    index = {c: i for i, c in enumerate(classes)}
    out = np.empty(len(meta), dtype=np.int64)
    for i, m in enumerate(meta):
        value = m.get("movement_class") if m else None
        if value is None and m and m.get("movement") is not None:
            value = "boom" if m["movement"] in ("boom_up", "boom_down") else m["movement"]
        if isinstance(value, int | np.integer) and not isinstance(value, bool):
            if not 0 <= int(value) < len(classes):
                raise InputError(
                    f"sequence {i}: movement_class {value} is not in [0, {len(classes)})"
                )
            out[i] = int(value)
        elif value in index:
            out[i] = index[value]
        else:
            raise InputError(
                f"sequence {i}: movement class {value!r} is not one of {list(classes)}"
            )
    return out


def split_indices(n: int, seed: int, test_fraction: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Seeded 9:1 split: (train indices, test indices) of ``range(n)``."""
    perm = np.random.default_rng(seed).permutation(n)
    n_test = max(1, int(round(n * test_fraction)))
    return np.sort(perm[n_test:]), np.sort(perm[:n_test])


class ClassifierTraining(NamedTuple):
    """What :func:`train_classifier` returns (unpacks as ``model, test_accuracy``)."""

    model: MovementClassifier
    test_accuracy: float


def accuracy(model: MovementClassifier, local, labels: np.ndarray) -> float:
    """Share of ``local`` (N, F, 5) classified as ``labels`` (N,)."""
    return float(np.mean(predict(model, local) == np.asarray(labels)))


def train_classifier(
    dataset,
    config: ClassifierConfig = ClassifierConfig(),
    seed: int = 0,
    epochs: int = 4,
    batch_size: int = 128,
    lr: float = 3e-4,
    noise: float = 0.003,
    progress: Callable[[dict], None] | None = None,
    checkpoint: str | os.PathLike | None = None,
    checkpoint_info: dict | None = None,
) -> ClassifierTraining:
    """Train the movement classifier on a 9:1 split of a labelled trajectory set.

    Args:
        dataset: any object with ``local`` (N, F, 5) and ``meta`` (list of N dicts with
            ``movement_class``), e.g. a ``CameraDataset`` or a ``SyntheticSet``.
        config: network shape; ``config.frames`` is the length the network runs on.
        seed: seeds the split, the initial weights, batch order and the noise augmentation.
        epochs: passes over the training split.
        batch_size: sequences per step.
        lr: peak AdamW learning rate (linear warm-up over 100 steps, cosine decay).
        noise: std of Gaussian noise added to training inputs, relative to the first-frame
            distance for positions and absolute for the screen, so generated (noisy)
            trajectories are classified as robustly as clean ones.
        progress: called with a dict after every epoch (the CLI logs it).
        checkpoint: if given, the model is saved there (atomically) after every epoch.
        checkpoint_info: extra JSON fields saved with every checkpoint (e.g. the command).

    Returns:
        ``(model, test_accuracy)`` with the accuracy on the held-out 10% in [0, 1].
    """
    local = np.asarray(dataset.local, dtype=np.float32)
    if local.ndim != 3 or local.shape[-1] != 5 or local.shape[0] < 10:
        raise InputError(f"training data must be (N >= 10, F, 5) trajectories, got {local.shape}")
    labels = labels_from_meta(list(dataset.meta))
    x = _check_local(local, config)  # (N, frames, 5)
    train_idx, test_idx = split_indices(x.shape[0], seed)

    # nn.Module initialisers and dropout draw from torch's default generator: seed it inside a
    # fork, which restores the caller's state afterwards. Batch order and noise use ``gen``.
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return _train(
            x,
            labels,
            train_idx,
            test_idx,
            config,
            seed,
            epochs,
            batch_size,
            lr,
            noise,
            progress,
            checkpoint,
            checkpoint_info or {},
        )


def _train(
    x,
    labels,
    train_idx,
    test_idx,
    config,
    seed,
    epochs,
    batch_size,
    lr,
    noise,
    progress,
    checkpoint,
    checkpoint_info,
) -> ClassifierTraining:
    gen = torch.Generator().manual_seed(seed)
    model = MovementClassifier(config)

    opt = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=0.01)
    steps_per_epoch = math.ceil(len(train_idx) / batch_size)
    total = max(1, epochs * steps_per_epoch)
    warmup = min(100, total // 10 + 1)

    def schedule(step: int) -> float:
        if step < warmup:
            return (step + 1) / warmup
        return 0.5 * (1.0 + math.cos(math.pi * (step - warmup) / max(1, total - warmup)))

    sched = torch.optim.lr_scheduler.LambdaLR(opt, schedule)
    x_train = torch.from_numpy(x[train_idx])
    y_train = torch.from_numpy(labels[train_idx])
    loss_fn = nn.CrossEntropyLoss()
    test_acc = float("nan")
    for epoch in range(epochs):
        model.train()
        order = torch.randperm(len(train_idx), generator=gen)
        loss_sum, seen = 0.0, 0
        for b in range(steps_per_epoch):
            idx = order[b * batch_size : (b + 1) * batch_size]
            xb, yb = x_train[idx], y_train[idx]  # (B, frames, 5), (B,)
            if noise > 0:
                d0 = xb[:, :1, :3].norm(dim=-1, keepdim=True)  # (B, 1, 1)
                eps = torch.randn(xb.shape, generator=gen) * noise
                xb = xb + eps * torch.cat(
                    [d0.expand(-1, 1, 3), torch.ones_like(d0).expand(-1, 1, 2)], -1
                )
            loss = loss_fn(model(xb), yb)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            sched.step()
            loss_sum += float(loss.detach()) * len(idx)
            seen += len(idx)
        test_acc = accuracy(model, x[test_idx], labels[test_idx])
        info = {
            "epoch": epoch + 1,
            "epochs": epochs,
            "train_loss": loss_sum / max(1, seen),
            "test_accuracy": test_acc,
            "n_train": int(len(train_idx)),
            "n_test": int(len(test_idx)),
        }
        if checkpoint is not None:
            save_classifier(model, checkpoint, {**checkpoint_info, **info, "seed": seed})
        if progress is not None:
            progress(info)
    return ClassifierTraining(model, test_acc)


def _json_path(path: Path) -> Path:
    return path.with_suffix(".json")


def save_classifier(model: MovementClassifier, path: str | os.PathLike, info: dict | None = None):
    """Write the weights (float16 safetensors at ``path``) and ``path`` with suffix ``.json``.

    The JSON holds the config, the class names and ``info`` (e.g. test accuracy, the training
    command); loading needs nothing else and never executes code. Both writes are atomic.
    """
    from safetensors.torch import save_file

    path = Path(path)
    if path.suffix != ".safetensors":
        raise InputError(f"{path}: classifier checkpoints end in .safetensors")
    tensors = {k: v.detach().to(torch.float16).contiguous() for k, v in model.state_dict().items()}
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata={"format": "cinecam-classifier-v1"})
    meta = {
        "format": "cinecam-classifier-v1",
        "config": asdict(model.config),
        "classes": list(model.classes),
        "dtype": "float16",
        "info": info or {},
    }
    atomic_write_text(_json_path(path), json.dumps(meta, indent=2) + "\n")


def load_classifier(path: str | os.PathLike | None = None) -> MovementClassifier:
    """Load a classifier saved by :func:`save_classifier` (default: the shipped one), in eval mode.

    The JSON side-car's ``info`` is available as ``model.info``.
    """
    from safetensors.torch import load_file

    path = Path(path) if path is not None else DEFAULT_CLASSIFIER_PATH
    if path.is_dir():
        path = path / "classifier.safetensors"
    meta_path = _json_path(path)
    if not path.is_file() or not meta_path.is_file():
        raise InputError(f"{path}: classifier checkpoint (.safetensors + .json) not found")
    try:
        meta = json.loads(meta_path.read_text())
        config = ClassifierConfig(**meta["config"])
        classes = tuple(meta["classes"])
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{meta_path}: not a cinecam classifier config ({exc})") from None
    model = MovementClassifier(config, classes)
    state = {k: v.float() for k, v in load_file(str(path)).items()}
    try:
        model.load_state_dict(state)
    except RuntimeError as exc:
        raise InputError(
            f"{path}: weights do not match the config ({str(exc).splitlines()[0]})"
        ) from None
    model.info = dict(meta.get("info", {}))
    return model.eval()
