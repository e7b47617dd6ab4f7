"""CLIP backends (paper: ViT-B/32): the text tower for prompts, the image tower for reference frames.

Both towers end in CLIP's projection, so text and image vectors live in one joint space (512-d
for ViT-B/32): a model trained on ``clip`` text embeddings can be driven by the average-pooled
image embedding of film frames instead (paper §5.3.2, example-based generation).

Weights come from a hub id (default ``openai/clip-vit-base-patch32``, read from the local
Hugging Face cache or downloaded) or a local folder written by ``save_pretrained`` (config.json,
model weights, tokenizer files; preprocessor_config.json for the image tower). There is no
silent fallback: missing weights raise a one-line :class:`InputError` saying how to provide them.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cinecam.errors import InputError
from cinecam.text.base import (
    check_device,
    check_texts,
    encode_in_batches,
    folder_fingerprint,
    l2_normalise,
    quiet_transformers,
    warn_truncated,
)

#: The paper's CLIP (ViT-B/32, 512-d joint space).
DEFAULT_CLIP = "openai/clip-vit-base-patch32"

#: Extensions :func:`load_frames` reads as videos (needs imageio).
VIDEO_SUFFIXES = (".mp4", ".mov", ".avi", ".mkv", ".webm", ".gif")


def resolve_weights(path: str | None) -> tuple[str, bool, str]:
    """Where CLIP weights come from.

    Returns:
        (source for ``from_pretrained``, is a local folder, encoder id). The id is
        ``"clip:<hub id>"`` for a hub id and ``"clip:<folder name>@<fingerprint>"`` for a folder.
    """
    spec = DEFAULT_CLIP if path is None else str(path)
    folder = Path(spec).expanduser()
    if folder.exists():
        if not (folder / "config.json").is_file():
            raise InputError(
                f"CLIP weights: {folder} has no config.json; pass --text-encoder-path DIR with a "
                "folder written by save_pretrained (config.json, model weights, tokenizer files)"
            )
        folder = folder.resolve()
        return str(folder), True, f"clip:{folder.name}@{folder_fingerprint(folder)}"
    if "@" in spec:
        raise InputError(
            f"CLIP weights {spec!r}: this encoder id names a local folder by its fingerprint; "
            "pass --text-encoder-path DIR pointing at that folder"
        )
    looks_like_path = spec.startswith(("/", ".", "~")) or spec.count("/") > 1 or "\\" in spec
    if looks_like_path:
        raise InputError(f"CLIP weights: folder {spec} does not exist")
    return spec, False, f"clip:{spec}"


def _missing_weights(what: str, spec: str, exc: Exception) -> InputError:
    offline = os.environ.get("HF_HUB_OFFLINE", "") not in ("", "0", "false", "False")
    why = "HF_HUB_OFFLINE is set" if offline else "the hub is unreachable or the id is wrong"
    return InputError(
        f"CLIP {what}: cannot load weights {spec!r} (not in the local Hugging Face cache and "
        f"{why}: {type(exc).__name__}); download them once with hub access, or pass "
        "--text-encoder-path DIR with a CLIP folder saved by save_pretrained"
    )


def _load(loader: Any, source: str, local: bool, what: str) -> Any:
    try:
        with quiet_transformers():
            return loader.from_pretrained(source, local_files_only=local)
    except (OSError, ValueError) as exc:  # missing files, offline hub, bad id
        raise _missing_weights(what, source, exc) from None


class CLIPTextEncoder:
    """The CLIP text tower with projection (``text_embeds``), L2-normalised.

    Args:
        path: a hub id or a local folder; None = ``openai/clip-vit-base-patch32``.
        device: torch device.
        batch_size: prompts per forward pass.

    Attributes:
        id: ``"clip:openai/clip-vit-base-patch32"`` (hub id) or ``"clip:<folder>@<fingerprint>"``.
        dim: the projection width (512 for ViT-B/32).
        max_tokens: CLIP's context length (77 for ViT-B/32), special tokens included.
    """

    def __init__(self, path: str | None = None, device: str = "cpu", batch_size: int = 256):
        self.device = check_device(device)
        source, local, self.id = resolve_weights(path)
        self.source = source  # where the weights came from: the image tower loads from here too
        import torch
        from transformers import AutoTokenizer, CLIPTextModelWithProjection

        self._torch = torch
        # AutoTokenizer fails on missing files, where CLIPTokenizer would return an empty one.
        self._tokenizer = _load(AutoTokenizer, source, local, "text encoder")
        self._model = _load(CLIPTextModelWithProjection, source, local, "text encoder")
        self._model.to(self.device).eval()
        self.dim = int(self._model.config.projection_dim)
        limits = [int(self._model.config.max_position_embeddings)]
        if 0 < getattr(self._tokenizer, "model_max_length", 0) < 1_000_000:
            limits.append(int(self._tokenizer.model_max_length))
        self.max_tokens = min(limits)
        self.batch_size = int(batch_size)

    def encode(self, texts: list[str]) -> np.ndarray:
        """Embed prompts: float32 (N, dim), rows L2-normalised."""
        texts = check_texts(texts)
        if not texts:
            return np.empty((0, self.dim), dtype=np.float32)
        with quiet_transformers():
            lengths = [len(ids) for ids in self._tokenizer(texts)["input_ids"]]
            warn_truncated(self.id, lengths, self.max_tokens)
            return encode_in_batches(texts, self.batch_size, self.dim, self._embed)

    def _embed(self, batch: list[str]) -> np.ndarray:
        enc = self._tokenizer(
            batch, padding=True, truncation=True, max_length=self.max_tokens, return_tensors="pt"
        ).to(self.device)
        with self._torch.no_grad():
            return self._model(**enc).text_embeds.float().cpu().numpy()  # (B, dim)


ImageLike = str | os.PathLike | Any  # a path or a PIL.Image.Image


class ImageEncoder:
    """The CLIP image tower with projection (``image_embeds``), L2-normalised.

    Same weights and id as :class:`CLIPTextEncoder` for the same ``path``, so an image vector can
    stand in for a prompt vector of a model trained on ``clip`` text embeddings.

    Args:
        path: a hub id or a local folder; None = ``openai/clip-vit-base-patch32``.
        device: torch device.
        batch_size: images per forward pass.
    """

    def __init__(self, path: str | None = None, device: str = "cpu", batch_size: int = 32):
        self.device = check_device(device)
        source, local, self.id = resolve_weights(path)
        import torch
        from transformers import AutoImageProcessor, CLIPVisionModelWithProjection

        _require_pillow()
        self._torch = torch
        self._processor = _load(AutoImageProcessor, source, local, "image encoder")
        self._model = _load(CLIPVisionModelWithProjection, source, local, "image encoder")
        self._model.to(self.device).eval()
        self.dim = int(self._model.config.projection_dim)
        self.batch_size = int(batch_size)

    def encode_images(self, images: Sequence[ImageLike]) -> np.ndarray:
        """Embed images (file paths or PIL images): float32 (N, dim), rows L2-normalised.

        Raises:
            InputError: no images, or a file that cannot be read as an image.
        """
        if isinstance(images, str | os.PathLike) or not isinstance(images, Sequence):
            images = [images]
        if len(images) == 0:
            raise InputError("image encoder: no images given")
        out = np.empty((len(images), self.dim), dtype=np.float32)
        for start in range(0, len(images), self.batch_size):
            batch = [_open_image(im) for im in images[start : start + self.batch_size]]
            with quiet_transformers():
                pixels = self._processor(images=batch, return_tensors="pt")["pixel_values"]
            with self._torch.no_grad():
                emb = self._model(pixel_values=pixels.to(self.device)).image_embeds  # (B, dim)
            out[start : start + len(batch)] = l2_normalise(emb.float().cpu().numpy())
        return out

    def encode_reference(self, paths: Sequence[ImageLike]) -> np.ndarray:
        """The reference embedding of a clip: L2-normalised mean of its frame embeddings (dim,).

        ``paths`` are stills or video files (a video contributes its sampled frames, see
        :func:`load_frames`).
        """
        if isinstance(paths, str | os.PathLike):
            paths = [paths]
        frames: list[ImageLike] = []
        for p in paths:
            is_video = isinstance(p, str | os.PathLike) and Path(p).suffix.lower() in VIDEO_SUFFIXES
            frames.extend(load_frames(p) if is_video else [p])
        emb = self.encode_images(frames)  # (F, dim)
        return l2_normalise(emb.mean(axis=0))


def _require_pillow() -> None:
    try:
        import PIL.Image  # noqa: F401
    except ImportError:
        raise InputError("image encoder: needs Pillow (pip install pillow)") from None


def _open_image(image: ImageLike) -> Any:
    """A PIL RGB image from a path or a PIL image; InputError naming an unreadable file."""
    from PIL import Image, UnidentifiedImageError

    if isinstance(image, Image.Image):
        return image.convert("RGB")
    if not isinstance(image, str | os.PathLike):
        raise InputError(f"image encoder: expected an image path, got {type(image).__name__}")
    try:
        with Image.open(image) as im:
            return im.convert("RGB")
    except FileNotFoundError:
        raise InputError(f"{image}: image file not found") from None
    except (UnidentifiedImageError, OSError) as exc:
        raise InputError(f"{image}: cannot read as an image ({type(exc).__name__})") from None


def load_frames(path: str | os.PathLike, max_frames: int = 16) -> list[Any]:
    """Up to ``max_frames`` evenly spaced RGB frames of a video file, as PIL images (needs imageio).

    Raises:
        InputError: imageio is missing or the file cannot be read as a video.
    """
    try:
        import imageio.v3 as iio
    except ImportError:
        raise InputError(
            f"{path}: reading videos needs imageio (pip install imageio imageio-ffmpeg); "
            "or pass extracted frames as images"
        ) from None
    from PIL import Image

    try:
        frames = [np.asarray(f) for f in iio.imiter(path)]
    except FileNotFoundError:
        raise InputError(f"{path}: video file not found") from None
    except Exception as exc:  # imageio raises many plugin-specific types
        raise InputError(f"{path}: cannot read as a video ({type(exc).__name__})") from None
    if not frames:
        raise InputError(f"{path}: video has no frames")
    pick = np.linspace(0, len(frames) - 1, num=min(max_frames, len(frames))).round().astype(int)
    return [Image.fromarray(frames[i][..., :3]).convert("RGB") for i in pick]


_IMAGE_ENCODERS: dict[tuple[str | None, str], ImageEncoder] = {}


def get_image_encoder(path_or_hub_id: str | None = None, device: str = "cpu") -> ImageEncoder:
    """The CLIP image encoder for ``path_or_hub_id`` (default the paper's), loaded once per process."""
    key = (None if path_or_hub_id is None else str(path_or_hub_id), device)
    if key not in _IMAGE_ENCODERS:
        _IMAGE_ENCODERS[key] = ImageEncoder(path_or_hub_id, device=device)
    return _IMAGE_ENCODERS[key]
