"""The camera denoiser: a transformer over frame patches with adaptive-norm conditioning.

Camera motion is smooth, so the sequence is cut into patches of ``patch`` frames, one token
each (300 frames / 10 = 30 tokens): attention cost and sampling time fall with the square and
the first power of the token count, and a linear read-out per patch keeps the path smooth.

Conditioning (paper §4.2-4.3):
- the diffusion step and the pooled prompt form a vector ``c`` that modulates *every* token of
  *every* layer (adaLN-Zero, Peebles & Xie 2023), so no layer can ignore the prompt;
- each prompt sentence is also a token that frame tokens attend to (``c_s`` as a set);
- keyframes ``c_k`` enter as extra input channels at frame 0 (start) and frame T-1 (end), with a
  presence channel, so holding them is a local copy rather than something to infer;
- rows with ``drop`` use learned null embeddings (classifier-free guidance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from cinecam.errors import InputError
from cinecam.model.conditioning import Conditioning


@dataclass(frozen=True)
class DenoiserConfig:
    """Shape of the denoiser.

    Attributes:
        frames: sequence length T the model generates (paper: 60 for evaluation, 300 for results).
        channels: feature channels per frame (6: log d, direction, px, py).
        patch: frames per token; ``frames`` must be a multiple of it.
        width, layers, heads, ff_mult: transformer size.
        text_dim: size of one sentence embedding (384 MiniLM, 512 CLIP).
        max_sentences: sentence tokens per prompt.
        dropout: attention / feed-forward dropout.
        keyframes_in_null: the null condition drops the text only and keeps the keyframes, so
            classifier-free guidance strengthens the prompt *given* the keyframes rather than
            prompt and keyframes together (the lever for keyframes that conflict with the
            prompt). ``False`` (the default) drops both.
        hold_channel: the last of the ``channels`` (then 7) is a hold flag, +1 while the camera
            moves and -1 once it has arrived (the static padding after a move, or a whole static
            shot). The network generates it with the frames; the pipeline holds the pose
            exactly from the frame the flag turns (:func:`cinecam.pipeline.hold_start`), so a
            move's length is the network's own decision and its padding does not creep. Its
            keyframe value is never given (keyframes fix a pose, not whether it is the end).
    """

    frames: int = 300
    channels: int = 6
    patch: int = 10
    width: int = 256
    layers: int = 4
    heads: int = 4
    ff_mult: int = 4
    text_dim: int = 384
    max_sentences: int = 8
    dropout: float = 0.0
    keyframes_in_null: bool = False
    hold_channel: bool = False

    def __post_init__(self):
        if self.channels != 6 + int(self.hold_channel):
            raise InputError(
                f"channels must be 6 (+1 with hold_channel), got {self.channels} "
                f"(hold_channel={self.hold_channel})"
            )
        if self.frames <= 0 or self.patch <= 0 or self.frames % self.patch:
            raise InputError(
                f"frames ({self.frames}) must be a positive multiple of patch ({self.patch})"
            )
        if self.width % self.heads:
            raise InputError(f"width {self.width} must be divisible by heads {self.heads}")

    @property
    def tokens(self) -> int:
        return self.frames // self.patch


def timestep_embedding(t: torch.Tensor, dim: int, max_period: float = 10000.0) -> torch.Tensor:
    """Sinusoidal embedding of diffusion steps: (B,) -> (B, dim)."""
    half = dim // 2
    freqs = torch.exp(-math.log(max_period) * torch.arange(half, device=t.device) / half)
    args = t.float()[:, None] * freqs[None]  # (B, half)
    return torch.cat([torch.cos(args), torch.sin(args)], dim=-1)


def _modulate(x: torch.Tensor, shift: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    # x (B, L, W); shift, scale (B, W)
    return x * (1 + scale[:, None]) + shift[:, None]


class Block(nn.Module):
    """Pre-norm transformer block with adaLN-Zero modulation from the condition vector."""

    def __init__(self, cfg: DenoiserConfig):
        super().__init__()
        w = cfg.width
        self.heads = cfg.heads
        self.norm1 = nn.LayerNorm(w, elementwise_affine=False, eps=1e-6)
        self.qkv = nn.Linear(w, 3 * w)
        self.proj = nn.Linear(w, w)
        self.norm2 = nn.LayerNorm(w, elementwise_affine=False, eps=1e-6)
        self.mlp = nn.Sequential(
            nn.Linear(w, cfg.ff_mult * w),
            nn.GELU(approximate="tanh"),
            nn.Linear(cfg.ff_mult * w, w),
        )
        self.ada = nn.Linear(w, 6 * w)
        self.dropout = cfg.dropout
        nn.init.zeros_(self.ada.weight)
        nn.init.zeros_(self.ada.bias)

    def forward(self, x: torch.Tensor, c: torch.Tensor, attn_mask: torch.Tensor | None):
        b, length, w = x.shape
        shift1, scale1, gate1, shift2, scale2, gate2 = self.ada(F.silu(c)).chunk(6, dim=-1)
        h = _modulate(self.norm1(x), shift1, scale1)
        q, k, v = self.qkv(h).view(b, length, 3, self.heads, w // self.heads).unbind(2)
        q, k, v = (z.transpose(1, 2) for z in (q, k, v))  # (B, nh, L, hs)
        drop = self.dropout if self.training else 0.0
        a = F.scaled_dot_product_attention(q, k, v, attn_mask=attn_mask, dropout_p=drop)
        a = a.transpose(1, 2).reshape(b, length, w)  # (B, L, W)
        x = x + gate1[:, None] * self.proj(a)
        h = _modulate(self.norm2(x), shift2, scale2)
        return x + gate2[:, None] * F.dropout(self.mlp(h), drop, self.training)


class CameraDenoiser(nn.Module):
    """``model_output = f(x_t, t, c)`` over (B, T, C) feature sequences."""

    def __init__(self, cfg: DenoiserConfig):
        super().__init__()
        self.cfg = cfg
        w, p, ch = cfg.width, cfg.patch, cfg.channels
        self.in_proj = nn.Linear(p * (2 * ch + 1), w)
        self.pos = nn.Parameter(torch.randn(1, cfg.tokens, w) * 0.02)
        self.time_mlp = nn.Sequential(nn.Linear(w, w), nn.SiLU(), nn.Linear(w, w))
        self.text_proj = nn.Linear(cfg.text_dim, w)
        self.pool_mlp = nn.Sequential(nn.Linear(w, w), nn.SiLU(), nn.Linear(w, w))
        self.text_type = nn.Parameter(torch.zeros(1, 1, w))
        self.null_text = nn.Parameter(torch.randn(1, 1, w) * 0.02)
        self.null_pool = nn.Parameter(torch.zeros(1, w))
        self.kf_flags = nn.Embedding(4, w)  # none / start / end / both
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.layers))
        self.norm_out = nn.LayerNorm(w, elementwise_affine=False, eps=1e-6)
        self.ada_out = nn.Linear(w, 2 * w)
        self.out = nn.Linear(w, p * ch)
        for m in (self.ada_out, self.out):
            nn.init.zeros_(m.weight)
            nn.init.zeros_(m.bias)

    def forward(self, x_t: torch.Tensor, t: torch.Tensor, cond: Conditioning) -> torch.Tensor:
        """Args: x_t (B, T, C) noisy features; t (B,) long steps; cond batched like x_t.

        Returns (B, T, C), interpreted by the diffusion prediction type (eps / x0 / v).
        """
        cfg = self.cfg
        b, frames, ch = x_t.shape
        if frames != cfg.frames or ch != cfg.channels:
            raise InputError(
                f"model takes ({cfg.frames}, {cfg.channels}) sequences, got ({frames}, {ch})"
            )
        keep = ~cond.drop  # (B,)
        kf_mask = cond.keyframe_mask  # (B, 2)
        if not cfg.keyframes_in_null:
            kf_mask = kf_mask & keep[:, None]

        # 1. frame tokens: x_t, the keyframe values at their frames, and a presence channel
        known = x_t.new_zeros(b, frames, ch)
        present = x_t.new_zeros(b, frames, 1)
        known[:, 0] = cond.keyframes[:, 0] * kf_mask[:, :1]
        known[:, -1] = cond.keyframes[:, 1] * kf_mask[:, 1:]
        if cfg.hold_channel:  # a keyframe fixes a pose, not whether the move has ended
            known[..., -1] = 0.0
        present[:, 0, 0] = kf_mask[:, 0].to(x_t.dtype)
        present[:, -1, 0] = kf_mask[:, 1].to(x_t.dtype)
        inp = torch.cat([x_t, known, present], dim=-1)  # (B, T, 2C+1)
        inp = inp.reshape(b, cfg.tokens, cfg.patch * (2 * ch + 1))  # (B, N, p*(2C+1))
        h = self.in_proj(inp) + self.pos  # (B, N, W)

        # 2. sentence tokens and their pooled summary; dropped rows get the null embeddings
        text = self.text_proj(cond.text) + self.text_type  # (B, S, W)
        tmask = cond.text_mask & keep[:, None]  # (B, S)
        n_text = tmask.sum(1, keepdim=True).clamp_min(1)
        pooled = (text * tmask[..., None]).sum(1) / n_text  # (B, W)
        pooled = torch.where(keep[:, None], self.pool_mlp(pooled), self.null_pool.expand(b, -1))
        null = self.null_text.expand(b, -1, -1)  # (B, 1, W)
        tokens = torch.cat([null, text, h], dim=1)  # (B, 1+S+N, W)
        # the null token is attended to only by unconditional rows (and by rows with no sentence)
        null_on = ~tmask.any(1)
        key_ok = torch.cat([null_on[:, None], tmask, tmask.new_ones(b, cfg.tokens)], dim=1)
        attn_mask = key_ok[:, None, None, :]  # (B, 1, 1, L)

        # 3. condition vector: step + prompt + which keyframes are given
        flags = kf_mask[:, 0].long() + 2 * kf_mask[:, 1].long()
        c = (
            self.time_mlp(timestep_embedding(t, cfg.width)) + pooled + self.kf_flags(flags)
        )  # (B, W)

        for block in self.blocks:
            tokens = block(tokens, c, attn_mask)
        h = tokens[:, -cfg.tokens :]  # (B, N, W)
        shift, scale = self.ada_out(F.silu(c)).chunk(2, dim=-1)
        out = self.out(_modulate(self.norm_out(h), shift, scale))  # (B, N, p*C)
        return out.reshape(b, frames, ch)  # (B, T, C)

    def num_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())


def add_hold_channel(state: dict, old: DenoiserConfig) -> dict:
    """Weights of a 6-channel denoiser laid out for its ``hold_channel`` twin (7 channels).

    The frame read-in (per frame: noisy channels, keyframe channels, presence) and the read-out
    get zero weights for the new channel, so the expanded model computes exactly what the old
    one did and starts by predicting a hold flag of 0; fine-tuning learns the flag.
    """
    if old.hold_channel or old.channels != 6:
        raise InputError("only a 6-channel model can be given a hold channel")
    p, c, w = old.patch, old.channels, old.width
    new = dict(state)
    w_in = state["in_proj.weight"].reshape(w, p, 2 * c + 1)
    grown = w_in.new_zeros(w, p, 2 * (c + 1) + 1)
    grown[:, :, :c] = w_in[:, :, :c]  # the noisy frame
    grown[:, :, c + 1 : 2 * c + 1] = w_in[:, :, c : 2 * c]  # the keyframe values
    grown[:, :, -1] = w_in[:, :, -1]  # keyframe presence
    new["in_proj.weight"] = grown.reshape(w, p * (2 * (c + 1) + 1))
    w_out = state["out.weight"].reshape(p, c, w)
    out = w_out.new_zeros(p, c + 1, w)
    out[:, :c] = w_out
    new["out.weight"] = out.reshape(p * (c + 1), w)
    b_out = state["out.bias"].reshape(p, c)
    new["out.bias"] = torch.cat([b_out, b_out.new_zeros(p, 1)], dim=1).reshape(-1)
    return new
