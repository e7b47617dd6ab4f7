"""The shipped models load offline and generate what the prompt asks (a few steps)."""

import os

import numpy as np
import pytest
import torch

from cinecam.pipeline import ASSETS, SHIPPED_MODELS, CameraPipeline, SamplingConfig

pytestmark = pytest.mark.skipif(
    not (ASSETS / SHIPPED_MODELS["cinecam-60"]).is_file(), reason="shipped model not installed"
)


@pytest.fixture(scope="module")
def pipe():
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    return CameraPipeline.from_pretrained()


def test_default_model_gives_300_frames_at_30_fps(pipe):
    assert pipe.output_frames(30.0) == 300 and pipe.info["name"] == "cinecam-60"
    assert CameraPipeline.from_pretrained("cinecam-300").frames == 300
    assert (ASSETS / "cinecam-300.safetensors").stat().st_size < 30e6
    assert (ASSETS / "cinecam-60.safetensors").stat().st_size < 30e6


def test_shipped_cards_hold_the_measured_guidance_interval(pipe):
    """The .json card's ``sampling`` object is what the pipeline samples with."""
    import json

    for name, interval in (("cinecam-60", (0.1, 0.9)), ("cinecam-300", (0.0, 0.95))):
        model = pipe if name == "cinecam-60" else CameraPipeline.from_pretrained(name)
        card = json.loads((ASSETS / f"{name}.json").read_text())
        assert model.sampling.guidance_interval == interval
        assert tuple(card["sampling"]["guidance_interval"]) == interval
        assert not any(k.startswith("default_guidance") for k in card)
        assert model.sampling == SamplingConfig.from_dict(card["sampling"])


def test_shipped_cards_hold_the_measured_guidance_start(pipe):
    """cinecam-300 ramps its guidance over the first 5% of the frames; cinecam-60 does not."""
    import json

    for name, start in (("cinecam-60", (0.0, 1.0)), ("cinecam-300", (0.05, 1.0))):
        model = pipe if name == "cinecam-60" else CameraPipeline.from_pretrained(name)
        card = json.loads((ASSETS / f"{name}.json").read_text())
        assert model.sampling.guidance_start == start
        assert tuple(card["sampling"].get("guidance_start", (0.0, 1.0))) == start
    shot = CameraPipeline.from_pretrained("cinecam-300")("The camera pans.", steps=2)[0]
    assert shot.extra["guidance_start"] == [0.05, 1.0]


def test_orbit_prompt_orbits(pipe):
    from cinecam.eval.classifier import load_classifier, predict

    trajs = pipe(
        "The camera orbits around the character.",
        num_samples=8,
        steps=8,
        generator=torch.Generator().manual_seed(0),
    )
    local = np.stack([t.local for t in trajs])
    assert local.shape == (8, 300, 5) and np.isfinite(local).all()
    classes = predict(load_classifier(), local)
    assert (classes == 5).mean() >= 0.75, classes
    theta = np.unwrap(np.arctan2(local[..., 0], local[..., 2]), axis=1)
    assert np.median(np.abs(theta[:, -1] - theta[:, 0])) > np.pi / 4  # it really turns


def test_orbit_starts_and_ends_on_the_named_views(pipe):
    """The shipped model reads which view an orbit starts on and which it ends on."""
    from cinecam.data.synthetic.properties import classify_view
    from cinecam.geometry.conventions import cartesian_to_spherical

    assert pipe.config.text_clauses == "transitions"
    prompt = "The camera orbits around him. The view changes from the front to the left side."
    # the prompt reader rewrites it into the captions' own sentence, cut at its change
    assert pipe.prompt_clauses(prompt)[1:] == [
        "It starts from the front.",
        "ends from the left side.",
    ]
    trajs = pipe(prompt, num_samples=8, steps=8, generator=torch.Generator().manual_seed(3))
    starts, ends = [], []
    for t in trajs:
        _, _, theta = cartesian_to_spherical(t.local[:, :3])
        last = max(t.motion_length, 1) - 1
        starts.append(classify_view(theta[0], tol=np.pi))  # the nearest named view
        ends.append(classify_view(theta[last], tol=np.pi))
    assert starts.count("front") >= 6 and ends.count("left") >= 6, (starts, ends)


def test_quick_start_prompt_starts_on_a_long_shot(pipe):
    """The README's prompt names the movement and the change in one sentence."""
    from cinecam.data.synthetic.properties import SCALES

    prompt = (
        "The camera pushes in from a long shot to a close-up. Low angle. "
        "The character is on the left of the frame."
    )
    clauses = pipe.prompt_clauses(prompt)  # the reader's caption sentences, cut at the change
    assert clauses[0] == "The camera pushes in on the character."
    assert "The camera moves from a long shot." in clauses and "to a close-up." in clauses
    trajs = pipe(prompt, num_samples=16, steps=8, generator=torch.Generator().manual_seed(0))
    d0 = np.array([np.linalg.norm(t.local[0, :3]) for t in trajs])
    lo, hi = SCALES["long"]
    assert np.mean((d0 >= lo * 0.9) & (d0 <= hi * 1.1)) >= 0.75, d0


def test_quick_start_prompt_ends_on_a_close_up(pipe):
    """The README's prompt ends on a close-up (distance in the close-up band of
    ``SCALES``, character heights) in at least 20 of 32 samples at 8 steps; the shipped
    ``cinecam-60`` gives 23, the other 9 nearer (an extreme close-up). The end weight
    (docs/MODEL.md, "Training losses and weights") is what keeps a model from ending past it."""
    from cinecam.data.synthetic.properties import SCALES

    prompt = (
        "The camera pushes in from a long shot to a close-up. Low angle. "
        "The character is on the left of the frame."
    )
    trajs = pipe(prompt, num_samples=32, steps=8, generator=torch.Generator().manual_seed(0))
    d1 = np.array([np.linalg.norm(t.local[-1, :3]) for t in trajs])
    lo, hi = SCALES["close_up"]
    assert np.sum((d1 >= lo) & (d1 < hi)) >= 20, d1


@pytest.mark.parametrize(
    "prompt, clause, way",
    [
        (
            "The camera pans from left to right.",
            "The camera pans to follow the character.",
            "right",
        ),
        ("Pan right to left.", "The camera pans to follow the character.", "left"),
    ],
)
def test_a_pan_from_side_to_side_turns_that_way(pipe, prompt, clause, way):
    """ "from left to right" is a pan's direction, not a start and an end view (and the
    direction rule adds the captions' sentence for it)."""
    from cinecam.eval.attributes import turn_direction

    assert pipe.prompt_clauses(prompt) == [clause, f"It pans to the {way}."]
    trajs = pipe(prompt, num_samples=8, steps=8, generator=torch.Generator().manual_seed(0))
    got = turn_direction(np.stack([t.local for t in trajs]), ["pan"] * 8)
    assert list(got).count(way) >= 6, got


def test_push_in_gets_closer(pipe):
    trajs = pipe(
        "The camera pushes in from a long shot to a close-up.",
        num_samples=8,
        steps=8,
        generator=torch.Generator().manual_seed(1),
    )
    d = np.stack([np.linalg.norm(t.local[:, :3], axis=1) for t in trajs])
    assert np.median(d[:, -1] / d[:, 0]) < 0.6


def test_keyframes_hold_on_the_shipped_model(pipe):
    # a push in that the keyframes agree with: same direction and screen position, closer
    start = np.array([0.0, 0.1, 1.6, -0.4, 0.0])
    end = np.array([0.0, 0.1 * 0.3 / 1.6, 0.3, -0.4, 0.0])
    tr = pipe(
        "The camera pushes in.",
        start_keyframe=start,
        end_keyframe=end,
        steps=8,
        generator=torch.Generator().manual_seed(2),
    )[0]
    np.testing.assert_allclose(tr.local[0], start, atol=1e-9)
    np.testing.assert_allclose(tr.local[-1], end, atol=1e-9)
    # the network's own residual (no snapping) is small too: the median over 16 samples of the
    # position error relative to the camera distance, and of the screen error
    n = 16
    cond = pipe.conditioning(
        [["The camera pushes in."]] * n, np.repeat(start[None], n, 0), np.repeat(end[None], n, 0)
    )
    raw = pipe.sampling.replace(steps=8, snap_keyframes=False, keyframe_projection=0)
    raw = pipe.sample_local(cond, raw, torch.Generator().manual_seed(2)).local
    for frame, kf in ((0, start), (-1, end)):
        rel = np.linalg.norm(raw[:, frame, :3] - kf[:3], axis=1) / np.linalg.norm(kf[:3])
        screen = np.abs(raw[:, frame, 3:] - kf[3:]).max(axis=1)
        assert np.median(rel) < 0.1 and np.median(screen) < 0.1, (frame, rel, screen)


def test_velocity_words_set_the_motion_length_and_the_padding_holds(pipe):
    """ "fast" ends the move early and the camera then holds still; "slow" takes the shot."""
    g = lambda: torch.Generator().manual_seed(2)  # noqa: E731
    prompt = "The camera pushes in from a long shot to a close-up. {} camera movement."
    fast = pipe(prompt.format("Fast"), num_samples=8, steps=8, generator=g(), trim=True)
    slow = pipe(prompt.format("Slow"), num_samples=8, steps=8, generator=g())
    fast_len = np.median([t.motion_length for t in fast])
    slow_len = np.median([t.motion_length for t in slow])
    assert 60 <= fast_len <= 130 and slow_len >= 220, (fast_len, slow_len)  # 30 fps frames
    assert all(t.n_frames == t.motion_length for t in fast if 2 <= t.motion_length < 300)
    held = [t.local for t in slow if t.motion_length < 290]
    for x in held:  # after the move: exactly the same camera
        assert np.ptp(x[-5:], axis=0).max() < 1e-9


def test_cinecam_300_orbits_the_way_the_words_say():
    """The same seeds turn an orbit the way its direction sentence names, not the way the starting
    noise leans: at least 9 of 16 each way and 22 of the 32 together (the shipped ``cinecam-300``:
    12 and 14). A model trained without high-noise timesteps reads the turn off the noise
    (docs/MODEL.md, "Training losses and weights", high-noise share)."""
    from cinecam.eval.attributes import turn_direction

    long = CameraPipeline.from_pretrained("cinecam-300")
    got = {}
    for way in ("clockwise", "counter-clockwise"):
        trajs = long(
            f"The camera orbits around the character. It turns {way}.",
            num_samples=16,
            steps=8,
            generator=torch.Generator().manual_seed(0),
        )
        local = np.stack([t.local for t in trajs])
        got[way] = list(turn_direction(local, ["orbit"] * 16))
    right = got["clockwise"].count("clockwise"), got["counter-clockwise"].count("counter_clockwise")
    assert min(right) >= 9 and sum(right) >= 22, got


STILL_START = [0.124, -0.061, -0.12, 0.683, 0.387]
STILL_END = [1.725, -0.85, -1.667, 0.683, 0.387]


@pytest.fixture(scope="module")
def still_prompt_between_keyframes():
    """8 samples of cinecam-300 for a static prompt given two different keyframes (the
    far-to-style protocol's conflict)."""
    pipe = CameraPipeline.from_pretrained("cinecam-300")
    return pipe(
        "The camera stays still. Close-up.",
        num_samples=8,
        steps=8,
        start_keyframe=STILL_START,
        end_keyframe=STILL_END,
        generator=torch.Generator().manual_seed(0),
    )


def _peak_accel_over_speed(local: np.ndarray) -> float:
    p = local[:, :3]
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1).mean()
    return float(np.linalg.norm(np.diff(p, n=2, axis=0), axis=1).max() / speed)


def test_cinecam_300_static_prompt_between_two_keyframes_moves_without_a_jump(
    still_prompt_between_keyframes,
):
    """Where the network marks the hold from frame 0, the hold is dropped when the end keyframe
    leaves no room to fade onto it, or when the hold starts far short of it (``held_from``), so
    the seam filter covers the whole move and no patch seam (frames 9|10, ...) is left as a jump:
    every sample's peak acceleration is under 12 times its mean speed (both per frame;
    the shipped ``cinecam-300``: 0.21 to 1.67), and both keyframes are met."""
    for t in still_prompt_between_keyframes:
        assert _peak_accel_over_speed(t.local) < 12
        np.testing.assert_allclose(t.local[[0, -1]], [STILL_START, STILL_END], atol=1e-6)


def test_cinecam_300_still_shot_between_two_keyframes_eases_out_holds_and_eases_in(
    still_prompt_between_keyframes,
):
    """A shot the network holds from (nearly) frame 0 is held at its mid-shot pose over the
    middle three fifths and eased out of and into the keyframes with the projection's cosine
    step (``still_onto_keyframes``): at least 3 of these 8 samples, each with a peak
    acceleration under half its mean speed (the shipped ``cinecam-300``: 4 samples, 0.21 to
    0.24)."""
    trajs = still_prompt_between_keyframes
    t = trajs[0].n_frames
    still = [tr for tr in trajs if np.ptp(tr.local[t // 5 : t - t // 5], axis=0).max() == 0]
    assert len(still) >= 3
    for tr in still:
        assert _peak_accel_over_speed(tr.local) < 0.5
        np.testing.assert_allclose(tr.local[[0, -1]], [STILL_START, STILL_END], atol=1e-6)


def test_cinecam_300_push_in_starts_on_the_named_framing():
    """A push-in starts on the framing its prompt names: the first frame's distance (character
    heights) is in the long-shot band (1.2-2) in at least 22 of 32 samples, and in the medium
    band (0.6-1.2) in at least 26 of 32. Sampled as users get it: the default 20 steps. A prompt
    names the start framing in one frame and the end framing in the whole held padding; the
    start weight is what keeps the start from drifting far (docs/MODEL.md, "Training losses and
    weights")."""
    long = CameraPipeline.from_pretrained("cinecam-300")

    def starts(prompt: str) -> np.ndarray:
        trajs = long(prompt, num_samples=32, generator=torch.Generator().manual_seed(1))
        return np.array([np.linalg.norm(t.local[0, :3]) for t in trajs])

    far = starts("The camera pushes in from a long shot to a close-up.")
    mid = starts("The camera pushes in. The camera moves from a medium shot to a close-up.")
    # the shipped cinecam-300: 27 of 32 on a long shot, the other 5 farther (median 1.78), and 32
    # on a medium one (other checkpoints: experiments/results/push_in_start*.json; experiments/,
    # at 179469c)
    assert np.sum((far >= 1.2) & (far <= 2.0)) >= 22, far
    assert np.sum((mid >= 0.6) & (mid <= 1.2)) >= 26, mid
