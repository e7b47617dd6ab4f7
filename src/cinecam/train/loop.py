"""The training loop: AdamW with warmup and linear decay, EMA, clipping, atomic checkpoints,
exact resume, sample dumps, and DistributedDataParallel under ``torchrun``.

Exact resume: the run draws every batch, step and noise from one ``torch.Generator`` whose state
is checkpointed with the weights, the optimiser and the EMA, so a run killed and resumed from
step k continues the loss curve it would have followed (on the same machine and thread count).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as F

from cinecam.atomic import atomic_path, atomic_write_text
from cinecam.data.representation import N_FEATURES, Normaliser, model_features
from cinecam.diffusion.prediction import model_predictions, training_target
from cinecam.diffusion.schedules import NoiseSchedule
from cinecam.errors import InputError
from cinecam.model.checkpoint import (
    Checkpoint,
    load_checkpoint,
    load_weights_into,
    nonfinite_tensor,
    save_checkpoint,
)
from cinecam.model.config import RunConfig
from cinecam.model.denoiser import CameraDenoiser, add_hold_channel
from cinecam.model.prompt import standardisation
from cinecam.train.batching import TrainingBatcher, condition_mask, sequence_weights
from cinecam.train.ema import EMA

CHECKPOINT_NAME = "checkpoint.safetensors"


@dataclass
class PreparedData:
    """Training tensors derived from a dataset folder."""

    features: torch.Tensor  # (N, T, C) standardised
    sentence_index: torch.Tensor  # (N, S) long, -1 padded
    vocab: torch.Tensor  # (V, E) standardised clause embeddings (one per distinct clause)
    normaliser: Normaliser
    text_mean: np.ndarray
    text_std: np.ndarray
    text_encoder_id: str
    vocabulary: list[str]
    weights: np.ndarray | None = None  # (N,) oversampling draw weights (None: uniform)
    path_mask: np.ndarray | None = None  # (N,) where the path-shape loss applies (None: all)


def prepare_data(
    data_dir, cfg: RunConfig, encoder=None, cache=None, standards=None
) -> PreparedData:
    """Load a dataset, fit the normaliser, embed each distinct sentence once.

    Args:
        data_dir: a dataset folder, or a loaded :class:`~cinecam.data.dataset.CameraDataset`
            (a recipe's mix of parts, :func:`~cinecam.data.dataset.concat_datasets`).
        standards: ``(normaliser, text_mean (E,), text_std (E,))`` to use instead of fitting
            them on this data (fine-tuning a model keeps the feature and text scales its
            weights learnt); None = fit them here.
    """
    from cinecam.data.dataset import CameraDataset, load_dataset
    from cinecam.text import get_encoder
    from cinecam.text.cache import EmbeddingCache
    from cinecam.text.clauses import condition_clauses

    ds = data_dir if isinstance(data_dir, CameraDataset) else load_dataset(data_dir)
    if ds.frames != cfg.denoiser.frames:
        where = "the recipe's data" if isinstance(data_dir, CameraDataset) else data_dir
        raise InputError(
            f"{where}: sequences have {ds.frames} frames, config {cfg.name} trains "
            f"{cfg.denoiser.frames}-frame models (generate the data with --frames {cfg.denoiser.frames})"
        )
    encoder = encoder or get_encoder(cfg.text_encoder)
    if encoder.dim != cfg.denoiser.text_dim:
        raise InputError(
            f"text encoder {encoder.id} is {encoder.dim}-d; config {cfg.name} expects {cfg.denoiser.text_dim}"
        )
    cache = cache if cache is not None else EmbeddingCache()
    clauses = [condition_clauses(sents, cfg.text_clauses) for sents in ds.sentences]
    vocabulary = sorted({c for cs in clauses for c in cs})
    lookup = {c: i for i, c in enumerate(vocabulary)}
    slots = max(len(cs) for cs in clauses)
    index = np.full((len(clauses), slots), -1, dtype=np.int64)
    for i, cs in enumerate(clauses):
        index[i, : len(cs)] = [lookup[c] for c in cs]
    raw = np.asarray(cache.encode(encoder, vocabulary), dtype=np.float32)  # (V, E)
    if standards is None:
        mean, std = standardisation(raw)
        normaliser = Normaliser.fit(ds.local)
    else:
        normaliser, mean, std = standards
        mean = np.asarray(mean, np.float32)
        std = np.asarray(std, np.float32)
    feats = model_features(ds.local, normaliser, cfg.denoiser.hold_channel)  # (N, T, 6 or 7)
    features = torch.as_tensor(feats, dtype=torch.float32)
    return PreparedData(
        features=features,
        sentence_index=torch.as_tensor(index),
        vocab=torch.as_tensor((raw - mean) / std),
        normaliser=normaliser,
        text_mean=mean,
        text_std=std,
        text_encoder_id=encoder.id,
        vocabulary=vocabulary,
        weights=sequence_weights(ds.meta, cfg.train.oversample),
        path_mask=(
            condition_mask(ds.meta, *cfg.train.path_only, flag="path_only")
            if cfg.train.path_only
            else None
        ),
    )


def sample_timesteps(b: int, num_train_steps: int, g, high_noise=(0.0, 0.9)) -> torch.Tensor:
    """(b,) training timesteps: uniform, except a share drawn from the top of the schedule.

    ``high_noise = (share, start)``: each timestep is, with probability ``share``, uniform in
    ``[ceil(start * T), T)`` instead of ``[0, T)``. Share 0 draws one ``randint`` only.

    Why: a model of long sequences reads its coarse structure off x_t already at high noise (an
    orbit's direction is readable from x_t at t / T = 0.95 on 300 frames; the noise averages out
    over many frames), so uniform timesteps spend little gradient on the few levels where only
    the text can say it, and sampling from pure noise then ignores the text (docs/MODEL.md,
    "Training losses and weights", high-noise share).
    """
    share, start = high_noise
    t = torch.randint(0, num_train_steps, (b,), generator=g)
    if share > 0:
        lo = min(num_train_steps - 1, math.ceil(start * num_train_steps))
        high = torch.randint(lo, num_train_steps, (b,), generator=g)
        t = torch.where(torch.rand(b, generator=g) < share, high, t)
    return t


def pose_frames(frames: int) -> int:
    """K = max(1, frames // 20): the frames of a shot's start pose that
    :func:`start_frame_weights` weighs up, and the frames' worth of extra weight that
    :func:`end_frame_weights` gives each end pose (per unit of weight)."""
    return max(1, frames // 20)


def start_frame_weights(frames: int, start_weight: float) -> torch.Tensor | None:
    """(frames,) loss weight per frame: ``1 + start_weight * max(0, 1 - f / K)`` over the
    first K = max(1, frames // 20) frames, 1 elsewhere, scaled to mean 1 (None when the weight
    is 0: every frame alike).

    Why: a prompt names the start framing (scale, view, angle) of one frame, frame 0, and the
    end framing of every frame of the held padding after the move. A fast 300-frame push-in
    holds its end for about 200 frames, so a uniform loss weighs the end pose some 200 times
    more than the start, and push-ins start too far away (docs/MODEL.md, "Training losses and
    weights", start weight).
    """
    if start_weight == 0:
        return None
    k = pose_frames(frames)
    f = torch.arange(frames, dtype=torch.float32)
    w = 1.0 + start_weight * torch.clamp(1.0 - f / k, min=0.0)
    return w / w.mean()


def end_frame_weights(
    hold: torch.Tensor, end_weight: float, frame_weights: torch.Tensor | None = None
) -> torch.Tensor:
    """(B, T) loss weight per frame with the held end of each shot weighted up.

    ``hold`` (B, T) is the clean sequences' hold channel (-1 from the frame the camera arrives).
    Each shot's n held frames get ``end_weight * K / n`` more, K = :func:`pose_frames` (T), the
    start weights' window, so every shot's end pose gains the same total weight
    (``end_weight`` times K frames' worth) however long it holds; the result (times
    ``frame_weights`` (T,), the start weights, if given) is scaled to mean 1.

    Why: a prompt names the end framing of the held padding, so a uniform loss weighs a fast
    move's end pose about six times more than a slow move's (held-out 60-frame push-ins hold a
    median 43 frames when fast, 7 when slow: ``real_long_to_close_push_ins`` in
    experiments/results/end_pose.json; experiments/, at 179469c). docs/MODEL.md, "Training
    losses and weights", end weight, has what the weight gains.
    """
    held = (hold < 0).to(torch.float32)  # (B, T)
    k = pose_frames(hold.shape[1])
    n = held.sum(1, keepdim=True).clamp_min(1.0)
    w = 1.0 + end_weight * k * held / n
    if frame_weights is not None:
        w = w * frame_weights.to(w.dtype)[None, :]
    return w / w.mean()


#: log-distance bounds (character heights) of a decoded prediction in :func:`path_loss`: a
#: noisy x0 estimate may say any log d, and exp of it must stay finite.
_PATH_LOG_D = (math.log(0.02), math.log(20.0))


def _positions(z: torch.Tensor, normaliser: Normaliser) -> torch.Tensor:
    """(B, T, 3) camera positions in the character's local frame of standardised features z
    (log d clamped to :data:`_PATH_LOG_D` first)."""
    lo, hi = ((v - normaliser.mean[0]) / normaliser.std[0] for v in _PATH_LOG_D)
    z = torch.cat([z[..., :1].clamp(lo, hi), z[..., 1:N_FEATURES]], dim=-1)
    return normaliser.decode(z)[..., :3]


def path_loss(
    pred_x0: torch.Tensor,
    x0: torch.Tensor,
    normaliser: Normaliser,
    strides,
    mask: torch.Tensor | None = None,
) -> torch.Tensor:
    """Scale-free error of the camera path's shape in the character's own space.

    For each stride k: ``|(p_hat[n + k] - p_hat[n]) - (p[n + k] - p[n])|^2 / d[n]^2``, with p the
    camera position decoded from the features and d = |p| the true distance, weighted 1 / k and
    summed over the frames like the smoothness term. Why: the network denoises
    (log d, direction), where a pan (the camera sliding along a straight line in the
    character's frame, x and y fixed) is a curve that log d and the direction must trace
    together; a sample whose direction leads its distance drifts sideways and reads as an orbit.
    Here a pan's sideways drift is an error of its own, relative to the shot's distance, at
    every shot scale. ``mask`` (B,) of 1 / 0 keeps the term of the sequences it marks (the
    batch mean counts the others as 0; None = every sequence).
    """
    p_hat = _positions(pred_x0, normaliser)
    p = _positions(x0, normaliser)
    d = p.norm(dim=-1, keepdim=True).clamp_min(1e-3)
    loss = pred_x0.new_zeros(())
    for k in strides:
        if k >= x0.shape[1]:
            continue
        err = (p_hat[:, k:] - p_hat[:, :-k]) - (p[:, k:] - p[:, :-k])
        term = (err / d[:, :-k]).pow(2).sum(-1)  # (B, T - k)
        if mask is not None:
            term = term * mask.to(term.dtype)[:, None]
        loss = loss + term.mean() / k * x0.shape[1] / 10.0
    return loss


def diffusion_loss(
    model,
    x0,
    cond,
    schedule: NoiseSchedule,
    prediction: str,
    g,
    smooth_weight,
    strides=(1,),
    high_noise=(0.0, 0.9),
    frame_weights: torch.Tensor | None = None,
    path_weight: float = 0.0,
    normaliser: Normaliser | None = None,
    path_mask: torch.Tensor | None = None,
):
    """The paper's simple loss in the chosen parameterisation, plus a smoothness term.

    ``|| target - f(x_t, t, c) ||^2`` and ``smooth_weight * || diff(x0_hat) - diff(x0) ||^2``
    over time (first differences of the predicted clean sequence), which removes the
    frame-to-frame jitter an MSE on frames alone leaves in close-ups. Each further stride k
    of ``strides`` adds the same term on differences ``x[n + k] - x[n]`` with weight
    ``smooth_weight / k``: a slow drift of the static padding is small per frame but large
    over k frames. Timesteps come from :func:`sample_timesteps` (``high_noise``).
    ``frame_weights`` (T,) or (B, T) weighs the frames of the first term
    (:func:`start_frame_weights`, :func:`end_frame_weights`; None: uniform).

    ``path_weight`` > 0 adds that weight times :func:`path_loss` (at ``strides``) of the
    predicted clean sequence, decoded with ``normaliser``; 0 = off.
    ``path_mask`` (B,) restricts it to the sequences it marks (None: all of them).
    """
    if path_weight > 0 and normaliser is None:
        raise ValueError("path_weight > 0 needs the normaliser to decode positions")
    b = x0.shape[0]
    t = sample_timesteps(b, schedule.num_train_steps, g, high_noise)
    noise = torch.randn(x0.shape, generator=g)
    x_t = schedule.q_sample(x0, t, noise)
    out = model(x_t, t, cond)
    target = training_target(x0, noise, t, schedule, prediction)
    if frame_weights is None:
        loss = F.mse_loss(out, target)
    else:
        w = frame_weights.to(out.device, out.dtype)
        w = w[None, :, None] if w.dim() == 1 else w[..., None]
        loss = ((out - target).pow(2) * w).mean()
    if smooth_weight > 0 or path_weight > 0:
        pred_x0 = model_predictions(out, x_t, t, schedule, prediction).pred_x0
    if smooth_weight > 0:
        err = pred_x0 - x0
        for k in strides:
            if k >= x0.shape[1]:
                continue
            dv = err[:, k:] - err[:, :-k]  # = diff_k(x0_hat) - diff_k(x0)
            loss = loss + smooth_weight / k * dv.pow(2).mean() * x0.shape[1] / 10.0
    if path_weight > 0:
        loss = loss + path_weight * path_loss(
            pred_x0.float(), x0.float(), normaliser, strides, path_mask
        )
    return loss


def lr_at(step: int, cfg) -> float:
    """Linear warmup, then linear decay to zero at ``cfg.steps``."""
    if cfg.warmup > 0 and step < cfg.warmup:
        return cfg.lr * (step + 1) / cfg.warmup
    return cfg.lr * max(0.0, 1.0 - (step - cfg.warmup) / max(1, cfg.steps - cfg.warmup))


def training_device(device: str | None = None) -> torch.device:
    """The device this process trains on: ``device`` ("cpu", "cuda", "cuda:K"; under torchrun
    "cuda" means this process's ``cuda:LOCAL_RANK``), or, when None, the local GPU if there is
    one, else the CPU. An unusable name is an :class:`InputError`."""
    local = f"cuda:{int(os.environ.get('LOCAL_RANK', 0))}"
    if device is None:
        return torch.device(local if torch.cuda.is_available() else "cpu")
    try:
        dev = torch.device(local if device == "cuda" else device)
    except (RuntimeError, TypeError):
        raise InputError(f"device {device!r}: not a device name (cpu, cuda, cuda:K)") from None
    if dev.type not in ("cpu", "cuda"):
        raise InputError(f"device {device!r}: training runs on cpu or cuda")
    if dev.type == "cuda" and not (
        torch.cuda.is_available() and (dev.index or 0) < torch.cuda.device_count()
    ):
        raise InputError(f"device {device!r}: no such CUDA device on this machine")
    return dev


def start_distributed(device: torch.device) -> tuple[int, int]:
    """(rank, world size): joins the process group when started by ``torchrun``
    (``WORLD_SIZE`` > 1; NCCL on CUDA, gloo on the CPU), else (0, 1)."""
    if not (dist.is_available() and int(os.environ.get("WORLD_SIZE", "1")) > 1):
        return 0, 1
    if not dist.is_initialized():
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    return dist.get_rank(), dist.get_world_size()


def barrier() -> None:
    """Wait for every process of a torchrun group (nothing when not distributed)."""
    if dist.is_available() and dist.is_initialized():
        dist.barrier()


class Trainer:
    """One training run in ``out_dir``; ``resume=True`` continues from its checkpoint.

    ``init_from`` starts from another checkpoint's EMA weights (step, optimiser and schedule
    start afresh); ``device`` as :func:`training_device`. After :meth:`run`, ``stopped`` says
    whether SIGTERM / SIGINT ended it before its last step.
    """

    def __init__(
        self,
        cfg: RunConfig,
        data: PreparedData,
        out_dir: str | Path,
        resume: bool = False,
        log: Callable[[str], None] | None = None,
        init_from: str | Path | None = None,
        device: str | None = None,
    ):
        self.cfg, self.data, self.out = cfg, data, Path(out_dir)
        self.log = log or (lambda msg: None)
        self.device = training_device(device)
        self.rank, self.world = start_distributed(self.device)
        self.distributed = self.world > 1
        self.stopped = False
        torch.manual_seed(cfg.train.seed)  # parameter init only; every draw below uses self.g
        self.model = CameraDenoiser(cfg.denoiser).to(self.device)
        self.ema = EMA(self.model, cfg.train.ema_decay)
        self.opt = torch.optim.AdamW(
            self.model.parameters(),
            lr=cfg.train.lr,
            weight_decay=cfg.train.weight_decay,
            foreach=True,
        )
        self.schedule = NoiseSchedule.from_config(cfg.diffusion.schedule)
        self.frame_weights = start_frame_weights(cfg.denoiser.frames, cfg.train.start_weight)
        if cfg.train.end_weight > 0 and not cfg.denoiser.hold_channel:
            raise InputError(
                "end_weight needs the hold channel (hold_channel: true): it finds each shot's "
                "held end from it"
            )
        self.g = torch.Generator().manual_seed(cfg.train.seed * 1000 + self.rank)
        self.step = 0
        self.elapsed = 0.0
        self.batcher = TrainingBatcher(
            data.features,
            data.sentence_index,
            data.vocab,
            # every clause of a description gets a slot (the denoiser has no per-slot weights;
            # the config's max_sentences would drop the 9th sentence, or a split's second half)
            max(cfg.denoiser.max_sentences, data.sentence_index.shape[1]),
            cfg.train.augmentation,
            cfg.train.cond_drop,
            cfg.train.keyframe_prob,
            data.weights,
            data.path_mask,
        )
        ckpt_path = self.out / CHECKPOINT_NAME
        if resume and self.rank == 0:
            remove_stale_temps(self.out)
        self.init_from = None
        if resume and ckpt_path.exists():
            self._restore(ckpt_path)
        elif init_from is not None:
            self._init_weights(Path(init_from))
        elif ckpt_path.exists() and not resume:
            raise InputError(
                f"{self.out}: run folder has a checkpoint; pass --resume to continue it"
            )
        self.ddp = None
        if self.distributed:
            self.ddp = torch.nn.parallel.DistributedDataParallel(self.model)

    # -- checkpoints ---------------------------------------------------------------------------
    def _restore(self, path: Path) -> None:
        ck = load_checkpoint(path)
        if ck.config.denoiser != self.cfg.denoiser:
            raise InputError(f"{path}: checkpoint was trained with another model config")
        self._check_encoder(ck, path)
        load_weights_into(self.model, ck.model, path)
        load_weights_into(self.ema.model, ck.ema or ck.model, path)
        if ck.optimizer is not None:
            self.opt.load_state_dict(ck.optimizer)
        if ck.rng_state is not None and self.rank == 0:
            self.g.set_state(ck.rng_state)
        elif self.rank > 0:
            self.g.manual_seed(self.cfg.train.seed * 1000 + self.rank + ck.step)
        self.step = ck.step
        self.elapsed = float(ck.info.get("train_seconds", 0.0))
        self.ema.updates = int(ck.info.get("ema_updates", ck.step))
        self.init_from = ck.info.get("init_from")
        self.log(f"resumed from {path} at step {self.step}")

    def _check_encoder(self, ck, path: Path) -> None:
        """The run's text vectors must come from the encoder the checkpoint learnt them from."""
        if ck.text_encoder_id != self.data.text_encoder_id:
            raise InputError(
                f"{path}: checkpoint was trained with text encoder {ck.text_encoder_id}, this run "
                f"embeds its sentences with {self.data.text_encoder_id} (give the run the text encoder "
                "and path it had)"
            )

    def _init_weights(self, path: Path) -> None:
        """Start from another run's weights (fine-tuning): step, optimiser and schedule start afresh.

        The model shape must match; only ``keyframes_in_null`` may differ, since it changes what
        the null condition sees, not the tensors.
        """
        ck = load_checkpoint(path)
        mine = dataclasses.replace(self.cfg.denoiser, keyframes_in_null=False)
        theirs = dataclasses.replace(ck.config.denoiser, keyframes_in_null=False)
        weights = ck.ema or ck.model
        if mine.hold_channel and not theirs.hold_channel:  # grow a read-in / read-out channel
            theirs = dataclasses.replace(theirs, channels=7, hold_channel=True)
            if mine == theirs:
                weights = add_hold_channel(weights, ck.config.denoiser)
        if mine != theirs:
            raise InputError(f"{path}: the start checkpoint has another model shape")
        self._check_encoder(ck, path)
        load_weights_into(self.model, weights, path)
        load_weights_into(self.ema.model, weights, path)
        self.init_from = {"path": str(path), "step": ck.step}
        self.log(f"initialised from {path} (step {ck.step})")

    def save(self) -> Path | None:
        """Write the run's checkpoint (rank 0), never one with non-finite weights: a
        FloatingPointError leaves the last good checkpoint in place."""
        if self.rank != 0:
            return None
        for prefix, module in (("model", self.model), ("ema", self.ema.model)):
            bad = nonfinite_tensor(module.state_dict())
            if bad is not None:
                raise FloatingPointError(
                    f"weights {prefix}.{bad} are not finite at step {self.step}; not saved, "
                    f"last good checkpoint kept in {self.out}"
                )
        ck = Checkpoint(
            config=self.cfg,
            normaliser=self.data.normaliser,
            text_encoder_id=self.data.text_encoder_id,
            text_mean=torch.as_tensor(self.data.text_mean),
            text_std=torch.as_tensor(self.data.text_std),
            model=self.model.state_dict(),
            ema=self.ema.model.state_dict(),
            optimizer=self.opt.state_dict(),
            rng_state=self.g.get_state(),
            step=self.step,
            info={
                "train_seconds": round(self.elapsed, 2),
                "ema_updates": self.ema.updates,
                "world_size": self.world,
                "device": str(self.device),
                "threads": torch.get_num_threads(),
                **({"init_from": self.init_from} if self.init_from else {}),
            },
        )
        return save_checkpoint(ck, self.out / CHECKPOINT_NAME)

    def _frame_weights(self, x0: torch.Tensor) -> torch.Tensor | None:
        """The loss's frame weights for this batch: the start weights, and the end weights of
        its shots (from their hold channel) when the run has an end weight."""
        if self.cfg.train.end_weight == 0:
            return self.frame_weights
        return end_frame_weights(x0[..., -1], self.cfg.train.end_weight, self.frame_weights)

    # -- loop ----------------------------------------------------------------------------------
    def run(self, max_steps: int | None = None, progress=None) -> dict:
        """Train until ``cfg.train.steps`` (or ``max_steps`` more steps); returns the last log row."""
        tc = self.cfg.train
        self.out.mkdir(parents=True, exist_ok=True)
        end = tc.steps if max_steps is None else min(tc.steps, self.step + max_steps)
        per_rank = max(1, tc.batch_size // self.world)
        net = self.ddp or self.model
        last_ckpt = time.monotonic()
        stop = _StopRequest()  # SIGTERM / SIGINT: finish the step, checkpoint, return
        row: dict = {}
        losses: list[float] = []
        log_path = self.out / "loss.jsonl"
        while self.step < end:
            t0 = time.monotonic()
            lr = lr_at(self.step, tc)
            for group in self.opt.param_groups:
                group["lr"] = lr
            x0, cond = self.batcher.sample(per_rank, self.g)
            x0, cond = x0.to(self.device), cond.to(self.device)
            with torch.autocast(
                self.device.type, dtype=torch.bfloat16, enabled=self.device.type == "cuda"
            ):
                loss = diffusion_loss(
                    net,
                    x0,
                    cond,
                    self.schedule,
                    self.cfg.diffusion.prediction,
                    self.g,
                    tc.smooth_weight,
                    tc.smooth_strides,
                    (tc.high_noise_share, tc.high_noise_from),
                    self._frame_weights(x0),
                    tc.path_weight,
                    self.data.normaliser,
                    self._path_mask(),
                )
            if not torch.isfinite(loss):
                raise FloatingPointError(
                    f"loss is {loss.item()} at step {self.step}; last good checkpoint kept in {self.out}"
                )
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), tc.grad_clip)
            self.opt.step()
            self.ema.update(self.model)
            self.step += 1
            self.elapsed += time.monotonic() - t0
            losses.append(loss.item())
            if progress is not None:
                progress(self.step, end, losses[-1])
            if self.rank == 0 and (self.step % tc.log_every == 0 or self.step == end):
                row = {
                    "step": self.step,
                    "loss": float(np.mean(losses)),
                    "lr": lr,
                    "seconds": round(self.elapsed, 2),
                }
                losses = []
                try:
                    with open(log_path, "a") as f:
                        f.write(json.dumps(row) + "\n")
                except OSError as exc:  # a full disk: stop with the checkpoint intact
                    raise InputError(
                        f"{log_path}: could not append to the loss log ({exc.strerror}); "
                        f"the last checkpoint in {self.out} is intact"
                    ) from None
                self.log(json.dumps(row))
            if tc.sample_every and self.step % tc.sample_every == 0 and self.rank == 0:
                self.dump_samples()
            if time.monotonic() - last_ckpt > tc.checkpoint_every_s:
                self.save()
                last_ckpt = time.monotonic()
            if stop.requested:
                self.log(f"stopped by signal at step {self.step}")
                self.stopped = self.step < tc.steps
                break
        stop.restore()
        self.save()
        if self.rank == 0:
            atomic_write_text(self.out / "config.json", json.dumps(self.cfg.to_dict(), indent=2))
        return row

    def _path_mask(self) -> torch.Tensor | None:
        """(B,) where the path-shape loss applies in the batch just drawn (None: everywhere)."""
        m = self.batcher.path_weights()
        return None if m is None else m.to(self.device)

    @torch.no_grad()
    def dump_samples(self, n: int = 4) -> Path:
        """Sample a few training prompts with the EMA weights (10 DDIM steps) into samples/."""
        from cinecam.diffusion.loop import sample
        from cinecam.diffusion.samplers import make_sampler

        g = torch.Generator().manual_seed(1234)  # separate from the training stream
        _, cond = self.batcher.sample(n, g)
        cond = cond.without_keyframes()
        cond = type(cond)(
            cond.text,
            cond.text_mask,
            cond.keyframes,
            cond.keyframe_mask,
            torch.zeros_like(cond.drop),
        )
        sampler = make_sampler("ddim", self.schedule, self.cfg.diffusion.prediction)
        model = self.ema.model

        def denoise(x, t):
            return model(x, t, cond)

        shape = (n, self.cfg.denoiser.frames, self.cfg.denoiser.channels)
        x0 = sample(denoise, shape, sampler, 10, g)
        local = self.data.normaliser.decode(x0[..., :N_FEATURES]).numpy()
        out = self.out / "samples" / f"step-{self.step:07d}.npz"
        out.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(out) as tmp:
            np.savez(tmp, local=local.astype(np.float32))
        return out


def remove_stale_temps(out_dir: Path) -> list[Path]:
    """Delete temp files a killed run left in ``out_dir`` (``.<name>.tmp-*`` of atomic writes).

    A SIGKILL during a checkpoint write leaves the previous checkpoint intact and a partial temp
    file beside it; resuming removes those, so repeated kills do not fill the disk.
    """
    removed = []
    for tmp in Path(out_dir).glob(".*.tmp-*"):
        if tmp.is_file():
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed


class _StopRequest:
    """Turns SIGTERM / SIGINT into a flag the loop checks after each step (main thread only)."""

    def __init__(self):
        self.requested = False
        self._old = {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGTERM, signal.SIGINT):
                self._old[sig] = signal.signal(sig, self._handle)

    def _handle(self, signum, frame):
        self.requested = True

    def restore(self) -> None:
        for sig, handler in self._old.items():
            signal.signal(sig, handler)


def close_distributed() -> None:
    if dist.is_available() and dist.is_initialized():
        dist.destroy_process_group()


__all__ = [
    "Trainer",
    "prepare_data",
    "diffusion_loss",
    "sample_timesteps",
    "lr_at",
    "remove_stale_temps",
    "training_device",
    "start_distributed",
    "barrier",
    "close_distributed",
]
