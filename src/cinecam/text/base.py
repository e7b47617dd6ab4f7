"""The text-encoder interface and prompt checks (the backends' registry is :mod:`cinecam.text.registry`).

A text encoder turns prompts into frozen, L2-normalised float32 vectors (N, dim). Its ``id`` names
the embedding space (backend + weights) and is recorded in every checkpoint, so a model is never
fed vectors from a space it was not trained in.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from cinecam.errors import InputError


@runtime_checkable
class TextEncoder(Protocol):
    """A frozen text encoder.

    Attributes:
        id: stable name of the embedding space, e.g. ``"minilm:all-MiniLM-L6-v2"``.
        dim: embedding width D.
        max_tokens: longest input in tokens (special tokens included); longer prompts are
            truncated with a warning.
    """

    id: str
    dim: int
    max_tokens: int

    def encode(self, texts: list[str]) -> np.ndarray:
        """Embed ``texts``: float32 (N, dim), rows L2-normalised."""
        ...


#: factory(path, device) -> TextEncoder; ``path`` is None for the backend's default weights.
EncoderFactory = Callable[[str | None, str], TextEncoder]


def check_texts(texts: Sequence[str], what: str = "prompt") -> list[str]:
    """Check a batch of prompts and return it as a list.

    Raises:
        InputError: ``texts`` is a bare string or not a sequence, or an item is not a string or is
            empty / whitespace only (the message names the item's index).
    """
    if isinstance(texts, str | bytes):
        raise InputError(f"expected a list of {what}s, got a single string {texts[:40]!r}")
    if not isinstance(texts, Sequence):
        raise InputError(f"expected a list of {what}s, got {type(texts).__name__}")
    out = list(texts)
    for i, text in enumerate(out):
        if not isinstance(text, str):
            raise InputError(f"{what} {i}: expected text, got {type(text).__name__}")
        if not text.strip():
            raise InputError(f"{what} {i}: is empty; describe the shot in words")
    return out


def l2_normalise(x: np.ndarray, eps: float = 1e-12) -> np.ndarray:
    """Rows of ``x`` (..., D) scaled to unit L2 norm (zero rows stay zero), float32."""
    x = np.asarray(x, dtype=np.float32)
    norm = np.linalg.norm(x, axis=-1, keepdims=True)
    return (x / np.maximum(norm, eps)).astype(np.float32)


def folder_fingerprint(folder: str | os.PathLike, n_samples: int = 32) -> str:
    """A short content fingerprint of a model folder (12 hex digits).

    Hashes ``config.json`` and, for each weight file, its size and ``n_samples`` 4 KiB chunks
    spread through it: cheap for a 600 MB file, and different for different weights (a
    random init, a fine-tune), so two folders that share a name never share a cache entry.
    """
    folder = Path(folder)
    h = hashlib.sha256()
    config = folder / "config.json"
    if config.is_file():
        h.update(config.read_bytes())
    weights = sorted(
        p for p in folder.iterdir() if p.suffix in (".safetensors", ".bin", ".pt", ".pth")
    )
    for p in weights:
        size = p.stat().st_size
        h.update(p.name.encode() + size.to_bytes(8, "little"))
        with open(p, "rb") as f:
            for k in range(n_samples):
                f.seek(size * k // n_samples)
                h.update(f.read(4096))
    return h.hexdigest()[:12]


@contextlib.contextmanager
def quiet_transformers() -> Iterator[None]:
    """Silence transformers' and the hub's load reports and progress bars (no prints in library)."""
    from huggingface_hub.utils import logging as hub_logging
    from transformers.utils import logging as hf_logging

    level, hub_level = hf_logging.get_verbosity(), hub_logging.get_verbosity()
    bars = hf_logging.is_progress_bar_enabled()
    hf_logging.set_verbosity_error()
    hub_logging.set_verbosity_error()  # the hub's "Retrying in 8s" lines when offline
    hf_logging.disable_progress_bar()
    try:
        yield
    finally:
        hf_logging.set_verbosity(level)
        hub_logging.set_verbosity(hub_level)
        if bars:
            hf_logging.enable_progress_bar()


def set_offline_default() -> None:
    """Set ``HF_HUB_OFFLINE=1`` unless the user set it (must run before transformers imports)."""
    os.environ.setdefault("HF_HUB_OFFLINE", "1")


def check_device(device: str) -> str:
    """Check a torch device string (``"cpu"``, ``"cuda"``, ``"cuda:1"``, ``"mps"``)."""
    import torch

    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError) as exc:
        raise InputError(f"device {device!r}: not a torch device ({exc})") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise InputError(f"device {device!r}: CUDA is not available on this machine; use 'cpu'")
    if dev.type == "mps" and not torch.backends.mps.is_available():
        raise InputError(f"device {device!r}: MPS is not available on this machine; use 'cpu'")
    return str(dev)


def warn_truncated(encoder_id: str, lengths: Sequence[int], max_tokens: int) -> None:
    """Warn once (one line) if any prompt is longer than ``max_tokens`` tokens."""
    long = [i for i, n in enumerate(lengths) if n > max_tokens]
    if long:
        warnings.warn(
            f"text encoder {encoder_id}: {len(long)} prompt(s) longer than {max_tokens} tokens "
            f"were truncated (first: prompt {long[0]}, {lengths[long[0]]} tokens)",
            stacklevel=3,
        )


def encode_in_batches(
    texts: list[str], batch_size: int, dim: int, embed: Callable[[list[str]], np.ndarray]
) -> np.ndarray:
    """Run ``embed`` on batches of similar length and return rows in the input order.

    Args:
        texts: N prompts.
        batch_size: prompts per call of ``embed``.
        dim: embedding width D.
        embed: list of B prompts -> float array (B, D).

    Returns:
        float32 (N, D), rows L2-normalised.
    """
    out = np.empty((len(texts), dim), dtype=np.float32)
    # Sorting by length keeps padding (wasted compute) small inside each batch.
    order = sorted(range(len(texts)), key=lambda i: len(texts[i]))
    for start in range(0, len(order), batch_size):
        idx = order[start : start + batch_size]
        out[idx] = l2_normalise(embed([texts[i] for i in idx]))
    return out
