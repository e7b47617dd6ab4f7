"""Training batches: sequences, augmented prompts (1-to-N), keyframes and condition dropout.

All randomness comes from the run's single ``torch.Generator``, so a resumed run draws exactly
the batches the uninterrupted run would have drawn.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import numpy as np
import torch

from cinecam.errors import InputError
from cinecam.model.conditioning import Conditioning


def parse_oversample(text: str) -> tuple[tuple[str, str, float], ...]:
    """``"movement=orbit:3,angle=low:1.5"`` -> ``(("movement", "orbit", 3.0), ...)``.

    A rule may join conditions with ``&`` (``movement=pan&scale_start=extreme_long:4``: the
    sequences that have both); it is kept as one triple whose key and value list the
    conditions' keys and values, joined by ``&`` (``("movement&scale_start",
    "pan&extreme_long", 4.0)``), so that a run's config stores it as before.
    """
    rules = []
    for part in text.split(","):
        cond, colon, factor = part.strip().rpartition(":")
        try:
            f = float(factor)
        except ValueError:
            f = float("nan")
        joined = _join_conditions(cond)
        if not (colon and math.isfinite(f) and f > 0 and joined):
            raise InputError(
                f"oversample wants KEY=VALUE:FACTOR rules like movement=orbit:3 or "
                f"movement=pan&scale_start=long:2 (factor > 0), got {part.strip()!r}"
            )
        rules.append((*joined, f))
    return tuple(rules)


def parse_conditions(text: str, flag: str = "path_only") -> tuple[str, str]:
    """``"movement=pan&scale_start=extreme_long"`` -> ``("movement&scale_start",
    "pan&extreme_long")``: the conditions of one :func:`parse_oversample` rule, without its
    factor (:func:`condition_mask` reads them)."""
    joined = _join_conditions(text)
    if not joined:
        raise InputError(
            f"{flag} wants KEY=VALUE conditions joined by &, like movement=pan or "
            f"movement=pan&scale_start=extreme_long, got {text.strip()!r}"
        )
    return joined


def _join_conditions(text: str) -> tuple[str, str] | None:
    """``KEY=VALUE[&KEY=VALUE...]`` -> (keys, values), each joined by ``&``; None if malformed."""
    pairs = [piece.strip().partition("=") for piece in text.split("&")]
    if not all(eq and key.strip() and value.strip() for key, eq, value in pairs):
        return None
    return "&".join(k.strip() for k, _, _ in pairs), "&".join(v.strip() for _, _, v in pairs)


def condition_mask(
    meta: Sequence[dict], key: str, value: str, flag: str = "oversample"
) -> np.ndarray:
    """(N,) whether each sequence meets every condition of ``key`` / ``value`` (joined by
    ``&`` as :func:`parse_conditions` makes them; ``sentence``: holds the phrase). Matching no
    sequence is an :class:`~cinecam.errors.InputError` naming ``flag`` (a typo would
    silently do nothing)."""
    keys, values = _split_conditions(key, value)
    hit = np.ones(len(meta), bool)
    for k, v in zip(keys, values):
        hit &= _condition_hits(meta, k, v)
    if not hit.any():
        raise InputError(f"{flag} {conditions_text(key, value)}: no training sequence has it")
    return hit


def sequence_weights(meta: Sequence[dict], rules) -> np.ndarray | None:
    """(N,) draw weights of the training sequences under oversampling ``rules`` (None: uniform).

    A sequence matching ``key == value`` gets that rule's factor; several matching rules
    multiply. The key ``sentence`` matches a sequence one of whose caption sentences holds
    ``value`` as a whole phrase, case-insensitively (``sentence=a wide shot`` matches "Opening
    framing: a wide shot." but not "a very wide shot"): the phrases a model confuses with a
    neighbour's get more of the gradient. A rule whose key and value join several conditions
    with ``&`` (:func:`parse_oversample`) matches the sequences that meet all of them. A rule
    that matches no sequence is an error (a typo would silently do nothing).
    """
    if not rules:
        return None
    w = np.ones(len(meta), np.float64)
    for key, value, factor in rules:
        w[condition_mask(meta, key, value)] *= factor
    return w


def _condition_hits(meta: Sequence[dict], key: str, value: str) -> np.ndarray:
    """(N,) whether each sequence meets ``key == value`` (``sentence``: holds the phrase)."""
    if key == "sentence":
        phrase = _phrase_pattern(value)
        return np.array(
            [any(phrase.search(s) for s in (m or {}).get("sentences", ())) for m in meta], bool
        )
    return np.array([str((m or {}).get(key)) == value for m in meta], bool)


def conditions_text(key: str, value: str) -> str:
    """``("movement&scale_start", "pan&extreme_long")`` -> ``"movement=pan&scale_start=extreme_long"``:
    the conditions of :func:`parse_conditions` as a user writes them."""
    keys, values = _split_conditions(key, value)
    return "&".join(f"{k}={v}" for k, v in zip(keys, values))


def _split_conditions(key: str, value: str) -> tuple[list[str], list[str]]:
    keys, values = key.split("&"), value.split("&")
    if len(keys) != len(values):  # a phrase holding "&" in a one-condition rule
        return [key], [value]
    return keys, values


def _phrase_pattern(phrase: str) -> re.Pattern:
    """``phrase``, case-insensitive, not inside a longer word or hyphenated compound."""
    return re.compile(r"(?<![\w-])" + re.escape(phrase) + r"(?![\w-])", re.IGNORECASE)


class TrainingBatcher:
    """Draws (x0, condition) training pairs.

    Args:
        features: (N, T, C) standardised feature sequences.
        sentence_index: (N, S) long, indices into ``vocab`` of each sequence's sentences,
            -1 where a sequence has fewer.
        vocab: (V, E) standardised embeddings of the distinct sentences.
        slots: text token slots of the model (>= S).
        augmentation: "1-to-N" or "1-to-1".
        cond_drop: probability of the null condition.
        keyframe_prob: probability of keyframes (then start, end or both, equally likely).
        weights: (N,) non-negative draw weights of the sequences (:func:`sequence_weights`);
            None = uniform.
        path_mask: (N,) whether the path-shape loss applies to each sequence
            (:func:`condition_mask` of ``path_only``); None = to every sequence.
            :meth:`path_weights` gives the drawn batch's.
    """

    def __init__(
        self,
        features: torch.Tensor,
        sentence_index: torch.Tensor,
        vocab: torch.Tensor,
        slots: int,
        augmentation: str = "1-to-N",
        cond_drop: float = 0.1,
        keyframe_prob: float = 0.5,
        weights: torch.Tensor | np.ndarray | None = None,
        path_mask: np.ndarray | None = None,
    ):
        if augmentation not in ("1-to-N", "1-to-1"):
            raise ValueError(f"unknown augmentation {augmentation!r}")
        self.features = features
        self.sentence_index = sentence_index[:, :slots]
        self.vocab = vocab
        self.slots = slots
        self.augmentation = augmentation
        self.cond_drop = cond_drop
        self.keyframe_prob = keyframe_prob
        self.weights = None
        if weights is not None:
            w = torch.as_tensor(np.asarray(weights, np.float64))
            if w.shape != (features.shape[0],) or not bool(torch.all(w >= 0)) or w.sum() <= 0:
                raise ValueError("weights must be (N,) non-negative with a positive sum")
            self.weights = w
        self.path_mask = None
        if path_mask is not None:
            m = torch.as_tensor(np.asarray(path_mask, bool))
            if m.shape != (features.shape[0],):
                raise ValueError("path_mask must be (N,)")
            self.path_mask = m.float()
        self.last_index: torch.Tensor | None = None

    def __len__(self) -> int:
        return self.features.shape[0]

    def sample(self, batch_size: int, generator: torch.Generator):
        """Returns x0 (B, T, C) and its :class:`Conditioning`."""
        g = generator
        if self.weights is None:
            idx = torch.randint(0, len(self), (batch_size,), generator=g)
        else:
            idx = torch.multinomial(self.weights, batch_size, replacement=True, generator=g)
        self.last_index = idx
        x0 = self.features[idx]  # (B, T, C)
        sent = self.sentence_index[idx]  # (B, S)
        valid = sent >= 0
        n = valid.sum(1)  # (B,)
        # 1-to-N: a random non-empty subset; sentence order carries no meaning for the model
        keys = torch.rand(sent.shape, generator=g).masked_fill(~valid, 2.0)
        rank = keys.argsort(1).argsort(1)  # rank of each slot in a random order
        if self.augmentation == "1-to-N":
            k = (torch.rand(batch_size, generator=g) * n).long() + 1  # (B,) in [1, n]
        else:
            k = n
        keep = valid & (rank < k[:, None])
        order = rank.masked_fill(~keep, 10_000).argsort(1)  # kept slots first
        sent = sent.gather(1, order)
        keep = keep.gather(1, order)
        s = sent.shape[1]
        text = self.vocab[sent.clamp_min(0)] * keep[..., None]  # (B, S, E)
        if s < self.slots:
            text = torch.cat([text, text.new_zeros(batch_size, self.slots - s, text.shape[-1])], 1)
            keep = torch.cat([keep, keep.new_zeros(batch_size, self.slots - s)], 1)

        # keyframes: absent with prob 1 - p; else start only / end only / both
        has_kf = torch.rand(batch_size, generator=g) < self.keyframe_prob
        which = torch.randint(0, 3, (batch_size,), generator=g)
        kf_mask = torch.stack([has_kf & (which != 1), has_kf & (which != 0)], dim=1)  # (B, 2)
        keyframes = torch.stack([x0[:, 0], x0[:, -1]], dim=1)  # (B, 2, C)
        drop = torch.rand(batch_size, generator=g) < self.cond_drop
        return x0, Conditioning(text, keep, keyframes, kf_mask, drop)

    def path_weights(self) -> torch.Tensor | None:
        """(B,) 1 / 0: whether the path-shape loss applies to each sequence of the last
        :meth:`sample` (None: to all of them)."""
        if self.path_mask is None or self.last_index is None:
            return None
        return self.path_mask[self.last_index]
