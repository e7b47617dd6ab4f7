"""The paper's evaluation protocols (§5) and a runner that scores any generator with them.

A generator is any callable with the :class:`GenerateFn` signature: it is handed prompts (each a
list of sentences), optional start / end keyframes, a seed and a guidance scale, and returns
(N, F, 5) local trajectories. cinecam's diffusion pipeline, a baseline, or a file of someone
else's trajectories (:func:`score_set`) are all scored the same way.

Protocols (``PROTOCOLS``):
- ``script_to_camera``: prompts of random real sequences (their full descriptions), no
  keyframes: FID, R Prec, Div, MM, attribute accuracy, jerk; and the real-data row (two
  disjoint random halves of the real set against each other).
- ``near_style_keyframes``: as above with the real sequence's first and last frame as keyframes:
  FID, KF dist, R Prec.
- ``far_to_style_keyframes``: keyframes from a different random real sequence, so they may
  conflict with the prompt: FID, KF dist, R Prec (against the prompt's movement).
- ``same_keyframes_other_text``: pairs of real sequences of different movements whose keyframes
  are closest; both prompts are generated with the first member's keyframes: KF dist, R Prec.
  Both keyframe-conflict protocols also score a reference row, ``real_on_keyframes``: the
  prompt's own real sequence moved onto the requested keyframes (:func:`onto_keyframes`), i.e.
  a generator that follows the text exactly and then meets the keyframes. It bounds what R Prec
  the classifier grants a text-faithful, keyframe-exact camera on this data.
- The script-to-camera real row has an MM too: the feature distance between real sequences
  whose full descriptions name the same values (:func:`description_groups`), the data's own
  spread for one description.
- ``guidance_sweep``: near-style keyframes at guidance 0.5, 1, 1.5 (paper Table 5).
- ``prompt_detail``: for a few shots, the diversity among samples as the shot's sentences are
  added to the prompt one at a time (vaguer prompts should give more varied cameras).

Checks of the camera's motion and of the words (:mod:`cinecam.eval.checks`,
:mod:`cinecam.eval.prompts`), on ``n_checks`` random real sequences' full descriptions:

- ``keyframe_jerk``: where the jerk sits (overall, median sample, the worst 5%'s share, the
  ends / projection window / middle of the shot) with no keyframes, near-style and far-to-style
  keyframes, against the real shots and the real shots moved onto the far keyframes.
- ``seams``: the jerk across the boundaries of the denoiser's patches against inside them
  (the generator must say its ``patch`` length); real shots have a ratio of about 1.
- ``velocity``: per velocity word, the evaluator's velocity accuracy, when the camera arrives
  relative to the true motion length, and whether it holds still afterwards.
- ``prompts``: each of :data:`cinecam.eval.prompts.FILMMAKER_PROMPTS`, ``n_prompt_samples``
  samples: the share taken for the named movement and the share that meet every named word.
  Each prompt is handed over as the prompt reader's caption sentences
  (:func:`cinecam.text.reader.read_prompt`), which is what ``cinecam generate`` conditions on.

The film moves (:mod:`cinecam.eval.moves`), on a film-grammar reference set:

- ``moves``: ``n_moves`` random reference sequences' captions, no keyframes; each output is
  scored with its move's geometric check (:func:`cinecam.eval.moves.check_move`: the movement,
  its direction and an orbit's amount, from the local frames, the lens and the character's
  track alone, not the classifier): the pass rate per move class and overall, for the
  generator and for the reference sequences themselves (the ``real`` row: 100% by the
  generator's tests). The lens is the one the generator returns (a
  :class:`cinecam.pipeline.generate_fn.GeneratedCameras`; a bare array: 45 degrees, no
  roll); the track is the generator's if it returns one, else the reference shot's (the
  character's walk is part of the scene the caption describes; ``local`` is relative to the
  current head). Per-move rates carry a 95% Wilson interval on the counts pooled over the
  replications.

Free-text captions (an imported E.T. / DataDoP set, or any set), :mod:`cinecam.eval.captions`:

- ``captions``: up to ``n_captions`` reference clips; each clip's caption (an imported set's
  first sentence, its movement caption; else the clip's sentences joined) is read in the film
  grammar and generated from (a generator that says its ``grammar``, as cinecam's does, gets
  the reader's clauses for that grammar, which is what ``cinecam generate CAPTION`` conditions
  on; any other gets ``[caption]``). The generated cameras and the clips themselves (the
  ``real`` row: how often real shots agree with their own captions under cinecam's checks)
  are scored with the caption's move check (``moves_pct`` over the clips whose reading names
  one move the checks know; ``unreadable_pct``: the rest), each property the reading names
  (attribute checks), and FID / Diversity in the classifier's feature space (``cinecam
  evaluate`` hands this protocol the film classifier, which reads the lens and the track) and
  jerk (generated against the same clips; the real row: one half of the clips against the
  other).
  Rates carry a 95% Wilson interval on the counts pooled over the replications. It needs no
  movement classes; on a set without them (an imported one) the protocols that do are refused.

Each protocol is run ``replications`` times with fresh prompts and seeds; every metric is
reported as a mean with a 95% Student-t interval over the replications.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Protocol

import numpy as np

from cinecam.data.motion import check_batch
from cinecam.errors import InputError
from cinecam.eval import metrics
from cinecam.eval.attributes import attribute_accuracy
from cinecam.eval.checks import VELOCITY_WORDS, jerk_profile, seam_jerk, velocity_check
from cinecam.eval.classifier import (
    MovementClassifier,
    features,
    labels_from_meta,
    predict,
    predict_from_features,
)


class GenerateFn(Protocol):
    """What a protocol needs from a generator (the lead wraps the diffusion pipeline in this).

    Args:
        prompts: N prompts, each a list of sentences (joined by the generator as it likes).
        start_kf: (N, 5) requested first frames (x, y, z, px, py), or None.
        end_kf: (N, 5) requested last frames, or None.
        seed: seed of this call's sampling noise.
        guidance: classifier-free guidance scale, or None for the generator's default.

    Returns:
        (N, F, 5) local trajectories, F = the real data's frame count, or a
        :class:`cinecam.pipeline.generate_fn.GeneratedCameras` with them, their lens
        (N, F, 2) (fov_deg, roll_deg; None: 45 degrees, no roll) and optionally the
        character track (N, F, 4) they were made for (the ``moves`` protocol reads both).
    """

    def __call__(
        self,
        prompts: list[list[str]],
        start_kf: np.ndarray | None,
        end_kf: np.ndarray | None,
        seed: int,
        guidance: float | None,
    ) -> np.ndarray: ...


@dataclass(frozen=True)
class ProtocolSizes:
    """Sample sizes of one replication (defaults: the paper's)."""

    n_fid: int = 12000  # generated sequences for FID / R Prec / Div (paper: 12,000)
    n_mm_prompts: int = 20  # prompts for MultiModality (paper: "tens")
    n_mm_samples: int = 100  # samples per MM prompt (paper: 100)
    div_pairs: int = 300  # random pairs for Diversity
    mm_pairs: int = 10  # random pairs per prompt for MultiModality
    n_pairs_same_kf: int = 200  # keyframe pairs (paper: "hundreds")
    n_detail_shots: int = 10  # shots of the prompt-detail study
    n_detail_samples: int = 100  # samples per prompt of the prompt-detail study
    guidances: tuple[float, ...] = (0.5, 1.0, 1.5)  # paper Table 5
    batch: int = 4000  # largest number of prompts handed to one generate call
    n_checks: int = 1000  # sequences of the keyframe_jerk, seams and velocity checks
    n_prompt_samples: int = 32  # samples per filmmaker prompt
    n_moves: int = 2200  # reference captions of the moves protocol (100 per film move class)
    n_captions: int = 1000  # most reference clips of the captions protocol


#: Small sizes for ``--quick`` runs and tests.
QUICK_SIZES = ProtocolSizes(
    n_fid=96,
    n_mm_prompts=3,
    n_mm_samples=8,
    div_pairs=100,
    mm_pairs=10,
    n_pairs_same_kf=16,
    n_detail_shots=2,
    n_detail_samples=8,
    n_checks=48,
    n_prompt_samples=4,
    n_moves=88,
    n_captions=48,
)


@dataclass(frozen=True)
class ProtocolSpec:
    """A protocol: its name, a one-line title for the report and which metrics it reports."""

    name: str
    title: str
    metrics: tuple[str, ...]


PROTOCOLS: dict[str, ProtocolSpec] = {
    p.name: p
    for p in (
        ProtocolSpec(
            "script_to_camera",
            "Script-to-camera (no keyframes)",
            ("fid", "r_precision", "diversity", "multimodality", "jerk"),
        ),
        ProtocolSpec(
            "near_style_keyframes",
            "Near-style keyframes (first and last frame of the prompt's own sequence)",
            ("fid", "kf_dist", "r_precision", "jerk"),
        ),
        ProtocolSpec(
            "far_to_style_keyframes",
            "Far-to-style keyframes (from another random sequence)",
            ("fid", "kf_dist", "r_precision", "jerk"),
        ),
        ProtocolSpec(
            "same_keyframes_other_text",
            "Same keyframes, different movement prompts",
            ("kf_dist", "r_precision"),
        ),
        ProtocolSpec(
            "guidance_sweep",
            "Guidance scale sweep (near-style keyframes)",
            ("fid", "kf_dist", "r_precision"),
        ),
        ProtocolSpec(
            "prompt_detail",
            "Prompt detail: diversity as sentences are added one at a time",
            ("diversity",),
        ),
        ProtocolSpec(
            "keyframe_jerk",
            "Keyframe jerk: where in the shot, and in which samples, the jerk sits",
            ("jerk", "jerk_median", "jerk_worst", "jerk_ends", "jerk_window", "jerk_middle"),
        ),
        ProtocolSpec(
            "seams",
            "Patch seams: jerk across the denoiser's patch boundaries against inside them",
            ("jerk", "seam_jerk", "inside_jerk", "seam_ratio"),
        ),
        ProtocolSpec(
            "velocity",
            "Velocity words: duration as asked, arrival, and holding still afterwards",
            ("velocity_pct", "arrival_ratio", "settle", "settled_pct"),
        ),
        ProtocolSpec(
            "prompts",
            "Filmmaker prompts: does each sample do what the words say",
            ("movement_pct", "named_pct"),
        ),
        ProtocolSpec(
            "moves",
            "Film moves: the geometric check of each caption's move on the output",
            ("moves_pct",),
        ),
        ProtocolSpec(
            "captions",
            "Free-text captions: the checks each caption allows, on the output and the clips",
            ("moves_pct", "unreadable_pct", "fid", "diversity", "jerk"),
        ),
    )
}

#: Protocols that score against the real set's movement classes (R Prec, or the film moves).
NEEDS_CLASSES = (
    "script_to_camera",
    "near_style_keyframes",
    "far_to_style_keyframes",
    "same_keyframes_other_text",
    "guidance_sweep",
    "moves",
)


@dataclass
class _Context:
    """What every protocol of one run shares: the real set, its features, the classifier."""

    generate_fn: Callable
    local: np.ndarray  # (N, F, 5) real trajectories
    meta: list[dict]
    sentences: list[list[str]]
    labels: np.ndarray  # (N,) real movement class ids
    feats: np.ndarray  # (N, D) real middle features
    classifier: MovementClassifier
    sizes: ProtocolSizes
    fps: float
    length: np.ndarray  # (N,) real motion lengths, frames
    patch: int | None  # the generator's patch length in frames (None: not a patch model)
    lens: np.ndarray | None = None  # (N, F, 2) real lens (None: 45 degrees, no roll)
    track: np.ndarray | None = None  # (N, F, 4) real character tracks (None: standing)
    grammar: str | None = None  # the real set's generator grammar, when it says

    @property
    def n(self) -> int:
        return int(self.local.shape[0])


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**31 - 1))


def _generate(ctx: _Context, prompts, start_kf, end_kf, rng, guidance=None) -> np.ndarray:
    """Call the generator in chunks of ``sizes.batch`` and check what comes back: (N, F, 5)."""
    return _generate_cameras(ctx, prompts, start_kf, end_kf, rng, guidance)[0]


def _generated_parts(chunk, want: tuple[int, int, int]):
    """(local, lens or None, track or None) of one generate call's return value, checked."""
    lens = getattr(chunk, "lens", None)
    track = getattr(chunk, "track", None)
    local = np.asarray(getattr(chunk, "local", chunk), dtype=np.float64)
    if local.shape != want:
        raise InputError(f"generator returned shape {local.shape}, expected {want}")
    if not np.all(np.isfinite(local)):
        raise InputError("generator returned NaN or infinite frames")
    parts = [local]
    for name, value, width in (("lens", lens, 2), ("track", track, 4)):
        if value is not None:
            value = np.asarray(value, dtype=np.float64)
            if value.shape != (*want[:2], width) or not np.all(np.isfinite(value)):
                raise InputError(
                    f"generator returned a {name} of shape {value.shape} (finite values, "
                    f"{(*want[:2], width)} expected)"
                )
        parts.append(value)
    return tuple(parts)


def _generate_cameras(ctx: _Context, prompts, start_kf, end_kf, rng, guidance=None):
    """As :func:`_generate`, with the lens and track the generator returns: (local (N, F, 5),
    lens (N, F, 2) or None, track (N, F, 4) or None); None where a call gave none."""
    out, lenses, tracks = [], [], []
    n = len(prompts)
    for s in range(0, n, ctx.sizes.batch):
        e = min(n, s + ctx.sizes.batch)
        chunk = ctx.generate_fn(
            [list(p) for p in prompts[s:e]],
            None if start_kf is None else np.asarray(start_kf[s:e], np.float64),
            None if end_kf is None else np.asarray(end_kf[s:e], np.float64),
            _seed(rng),
            guidance,
        )
        local, lens, track = _generated_parts(chunk, (e - s, ctx.local.shape[1], 5))
        out.append(local)
        lenses.append(lens)
        tracks.append(track)

    def joined(parts):
        return None if any(p is None for p in parts) else np.concatenate(parts)

    return np.concatenate(out), joined(lenses), joined(tracks)


def _sample(ctx: _Context, rng: np.random.Generator, k: int) -> np.ndarray:
    """``k`` random real indices (without replacement while the set is large enough)."""
    return rng.choice(ctx.n, size=k, replace=k > ctx.n)


def _real_reference(ctx: _Context, rng: np.random.Generator, k: int) -> np.ndarray:
    return ctx.feats[_sample(ctx, rng, k)]


def _quality_row(
    ctx, gen, idx, rng, start_kf=None, end_kf=None, with_attributes=True, lens=None
) -> dict:
    """FID, R Prec, Div, jerk (and KF dist, attribute accuracy) of generated sequences ``gen``
    made from the prompts of real sequences ``idx``; ``lens`` (N, F, 2): the generated lens
    the shot scales are read with (None: 45 degrees). A film classifier reads that lens and the
    reference shots' character tracks (the paper classifier ignores both)."""
    track = None if ctx.track is None else ctx.track[idx]
    f = features(ctx.classifier, gen, lens=lens, track=track)
    row = {
        "fid": metrics.frechet_distance(f, _real_reference(ctx, rng, len(idx))),
        "r_precision": 100.0
        * metrics.r_precision(predict_from_features(ctx.classifier, f), ctx.labels[idx]),
        "diversity": metrics.diversity(f, rng, ctx.sizes.div_pairs),
        "jerk": metrics.jerk(gen, ctx.fps),
    }
    if start_kf is not None or end_kf is not None:
        row["kf_dist"] = metrics.kf_dist(gen, start_kf, end_kf)
    meta = [ctx.meta[i] for i in idx]
    attrs = attribute_accuracy(gen, meta, lens=lens) if with_attributes else {}
    return {"metrics": row, "attributes": attrs}


#: Labels behind each described property (``sentence_properties``) of a sequence's metadata.
_DESCRIBED = {
    "scale": ("scale_start", "scale_end"),
    "view": ("view_start", "view_end"),
}


def _described_value(meta: dict, prop: str):
    if prop == "duration":  # the captions say whole seconds ("about nine seconds")
        seconds = meta.get("seconds")
        return None if seconds is None else int(np.floor(float(seconds) + 0.5))
    return tuple(str(meta.get(k)) for k in _DESCRIBED.get(prop, (prop,)))


def description_groups(meta: Sequence[dict], min_size: int = 2) -> list[np.ndarray]:
    """Index arrays of real sequences whose descriptions name the same values.

    Two sequences share a group when they describe the same properties
    (``meta["sentence_properties"]``) with the same labels (movement, direction, angle, scale
    and view at start and end, screen x / y, velocity, whole seconds): their full prompts differ
    only in wording. Groups smaller than ``min_size`` are dropped; sequences without
    ``sentence_properties`` are left out.
    """
    groups: dict[tuple, list[int]] = {}
    for i, m in enumerate(meta):
        props = m.get("sentence_properties")
        if not props:
            continue
        key = tuple((p, _described_value(m, p)) for p in sorted(set(props)))
        groups.setdefault(key, []).append(i)
    return [np.asarray(v) for v in groups.values() if len(v) >= min_size]


def _real_multimodality(ctx: _Context, rng: np.random.Generator) -> float | None:
    """MM of the real data: mean within-description feature distance, over up to
    ``n_mm_prompts * 10`` random description groups (None if no description repeats)."""
    groups = description_groups(ctx.meta)
    if not groups:
        return None
    pick = rng.permutation(len(groups))[: ctx.sizes.n_mm_prompts * 10]
    return metrics.multimodality([ctx.feats[groups[k]] for k in pick], rng, ctx.sizes.mm_pairs)


def onto_keyframes(local: np.ndarray, start_kf, end_kf, window: int | None = None) -> np.ndarray:
    """(N, F, 5) sequences moved onto requested first / last frames.

    The offset at each end fades out over ``window`` frames (default F // 5) with the cosine
    step cinecam's sampler uses for its keyframe projection
    (:func:`cinecam.diffusion.projection.end_projection`), applied here in local units.
    """
    from cinecam.diffusion.projection import default_window, project_ends

    n, f, _ = np.shape(local)
    ends = np.zeros((n, 2, 5))
    mask = np.zeros((n, 2), dtype=bool)
    for j, kf in enumerate((start_kf, end_kf)):
        if kf is not None:
            ends[:, j], mask[:, j] = kf, True
    out = project_ends(local, ends, mask, default_window(f) if window is None else window)
    out[..., 3:5] = np.clip(out[..., 3:5], -1.0, 1.0)
    return out


def _script_to_camera(ctx: _Context, rng: np.random.Generator) -> dict:
    s = ctx.sizes
    idx = _sample(ctx, rng, s.n_fid)
    gen, lens, _ = _generate_cameras(ctx, [ctx.sentences[i] for i in idx], None, None, rng)
    generated = _quality_row(ctx, gen, idx, rng, lens=lens)
    mm_idx = _sample(ctx, rng, s.n_mm_prompts)
    mm_prompts = [ctx.sentences[i] for i in mm_idx for _ in range(s.n_mm_samples)]
    mm_gen = _generate(ctx, mm_prompts, None, None, rng)
    mm_feats = features(ctx.classifier, mm_gen).reshape(s.n_mm_prompts, s.n_mm_samples, -1)
    generated["metrics"]["multimodality"] = metrics.multimodality(list(mm_feats), rng, s.mm_pairs)
    real = _real_row(ctx, rng)
    real_mm = _real_multimodality(ctx, rng)
    if real_mm is not None:
        real["metrics"]["multimodality"] = real_mm
    return {"generated": generated, "real": real}


def _real_row(ctx: _Context, rng: np.random.Generator, keyframes: bool = False) -> dict:
    """The real-data row: one random half of the real set scored against the other half.

    ``keyframes`` adds the KF dist of the real sequences to their own first and last frames:
    the floor of that metric (a moving start is not still for the first 3 frames).
    """
    half = min(ctx.sizes.n_fid, ctx.n // 2)
    if half < 2:
        raise InputError(f"the real set has {ctx.n} sequences; the real-data row needs 4 or more")
    perm = rng.permutation(ctx.n)
    a, b = perm[:half], perm[half : 2 * half]
    row = {
        "fid": metrics.frechet_distance(ctx.feats[a], ctx.feats[b]),
        "r_precision": 100.0
        * metrics.r_precision(predict_from_features(ctx.classifier, ctx.feats[a]), ctx.labels[a]),
        "diversity": metrics.diversity(ctx.feats[a], rng, ctx.sizes.div_pairs),
        "jerk": metrics.jerk(ctx.local[a], ctx.fps),
    }
    if keyframes:
        row["kf_dist"] = metrics.kf_dist(ctx.local[a], ctx.local[a, 0], ctx.local[a, -1])
    return {
        "metrics": row,
        "attributes": attribute_accuracy(
            ctx.local[a], [ctx.meta[i] for i in a], lens=None if ctx.lens is None else ctx.lens[a]
        ),
    }


def _near_style(ctx: _Context, rng: np.random.Generator, guidance=None) -> dict:
    idx = _sample(ctx, rng, ctx.sizes.n_fid)
    start, end = ctx.local[idx, 0], ctx.local[idx, -1]
    gen, lens, _ = _generate_cameras(
        ctx, [ctx.sentences[i] for i in idx], start, end, rng, guidance
    )
    return _quality_row(ctx, gen, idx, rng, start, end, lens=lens)


def _far_to_style(ctx: _Context, rng: np.random.Generator) -> dict:
    idx = _sample(ctx, rng, ctx.sizes.n_fid)
    other = (idx + rng.integers(1, ctx.n, size=len(idx))) % ctx.n  # a different sequence
    start, end = ctx.local[other, 0], ctx.local[other, -1]
    gen = _generate(ctx, [ctx.sentences[i] for i in idx], start, end, rng)
    moved = onto_keyframes(ctx.local[idx], start, end)
    return {
        "generated": _quality_row(ctx, gen, idx, rng, start, end, with_attributes=False),
        "real_on_keyframes": _quality_row(ctx, moved, idx, rng, start, end, with_attributes=False),
    }


def closest_keyframe_pairs(
    local: np.ndarray, labels: np.ndarray, n_pairs: int, rng: np.random.Generator, pool: int = 2000
) -> np.ndarray:
    """(P, 2) index pairs of sequences with different movement classes and the closest keyframes.

    Keyframes are the first and last frame (10 numbers); from a random pool of at most ``pool``
    sequences, each sequence's nearest neighbour of another class is found, and the ``n_pairs``
    closest such pairs (each sequence used once as first member) are returned.
    """
    n = local.shape[0]
    if len(np.unique(labels)) < 2:
        raise InputError("same-keyframe pairs need sequences of at least two movement classes")
    cand = rng.choice(n, size=min(n, pool), replace=False)
    kf = np.concatenate([local[cand, 0], local[cand, -1]], axis=1)  # (P, 10)
    d = np.linalg.norm(kf[:, None] - kf[None], axis=-1)  # (P, P)
    d[labels[cand][:, None] == labels[cand][None]] = np.inf
    nearest = d.argmin(1)
    order = np.argsort(d[np.arange(len(cand)), nearest])[:n_pairs]
    return np.stack([cand[order], cand[nearest[order]]], axis=1)


def _same_kf_other_text(ctx: _Context, rng: np.random.Generator) -> dict:
    pairs = closest_keyframe_pairs(ctx.local, ctx.labels, ctx.sizes.n_pairs_same_kf, rng)
    idx = pairs.reshape(-1)  # (2P,) first member, second member, ...
    keyed = np.repeat(pairs[:, 0], 2)  # both prompts use the first member's keyframes
    start, end = ctx.local[keyed, 0], ctx.local[keyed, -1]
    gen = _generate(ctx, [ctx.sentences[i] for i in idx], start, end, rng)
    moved = onto_keyframes(ctx.local[idx], start, end)
    rows = {}
    for name, x in (("generated", gen), ("real_on_keyframes", moved)):
        row = {
            "kf_dist": metrics.kf_dist(x, start, end),
            "r_precision": 100.0 * metrics.r_precision(predict(ctx.classifier, x), ctx.labels[idx]),
        }
        rows[name] = {"metrics": row, "attributes": {}}
    return rows


def _guidance_sweep(ctx: _Context, rng: np.random.Generator) -> dict:
    return {f"w={w:g}": _near_style(ctx, rng, guidance=float(w)) for w in ctx.sizes.guidances}


def _prompt_detail(ctx: _Context, rng: np.random.Generator) -> dict:
    s = ctx.sizes
    shots = _sample(ctx, rng, s.n_detail_shots)
    depth = min(len(ctx.sentences[i]) for i in shots)
    if depth < 1:
        raise InputError("prompt_detail needs real sequences with at least one sentence")
    prompts = [
        ctx.sentences[i][:k]
        for k in range(1, depth + 1)
        for i in shots
        for _ in range(s.n_detail_samples)
    ]
    gen = _generate(ctx, prompts, None, None, rng)
    f = features(ctx.classifier, gen).reshape(depth, len(shots), s.n_detail_samples, -1)
    rows = {}
    for k in range(depth):
        div = metrics.multimodality(list(f[k]), rng, s.mm_pairs)
        rows[f"{k + 1} sentence" + ("s" if k else "")] = {
            "metrics": {"diversity": div},
            "attributes": {},
        }
    return rows


def _check_row(values: dict[str, float]) -> dict:
    """A report row of check metrics; a metric with no value (NaN: e.g. no frame left after
    the move, an empty region) is left out of the row."""
    return {"metrics": {k: v for k, v in values.items() if np.isfinite(v)}, "attributes": {}}


def _keyframe_jerk(ctx: _Context, rng: np.random.Generator) -> dict:
    idx = _sample(ctx, rng, ctx.sizes.n_checks)
    other = (idx + rng.integers(1, ctx.n, size=len(idx))) % ctx.n  # a different sequence
    real, ends = ctx.local[idx], ctx.local[other]
    prompts = [ctx.sentences[i] for i in idx]
    sets = {
        "no keyframes": _generate(ctx, prompts, None, None, rng),
        "near-style": _generate(ctx, prompts, real[:, 0], real[:, -1], rng),
        "far-to-style": _generate(ctx, prompts, ends[:, 0], ends[:, -1], rng),
        "real": real,
        "real, moved onto the far-to-style keyframes": onto_keyframes(
            real, ends[:, 0], ends[:, -1]
        ),
    }
    return {k: _check_row(jerk_profile(x, ctx.fps)) for k, x in sets.items()}


def _seams(ctx: _Context, rng: np.random.Generator) -> dict:
    if not ctx.patch:
        raise InputError(
            "the seams protocol needs a generator with a patch length (a cinecam model)"
        )
    idx = _sample(ctx, rng, ctx.sizes.n_checks)
    gen = _generate(ctx, [ctx.sentences[i] for i in idx], None, None, rng)
    return {
        name: _check_row(seam_jerk(x, ctx.fps, ctx.patch))
        for name, x in (("generated", gen), ("real", ctx.local[idx]))
    }


def _velocity(ctx: _Context, rng: np.random.Generator) -> dict:
    pool = np.array([i for i, m in enumerate(ctx.meta) if m.get("velocity") in VELOCITY_WORDS])
    if len(pool) == 0:
        raise InputError("the velocity protocol needs real sequences with a velocity label")
    k = ctx.sizes.n_checks
    idx = pool[rng.choice(len(pool), size=k, replace=k > len(pool))]
    gen = _generate(ctx, [ctx.sentences[i] for i in idx], None, None, rng)
    words = [ctx.meta[i]["velocity"] for i in idx]
    rows = {}
    for tag, x in (("", gen), ("real, ", ctx.local[idx])):
        for word, r in velocity_check(x, words, ctx.length[idx]).items():
            r.pop("count")
            rows[f"{tag}{word}"] = _check_row(r)
    return rows


def _prompts(ctx: _Context, rng: np.random.Generator) -> dict:
    from cinecam.eval.prompts import FILMMAKER_PROMPTS, score_prompt
    from cinecam.text.reader import read_prompt

    k = ctx.sizes.n_prompt_samples
    # what `cinecam generate` conditions on: the prompt reader's caption sentences
    clauses = [list(read_prompt(text).clauses) for text, _ in FILMMAKER_PROMPTS]
    gen = _generate(ctx, [c for c in clauses for _ in range(k)], None, None, rng)
    gen = gen.reshape(len(clauses), k, *gen.shape[1:])
    rows = {}
    for j, (text, labels) in enumerate(FILMMAKER_PROMPTS):
        rows[text] = score_prompt(gen[j], labels, ctx.classifier)
    rows["all prompts"] = {
        "metrics": {
            m: float(np.mean([r["metrics"][m] for r in rows.values()]))
            for m in ("movement_pct", "named_pct")
        },
        "attributes": {},
    }
    return rows


def _moves_pool(ctx: _Context) -> np.ndarray:
    """Indices of the reference sequences with a film move (InputError if none, or if the
    set says it is not of the film grammar)."""
    from cinecam.eval.moves import split_movement

    hint = "the moves protocol needs a film-grammar reference set (cinecam data generate "
    hint += "--grammar film, then --data DIR)"
    if ctx.grammar not in (None, "film"):
        raise InputError(f"{hint}; this one is of the {ctx.grammar} grammar")
    pool = []
    for i, m in enumerate(ctx.meta):
        try:
            split_movement(str(m.get("movement")))
        except InputError:
            continue
        pool.append(i)
    if not pool:
        raise InputError(f"{hint}; no sequence has a film movement label")
    return np.asarray(pool)


def move_passes(local, lens, track, meta: Sequence[dict], fps: float = 30.0) -> np.ndarray:
    """(N,) bool: does each sequence pass its own move's check?

    Args:
        local: (N, F, 5); lens: (N, F, 2) or None (45 degrees, no roll); track: (N, F, 4) or
            None (a standing character).
        meta: N dicts with the film ``movement`` (fine name), ``direction`` and ``amount``.
        fps: frame rate.
    """
    from cinecam.eval.moves import check_move

    return np.array(
        [
            check_move(
                local[i],
                None if lens is None else lens[i],
                None if track is None else track[i],
                str(m["movement"]),
                m.get("direction"),
                m.get("amount"),
                fps,
            )
            for i, m in enumerate(meta)
        ],
        dtype=bool,
    )


def _move_row(passed: np.ndarray, classes: list[str]) -> dict:
    """A report row: overall ``moves_pct`` and, per film move class (in
    :data:`FILM_MOVEMENT_CLASSES` order; count 0 where none was drawn), the pass counts."""
    from cinecam.data.synthetic.film import FILM_MOVEMENT_CLASSES

    attrs = {}
    for klass in FILM_MOVEMENT_CLASSES:
        m = np.array([c == klass for c in classes], dtype=bool)
        attrs[klass] = {
            "accuracy": float(passed[m].mean()) if m.any() else float("nan"),
            "correct": int(passed[m].sum()),
            "count": int(m.sum()),
        }
    attrs["all moves"] = {
        "accuracy": float(passed.mean()),
        "correct": int(passed.sum()),
        "count": int(len(passed)),
    }
    return {"metrics": {"moves_pct": 100.0 * float(passed.mean())}, "attributes": attrs}


def _moves(ctx: _Context, rng: np.random.Generator) -> dict:
    from cinecam.data.synthetic.film import FILM_MOVEMENT_CLASSES
    from cinecam.eval.moves import split_movement

    pool = _moves_pool(ctx)
    k = ctx.sizes.n_moves
    idx = np.sort(pool[rng.choice(len(pool), size=k, replace=k > len(pool))])
    meta = [ctx.meta[i] for i in idx]
    classes = [split_movement(str(m["movement"]))[0] for m in meta]
    order = {c: j for j, c in enumerate(FILM_MOVEMENT_CLASSES)}
    ranked = sorted(range(len(idx)), key=lambda j: order[classes[j]])  # rows in class order
    idx, meta, classes = idx[ranked], [meta[j] for j in ranked], [classes[j] for j in ranked]
    real_lens = None if ctx.lens is None else ctx.lens[idx]
    real_track = None if ctx.track is None else ctx.track[idx]
    gen, lens, track = _generate_cameras(ctx, [ctx.sentences[i] for i in idx], None, None, rng)
    track = real_track if track is None else track
    return {
        "generated": _move_row(move_passes(gen, lens, track, meta, ctx.fps), classes),
        "real": _move_row(
            move_passes(ctx.local[idx], real_lens, real_track, meta, ctx.fps), classes
        ),
    }


def _imported(meta: dict) -> bool:
    """True for a clip of an imported set (``meta["source"]`` "et", "datadop", ...; a mix tags
    generated sequences "synthetic")."""
    return meta.get("source") not in (None, "synthetic")


def caption_text(meta: dict, sentences: Sequence[str]) -> str:
    """The caption a clip is checked against: an imported clip's first sentence (E.T.'s one
    caption, DataDoP's movement caption), any other clip's sentences joined by spaces."""
    if not sentences:
        return ""
    return str(sentences[0]) if _imported(meta) else " ".join(map(str, sentences))


def _caption_prompt(generate_fn, caption: str, meta: dict, sentences: Sequence[str]) -> list[str]:
    """The prompt a generator is handed for a clip's ``caption``: the reader's clauses for the
    generator's ``grammar`` when it says one (what ``cinecam generate CAPTION`` conditions on:
    a string is read by the reader, a list is taken as clauses), else ``[caption]`` for an
    imported clip and the clip's own ``sentences`` (the caption, unjoined) for any other."""
    from cinecam.text.reader import read_prompt

    grammar = getattr(generate_fn, "grammar", None)
    if grammar is None:
        return [caption] if _imported(meta) else list(sentences)
    try:
        clauses = list(read_prompt(caption, grammar=grammar).clauses)
    except InputError:
        clauses = []
    return clauses or list(read_prompt("the camera stays still", grammar=grammar).clauses)


def _caption_row(ctx, x, lens, track, checks, feats, rng, reference=None) -> dict:
    """One report row of the captions protocol for cameras ``x`` (N, F, 5) with ``lens``
    (N, F, 2) or None and ``track`` (N, F, 4) or None, scored against ``checks`` (N
    :class:`cinecam.eval.captions.CaptionCheck`); ``feats`` (N, D) their film features;
    ``reference`` (M, D) the features FID is taken against (None: one half of ``feats``
    against the other)."""
    from cinecam.eval.moves import check_move

    readable = [j for j, c in enumerate(checks) if c.movement is not None]
    passed = np.array(
        [
            check_move(
                x[j],
                None if lens is None else lens[j],
                None if track is None else track[j],
                checks[j].movement,
                checks[j].direction,
                checks[j].amount,
                ctx.fps,
            )
            for j in readable
        ],
        dtype=bool,
    )
    row = _move_row(passed, [checks[j].move_class for j in readable])
    if not readable:
        row["metrics"].pop("moves_pct")
    n = len(checks)
    row["attributes"]["unreadable caption"] = {
        "accuracy": (n - len(readable)) / n,
        "correct": n - len(readable),
        "count": n,
    }
    row["metrics"]["unreadable_pct"] = 100.0 * (n - len(readable)) / n
    attrs = attribute_accuracy(x, [c.labels for c in checks], lens=lens)
    row["attributes"].update({k: v for k, v in attrs.items() if v["count"] > 0})
    if reference is None:
        perm = rng.permutation(n)
        a, b = feats[perm[: n // 2]], feats[perm[n // 2 : 2 * (n // 2)]]
    else:
        a, b = feats, reference
    if len(a) >= 2 and len(b) >= 2:
        row["metrics"]["fid"] = metrics.frechet_distance(a, b)
    if n >= 2:
        row["metrics"]["diversity"] = metrics.diversity(feats, rng, ctx.sizes.div_pairs)
    row["metrics"]["jerk"] = metrics.jerk(x, ctx.fps)
    return row


def _captions(ctx: _Context, rng: np.random.Generator) -> dict:
    from cinecam.eval.captions import caption_check

    pool = np.array([i for i, s in enumerate(ctx.sentences) if s])
    if len(pool) == 0:
        raise InputError("the captions protocol needs reference clips with captions (sentences)")
    k = min(ctx.sizes.n_captions, len(pool))
    idx = np.sort(pool[rng.choice(len(pool), size=k, replace=False)])
    captions = [caption_text(ctx.meta[i], ctx.sentences[i]) for i in idx]
    checks = [caption_check(c) for c in captions]
    real_lens = None if ctx.lens is None else ctx.lens[idx]
    real_track = None if ctx.track is None else ctx.track[idx]
    prompts = [
        _caption_prompt(ctx.generate_fn, c, ctx.meta[i], ctx.sentences[i])
        for c, i in zip(captions, idx, strict=True)
    ]
    gen, lens, track = _generate_cameras(ctx, prompts, None, None, rng)
    track = real_track if track is None else track
    gen_feats = features(ctx.classifier, gen, lens=lens, track=track)
    real_feats = features(ctx.classifier, ctx.local[idx], lens=real_lens, track=real_track)
    return {
        "generated": _caption_row(
            ctx, gen, lens, track, checks, gen_feats, rng, reference=real_feats
        ),
        "real": _caption_row(ctx, ctx.local[idx], real_lens, real_track, checks, real_feats, rng),
    }


_RUNNERS = {
    "script_to_camera": _script_to_camera,
    "near_style_keyframes": lambda ctx, rng: {
        "generated": _near_style(ctx, rng),
        "real": _real_row(ctx, rng, keyframes=True),
    },
    "far_to_style_keyframes": _far_to_style,
    "same_keyframes_other_text": _same_kf_other_text,
    "guidance_sweep": _guidance_sweep,
    "prompt_detail": _prompt_detail,
    "keyframe_jerk": _keyframe_jerk,
    "seams": _seams,
    "velocity": _velocity,
    "prompts": _prompts,
    "moves": _moves,
    "captions": _captions,
}


def _real_lens_track(real, shape: tuple[int, ...]):
    """(lens (N, F, 2) or None, track (N, F, 4) or None) of a real set, checked."""
    out = []
    for name, width in (("lens", 2), ("track", 4)):
        value = getattr(real, name, None)
        if value is not None:
            value = np.asarray(value, dtype=np.float64)
            if value.shape != (*shape[:2], width):
                raise InputError(
                    f"real data: {name} is {value.shape}, expected {(*shape[:2], width)}"
                )
        out.append(value)
    return tuple(out)


def _real_arrays(real) -> tuple[np.ndarray, list[dict], list[list[str]], float, np.ndarray]:
    local = np.asarray(real.local, dtype=np.float64)
    if local.ndim != 3 or local.shape[-1] != 5 or local.shape[0] < 4:
        raise InputError(f"real data must be (N >= 4, F, 5) trajectories, got {local.shape}")
    meta = list(real.meta)
    sentences = getattr(real, "sentences", None)
    if sentences is None:
        sentences = [m.get("sentences") for m in meta]
    sentences = [list(s) if s is not None else [] for s in sentences]
    if len(meta) != local.shape[0] or len(sentences) != local.shape[0]:
        raise InputError("real data: local, meta and sentences differ in length")
    fps = float(getattr(real, "fps", 30.0))
    length = getattr(real, "length", None)
    if length is None:
        from cinecam.data.motion import motion_length

        length = motion_length(local)
    return local, meta, sentences, fps, np.asarray(length, dtype=np.int64)


def _aggregate(reps: list[dict], level: float = 0.95, pooled: bool = False) -> dict:
    """Per row: each metric's values over the replications that have it -> mean, CI, values.

    Attribute rates get a Student-t interval over the replications, or with ``pooled`` the
    Wilson interval of the counts pooled over them (:func:`metrics.pass_rate_interval`)."""
    rows: list[str] = []
    for r in reps:
        rows += [name for name in r if name not in rows]
    out = {}
    for row in rows:
        have = [r[row] for r in reps if row in r]
        m = {}
        names: list[str] = []
        for h in have:
            names += [name for name in h["metrics"] if name not in names]
        for name in names:
            values = [h["metrics"][name] for h in have if name in h["metrics"]]
            m[name] = {**metrics.confidence_interval(values, level).to_dict(), "values": values}
        attrs = {}
        props: list[str] = []
        for h in have:
            props += [p for p in h["attributes"] if p not in props]
        for prop in props:
            per = [h["attributes"][prop] for h in have if prop in h["attributes"]]
            if sum(p["count"] for p in per) == 0:
                continue
            values = [100.0 * p["accuracy"] for p in per if p["count"] > 0]
            correct, count = sum(p["correct"] for p in per), sum(p["count"] for p in per)
            interval = (
                metrics.pass_rate_interval(correct, count, level)
                if pooled
                else metrics.confidence_interval(values, level)
            )
            attrs[prop] = {
                **interval.to_dict(),
                **({"interval": "wilson"} if pooled else {}),
                "values": values,
                "count": int(sum(p["count"] for p in per)),
                "correct": int(sum(p["correct"] for p in per)),
            }
        out[row] = {"metrics": m, "attributes": attrs}
    return out


#: (classifier, real set, its features) of the last run: the real set's features cost more
#: than a protocol's own generated sets, and an evaluation runs several protocols on one set.
_LAST_REAL: list = []


def _real_features(
    classifier: MovementClassifier, real, local: np.ndarray, lens=None, track=None
) -> np.ndarray:
    if _LAST_REAL and _LAST_REAL[0] is classifier and _LAST_REAL[1] is real:
        feats = _LAST_REAL[2]
        if feats.shape[0] == local.shape[0]:
            return feats
    feats = features(classifier, local, lens=lens, track=track)
    _LAST_REAL[:] = [classifier, real, feats]
    return feats


def check_classes(name: str, meta: Sequence[dict]) -> None:
    """InputError (one line) when protocol ``name`` needs movement classes (:data:`NEEDS_CLASSES`)
    and the real set has none: an imported set, whose clips carry captions only."""
    if name not in NEEDS_CLASSES:
        return
    if all(m.get("movement_class") is not None or m.get("movement") is not None for m in meta):
        return
    sources = sorted({str(m["source"]) for m in meta if m.get("source")})
    what = f"an imported set ({', '.join(sources)})" if sources else "this set"
    kind = "film movement labels" if name == "moves" else "movement classes"
    raise InputError(
        f"the {name} protocol needs {kind}, which {what} does not have: use the captions protocol"
    )


def run_protocol(
    name: str,
    generate_fn: GenerateFn,
    real,
    classifier: MovementClassifier,
    rng: np.random.Generator,
    quick: bool = False,
    replications: int = 3,
    sizes: ProtocolSizes | None = None,
    method: str = "cinecam",
) -> dict:
    """Run one protocol ``replications`` times and aggregate its metrics with 95% intervals.

    Args:
        name: a key of :data:`PROTOCOLS`.
        generate_fn: the generator under test (:class:`GenerateFn`); the ``seams`` protocol
            reads its ``patch`` attribute (frames per denoiser patch).
        real: the real (test) set: ``local`` (N, F, 5), ``meta`` (N dicts with movement_class
            and the property labels), ``sentences`` (N lists of str), ``fps``, optionally
            ``length`` (N motion lengths, frames; else detected).
        classifier: the feature extractor / movement classifier.
        rng: source of prompt choices, seeds and metric pairs.
        quick: use :data:`QUICK_SIZES` instead of the paper's sizes.
        replications: independent repetitions (>= 1; intervals need >= 2).
        sizes: explicit sizes (overrides ``quick``).
        method: the generator's name in the report.

    Returns:
        A JSON-serialisable dict: ``protocol``, ``title``, ``method``, ``quick``,
        ``replications``, ``sizes``, ``rows`` ({row: {"metrics": {metric: interval},
        "attributes": {property: interval + counts}}}); the report module renders it.
    """
    if name not in PROTOCOLS:
        raise InputError(f"unknown protocol {name!r} (one of: {', '.join(PROTOCOLS)})")
    if replications < 1:
        raise InputError(f"replications must be >= 1, got {replications}")
    sizes = sizes or (QUICK_SIZES if quick else ProtocolSizes())
    local, meta, sentences, fps, length = _real_arrays(real)
    lens, track = _real_lens_track(real, local.shape)
    check_classes(name, meta)
    geometric = name == "moves"  # no classifier: no labels or features of the real set
    ctx = _Context(
        generate_fn=generate_fn,
        local=local,
        meta=meta,
        sentences=sentences,
        labels=labels_from_meta(meta, classifier.classes)
        if name in NEEDS_CLASSES and not geometric
        else np.empty(0, np.int64),
        feats=np.empty((0, 0))
        if geometric or name == "captions"  # captions: the sampled clips' features only
        else _real_features(classifier, real, local, lens, track),
        classifier=classifier,
        sizes=sizes,
        fps=fps,
        length=length,
        patch=getattr(generate_fn, "patch", None),
        lens=lens,
        track=track,
        grammar=getattr(real, "grammar", None),
    )
    reps = [_RUNNERS[name](ctx, rng) for _ in range(replications)]
    return {
        "protocol": name,
        "title": PROTOCOLS[name].title,
        "method": method,
        "quick": bool(quick),
        "replications": replications,
        "frames": int(local.shape[1]),
        "n_real": ctx.n,
        "sizes": asdict(sizes),
        "classifier": {} if geometric else dict(getattr(classifier, "info", {})),
        "rows": _aggregate(reps, pooled=geometric or name == "captions"),
    }


def score_set(
    local: np.ndarray,
    labels: Sequence[dict | None] | None,
    classifier: MovementClassifier,
    rng: np.random.Generator,
    real=None,
    fps: float = 30.0,
    replications: int = 3,
    name: str = "trajectories",
) -> dict:
    """Score a given set of trajectories (no generator): the evaluator for external sets.

    Reported: Div and jerk always; R Prec and attribute accuracy where ``labels`` give the
    requested movement / properties; KF dist where labels carry ``start_kf`` / ``end_kf``;
    FID (and the real row) when a real reference set is given. Replications resample the set
    with replacement (a bootstrap) so every metric gets an interval.

    Args:
        local: (N, F, 5) trajectories.
        labels: N dicts (meta keys; None = nothing requested) or None.
        classifier: the feature extractor.
        rng: source of the bootstrap and metric pairs.
        real: optional real reference set (``local``, ``meta``), same F.
        fps: frames per second of ``local``.
        replications: bootstrap replications.
        name: the set's name in the report.
    """
    x = check_batch(local)
    if x.shape[0] < 2:
        raise InputError(f"trajectories must be (N >= 2, F, 5), got {x.shape}")
    n = x.shape[0]
    labels = list(labels) if labels is not None else [None] * n
    if len(labels) != n:
        raise InputError(f"{len(labels)} label rows for {n} trajectories")
    true = np.array(
        [
            labels_from_meta([lab], classifier.classes)[0]
            if lab and (lab.get("movement_class") is not None or lab.get("movement") is not None)
            else -1
            for lab in labels
        ]
    )
    feats = features(classifier, x)
    pred = predict_from_features(classifier, feats)
    real_feats = None
    if real is not None:
        real_local = np.asarray(real.local, dtype=np.float64)
        if real_local.shape[1:] != x.shape[1:]:
            raise InputError(
                f"real reference has {real_local.shape[1]} frames, the set has {x.shape[1]}"
            )
        real_feats = features(classifier, real_local)
    kf_rows = [
        i for i, lab in enumerate(labels) if lab and (lab.get("start_kf") or lab.get("end_kf"))
    ]
    reps = []
    for _ in range(replications):
        b = rng.integers(0, n, size=n)  # bootstrap resample
        row = {"diversity": metrics.diversity(feats[b], rng), "jerk": metrics.jerk(x[b], fps)}
        has = true[b] >= 0
        if has.any():
            row["r_precision"] = 100.0 * metrics.r_precision(pred[b][has], true[b][has])
        if real_feats is not None:
            row["fid"] = metrics.frechet_distance(feats[b], real_feats)
        if kf_rows:
            kb = np.asarray(kf_rows)[rng.integers(0, len(kf_rows), size=len(kf_rows))]
            row["kf_dist"] = _kf_from_labels(x[kb], [labels[i] for i in kb])
        attrs = attribute_accuracy(x[b], [labels[i] for i in b])
        reps.append({"generated": {"metrics": row, "attributes": attrs}})
    return {
        "protocol": "external_set",
        "title": f"External trajectory set: {name}",
        "method": name,
        "quick": False,
        "replications": replications,
        "frames": int(x.shape[1]),
        "n_sequences": n,
        "sizes": {"bootstrap": n},
        "classifier": dict(getattr(classifier, "info", {})),
        "rows": _aggregate(reps),
    }


def _kf_from_labels(x: np.ndarray, labels: list[dict]) -> float:
    dists = []
    for i, lab in enumerate(labels):
        for key in ("start_kf", "end_kf"):
            if lab.get(key) is not None:
                kf = np.asarray(lab[key], dtype=np.float64)
                if kf.shape != (5,):
                    raise InputError(f"{key} must have 5 numbers, got shape {kf.shape}")
                one = {"start_kf": None, "end_kf": None, key: kf[None]}
                dists.append(metrics.kf_dist(x[i : i + 1], one["start_kf"], one["end_kf"]))
    return float(np.mean(dists))
