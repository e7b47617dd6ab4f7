"""The one object users call: prompts + keyframes + sampling settings + seed -> trajectories.

    from cinecam.pipeline import CameraPipeline
    pipe = CameraPipeline.from_pretrained()            # the shipped default model, offline
    shots = pipe("The camera pushes in. Low angle.", num_samples=4, seed=0)
    shots[0].save("shot.json")

A call checks its inputs, conditions the model on them, samples, finishes the sampled frames
(:mod:`cinecam.pipeline.postprocess`) and returns trajectories. A prompt is split into clauses
(:func:`cinecam.text.clauses.split_clauses`); each clause is embedded on its own and becomes one
condition token (the model was trained on one sentence per property). Keyframes are local frames
(x, y, z, px, py) in character heights; they are a condition of the network (the paper's method)
or imposed by inpainting (its ablation), as :class:`SamplingConfig` says.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from cinecam.data.motion import motion_length
from cinecam.data.representation import N_FEATURES, Normaliser
from cinecam.diffusion.guidance import make_guided_denoiser
from cinecam.diffusion.loop import sample
from cinecam.diffusion.projection import end_projection, project_denoiser
from cinecam.diffusion.samplers import make_sampler
from cinecam.diffusion.schedules import NoiseSchedule
from cinecam.errors import InputError
from cinecam.model.checkpoint import load_checkpoint, load_weights_into
from cinecam.model.conditioning import Conditioning
from cinecam.model.config import RunConfig
from cinecam.model.denoiser import CameraDenoiser
from cinecam.model.prompt import PromptEmbedder, pack_tokens
from cinecam.pipeline.inputs import (
    Shot,
    check_shot,
    check_text_embeddings,
    check_track,
    clause_slots,
    lens_over_shot,
    make_generator,
    min_fps,
    prompt_clauses,
)
from cinecam.pipeline.loading import LazyEncoder, read_card, resolve_model_path
from cinecam.pipeline.postprocess import finish_local, fit_shot
from cinecam.pipeline.sampling import SamplingConfig


@dataclass
class GenerationResult:
    """Raw output of one call: local frames (N, T, 5) and per-sample motion length."""

    local: np.ndarray
    motion_length: np.ndarray


class CameraPipeline:
    """A loaded camera diffusion model with its text encoder, ready to sample.

    ``info`` is the model card (:func:`cinecam.pipeline.loading.read_card`); its sampling
    defaults are :attr:`sampling`.
    """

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
        A bad model card is refused here, not at the first call.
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
            clause_slots(ck.config.denoiser.max_sentences),
            cache=cache,
        )
        info = dict(read_card(path, ck.info), step=ck.step)
        pipe = cls(model, ck.config, ck.normaliser, embedder, source=str(path), info=info)
        pipe.sampling  # noqa: B018 (checks the card's sampling defaults)
        return pipe

    # -- the model's numbers -----------------------------------------------------------------
    @property
    def frames(self) -> int:
        return self.config.denoiser.frames

    @property
    def model_fps(self) -> float:
        """Frame rate of the model's frames: the data's 30 fps resampled to ``frames`` over
        10 s (300 frames: 30 fps; 60 frames: 6 fps), unless the checkpoint records one."""
        return float(self.info.get("fps") or 30.0 * self.frames / 300.0)

    def output_frames(self, fps: float = 30.0) -> int:
        """Frames of a full-length shot at ``fps`` (the model's duration times ``fps``)."""
        return max(2, int(round(self.frames * float(fps) / self.model_fps)))

    @property
    def min_fps(self) -> float:
        """The lowest output frame rate: the one that gives a full-length shot 2 frames."""
        return min_fps(self.frames, self.model_fps)

    @property
    def device(self) -> torch.device:
        return next(self.model.parameters()).device

    @property
    def clause_slots(self) -> int:
        """Clause tokens per prompt: longer prompts keep their first ``clause_slots`` clauses."""
        return clause_slots(self.config.denoiser.max_sentences)

    @property
    def grammar(self) -> str:
        """The camera grammar of the model's training data, from its card's ``data``: "film"
        when the data was the film grammar (all or part of a mix), else "paper" (the shipped
        models; also a card that does not say). The prompt reader reports what it cannot make."""
        data = self.info.get("data")
        return "film" if "--grammar film" in json.dumps(data) else "paper"

    # -- sampling settings -------------------------------------------------------------------
    @property
    def sampling(self) -> SamplingConfig:
        """The model card's sampling defaults (:meth:`SamplingConfig.from_card`), read from
        :attr:`info` on every access."""
        return SamplingConfig.from_card(self.info, f"model {Path(self.source).name}")

    def resolve_sampling(
        self,
        sampling: SamplingConfig | None = None,
        steps: int | None = None,
        guidance: float | None = None,
    ) -> SamplingConfig:
        """``sampling`` (default :attr:`sampling`) with ``steps`` / ``guidance`` when given, its
        windows set for this model (:meth:`SamplingConfig.for_model`)."""
        if sampling is None:
            sampling = self.sampling
        elif not isinstance(sampling, SamplingConfig):
            raise InputError(f"sampling must be a SamplingConfig, got {type(sampling).__name__}")
        changes = {k: v for k, v in (("steps", steps), ("guidance", guidance)) if v is not None}
        cfg = self.config.denoiser
        return sampling.replace(**changes).for_model(
            cfg.frames, cfg.patch, self.schedule.num_train_steps
        )

    # -- the call ----------------------------------------------------------------------------
    def __call__(
        self,
        prompt: str | list[str],
        num_samples: int = 1,
        *,
        steps: int | None = None,
        guidance: float | None = None,
        start_keyframe=None,
        end_keyframe=None,
        frames: int | None = None,
        fps: float = 30.0,
        character_height: float = 1.8,
        track=None,
        trim: bool = False,
        seed: int | None = None,
        generator: torch.Generator | None = None,
        sampling: SamplingConfig | None = None,
        text_embeddings: torch.Tensor | None = None,
        progress=None,
        lens=None,
    ) -> list:
        """Generate ``num_samples`` trajectories for one prompt.

        Args:
            prompt: the shot description, or its clauses as a list.
            num_samples: N, an integer (Python or numpy) in [1, 1024].
            steps, guidance: override ``sampling``'s (None: keep them).
            start_keyframe, end_keyframe: local (x, y, z, px, py) of the first / last frame, or
                7 numbers with the lens (fov_deg, roll_deg): the output's lens is then held or
                eased between the pinned ones (:func:`cinecam.pipeline.inputs.lens_over_shot`;
                the shipped models do not generate the lens, and say so when the pins differ).
            frames: output length (default: the model's duration at ``fps``). Shorter keeps the
                motion and its hold when they fit, else retimes the motion to fit (recorded in
                ``extra['retimed']``); longer is refused (chain shots with ``sequence``).
            fps: output frames per second, in [:attr:`min_fps`, 1000] (a full-length shot has
                at least 2 frames); character_height: metres per local unit;
            track: the character's motion: a :class:`cinecam.geometry.character.CharacterTrack`
                (one pose, or at least the shot's frames), or a track file's path (.json, .csv,
                .bvh), read and resampled to the shot's frames at ``fps`` as ``cinecam generate
                --character-track`` does (default scale and head joint; for others, read it with
                :func:`cinecam.geometry.tracks.read_character_track`).
            trim: cut each sample at the end of its detected motion (``extra['trimmed']``); a
                shot that never moves keeps its frames.
            seed, generator: the noise: ``seed=k`` draws it from
                ``torch.Generator().manual_seed(k)`` and is recorded in the output; a
                ``generator`` (a ``torch.Generator``) is used as it is; neither is seed 0; both
                is an error.
            sampling: the sampling settings (default: the model card's, :attr:`sampling`).
            text_embeddings: (k, E) standardised condition tokens used instead of the prompt's
                (a reference image, a blend), k at most :attr:`clause_slots`, any float dtype
                (numpy arrays too); ``prompt`` is then only recorded.
            lens: (fov_deg, roll_deg) held on every frame where no keyframe pins the lens (e.g.
                a prompt's "on a 35 mm lens" or "dutch angle"); None: the default lens.
            progress: wraps the sampling loop's timesteps (``progress(iterable) -> iterable``,
                :func:`cinecam.diffusion.loop.sample`), e.g. to draw a progress bar.

        A prompt longer than :attr:`clause_slots` clauses keeps its first ones (the rest are
        listed in ``extra['dropped_clauses']``; ``extra['clauses']`` is what the model reads),
        with a :class:`cinecam.pipeline.inputs.PromptWarning`; another says when no clause has
        a word of the captions' English camera language.

        Returns:
            N :class:`cinecam.data.trajectory.Trajectory`, each recording the sampling settings
            used in ``extra``.
        """
        shot = check_shot(
            prompt, num_samples, start_keyframe, end_keyframe, frames, fps, character_height,
            self.output_frames, self.config.text_clauses, self.clause_slots, self.min_fps,
            warn=text_embeddings is None, lens=lens, grammar=self.grammar,
        )  # fmt: skip
        sampling = self.resolve_sampling(sampling, steps, guidance)
        generator, seed = make_generator(seed, generator)
        track = check_track(track, shot.frames, shot.fps)
        if text_embeddings is not None:
            text_embeddings = check_text_embeddings(
                text_embeddings, self.config.denoiser.text_dim, self.clause_slots
            )
        cond = self.condition(shot, text_embeddings)
        result = self.sample_local(cond, sampling, generator, progress=progress)
        return self.trajectories(result, shot, sampling, seed, track, trim, text_embeddings)

    # -- conditioning ------------------------------------------------------------------------
    def prompt_clauses(self, prompt: str | list[str]) -> list[str]:
        """The condition clauses of ``prompt`` for this model
        (:func:`cinecam.pipeline.inputs.prompt_clauses`)."""
        return prompt_clauses(prompt, self.config.text_clauses, self.grammar)

    def condition(self, shot: Shot, text_embeddings: torch.Tensor | None = None) -> Conditioning:
        """The conditioning of ``shot``'s N samples: its clauses (or ``text_embeddings`` (k, E)
        as every sample's tokens) and its keyframes."""
        n = shot.num_samples
        if text_embeddings is not None:
            tokens = pack_tokens(
                text_embeddings.repeat(n, 1), [len(text_embeddings)] * n, self.clause_slots
            )
        else:  # the clauses are already cut for this model: embed them, do not cut them again
            tokens = self.embedder.tokens([shot.clauses] * n)
        return self.conditioning([shot.clauses] * n, *shot.keyframes(), text_tokens=tokens)

    def conditioning(
        self,
        prompts: list,
        start_keyframes=None,
        end_keyframes=None,
        text_tokens: tuple[torch.Tensor, torch.Tensor] | None = None,
    ) -> Conditioning:
        """Conditioning for B prompts; keyframes are (B, 5) local arrays or None.

        ``text_tokens`` (text, mask), when given, are used as the prompts' tokens."""
        if text_tokens is None:
            text, mask = self.embedder.tokens([self.prompt_clauses(p) for p in prompts])
        else:
            text, mask = text_tokens
        b = text.shape[0]
        kfs = torch.zeros(b, 2, self.config.denoiser.channels)
        kf_mask = torch.zeros(b, 2, dtype=torch.bool)
        for j, kf in enumerate((start_keyframes, end_keyframes)):
            if kf is not None:
                arr = np.asarray(kf, dtype=np.float64).reshape(b, 5)
                z = torch.as_tensor(self.normaliser.encode(arr), dtype=torch.float32)
                kfs[:, j, :N_FEATURES] = z  # a hold channel's keyframe value stays 0
                kf_mask[:, j] = True
        return Conditioning(text, mask, kfs, kf_mask, torch.zeros(b, dtype=torch.bool))

    # -- sampling ----------------------------------------------------------------------------
    @torch.no_grad()
    def sample_local(
        self,
        cond: Conditioning,
        sampling: SamplingConfig | None = None,
        generator: torch.Generator | None = None,
        progress=None,
    ) -> GenerationResult:
        """Sample one sequence per row of ``cond`` and finish it: local frames (B, T, 5) at the
        model's length (:func:`cinecam.pipeline.postprocess.finish_local`).

        ``sampling`` (default :attr:`sampling`; see :class:`SamplingConfig`) says how; the
        noise comes from ``generator`` (default: seed 0); ``progress`` wraps the sampling
        loop's timesteps (:func:`cinecam.diffusion.loop.sample`).
        """
        sampling = self.resolve_sampling(sampling)
        generator = generator or torch.Generator().manual_seed(0)
        # 1. keyframes: imposed on the noisy sample (inpaint) or a condition of the network
        cfg = self.config.denoiser
        b = cond.batch_size
        known_x0 = known_mask = None
        if sampling.keyframe_mode == "inpaint" and cond.keyframe_mask.any():
            known_x0 = torch.zeros(b, cfg.frames, cfg.channels)
            known_mask = torch.zeros(b, cfg.frames, dtype=torch.bool)
            known_x0[:, 0], known_x0[:, -1] = cond.keyframes[:, 0], cond.keyframes[:, 1]
            known_mask[:, 0], known_mask[:, -1] = cond.keyframe_mask[:, 0], cond.keyframe_mask[:, 1]
            kf_mask = known_mask[:, [0, -1]].numpy()
            kf_local = self.normaliser.decode(known_x0[:, [0, -1], :N_FEATURES].double()).numpy()
            cond = cond.without_keyframes()
        else:
            kf_mask = cond.keyframe_mask.numpy()  # (B, 2)
            kf_local = self.normaliser.decode(cond.keyframes.double()[..., :N_FEATURES]).numpy()
        dev = self.device
        cond = cond.to(dev)
        # 2. the guided network, with the keyframe projection of its x0 estimate
        denoise = make_guided_denoiser(
            lambda x, t, c: self.model(x, t, c),
            cond,
            cond.null(),
            sampling.guidance,
            concat_fn=lambda a, c: Conditioning.cat([a, c]),
            interval=sampling.guidance_interval,
            num_train_steps=self.schedule.num_train_steps,
            start=sampling.guidance_start,
        )
        prediction = self.config.diffusion.prediction
        if sampling.keyframe_projection > 0 and known_mask is None and cond.keyframe_mask.any():
            project = end_projection(
                cond.keyframes, cond.keyframe_mask, sampling.keyframe_projection, N_FEATURES
            )
            denoise = project_denoiser(denoise, project, self.schedule, prediction)
        # 3. the sampling loop
        x0 = sample(
            denoise,
            (b, cfg.frames, cfg.channels),
            make_sampler(sampling.sampler, self.schedule, prediction),
            sampling.steps,
            generator,
            known_x0=None if known_x0 is None else known_x0.to(dev),
            known_mask=None if known_mask is None else known_mask.to(dev),
            schedule=self.schedule,
            progress=progress,
            device=dev,
        )
        # 4. seams, exact keyframes, the hold
        local = finish_local(
            x0.double().cpu(),
            kf_local,
            kf_mask,
            self.normaliser,
            inpainted=known_mask is not None,
            snap_keyframes=sampling.snap_keyframes,
            projected=known_mask is None and sampling.keyframe_projection > 0,
            seam_filter=sampling.seam_filter,
            hold_channel=cfg.hold_channel,
        )
        return GenerationResult(local, motion_length(local))

    # -- trajectories ------------------------------------------------------------------------
    def trajectories(
        self,
        result: GenerationResult,
        shot: Shot,
        sampling: SamplingConfig,
        seed: int | None,
        track=None,
        trim: bool = False,
        text_embeddings: torch.Tensor | None = None,
    ) -> list:
        """``result``'s samples as ``shot`` asked for them (:func:`cinecam.pipeline.postprocess.
        fit_shot`), as Trajectories recording the settings used."""
        from cinecam.data.trajectory import Trajectory

        out = []
        for i in range(len(result.local)):
            local, length, extra = fit_shot(
                result.local[i], int(result.motion_length[i]), shot.full, shot.frames, trim
            )
            extra = dict(extra, **sampling.to_dict(), sample_index=i)
            if text_embeddings is None:
                extra["clauses"] = list(shot.clauses)
                if shot.dropped:
                    extra["dropped_clauses"] = list(shot.dropped)
            lens = lens_over_shot(shot.start_lens, shot.end_lens, length, len(local))
            out.append(
                Trajectory(
                    local=local,
                    fps=shot.fps,
                    character_height=shot.character_height,
                    track=track,
                    lens=lens,
                    prompt=shot.prompt,
                    seed=seed,
                    model=Path(self.source).name,
                    motion_length=length,
                    extra=extra,
                )
            )
        return out

    # -- reference images ----------------------------------------------------------------------
    @property
    def accepts_images(self) -> bool:
        """Whether the model's text space is CLIP's, shared with CLIP image embeddings."""
        return self.embedder is not None and self.embedder.encoder.id.startswith("clip")

    def from_reference_images(self, images: list, prompt: str | None = None, **kwargs) -> list:
        """Example-based generation (paper §5.3.2): condition on the mean CLIP image embedding
        of reference frames (plus the clauses of ``prompt``, if given); ``kwargs`` as
        :meth:`__call__`'s."""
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
