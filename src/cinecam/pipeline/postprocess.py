"""What the pipeline does to the sampled sequence, in the order it does it.

On the model's frames (:func:`finish_local`, after the sampling loop):

1. the end of motion: with a hold channel, the frame the network's hold starts
   (:func:`hold_start`), unless an end keyframe cannot be faded into from there
   (:func:`held_from`);
2. the seam filter over the move (:func:`cinecam.model.seams.filter_seams`);
3. keyframes made exact: inpainted ends copied, conditioned ends snapped
   (:func:`snap_to_keyframes`);
4. the hold: the pose held still from its first frame (:func:`hold_padding`), and a still shot
   between two keyframes eased out of and into them (:func:`still_onto_keyframes`).

On the user's frames (:func:`fit_shot`): retimed from the model's frame rate to the requested
one (:func:`retime`), cut or retimed to the requested length (:func:`fit_length`) and, when
asked, trimmed after the motion (:func:`trim_padding`).
"""

from __future__ import annotations

import numpy as np
import torch

from cinecam.data.representation import (
    N_FEATURES,
    Normaliser,
    features_to_local,
    local_to_features,
)
from cinecam.diffusion.projection import default_window, project_ends
from cinecam.errors import InputError
from cinecam.model.seams import filter_seams


def finish_local(
    x0: torch.Tensor,
    kf_local: np.ndarray,
    kf_mask: np.ndarray,
    normaliser: Normaliser,
    *,
    inpainted: bool,
    snap_keyframes: bool,
    projected: bool,
    seam_filter: float,
    hold_channel: bool,
) -> np.ndarray:
    """Steps 1-4 of the module docstring: sampled features -> local frames.

    Args:
        x0: (B, T, C) float64 sampled features (the model's standardised space; with a hold
            channel, it is the last of the C channels).
        kf_local: (B, 2, 5) start / end keyframes in local units; ``kf_mask`` (B, 2) bool says
            which are given.
        normaliser: the model's feature normaliser.
        inpainted: the keyframes were imposed on the noisy sample (they are exact already).
        snap_keyframes: conditioned keyframes are made exact (:func:`snap_to_keyframes`);
            False (and not inpainted) leaves the network's own output, ends and hold included.
        projected: the sampler's keyframe projection ran (the arrival test of
            :func:`held_from` can then trust the network's end pose).
        seam_filter: the seam filter's time scale in model frames (0 = off).
        hold_channel: whether the model marks its end of motion in a last channel.

    Returns:
        (B, T, 5) float64 local frames; screen positions in [-1, 1].
    """
    frames = x0.shape[1]
    pinned = inpainted or snap_keyframes  # else: the network's raw output
    held = still = None
    if hold_channel:  # the network's own end of motion, where the keyframes allow one
        held = hold_start(x0[..., -1].numpy())
        if pinned:
            # a still shot: held before an end keyframe leaves room to fade into it
            last = frames - 1
            still = (held < last) & (held_from(held, kf_mask, frames) >= last)
            # the arrival test wants the projection to have met the end keyframe
            raw = normaliser.decode(x0[..., :N_FEATURES]).numpy() if projected else None
            held = held_from(held, kf_mask, frames, local=raw, kf_local=kf_local)
    x0 = filter_seams(x0, seam_filter, N_FEATURES, held)
    local = normaliser.decode(x0[..., :N_FEATURES]).numpy()  # (B, T, 5)
    local[..., 3:5] = np.clip(local[..., 3:5], -1.0, 1.0)
    if inpainted:  # inpainted frames are exact in local units too
        for j, n in enumerate((0, -1)):
            local[kf_mask[:, j], n] = kf_local[kf_mask[:, j], j]
    elif snap_keyframes and kf_mask.any():
        local = snap_to_keyframes(local, kf_local, kf_mask)
    if hold_channel:  # hold the pose exactly from there
        local = hold_padding(local, held, kf_local, kf_mask if pinned else None)
        if still is not None and still.any():
            local[still] = still_onto_keyframes(local[still], kf_local[still], kf_mask[still])
    return local


def fit_shot(
    local: np.ndarray, length: int, full: int, frames: int, trim: bool
) -> tuple[np.ndarray, int, dict]:
    """One sample (T, 5) of the model's frames, with ``length`` frames of motion, as the shot
    asked for: retimed to ``full`` frames (the model's duration at the requested fps), then
    fitted to ``frames`` (:func:`fit_length`) and, with ``trim``, cut after its motion
    (:func:`trim_padding`). Returns (local, motion length, extra); ``extra`` records a retime
    or a trim of the motion."""
    t_model = local.shape[0]
    if full != t_model:  # the model's own frame rate -> the requested one
        moved = length > 0
        local = retime(local, full)
        length = min(full, int(round((max(length, 1) - 1) * (full - 1) / (t_model - 1))) + 1)
        length = length if moved else 0
    local, length, extra = fit_length(local, length, frames)
    if trim:
        local, extra = trim_padding(local, length, extra)
    return local, length, extra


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

    The pipeline applies it to a shot the network holds from (nearly) its first frame when an
    end keyframe leaves no room for a hold (:func:`held_from`), e.g. a static prompt between two
    different keyframes: the network's frames there are held padding that jumps away from a
    contradicting start keyframe within a few frames. The pose held is the one at mid-shot,
    outside both projection windows (docs/MODEL.md, "Keyframes: a condition, a projection and a
    snap", has the jerk it saves; the ``keyframe_jerk`` protocol of ``cinecam evaluate`` measures
    it).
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
