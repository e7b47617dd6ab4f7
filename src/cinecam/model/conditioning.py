"""The typed condition ``c = [c_s, c_k]`` the denoiser takes (paper §4.2-4.3).

``c_s`` is the prompt, given as a *set* of sentence (clause) embeddings: the training captions
are one sentence per property, and a user's prompt is split into clauses
(:func:`cinecam.text.clauses.split_clauses`), each embedded on its own. Every property then has
its own token instead of competing inside one pooled vector (docs/MODEL.md, "Text as clause
tokens"). ``c_k`` is an optional start and an optional end
keyframe, each independently present.

All tensors are batch-first. Dropping the whole condition (classifier-free guidance) is the
``drop`` flag; the network substitutes its learned null embedding.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import torch


@dataclass(frozen=True)
class Conditioning:
    """Batched condition.

    Attributes:
        text: (B, S, E) float, standardised sentence embeddings (padding rows are ignored).
        text_mask: (B, S) bool, True where ``text`` holds a sentence.
        keyframes: (B, 2, C) float, start and end keyframes in the model's standardised feature
            space (:class:`cinecam.data.representation.Normaliser`).
        keyframe_mask: (B, 2) bool, True where the start / end keyframe is given.
        drop: (B,) bool, True = unconditional (the learned null condition replaces everything).
    """

    text: torch.Tensor
    text_mask: torch.Tensor
    keyframes: torch.Tensor
    keyframe_mask: torch.Tensor
    drop: torch.Tensor

    @property
    def batch_size(self) -> int:
        return self.text.shape[0]

    def to(self, device: torch.device | str) -> Conditioning:
        return self._map(lambda v: v.to(device))

    @staticmethod
    def _fields() -> tuple[str, ...]:
        return ("text", "text_mask", "keyframes", "keyframe_mask", "drop")

    def _map(self, fn) -> Conditioning:
        """``fn`` applied to every tensor field."""
        return Conditioning(*(fn(getattr(self, f)) for f in self._fields()))

    def null(self) -> Conditioning:
        """The same batch with every condition dropped."""
        return replace(self, drop=torch.ones_like(self.drop))

    def without_keyframes(self) -> Conditioning:
        return replace(self, keyframe_mask=torch.zeros_like(self.keyframe_mask))

    def repeat(self, k: int) -> Conditioning:
        """Each row repeated ``k`` times consecutively: (B, ...) -> (B*k, ...)."""
        return self._map(lambda v: v.repeat_interleave(k, dim=0))

    @staticmethod
    def cat(items: list[Conditioning]) -> Conditioning:
        """Concatenate along the batch (used for the doubled guidance batch)."""
        s = max(c.text.shape[1] for c in items)
        padded = [c.padded_to(s) for c in items]
        fields = Conditioning._fields()
        return Conditioning(*(torch.cat([getattr(c, f) for c in padded], dim=0) for f in fields))

    def padded_to(self, s: int) -> Conditioning:
        """Pad the sentence axis to ``s`` slots."""
        b, s0, e = self.text.shape
        if s0 == s:
            return self
        text = torch.cat([self.text, self.text.new_zeros(b, s - s0, e)], dim=1)
        mask = torch.cat([self.text_mask, self.text_mask.new_zeros(b, s - s0)], dim=1)
        return replace(self, text=text, text_mask=mask)
