"""The motion checks (eval/checks.py) and the filmmaker-prompt scoring (eval/prompts.py) on
trajectories whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from cinecam.data.synthetic.generator import generate_sequences
from cinecam.errors import InputError
from cinecam.eval.checks import (
    arrival_frame,
    jerk_by_frame,
    jerk_profile,
    seam_jerk,
    seam_mask,
    settle_deviation,
    shot_regions,
    velocity_check,
)
from cinecam.eval.metrics import jerk


def _dolly(n: int = 20, frames: int = 60) -> np.ndarray:
    """(n, F, 5) smooth push-ins: distance 4 -> 2 along a cosine ease, at slightly different
    heights (constant screen position)."""
    s = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, frames))  # (F,)
    x = np.zeros((n, frames, 5))
    x[..., 2] = 4.0 - 2.0 * s[None]
    x[..., 1] = np.linspace(0.1, 0.5, n)[:, None]
    return x


def test_jerk_by_frame_agrees_with_the_metric():
    x = _dolly()
    x[:, :, 0] += np.sin(np.arange(60) / 3.0)[None] * 0.05
    assert jerk_by_frame(x, 30.0).shape == (20, 57)
    assert jerk_by_frame(x, 30.0).mean() == pytest.approx(jerk(x, 30.0))


def test_regions_cover_the_shot_once():
    masks = shot_regions(300)
    total = sum(m.astype(int) for m in masks.values())
    assert np.all(total == 1)
    # the ends hold the first and last 15 frames' centres; the window up to 60
    assert masks["ends"][:14].all() and not masks["ends"][14]
    assert masks["window"][14:59].all() and masks["middle"][59]


def test_a_jerk_spike_at_the_end_shows_in_the_ends_and_the_worst_share():
    smooth = _dolly()
    spiked = smooth.copy()
    spiked[0, -2:, 2] += 0.3  # one sample jumps onto a keyframe in its last two frames
    a, b = jerk_profile(smooth, 30.0), jerk_profile(spiked, 30.0)
    assert b["jerk_ends"] > 20 * a["jerk_ends"]
    assert b["jerk_middle"] == pytest.approx(a["jerk_middle"])
    assert b["jerk_median"] == pytest.approx(a["jerk_median"], rel=0.05)
    # one of 20 samples is the worst 5%: it carries most of the jerk once it spikes
    assert a["jerk_worst"] < 10.0 and b["jerk_worst"] > 50.0


def test_a_step_at_every_patch_boundary_is_a_seam():
    frames, patch = 60, 10
    smooth = _dolly(frames=frames)
    stepped = smooth.copy()
    for k in range(patch, frames, patch):
        stepped[:, k:, 2] += 0.02  # each patch starts a little farther out
    a, b = seam_jerk(smooth, 30.0, patch), seam_jerk(stepped, 30.0, patch)
    assert 0.5 < a["seam_ratio"] < 2.0
    assert b["seam_ratio"] > 10.0
    assert b["inside_jerk"] == pytest.approx(a["inside_jerk"], rel=1e-6)
    # the same steps half a patch off the boundaries are not at the seams
    off = smooth.copy()
    for k in range(patch // 2, frames, patch):
        off[:, k:, 2] += 0.02
    assert seam_jerk(off, 30.0, patch)["seam_ratio"] < 1.0


def test_seam_mask_marks_the_differences_that_cross_a_boundary():
    m = seam_mask(13, 5)  # differences 0..9; frames n..n+3 cross 5 or 10 for n = 2..4, 7..9
    assert np.flatnonzero(m).tolist() == [2, 3, 4, 7, 8, 9]
    with pytest.raises(InputError):
        seam_mask(13, 0)


def test_velocity_check_of_real_shots_and_of_a_camera_that_never_settles():
    real = generate_sequences(300, seed=4, frames=60)
    words = [m["velocity"] for m in real.meta]
    local = real.local.astype(np.float64)
    rows = velocity_check(local, words, real.length)
    assert set(rows) == {"fast", "normal", "slow"}
    for r in rows.values():
        assert r["velocity_pct"] == pytest.approx(100.0)
        assert r["settled_pct"] == pytest.approx(100.0)
        assert 0.8 < r["arrival_ratio"] <= 1.05
    # the same shots with a slow drift after the move: it ends later and never holds still
    drift = local.copy()
    for i, n in enumerate(real.length):
        tail = np.arange(60 - n)
        drift[i, n:, :3] *= (1.0 + 0.004 * tail)[:, None]
    bad = velocity_check(drift, words, real.length)
    assert bad["fast"]["settled_pct"] < 10.0
    assert bad["fast"]["arrival_ratio"] > rows["fast"]["arrival_ratio"] + 0.3
    assert bad["fast"]["velocity_pct"] < rows["fast"]["velocity_pct"]


def test_arrival_and_settle_of_a_still_camera():
    x = np.zeros((2, 30, 5))
    x[..., 2] = 3.0
    assert arrival_frame(x).tolist() == [0, 0]
    assert settle_deviation(x, [10, 28]).tolist()[0] == 0.0
    assert np.isnan(settle_deviation(x, [10, 28])[1])  # no frames left after the move


def test_velocity_check_refuses_mismatched_rows():
    with pytest.raises(InputError, match="words"):
        velocity_check(_dolly(3), ["fast"], [10, 10, 10])
