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
- **The film classifier** (``in_dim`` 11: :data:`FILM_CLASSES`, trained on the film grammar,
  shipped as ``classifier-film.safetensors``) reads per frame the 5 local numbers, the lens
  (fov_deg, roll_deg) and the character track (head x, y, z in h, heading change in radians)
  and adds 8 scale-free features to the 11 above: ``log(t_n / t_0)`` and ``log(t_n / t_45)``
  with ``t = tan(fov / 2)`` (a zoom's shape, and how long the lens is), the roll and its
  change ``r_n``, ``r_n - r_0`` (radians), the head's travel ``h_n / d_0`` (3 numbers: the
  walk relative to the first camera distance, so scale-free too) and the heading change.
  The paper classifier (``in_dim`` 5) is unchanged.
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
from cinecam.data.synthetic.film import FILM_MOVEMENT_CLASSES
from cinecam.errors import InputError

#: The shipped checkpoint (trained by ``cinecam evaluate --train-classifier``).
DEFAULT_CLASSIFIER_PATH = (
    Path(__file__).resolve().parent.parent / "assets" / "classifier" / "classifier.safetensors"
)
#: Class order of the movement labels (the data package's ``MOVEMENT_CLASSES``).
DEFAULT_CLASSES = ("static", "push_in", "pull_out", "pan", "boom", "orbit")
#: The film grammar's classes (the film classifier's class order).
FILM_CLASSES = tuple(FILM_MOVEMENT_CLASSES)
#: The shipped film classifier (trained by ``cinecam evaluate --train-classifier`` with
#: ``classifier: {grammar: film}``); absent until it is trained.
FILM_CLASSIFIER_PATH = DEFAULT_CLASSIFIER_PATH.with_name("classifier-film.safetensors")
#: Number of scale-free features computed from the 5 input numbers of a frame.
N_INPUT_FEATURES = 11
#: Numbers per frame of the film classifier's input: local (5), lens (2), track (4).
FILM_IN_DIM = 11
#: Scale-free features of the film classifier's input (11 + 8, see the module docstring).
N_FILM_FEATURES = 19
#: The input dimensions a classifier may have: the paper's and the film grammar's.
IN_DIMS = {5: N_INPUT_FEATURES, FILM_IN_DIM: N_FILM_FEATURES}
_TAN_HALF_45 = math.tan(math.radians(22.5))
_MIN_DISTANCE = 1e-3


@dataclass(frozen=True)
class ClassifierConfig:
    """Shape of the movement classifier.

    Attributes:
        in_dim: numbers per input frame: 5 (x, y, z, px, py: the paper classifier) or 11
            (those, the lens (fov_deg, roll_deg) and the track (4): the film classifier).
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
    """(B, F, 5) local frames -> (B, F, 11) scale-free features; (B, F, 11) film frames
    (local, lens, track) -> (B, F, 19) (see the module docstring)."""
    if local.shape[-1] == FILM_IN_DIM:
        return _film_features(local)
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


def _film_features(x: torch.Tensor) -> torch.Tensor:
    """(B, F, 11) (local, lens, track) -> (B, F, 19): the paper's 11 features of the local
    numbers, then the lens and track features of the module docstring."""
    base = scale_free_features(x[..., :5])
    d0 = x[:, :1, :3].norm(dim=-1, keepdim=True).clamp_min(_MIN_DISTANCE)  # (B, 1, 1)
    tan = torch.tan(torch.deg2rad(x[..., 5:6]) / 2).clamp_min(1e-6)  # (B, F, 1)
    roll = torch.deg2rad(x[..., 6:7])
    return torch.cat(
        [
            base,
            torch.log(tan / tan[:, :1]),
            torch.log(tan / _TAN_HALF_45),
            roll,
            roll - roll[:, :1],
            (x[..., 7:10] - x[:, :1, 7:10]) / d0,
            x[..., 10:11] - x[:, :1, 10:11],
        ],
        dim=-1,
    )


def film_input(local, lens=None, track=None) -> np.ndarray:
    """(N, F, 11) float32 film-classifier input from (N, F, 5) local, (N, F, 2) lens (None:
    45 degrees, no roll) and (N, F, 4) track (None: a standing character)."""
    local = np.asarray(local, dtype=np.float32)
    if local.ndim != 3 or local.shape[-1] != 5:
        raise InputError(f"trajectories must have shape (N, F, 5), got {local.shape}")
    n, f, _ = local.shape
    if lens is None:
        lens = np.broadcast_to(np.array([45.0, 0.0], np.float32), (n, f, 2))
    if track is None:
        track = np.zeros((n, f, 4), np.float32)
    lens, track = np.asarray(lens, np.float32), np.asarray(track, np.float32)
    if lens.shape != (n, f, 2) or track.shape != (n, f, 4):
        raise InputError(
            f"lens must be ({n}, {f}, 2) and track ({n}, {f}, 4), got {lens.shape}, {track.shape}"
        )
    return np.concatenate([local, lens, track], axis=-1)


def model_input(model_or_config, local, lens=None, track=None) -> np.ndarray:
    """What a classifier reads: ``local`` (N, F, 5) itself for the paper classifier, the
    (N, F, 11) :func:`film_input` for the film classifier (``lens`` / ``track`` ignored by
    the paper classifier). An (N, F, 11) ``local`` with no lens or track is taken as film
    input already."""
    config = getattr(model_or_config, "config", model_or_config)
    if config.in_dim == FILM_IN_DIM:
        if lens is None and track is None and np.shape(local)[-1] == FILM_IN_DIM:
            return np.asarray(local, np.float32)
        return film_input(local, lens, track)
    return local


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

    def __init__(self, config: ClassifierConfig, classes: tuple[str, ...] | None = None):
        """``classes`` None: the paper's six for ``in_dim`` 5, :data:`FILM_CLASSES` for 11."""
        super().__init__()
        if classes is None:
            classes = FILM_CLASSES if config.in_dim == FILM_IN_DIM else DEFAULT_CLASSES
        if len(classes) != config.n_classes:
            raise InputError(f"{len(classes)} class names for n_classes={config.n_classes}")
        if config.in_dim not in IN_DIMS:
            raise InputError(f"in_dim must be one of {sorted(IN_DIMS)}, got {config.in_dim}")
        self.config = config
        self.classes = tuple(classes)
        self.input_process = nn.Linear(IN_DIMS[config.in_dim], config.width)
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
        """(B, frames, in_dim) trajectories -> (B, width) middle features."""
        h = self.input_process(scale_free_features(local))  # (B, F, width)
        h = self.encoder(h + self.positional[None])  # (B, F, width)
        return self.norm(h.mean(dim=1))  # (B, width)

    def forward(self, local: torch.Tensor) -> torch.Tensor:
        """(B, frames, in_dim) trajectories -> (B, n_classes) logits."""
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
def _run(model: MovementClassifier, local, batch_size: int, head: bool, lens, track):
    x = _check_local(model_input(model, local, lens, track), model.config)
    was_training = model.training
    model.eval()
    out = []
    for i in range(0, x.shape[0], batch_size):
        batch = torch.from_numpy(x[i : i + batch_size])
        out.append((model(batch) if head else model.embed(batch)).numpy())
    model.train(was_training)
    return np.concatenate(out).astype(np.float64)


def features(
    model: MovementClassifier, local, batch_size: int = 256, lens=None, track=None
) -> np.ndarray:
    """Middle features of trajectories (the FID / Diversity space).

    Args:
        model: a trained classifier.
        local: (N, F, 5) local trajectories in character heights; any F >= 2 (resampled).
        batch_size: sequences per forward pass.
        lens, track: (N, F, 2) / (N, F, 4) for the film classifier (None: 45 degrees and no
            roll / a standing character); the paper classifier ignores them.

    Returns:
        (N, width) float64 features.
    """
    return _run(model, local, batch_size, False, lens, track)


def predict_logits(
    model: MovementClassifier, local, batch_size: int = 256, lens=None, track=None
) -> np.ndarray:
    """(N, F, 5) trajectories (and lens / track, as :func:`features`) -> (N, n_classes)
    float64 logits."""
    return _run(model, local, batch_size, True, lens, track)


def predict(
    model: MovementClassifier, local, batch_size: int = 256, lens=None, track=None
) -> np.ndarray:
    """(N, F, 5) trajectories (and lens / track, as :func:`features`) -> (N,) int64 class ids
    into ``model.classes``."""
    return predict_logits(model, local, batch_size, lens, track).argmax(axis=1)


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
    """Share of ``local`` (N, F, in_dim: the classifier's own input) classified as ``labels``."""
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
    classes: tuple[str, ...] | None = None,
) -> ClassifierTraining:
    """Train the movement classifier on a 9:1 split of a labelled trajectory set.

    Args:
        dataset: any object with ``local`` (N, F, 5) and ``meta`` (list of N dicts with
            ``movement_class``), e.g. a ``CameraDataset`` or a ``SyntheticSet``; the film
            classifier (``config.in_dim`` 11) also reads its ``lens`` (N, F, 2) and ``track``
            (N, F, 4) (absent: 45 degrees, no roll, a standing character).
        config: network shape; ``config.frames`` is the length the network runs on.
        seed: seeds the split, the initial weights, batch order and the noise augmentation.
        epochs: passes over the training split.
        batch_size: sequences per step.
        lr: peak AdamW learning rate (linear warm-up over 100 steps, cosine decay).
        noise: std of Gaussian noise added to training inputs, relative to the first-frame
            distance for positions and absolute for the screen, so generated (noisy)
            trajectories are classified as robustly as clean ones (lens and track: none).
        progress: called with a dict after every epoch (the CLI logs it).
        checkpoint: if given, the model is saved there (atomically) after every epoch.
        checkpoint_info: extra JSON fields saved with every checkpoint (e.g. the command).
        classes: class names in label order (default: the paper's six for ``in_dim`` 5,
            :data:`FILM_CLASSES` for 11); ``config.n_classes`` must match.

    Returns:
        ``(model, test_accuracy)`` with the accuracy on the held-out 10% in [0, 1].
    """
    local = np.asarray(dataset.local, dtype=np.float32)
    if local.ndim != 3 or local.shape[-1] != 5 or local.shape[0] < 10:
        raise InputError(f"training data must be (N >= 10, F, 5) trajectories, got {local.shape}")
    if classes is None:
        classes = FILM_CLASSES if config.in_dim == FILM_IN_DIM else DEFAULT_CLASSES
    labels = labels_from_meta(list(dataset.meta), tuple(classes))
    x = model_input(config, local, getattr(dataset, "lens", None), getattr(dataset, "track", None))
    x = _check_local(x, config)  # (N, frames, in_dim)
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
            tuple(classes),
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
    classes,
) -> ClassifierTraining:
    gen = torch.Generator().manual_seed(seed)
    model = MovementClassifier(config, classes)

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
            xb, yb = x_train[idx], y_train[idx]  # (B, frames, in_dim), (B,)
            if noise > 0:
                d0 = xb[:, :1, :3].norm(dim=-1, keepdim=True)  # (B, 1, 1)
                eps = torch.randn(xb[..., :5].shape, generator=gen) * noise
                eps = eps * torch.cat(
                    [d0.expand(-1, 1, 3), torch.ones_like(d0).expand(-1, 1, 2)], -1
                )
                xb = torch.cat([xb[..., :5] + eps, xb[..., 5:]], dim=-1)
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
