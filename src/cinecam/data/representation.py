"""The model's internal, scale-aware camera representation and its normaliser.

Shot distances span 0.1 h (extreme close-up) to 4 h (extreme long shot). Normalising x, y, z per
axis makes a close-up's whole motion a tiny fraction of the range, so a small absolute error is a
large relative jitter. The denoiser therefore sees, per frame,

    (log d, ux, uy, uz, px, py)      d = |p|, u = p / d   (6 channels, "features")

so an error in ``log d`` is a *relative* distance error at every shot scale, and the direction is
a unit vector (no azimuth wrap-around). Each channel is then standardised with statistics of the
training set (:class:`Normaliser`), which a checkpoint stores.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch

from cinecam.errors import InputError

#: Channels of the feature representation.
FEATURE_CHANNELS = ("log_d", "ux", "uy", "uz", "px", "py")
N_FEATURES = len(FEATURE_CHANNELS)
#: Distances are clamped here before the log (a camera inside the head is not a shot).
MIN_DISTANCE = 1e-3


def local_to_features(local: np.ndarray | torch.Tensor):
    """(..., 5) local frames (x, y, z, px, py) -> (..., 6) features (log d, u, px, py)."""
    if local.shape[-1] != 5:
        raise InputError(
            f"local frames must have 5 values (x, y, z, px, py), got {local.shape[-1]}"
        )
    if isinstance(local, torch.Tensor):
        pos = local[..., :3]
        d = pos.norm(dim=-1, keepdim=True).clamp_min(MIN_DISTANCE)
        return torch.cat([d.log(), pos / d, local[..., 3:5]], dim=-1)
    local = np.asarray(local, dtype=np.float64)
    pos = local[..., :3]
    d = np.maximum(np.linalg.norm(pos, axis=-1, keepdims=True), MIN_DISTANCE)
    return np.concatenate([np.log(d), pos / d, local[..., 3:5]], axis=-1)


def features_to_local(feats: np.ndarray | torch.Tensor):
    """(..., 6) features -> (..., 5) local frames; the direction is re-normalised to unit length."""
    if isinstance(feats, torch.Tensor):
        u = feats[..., 1:4]
        u = u / u.norm(dim=-1, keepdim=True).clamp_min(1e-8)
        return torch.cat([feats[..., :1].exp() * u, feats[..., 4:6]], dim=-1)
    feats = np.asarray(feats, dtype=np.float64)
    u = feats[..., 1:4]
    u = u / np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), 1e-8)
    return np.concatenate([np.exp(feats[..., :1]) * u, feats[..., 4:6]], axis=-1)


def hold_flags(local: np.ndarray) -> np.ndarray:
    """(N, F) hold channel of real sequences: +1 while the camera moves, -1 once it has arrived.

    A sequence with L frames of motion arrives at frame L - 1 (the data's convention); from
    there on it is held. A static sequence (no motion) is held everywhere. L comes from
    :func:`cinecam.data.motion.motion_length`, exact on the synthetic data.
    """
    from cinecam.data.motion import motion_length

    x = np.asarray(local, dtype=np.float64)
    length = motion_length(x)  # (N,)
    n = np.arange(x.shape[1])[None, :]
    return np.where(n < (length[:, None] - 1), 1.0, -1.0)


def model_features(local: np.ndarray, normaliser: Normaliser, hold_channel: bool) -> np.ndarray:
    """(N, F, 6 or 7) the denoiser's clean sequence x0 for (N, F, 5) local frames: the
    standardised features, and the hold channel (:func:`hold_flags`) when the model has one.
    What training denoises, and what a probe of the network must feed it."""
    feats = normaliser.encode(local)  # (N, F, 6)
    if hold_channel:
        feats = np.concatenate([feats, hold_flags(local)[..., None]], axis=-1)  # (N, F, 7)
    return feats


@dataclass(frozen=True)
class Normaliser:
    """Per-channel standardisation of the features: ``z = (f - mean) / std``."""

    mean: tuple[float, ...]
    std: tuple[float, ...]

    @classmethod
    def fit(cls, local: np.ndarray) -> Normaliser:
        """Statistics of a (N, T, 5) set of local frames."""
        feats = local_to_features(np.asarray(local).reshape(-1, 5))  # (N*T, 6)
        mean = feats.mean(axis=0)
        std = np.maximum(feats.std(axis=0), 1e-3)
        return cls(tuple(float(v) for v in mean), tuple(float(v) for v in std))

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> Normaliser:
        mean, std = tuple(d["mean"]), tuple(d["std"])
        if len(mean) != N_FEATURES or len(std) != N_FEATURES:
            raise InputError(f"normaliser must have {N_FEATURES} channels")
        return cls(tuple(map(float, mean)), tuple(map(float, std)))

    def _stats(self, like):
        if isinstance(like, torch.Tensor):
            return (
                torch.tensor(self.mean, dtype=like.dtype, device=like.device),
                torch.tensor(self.std, dtype=like.dtype, device=like.device),
            )
        return np.asarray(self.mean), np.asarray(self.std)

    def encode(self, local):
        """(..., 5) local frames -> (..., 6) standardised model input."""
        feats = local_to_features(local)
        mean, std = self._stats(feats)
        return (feats - mean) / std

    def decode(self, z):
        """(..., 6) standardised model output -> (..., 5) local frames."""
        mean, std = self._stats(z)
        return features_to_local(z * std + mean)
