"""The backend registry: user backends, names and checkpoint ids."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from cinecam.errors import InputError
from cinecam.text import (
    EmbeddingCache,
    TextEncoder,
    available_encoders,
    get_encoder,
    register_encoder,
    registry,
)


class HashedWords:
    """A user's backend: a normalised bag of hashed words (64-d)."""

    def __init__(self, path, device):
        self.path, self.device = path, device
        self.id = f"hashed:{path or 'default'}"
        self.dim = 64
        self.max_tokens = 1000

    def encode(self, texts):
        out = np.zeros((len(texts), self.dim), dtype=np.float32)
        for i, text in enumerate(texts):
            for word in text.lower().split():
                out[i, int(hashlib.md5(word.encode()).hexdigest(), 16) % self.dim] += 1.0
        return out / np.linalg.norm(out, axis=1, keepdims=True)


@pytest.fixture
def clean_registry(monkeypatch):
    monkeypatch.setattr(registry, "_FACTORIES", dict(registry._FACTORIES))
    monkeypatch.setattr(registry, "_LOADED", dict(registry._LOADED))


def test_user_backend(clean_registry, tmp_path):
    register_encoder("hashed", HashedWords)
    assert {"clip", "hashed", "minilm"} <= set(available_encoders())
    enc = get_encoder("hashed", path="/models/x")
    assert isinstance(enc, TextEncoder) and enc.id == "hashed:/models/x"
    assert get_encoder("hashed", path="/models/x") is enc
    assert get_encoder("hashed") is not enc
    vectors = EmbeddingCache(tmp_path).encode(enc, ["the camera orbits", "a low angle"])
    assert vectors.shape == (2, 64)


def test_registering_twice_needs_overwrite(clean_registry):
    register_encoder("hashed", HashedWords)
    with pytest.raises(InputError, match="already registered"):
        register_encoder("hashed", HashedWords)
    register_encoder("hashed", HashedWords, overwrite=True)
    with pytest.raises(InputError, match="without ':'"):
        register_encoder("bad:name", HashedWords)
    with pytest.raises(InputError, match="callable"):
        register_encoder("nofactory", 3)


def test_unknown_name_lists_available():
    with pytest.raises(InputError, match="unknown; available: .*clip.*minilm"):
        get_encoder("t5-xxl")


def test_backend_missing_attributes(clean_registry):
    register_encoder("broken", lambda path, device: object())
    with pytest.raises(InputError, match="has no 'id'"):
        get_encoder("broken")
