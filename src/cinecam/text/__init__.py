"""Text (and image) conditioning: frozen encoders, an embedding cache, blending, clause splitting.

    encoder = get_encoder("minilm")                      # offline default, 384-d
    encoder = get_encoder("clip", path="/models/clip")   # the paper's CLIP ViT-B/32, 512-d
    vectors = EmbeddingCache().encode(encoder, split_clauses(prompt))   # (N, D) float32

Importing this package loads no model; encoders load on the first :func:`get_encoder` call.
"""

from cinecam.text.base import EncoderFactory, TextEncoder, check_texts
from cinecam.text.cache import EmbeddingCache, default_cache_root
from cinecam.text.clauses import split_clauses
from cinecam.text.clip import (
    DEFAULT_CLIP,
    CLIPTextEncoder,
    ImageEncoder,
    get_image_encoder,
    load_frames,
)
from cinecam.text.interpolate import blend_path, chain_weights, lerp, slerp
from cinecam.text.minilm import MiniLMEncoder
from cinecam.text.registry import available_encoders, get_encoder, register_encoder

__all__ = [
    "DEFAULT_CLIP",
    "CLIPTextEncoder",
    "EmbeddingCache",
    "EncoderFactory",
    "ImageEncoder",
    "MiniLMEncoder",
    "TextEncoder",
    "available_encoders",
    "blend_path",
    "chain_weights",
    "check_texts",
    "default_cache_root",
    "get_encoder",
    "get_image_encoder",
    "lerp",
    "load_frames",
    "register_encoder",
    "slerp",
    "split_clauses",
]
