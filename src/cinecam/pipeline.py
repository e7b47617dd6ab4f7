"""The one object users call: prompts + keyframes + steps + seed -> camera trajectories.

    from cinecam.pipeline import CameraPipeline
    pipe = CameraPipeline.from_pretrained()            # the shipped default model, offline
    shots = pipe("The camera pushes in. Low angle.", num_samples=4,
                 generator=torch.Generator().manual_seed(0))
    shots[0].save("shot.json")

A prompt is split into clauses (:func:`cinecam.text.clauses.split_clauses`); each clause is
embedded on its own and becomes one condition token (the model was trained on one sentence
per property). Keyframes are local frames (x, y, z, px, py) in character heights; they are
either a condition of the network (the paper's method) or imposed by inpainting (its ablation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from cinecam.data.motion import motion_length
from cinecam.data.representation import N_FEATURES, Normaliser
from cinecam.diffusion.guidance import (
    FULL_INTERVAL,
    NO_START,
    check_guidance_anchor,
    check_guidance_interval,
    check_guidance_start,
    make_guided_denoiser,
)
from cinecam.diffusion.loop import sample
from cinecam.diffusion.projection import (
    default_window,
    end_projection,
    project_denoiser,
    project_ends,
)
from cinecam.diffusion.samplers import make_sampler
from cinecam.diffusion.schedules import NoiseSchedule
from cinecam.errors import InputError
from cinecam.model.checkpoint import load_checkpoint, load_weights_into
from cinecam.model.conditioning import Conditioning
from cinecam.model.config import RunConfig
from cinecam.model.denoiser import CameraDenoiser
from cinecam.model.prompt import PromptEmbedder
from cinecam.model.seams import check_seam_filter, default_seam_filter, filter_seams

ASSETS = Path(__file__).parent / "assets" / "models"
#: Shipped models by name; the first is the default.
SHIPPED_MODELS = {"cinecam-60": "cinecam-60.safetensors", "cinecam-300": "cinecam-300.safetensors"}
#: The default is the model that follows prompts best on the project's evaluator (see the model
#: cards in assets/models): the 60-frame model, whose 6 fps frames are retimed to the requested
#: fps (30 by default: 300 frames for a 10 s shot).
DEFAULT_MODEL = "cinecam-60"
KEYFRAME_MODES = ("condition", "inpaint")
#: DPM-Solver++(2M) steps of every sampling entry point unless told otherwise: 20, where the
#: shot-scale accuracy stops rising (10 / 20 / 50 steps on 2,000 held-out descriptions:
#: scale start 87.6 / 89.8 / 90.1% for cinecam-60; ``benchmarks/bench_attribute_steps.py``,
#: ``benchmarks/results/attribute_steps.json``), at about twice the time of 10.
DEFAULT_STEPS = 20

#: Clause tokens a prompt may fill at generation. The denoiser has no per-slot weights, and
#: training already packs a description's every sentence (up to 9 in the paper-size data), so
#: the config's ``max_sentences`` (8) would silently drop the last clause of a long prompt.
MIN_CLAUSE_SLOTS = 12


def _clause_slots(denoiser_cfg) -> int:
    return max(denoiser_cfg.max_sentences, MIN_CLAUSE_SLOTS)


MAX_PROMPT_CHARS = 2000


def resolve_model_path(name_or_path: str | Path | None) -> Path:
    """A shipped model name, a run folder (its checkpoint) or a checkpoint file -> a file path."""
    if name_or_path is None or str(name_or_path) in ("", "default"):
        name_or_path = DEFAULT_MODEL
    if str(name_or_path) in SHIPPED_MODELS:
        path = ASSETS / SHIPPED_MODELS[str(name_or_path)]
        if not path.is_file():
            raise InputError(f"shipped model {name_or_path} is not installed ({path} missing)")
        return path
    path = Path(name_or_path)
    if path.is_dir():
        path = path / "checkpoint.safetensors"
    if not path.is_file():
        known = ", ".join(SHIPPED_MODELS)
        raise InputError(
            f"model {name_or_path}: no such shipped model ({known}), run folder or file"
        )
    return path


def check_keyframe(kf, name: str) -> np.ndarray:
    """Validate one local keyframe (x, y, z, px, py); returns float64 (5,)."""
    try:
        arr = np.asarray(kf, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected 5 numbers x,y,z,px,py, got {kf!r:.40}") from None
    if arr.shape != (5,):
        raise InputError(f"{name}: expected 5 numbers x,y,z,px,py, got {arr.size}")
    for v, field in zip(arr, ("x", "y", "z", "px", "py")):
        if not math.isfinite(v):
            raise InputError(f"{name}: {field} is {v}, expected a finite number")
    for v, field in zip(arr[3:], ("px", "py")):
        if not -1.0 <= v <= 1.0:
            raise InputError(f"{name}: screen {field[1]} {v:g} is outside [-1, 1]")
    d = float(np.linalg.norm(arr[:3]))
    if not 0.05 <= d <= 10.0:
        raise InputError(
            f"{name}: camera distance {d:.3g} h is outside [0.05, 10] character heights"
        )
    return arr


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


@dataclass
class GenerationResult:
    """Raw output of one call: local frames (N, T, 5) and per-sample motion length."""

    local: np.ndarray
    motion_length: np.ndarray


class CameraPipeline:
    """A loaded camera diffusion model with its text encoder, ready to sample."""

    def __init__(
        self,
        model: CameraDenoiser,
        config: RunConfig,
        normaliser: Normaliser,
        embedder: PromptEmbedder | None,
        source: str = "",
        info: dict | None = None,
    ):
        self.model = model.eval()
        self.config = config
        self.normaliser = normaliser
        self.embedder = embedder
        self.schedule = NoiseSchedule.from_config(config.diffusion.schedule)
        self.source = source
        self.info = info or {}

    @property
    def frames(self) -> int:
        return self.config.denoiser.frames

    @property
    def model_fps(self) -> float:
        """Frame rate of the model's frames: the data's 30 fps resampled to ``frames`` over
        10 s (300 frames: 30 fps; 60 frames: 6 fps), unless the checkpoint records one."""
        return float(self.info.get("fps") or 30.0 * self.frames / 300.0)

    def seam_filter_frames(self, seam_filter: float | None = None) -> float:
        """The seam filter's time scale in model frames: as given (checked), else the
        model's default (:func:`cinecam.model.seams.default_seam_filter`)."""
        cfg = self.config.denoiser
        if seam_filter is None:
            return default_seam_filter(cfg.patch)
        return check_seam_filter(seam_filter, cfg.frames)

    def output_frames(self, fps: float = 30.0) -> int:
        """Frames of a full-length shot at ``fps`` (the model's duration times ``fps``)."""
        return max(2, int(round(self.frames * float(fps) / self.model_fps)))

    @property
    def device(self) -> torch.device:
        return next(self.model.parameters()).device

    @property
    def default_guidance(self) -> float:
        """The guidance scale recorded with the model (chosen by its evaluation), else 2."""
        return float(self.info.get("default_guidance", 2.0))

    @property
    def default_guidance_interval(self) -> tuple[float, float]:
        """The noise levels t / T at which guidance applies, recorded with the model (chosen by
        ``benchmarks/bench_guidance_interval.py``), else every level (plain guidance)."""
        value = self.info.get("default_guidance_interval", FULL_INTERVAL)
        return check_guidance_interval(value, f"model {Path(self.source).name}: guidance interval")

    @property
    def default_guidance_start(self) -> tuple[float, float]:
        """The start ramp of the guidance scale (fraction of the frames, scale at frame 0),
        recorded with the model (chosen by ``benchmarks/bench_guidance_interval.py``), else none."""
        value = self.info.get("default_guidance_start", NO_START)
        return check_guidance_start(value, f"model {Path(self.source).name}: guidance start")

    @property
    def default_guidance_anchor(self) -> str:
        """What the guidance extrapolates from (:data:`cinecam.diffusion.guidance.
        GUIDANCE_ANCHORS`), recorded with the model, else ``none`` (the null condition)."""
        value = self.info.get("default_guidance_anchor", "none")
        return check_guidance_anchor(value, f"model {Path(self.source).name}: guidance anchor")

    @property
    def accepts_images(self) -> bool:
        """Whether the model's text space is CLIP's, shared with CLIP image embeddings."""
        return self.embedder is not None and self.embedder.encoder.id.startswith("clip")

    def from_reference_images(self, images: list, prompt: str | None = None, **kwargs) -> list:
        """Example-based generation (paper §5.3.2): condition on the mean CLIP image embedding
        of reference frames (plus the clauses of ``prompt``, if given)."""
        if not self.accepts_images:
            raise InputError(
                f"model {Path(self.source).name} uses text encoder {self.embedder.encoder.id}, "
                "which has no image tower; reference images need a model trained with --text-encoder clip"
            )
        from cinecam.text.clip import get_image_encoder

        enc = get_image_encoder(getattr(self.embedder.encoder, "source", None))
        if enc.id != self.embedder.encoder.id:
            raise InputError(
                f"image encoder {enc.id} is not the model's text encoder {self.embedder.encoder.id}"
            )
        image = torch.as_tensor(enc.encode_reference(images), dtype=torch.float32)  # (E,)
        tokens = [self.embedder.standardise(image)[None]]  # (1, E)
        if prompt:
            tokens.append(self.embedder.embed(self.prompt_clauses(prompt)))
        emb = torch.cat(tokens)[: self.clause_slots]  # (n, E)
        return self(prompt or "reference images", text_embeddings=emb, **kwargs)

    @classmethod
    def from_pretrained(
        cls,
        name_or_path: str | Path | None = None,
        text_encoder=None,
        text_encoder_path: str | None = None,
        device: str = "cpu",
        cache=None,
    ) -> CameraPipeline:
        """Load a shipped model name ("cinecam-300", "cinecam-60"), a run folder or a file.

        The checkpoint records its text encoder id; the matching encoder is loaded (MiniLM
        offline; CLIP from ``text_encoder_path`` or the hub) unless ``text_encoder`` is given.
        """
        path = resolve_model_path(name_or_path)
        ck = load_checkpoint(path)
        model = CameraDenoiser(ck.config.denoiser)
        load_weights_into(model, ck.ema or ck.model, path)
        model.to(device)
        if text_encoder is None:
            name = ck.text_encoder_id.split(":", 1)[0]
            if name == "clip":  # the recorded id names the weights unless a folder is given
                from cinecam.text import get_encoder

                spec = ck.text_encoder_id if text_encoder_path is None else name
                text_encoder = get_encoder(spec, path=text_encoder_path)
            else:  # loaded on the first prompt the embedding cache has not seen
                from cinecam.text import available_encoders

                if name not in available_encoders():
                    raise InputError(
                        f"{path}: model needs text encoder {ck.text_encoder_id!r}, which is not "
                        f"available (known: {', '.join(available_encoders())})"
                    )
                text_encoder = LazyEncoder(name, ck.text_encoder_id, int(ck.text_mean.numel()))
        if text_encoder.id != ck.text_encoder_id:
            raise InputError(
                f"{path}: model was trained with text encoder {ck.text_encoder_id}, got {text_encoder.id}"
            )
        embedder = PromptEmbedder(
            text_encoder,
            ck.text_mean.numpy(),
            ck.text_std.numpy(),
            _clause_slots(ck.config.denoiser),
            cache=cache,
        )
        info = dict(ck.info, step=ck.step)
        return cls(model, ck.config, ck.normaliser, embedder, source=str(path), info=info)

    @property
    def clause_slots(self) -> int:
        """Clause tokens per prompt: longer prompts keep their first ``clause_slots`` clauses."""
        return _clause_slots(self.config.denoiser)

    # -- conditioning ----------------------------------------------------------------------
    def prompt_clauses(self, prompt: str | list[str]) -> list[str]:
        from cinecam.text.clauses import condition_clauses, split_clauses

        if isinstance(prompt, (list, tuple)):
            clauses = [str(c) for c in prompt]
        else:
            if not isinstance(prompt, str):
                raise InputError(f"prompt must be text, got {type(prompt).__name__}")
            if len(prompt) > MAX_PROMPT_CHARS:
                raise InputError(
                    f"prompt is {len(prompt)} characters; the limit is {MAX_PROMPT_CHARS}"
                )
            clauses = split_clauses(prompt)
        clauses = [c.strip() for c in clauses if c and c.strip()]
        # training sentences end with a full stop; give clauses the same punctuation
        clauses = [c if c[-1] in ".!?" else c + "." for c in clauses]
        if not clauses:
            raise InputError("prompt is empty: describe the shot, e.g. 'The camera pushes in.'")
        return condition_clauses(clauses, self.config.text_clauses)

    def conditioning(
        self,
        prompts: list,
        start_keyframes=None,
        end_keyframes=None,
        text_tokens: tuple[torch.Tensor, torch.Tensor] | None = None,
        anchors: bool = True,
    ) -> Conditioning:
        """Conditioning for B prompts; keyframes are (B, 5) local arrays or None.

        ``text_tokens`` (text, mask), when given, embed the prompts' condition clauses, each
        prompt given as that list of clauses, already cut (or None).
        ``anchors``: record each clause's role for anchored guidance
        (:meth:`Conditioning.anchored`); False when the tokens are not the prompts' clauses
        (a reference image's embedding). Prompts given as None have no roles."""
        anchors = anchors and all(p is not None for p in prompts)
        if text_tokens is None:
            clauses = [self.prompt_clauses(p) for p in prompts]
            text, mask = self.embedder.tokens(clauses)
        else:  # the clauses the tokens embed: read as given, not cut again
            clauses = [[p] if isinstance(p, str) else list(p) for p in prompts] if anchors else []
            text, mask = text_tokens
        b = text.shape[0]
        roles = None
        if anchors:
            from cinecam.text.clauses import CLAUSE_ROLES, clause_role

            roles = torch.zeros(mask.shape, dtype=torch.long)
            for i, row in enumerate(clauses):
                codes = [CLAUSE_ROLES.index(clause_role(c)) for c in row][: mask.shape[1]]
                if len(codes) == int(mask[i].sum()):  # else the tokens are not these clauses
                    roles[i, : len(codes)] = torch.tensor(codes, dtype=torch.long)
        kfs = torch.zeros(b, 2, self.config.denoiser.channels)
        kf_mask = torch.zeros(b, 2, dtype=torch.bool)
        for j, kf in enumerate((start_keyframes, end_keyframes)):
            if kf is not None:
                arr = np.asarray(kf, dtype=np.float64).reshape(b, 5)
                z = torch.as_tensor(self.normaliser.encode(arr), dtype=torch.float32)
                kfs[:, j, :N_FEATURES] = z  # a hold channel's keyframe value stays 0
                kf_mask[:, j] = True
        return Conditioning(text, mask, kfs, kf_mask, torch.zeros(b, dtype=torch.bool), roles)

    # -- sampling --------------------------------------------------------------------------
    @torch.no_grad()
    def sample_local(
        self,
        cond: Conditioning,
        steps: int | None = None,
        sampler: str = "dpmpp",
        guidance: float = 2.0,
        keyframe_mode: str = "condition",
        generator: torch.Generator | None = None,
        snap_keyframes: bool = True,
        keyframe_projection: int | None = None,
        seam_filter: float | None = None,
        guidance_interval: tuple[float, float] | None = None,
        guidance_start: tuple[float, float] | None = None,
        guidance_anchor: str | None = None,
    ) -> GenerationResult:
        """Sample one sequence per row of ``cond``: local frames (B, T, 5).

        With keyframes as a condition the network lands within a few hundredths of them;
        ``snap_keyframes`` then removes that residual exactly, fading the correction out over
        the first / last ``T // 20`` frames (:func:`snap_to_keyframes`). ``False`` with
        ``keyframe_projection=0`` returns the network's own output (what the paper's KF dist
        measures).
        ``keyframe_projection`` (frames, condition mode only) also moves the network's x0
        estimate onto the keyframes at every step, the offset fading out over that many frames
        (:mod:`cinecam.diffusion.projection`), so the rest of the move is denoised around the
        keyframes rather than kinked at the end. ``None`` takes ``T // 5`` frames (12 at 60:
        measured best of 6 / 12 / 20 on near- and far-to-style KF dist); 0 turns it off.
        ``seam_filter`` (frames) is the time scale of the minimum-jerk correction of the
        sampled features that removes the steps between the denoiser's patches
        (:mod:`cinecam.model.seams`; ends held, so keyframes are untouched). ``None`` takes
        ``patch / 5``; 0 turns it off. With the hold channel the pose is held from the frame
        the network marks (:func:`hold_padding`), unless an end keyframe cannot be faded into
        from there (:func:`held_from`): then the move, and the seam filter, run to the last frame,
        except for a shot held from (nearly) its first frame, which is held at its mid-shot pose
        and eased out of and into its keyframes (:func:`still_onto_keyframes`).
        ``guidance_interval`` (lo, hi): the noise levels t / T at which ``guidance`` applies;
        elsewhere the conditional prediction alone (:mod:`cinecam.diffusion.guidance`). ``None``
        takes the model's (:attr:`default_guidance_interval`); (0, 1) is plain guidance.
        ``guidance_start`` (fraction, w0): over the first ``fraction`` of the frames the scale
        rises from ``w0`` at frame 0 to ``guidance`` (:func:`cinecam.diffusion.guidance.
        frame_guidance_scale`). ``None`` takes the model's (:attr:`default_guidance_start`);
        (0, 1) is off.
        ``guidance_anchor``: ``none`` extrapolates from the null condition; ``movement`` /
        ``end`` from each row's movement / end-framing clauses alone (:meth:`Conditioning.
        anchored`; rows without one: the null condition). ``None`` takes the model's
        (:attr:`default_guidance_anchor`).
        """
        if keyframe_mode not in KEYFRAME_MODES:
            raise InputError(
                f"unknown keyframe mode {keyframe_mode!r}; use {' or '.join(KEYFRAME_MODES)}"
            )
        steps = DEFAULT_STEPS if steps is None else steps
        if not (isinstance(steps, int) and 1 <= steps <= self.schedule.num_train_steps):
            raise InputError(
                f"steps must be an integer in [1, {self.schedule.num_train_steps}], got {steps}"
            )
        if not math.isfinite(guidance) or guidance < 0:
            raise InputError(f"guidance must be a finite number >= 0, got {guidance}")
        if guidance_interval is None:
            guidance_interval = self.default_guidance_interval
        guidance_interval = check_guidance_interval(guidance_interval)
        if guidance_start is None:
            guidance_start = self.default_guidance_start
        guidance_start = check_guidance_start(guidance_start)
        if guidance_anchor is None:
            guidance_anchor = self.default_guidance_anchor
        guidance_anchor = check_guidance_anchor(guidance_anchor)
        cfg = self.config.denoiser
        seam_filter = self.seam_filter_frames(seam_filter)
        b = cond.batch_size
        generator = generator or torch.Generator().manual_seed(0)
        known_x0 = known_mask = None
        if keyframe_mode == "inpaint" and cond.keyframe_mask.any():
            known_x0 = torch.zeros(b, cfg.frames, cfg.channels)
            known_mask = torch.zeros(b, cfg.frames, dtype=torch.bool)
            known_x0[:, 0], known_x0[:, -1] = cond.keyframes[:, 0], cond.keyframes[:, 1]
            known_mask[:, 0], known_mask[:, -1] = cond.keyframe_mask[:, 0], cond.keyframe_mask[:, 1]
            cond = cond.without_keyframes()
        dev = self.device
        cond = cond.to(dev)
        denoise = make_guided_denoiser(
            lambda x, t, c: self.model(x, t, c),
            cond,
            cond.null() if guidance_anchor == "none" else cond.anchored(guidance_anchor),
            float(guidance),
            concat_fn=lambda a, c: Conditioning.cat([a, c]),
            interval=guidance_interval,
            num_train_steps=self.schedule.num_train_steps,
            start=guidance_start,
        )
        prediction = self.config.diffusion.prediction
        if keyframe_projection is None:
            keyframe_projection = default_window(cfg.frames)
        if not (
            isinstance(keyframe_projection, int)
            and not isinstance(keyframe_projection, bool)
            and 0 <= keyframe_projection < cfg.frames
        ):
            raise InputError(
                f"keyframe projection must be a whole number of frames in [0, "
                f"{cfg.frames - 1}] (0 = off), got {keyframe_projection}"
            )
        if keyframe_projection > 0 and known_mask is None and cond.keyframe_mask.any():
            project = end_projection(
                cond.keyframes, cond.keyframe_mask, keyframe_projection, N_FEATURES
            )
            denoise = project_denoiser(denoise, project, self.schedule, prediction)
        smp = make_sampler(sampler, self.schedule, prediction)
        x0 = sample(
            denoise,
            (b, cfg.frames, cfg.channels),
            smp,
            steps,
            generator,
            known_x0=None if known_x0 is None else known_x0.to(dev),
            known_mask=None if known_mask is None else known_mask.to(dev),
            schedule=self.schedule,
            device=dev,
        )
        x0 = x0.double().cpu()
        kf_mask = cond.keyframe_mask.cpu().numpy()  # (B, 2)
        kf_local = self.normaliser.decode(cond.keyframes.double().cpu()[..., :N_FEATURES]).numpy()
        if known_mask is not None:
            kf_mask = known_mask[:, [0, -1]].numpy()
            kf_local = self.normaliser.decode(known_x0[:, [0, -1], :N_FEATURES].double()).numpy()
        pinned = known_mask is not None or snap_keyframes  # else: the network's raw output
        held = still = None
        if cfg.hold_channel:  # the network's own end of motion, where the keyframes allow one
            held = hold_start(x0[..., -1].numpy())
            if pinned:
                # a still shot: held before an end keyframe leaves room to fade into it
                last = cfg.frames - 1
                still = (held < last) & (held_from(held, kf_mask, cfg.frames) >= last)
                # the arrival test wants the projection to have met the end keyframe
                raw = None
                if known_mask is None and keyframe_projection > 0:
                    raw = self.normaliser.decode(x0[..., :N_FEATURES]).numpy()
                held = held_from(held, kf_mask, cfg.frames, local=raw, kf_local=kf_local)
        x0 = filter_seams(x0, seam_filter, N_FEATURES, held)
        local = self.normaliser.decode(x0[..., :N_FEATURES]).numpy()  # (B, T, 5)
        local[..., 3:5] = np.clip(local[..., 3:5], -1.0, 1.0)
        if known_mask is not None:  # inpainted frames are exact in local units too
            for j, n in enumerate((0, -1)):
                local[kf_mask[:, j], n] = kf_local[kf_mask[:, j], j]
        elif snap_keyframes and kf_mask.any():
            local = snap_to_keyframes(local, kf_local, kf_mask)
        if cfg.hold_channel:  # hold the pose exactly from there
            local = hold_padding(local, held, kf_local, kf_mask if pinned else None)
            if still is not None and still.any():
                local[still] = still_onto_keyframes(local[still], kf_local[still], kf_mask[still])
        return GenerationResult(local, motion_length(local))

    def __call__(
        self,
        prompt: str | list[str],
        num_samples: int = 1,
        steps: int | None = None,
        sampler: str = "dpmpp",
        guidance: float = 2.0,
        start_keyframe=None,
        end_keyframe=None,
        keyframe_mode: str = "condition",
        generator: torch.Generator | None = None,
        frames: int | None = None,
        fps: float = 30.0,
        character_height: float = 1.8,
        track=None,
        seed: int | None = None,
        text_embeddings: torch.Tensor | None = None,
        trim: bool = False,
        keyframe_projection: int | None = None,
        seam_filter: float | None = None,
        guidance_interval: tuple[float, float] | None = None,
        guidance_start: tuple[float, float] | None = None,
        guidance_anchor: str | None = None,
    ) -> list:
        """Generate ``num_samples`` trajectories for one prompt (see the module docstring).

        ``frames`` (default: the model's length) shorter than the model keeps the motion and
        its hold when they fit, and otherwise retimes the motion to fit (reported in
        ``Trajectory.extra['retimed']``); longer is refused (chain shots with ``sequence``).
        ``trim`` cuts each sample at the end of its detected motion (``motion_length``), so a
        "fast" move gives a short shot; the dropped frame count is in ``extra['trimmed']``.
        A shot that never moves keeps its frames. ``keyframe_projection`` is the window, in the
        model's frames, over which keyframes are imposed during sampling (:meth:`sample_local`;
        None = T // 5, 0 = off); ``seam_filter`` the time scale, in the model's frames, of the
        correction of the patch seams (None = patch / 5, 0 = off); ``guidance_interval`` the
        noise levels at which ``guidance`` applies, ``guidance_start`` its ramp over the first
        frames and ``guidance_anchor`` what it extrapolates from (None = the model's,
        :meth:`sample_local`).
        """
        from cinecam.data.trajectory import Trajectory

        if not isinstance(num_samples, int) or not 1 <= num_samples <= 1024:
            raise InputError(f"num_samples must be in [1, 1024], got {num_samples}")
        steps = DEFAULT_STEPS if steps is None else steps
        from cinecam.geometry.character import positive_number

        positive_number(fps, "fps")  # checked before sampling, not after
        if fps > 1000:
            raise InputError(f"fps {fps:g} is above 1000")
        positive_number(character_height, "character_height")
        full = self.output_frames(fps)
        frames = full if frames is None else frames
        if not isinstance(frames, int) or not 2 <= frames <= full:
            raise InputError(
                f"frames must be in [2, {full}] for this model at {fps:g} fps, got {frames}"
            )
        clauses = self.prompt_clauses(prompt)
        skf = (
            check_keyframe(start_keyframe, "start keyframe") if start_keyframe is not None else None
        )
        ekf = check_keyframe(end_keyframe, "end keyframe") if end_keyframe is not None else None
        n = num_samples
        if text_embeddings is not None:  # (k, E) standardised, e.g. a reference image
            from cinecam.model.prompt import pack_tokens

            slots = self.clause_slots
            tokens = pack_tokens(text_embeddings.repeat(n, 1), [len(text_embeddings)] * n, slots)
        else:  # the clauses are already cut for this model: embed them, do not cut them again
            tokens = self.embedder.tokens([clauses] * n)
        cond = self.conditioning(
            [clauses] * n,
            None if skf is None else np.repeat(skf[None], n, 0),
            None if ekf is None else np.repeat(ekf[None], n, 0),
            text_tokens=tokens,
            anchors=text_embeddings is None,
        )
        if guidance_interval is None:
            guidance_interval = self.default_guidance_interval
        if guidance_start is None:
            guidance_start = self.default_guidance_start
        if guidance_anchor is None:
            guidance_anchor = self.default_guidance_anchor
        res = self.sample_local(
            cond,
            steps,
            sampler,
            guidance,
            keyframe_mode,
            generator,
            keyframe_projection=keyframe_projection,
            seam_filter=seam_filter,
            guidance_interval=guidance_interval,
            guidance_start=guidance_start,
            guidance_anchor=guidance_anchor,
        )
        out = []
        t_model = self.frames
        for i in range(n):
            local, length = res.local[i], int(res.motion_length[i])
            if full != t_model:  # the model's own frame rate -> the requested one
                local = retime(local, full)
                length = min(
                    full, int(round((max(length, 1) - 1) * (full - 1) / (t_model - 1))) + 1
                )
                length = length if res.motion_length[i] > 0 else 0
            local, length, extra = fit_length(local, length, frames)
            if trim:
                local, extra = trim_padding(local, length, extra)
            traj = Trajectory(
                local=local,
                fps=fps,
                character_height=character_height,
                track=track,
                prompt=prompt if isinstance(prompt, str) else " ".join(map(str, prompt)),
                seed=seed,
                model=Path(self.source).name,
                motion_length=length,
                extra=dict(
                    extra,
                    sampler=sampler,
                    steps=steps,
                    guidance=guidance,
                    guidance_interval=list(guidance_interval),
                    guidance_start=list(guidance_start),
                    guidance_anchor=guidance_anchor,
                    keyframe_mode=keyframe_mode,
                    keyframe_projection=(
                        default_window(t_model)
                        if keyframe_projection is None
                        else keyframe_projection
                    ),
                    seam_filter=self.seam_filter_frames(seam_filter),
                    sample_index=i,
                    **({} if text_embeddings is not None else {"clauses": list(clauses)}),
                ),
            )
            out.append(traj)
        return out


def snap_to_keyframes(
    local: np.ndarray, keyframes: np.ndarray, mask: np.ndarray, window: int | None = None
) -> np.ndarray:
    """Make the first / last frames equal their keyframes, fading the offset out.

    Args:
        local: (B, T, 5) generated frames.
        keyframes: (B, 2, 5) start and end keyframes.
        mask: (B, 2) bool, which keyframes are given.
        window: frames over which each correction decays linearly to zero (default T // 20,
            at least 2).

    Returns:
        (B, T, 5) corrected frames; screen positions stay inside [-1, 1].
    """
    t = np.shape(local)[1]
    window = max(2, t // 20) if window is None else window
    out = project_ends(local, keyframes, mask, window, shape="linear")
    out[..., 3:5] = np.clip(out[..., 3:5], -1.0, 1.0)
    return out


def hold_start(flags: np.ndarray) -> np.ndarray:
    """(B,) first frame of the hold from a generated hold channel (B, T).

    The hold starts at the first frame from which the flag stays negative up to frame T - 2
    (the last frame is left out: an inpainted end keyframe pins it); T - 1 when it never does.
    """
    f = np.asarray(flags)[:, :-1] < 0.0  # (B, T-1)
    t = f.shape[1]
    # first frame n with f[n:] all True: one past the last False
    last_false = t - 1 - np.argmax(~f[:, ::-1], axis=1)
    return np.where(f.all(axis=1), 0, np.where(f[:, -1], last_false + 1, t))


END_ONLY = np.array([[False, True]])  # a keyframe mask: the end keyframe of one row


#: How far (a fraction of the end keyframe's camera distance) the pose where the network's hold
#: starts may lie from an end keyframe for the hold to be kept (:func:`held_from`)
ARRIVAL_TOLERANCE = 0.25


def held_from(
    start, kf_mask, frames: int, fade: int | None = None, local=None, kf_local=None
) -> np.ndarray:
    """(B,) the frame each row can be held from: its hold ``start``, or ``frames - 1`` (not
    held) where an end keyframe (``kf_mask[:, 1]``) cannot be faded into from there:

    - it leaves fewer than ``fade`` (default ``frames // 20``, at least 2) frames before
      ``start`` to fade the move onto it without touching the start keyframe (a static prompt
      given two different keyframes is a move through the whole shot, not a hold);
    - given the frames ``local`` (B, T, 5) and keyframes ``kf_local`` (B, 2, 5): the camera at
      ``start`` is farther from the end keyframe's than :data:`ARRIVAL_TOLERANCE` times that
      keyframe's distance (the network stopped short of it, and a fade of a few frames would be
      a lurch; not held, the move runs on to the keyframe that the sampler's projection
      already met over the shot's last fifth).

    ``kf_mask`` None: ``start`` as it is.

    Example:
        >>> held_from([0, 200], [[True, True], [True, True]], 300).tolist()
        [299, 200]
    """
    out = np.array(start, dtype=np.int64, copy=True)
    if kf_mask is None:
        return out
    fade = max(2, frames // 20) if fade is None else fade
    mask = np.asarray(kf_mask, dtype=bool)
    drop = mask[:, 1] & (out - fade < mask[:, 0].astype(np.int64))
    if local is not None:
        rows = np.arange(len(out))
        at = np.asarray(local, dtype=np.float64)[rows, np.clip(out, 0, frames - 1), :3]
        target = np.asarray(kf_local, dtype=np.float64)[:, 1, :3]
        gap = np.linalg.norm(at - target, axis=-1)
        drop |= mask[:, 1] & (gap > ARRIVAL_TOLERANCE * np.linalg.norm(target, axis=-1))
    out[drop & (out < frames - 1)] = frames - 1
    return out


def hold_padding(
    local, start, kf_local=None, kf_mask=None, fade: int | None = None, window: int | None = None
):
    """Hold each (T, 5) row of ``local`` exactly still from frame ``start`` on.

    Without an end keyframe the held pose is the one reached at ``start``. With one (row mask
    ``kf_mask[:, 1]``), the held pose is the keyframe (the data's padding equals its last
    frame): the move up to ``start`` is moved onto it, the offset fading out over the
    ``window`` frames before ``start`` (default ``T // 5``, the sampler's keyframe projection
    window, and never past frame 0) with the projection's cosine step, so nothing jumps or
    lurches. A row whose move ends fewer than ``fade`` frames (default ``T // 20``, at least 2)
    after its start keyframe is left as it is (:func:`held_from`).
    """
    out = np.array(local, dtype=np.float64, copy=True)
    b, t, _ = out.shape
    fade = max(2, t // 20) if fade is None else fade
    window = default_window(t) if window is None else window
    if window < 1:
        raise InputError(f"the hold's fade window must be >= 1 frame, got {window}")
    start = held_from(start, kf_mask, t, fade)
    for i in range(b):
        s = int(start[i])
        if s >= t - 1:
            continue
        if kf_mask is None or not kf_mask[i, 1]:
            out[i, s:] = out[i, s]
            continue
        # a cosine step over min(window, s) frames: at frame 0 the offset has faded to zero
        move = project_ends(out[i : i + 1, : s + 1], kf_local[i : i + 1], END_ONLY, min(window, s))
        out[i, : s + 1] = move[0]
        out[i, : s + 1, 3:5] = np.clip(out[i, : s + 1, 3:5], -1.0, 1.0)
        out[i, s:] = kf_local[i, 1]
    return out


def still_onto_keyframes(local, kf_local, kf_mask, window: int | None = None) -> np.ndarray:
    """(B, T, 5) still shots moved onto their keyframes: each row is held at its mid-shot pose
    and the offset to each given keyframe fades out over ``window`` frames (default ``T // 5``)
    with the sampler's projection step (cosine), so the camera eases out of the first keyframe,
    holds, and eases into the last.

    This is what the pipeline gives a shot the network holds from (nearly) its first frame when
    an end keyframe leaves no room for a hold (:func:`held_from`): a static prompt between two
    different keyframes. The network's frames there are its padding, held on one pose, and it
    leaves a contradicting start keyframe within a few frames (``bench_keyframe_jerk.py``); the
    pose it holds is the one at mid-shot, outside both projection windows.
    """
    local = np.asarray(local, dtype=np.float64)
    t = local.shape[1]
    window = default_window(t) if window is None else window
    if not 1 <= window <= t // 2:
        raise InputError(f"the still shot's fade window must be in [1, {t // 2}], got {window}")
    still = np.repeat(local[:, t // 2 : t // 2 + 1], t, axis=1)
    out = project_ends(still, kf_local, kf_mask, window)
    out[..., 3:5] = np.clip(out[..., 3:5], -1.0, 1.0)
    return out


def retime(local: np.ndarray, n_out: int) -> np.ndarray:
    """Resample (T, 5) frames to ``n_out`` frames over the same span (Catmull-Rom).

    Interpolates in the scale-aware features (log distance, direction, screen), so an orbit
    stays on its circle and a close-up keeps its relative precision; the first and last frames
    are reproduced exactly.
    """
    from cinecam.data.representation import features_to_local, local_to_features

    t = local.shape[0]
    if n_out == t:
        return np.array(local, dtype=np.float64, copy=True)
    f = local_to_features(local)  # (T, 6)
    s = np.linspace(0.0, t - 1, n_out)
    i = np.clip(np.floor(s).astype(int), 0, t - 2)
    u = (s - i)[:, None]  # (n_out, 1)
    p0, p1 = f[np.maximum(i - 1, 0)], f[i]
    p2, p3 = f[i + 1], f[np.minimum(i + 2, t - 1)]
    m1, m2 = (p2 - p0) / 2.0, (p3 - p1) / 2.0
    h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
    h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
    out = features_to_local(h00 * p1 + h10 * m1 + h01 * p2 + h11 * m2)
    out[0], out[-1] = local[0], local[-1]
    out[:, 3:5] = np.clip(out[:, 3:5], -1.0, 1.0)
    return out


def fit_length(local: np.ndarray, length: int, frames: int):
    """Cut or retime a (T, 5) generation to ``frames`` frames; returns (local, motion, extra)."""
    t = local.shape[0]
    if frames == t:
        return local, length, {}
    if length <= frames:
        return local[:frames].copy(), length, {}
    # the motion does not fit: resample it (it plays faster) and keep its last frame
    out = retime(local[:length], frames)
    return out, frames, {"retimed": {"from_frames": length, "to_frames": frames}}


def trim_padding(local: np.ndarray, length: int, extra: dict | None = None):
    """Cut (T, 5) frames after their ``length`` frames of motion; (local, extra).

    ``extra['trimmed']`` records the cut. A shot that never moves (length 0 or 1) or moves to
    its end is returned whole.
    """
    extra = dict(extra or {})
    t = local.shape[0]
    if 2 <= length < t:
        extra["trimmed"] = {"from_frames": t, "to_frames": int(length)}
        return local[:length].copy(), extra
    return local, extra


def blend_tokens(a: torch.Tensor, b: torch.Tensor, w: float) -> torch.Tensor:
    """Linear blend of two prompts' clause embeddings (the paper's latent interpolation).

    ``a`` (n, E) and ``b`` (m, E) are paired slot by slot; the shorter prompt is cycled to the
    longer one's length, so prompts of one clause each blend exactly as the paper's single
    embeddings do. Returns (max(n, m), E).
    """
    k = max(len(a), len(b))
    a = a[torch.arange(k) % len(a)]
    b = b[torch.arange(k) % len(b)]
    return torch.lerp(a, b, float(w))


def blend(pipe: CameraPipeline, prompt_a: str, prompt_b: str, weights, seed: int = 0, **kwargs):
    """One trajectory per blend weight, all from the same noise; returns [(w, Trajectory)]."""
    weights = [float(w) for w in weights]
    for w in weights:
        if not (math.isfinite(w) and 0.0 <= w <= 1.0):
            raise InputError(f"blend weight {w} is outside [0, 1]")
    ea = pipe.embedder.embed(pipe.prompt_clauses(prompt_a))
    eb = pipe.embedder.embed(pipe.prompt_clauses(prompt_b))
    out = []
    for w in weights:
        g = torch.Generator().manual_seed(seed)
        traj = pipe(
            f"{prompt_a} -> {prompt_b} @ {w:g}",
            text_embeddings=blend_tokens(ea, eb, w),
            generator=g,
            seed=seed,
            **kwargs,
        )[0]
        traj.extra["blend"] = {"a": prompt_a, "b": prompt_b, "weight": w}
        out.append((w, traj))
    return out


def as_generate_fn(
    pipe: CameraPipeline,
    steps: int | None = None,
    sampler: str = "dpmpp",
    keyframe_mode: str = "condition",
    batch_size: int = 512,
    snap_keyframes: bool = True,
    keyframe_projection: int | None = None,
    seam_filter: float | None = None,
    guidance_interval: tuple[float, float] | None = None,
    guidance_start: tuple[float, float] | None = None,
    guidance_anchor: str | None = None,
):
    """Wrap a pipeline in the evaluator's ``GenerateFn`` signature (cinecam.eval.protocols).

    ``fn(prompts (N lists of sentences), start_kf (N, 5) | None, end_kf (N, 5) | None, seed,
    guidance) -> (N, T, 5)`` local trajectories at the model's length.
    """

    def generate(prompts, start_kf, end_kf, seed, guidance):
        g = torch.Generator().manual_seed(int(seed))
        w = pipe.default_guidance if guidance is None else float(guidance)
        out = []
        for i in range(0, len(prompts), batch_size):
            sl = slice(i, i + batch_size)
            cond = pipe.conditioning(
                [list(p) for p in prompts[sl]],
                None if start_kf is None else np.asarray(start_kf)[sl],
                None if end_kf is None else np.asarray(end_kf)[sl],
            )
            res = pipe.sample_local(
                cond,
                steps,
                sampler,
                w,
                keyframe_mode,
                g,
                snap_keyframes,
                keyframe_projection,
                seam_filter,
                guidance_interval,
                guidance_start,
                guidance_anchor,
            )
            out.append(res.local)
        return np.concatenate(out, axis=0).astype(np.float32)

    return generate
