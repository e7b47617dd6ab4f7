"""Finding and loading a model: shipped names, run folders, checkpoint files, model cards."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from cinecam.errors import InputError

ASSETS = Path(__file__).parent.parent / "assets" / "models"
#: Shipped models by name; the first is the default.
SHIPPED_MODELS = {"cinecam-60": "cinecam-60.safetensors", "cinecam-300": "cinecam-300.safetensors"}
#: The default is the model that follows prompts best on the project's evaluator (see the model
#: cards in assets/models): the 60-frame model, whose 6 fps frames are retimed to the requested
#: fps (30 by default: 300 frames for a 10 s shot).
DEFAULT_MODEL = "cinecam-60"


def resolve_model_path(name_or_path: str | Path | None) -> Path:
    """A shipped model name, a run folder or a checkpoint file -> a file path.

    A run folder is a training run's (its ``checkpoint.safetensors``) or a recipe's (the model
    it ends with, ``NAME.safetensors`` for the ``name`` of its ``recipe.yaml``).
    """
    if name_or_path is None or str(name_or_path) in ("", "default"):
        name_or_path = DEFAULT_MODEL
    if str(name_or_path) in SHIPPED_MODELS:
        path = ASSETS / SHIPPED_MODELS[str(name_or_path)]
        if not path.is_file():
            raise InputError(f"shipped model {name_or_path} is not installed ({path} missing)")
        return path
    path = Path(name_or_path)
    if path.is_dir():
        path = _run_folder_model(path)
    if not path.is_file():
        known = ", ".join(SHIPPED_MODELS)
        raise InputError(
            f"model {name_or_path}: no such shipped model ({known}), run folder or file"
        )
    return path


def _run_folder_model(folder: Path) -> Path:
    if (folder / "checkpoint.safetensors").is_file() or not (folder / "recipe.yaml").is_file():
        return folder / "checkpoint.safetensors"
    from cinecam.structured_files import read_json_or_yaml

    doc = read_json_or_yaml(folder / "recipe.yaml", "recipe")
    name = doc.get("name") if isinstance(doc, dict) else None
    if not isinstance(name, str) or not name:
        raise InputError(f"{folder / 'recipe.yaml'}: a recipe has a name")
    model = folder / f"{name}.safetensors"
    if not model.is_file():
        raise InputError(
            f"{folder}: the recipe's model {model.name} is not written yet (run "
            f"`cinecam train --recipe {folder / 'recipe.yaml'} --out {folder} --resume`)"
        )
    return model


def read_card(weights: Path, info: dict) -> dict:
    """A model's card: the ``info`` its weights file records, updated by the ``.json`` card
    beside it (``NAME.json`` for ``NAME.safetensors``, as shipped models have), if there is one.
    A ``.json`` card with a ``sampling`` object drops the weights' ``default_guidance*`` entries
    (:mod:`cinecam.pipeline.sampling`).
    """
    card = dict(info)
    path = weights.with_suffix(".json")
    if path.is_file():
        try:
            extra = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            first = " ".join(str(exc).split())[:100]
            raise InputError(f"{path}: model card is not valid JSON ({first})") from None
        if not isinstance(extra, dict):
            raise InputError(f"{path}: model card must be a JSON object")
        if "sampling" in extra:  # it supersedes the weights' older sampling entries
            for key in ("default_guidance", "default_guidance_interval", "default_guidance_start"):
                card.pop(key, None)
        card.update(extra)
    return card


class LazyEncoder:
    """A registered text encoder that loads on its first ``encode`` call.

    With the embedding cache, a prompt seen before never loads the encoder, so a repeated
    ``cinecam generate`` starts in well under a second of model loading.
    """

    def __init__(self, name: str, expected_id: str, dim: int):
        self.name, self.id, self.dim = name, expected_id, dim
        self._encoder = None

    def _load(self):
        if self._encoder is None:
            from cinecam.text import get_encoder

            enc = get_encoder(self.name)
            if enc.id != self.id:
                raise InputError(f"model was trained with text encoder {self.id}, got {enc.id}")
            self._encoder = enc
        return self._encoder

    @property
    def max_tokens(self) -> int:
        return self._load().max_tokens

    def encode(self, texts: list[str]) -> np.ndarray:
        return self._load().encode(texts)
