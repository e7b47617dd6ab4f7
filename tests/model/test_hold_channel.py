"""The hold channel: the network marks where a move ends and the pipeline holds the pose there."""

import dataclasses

import numpy as np
import pytest
import torch

from cinecam.data.representation import hold_flags
from cinecam.errors import InputError
from cinecam.model.conditioning import Conditioning
from cinecam.model.denoiser import CameraDenoiser, DenoiserConfig, add_hold_channel
from cinecam.pipeline import (
    SamplingConfig,
    held_from,
    hold_padding,
    hold_start,
    still_onto_keyframes,
)

CFG = DenoiserConfig(frames=24, patch=4, width=32, layers=2, heads=2, keyframes_in_null=True)


def _cond(b, channels, g):
    text = torch.randn(b, 3, CFG.text_dim, generator=g)
    mask = torch.tensor([[True, True, False]] * b)
    kfs = torch.randn(b, 2, channels, generator=g)
    kf_mask = torch.tensor([[True, False], [False, True], [True, True]][:b])
    return Conditioning(text, mask, kfs, kf_mask, torch.zeros(b, dtype=torch.bool))


def test_grown_model_computes_what_the_old_one_did():
    g = torch.Generator().manual_seed(0)
    old = CameraDenoiser(CFG)
    for p in old.parameters():  # the read-out starts at zero; give every weight a value
        torch.nn.init.normal_(p, std=0.1, generator=g)
    new_cfg = dataclasses.replace(CFG, channels=7, hold_channel=True)
    new = CameraDenoiser(new_cfg)
    new.load_state_dict(add_hold_channel(old.state_dict(), CFG))
    x = torch.randn(3, 24, 6, generator=g)
    cond6 = _cond(3, 6, g)
    flag = torch.randn(3, 24, 1, generator=g)  # whatever the noisy flag holds
    kf7 = torch.cat([cond6.keyframes, torch.randn(3, 2, 1, generator=g)], dim=-1)
    cond7 = Conditioning(cond6.text, cond6.text_mask, kf7, cond6.keyframe_mask, cond6.drop)
    t = torch.tensor([5, 500, 999])
    with torch.no_grad():
        a = old(x, t, cond6)
        b = new(torch.cat([x, flag], -1), t, cond7)
    torch.testing.assert_close(b[..., :6], a, rtol=1e-5, atol=1e-5)
    assert torch.all(b[..., 6] == 0)  # the flag's read-out starts at zero
    with pytest.raises(InputError, match="6-channel"):
        add_hold_channel(new.state_dict(), new_cfg)
    with pytest.raises(InputError, match="channels must be"):
        DenoiserConfig(channels=7)


def test_keyframe_flag_values_are_never_seen():
    g = torch.Generator().manual_seed(1)
    cfg = dataclasses.replace(CFG, channels=7, hold_channel=True)
    net = CameraDenoiser(cfg)
    for p in net.parameters():
        torch.nn.init.normal_(p, std=0.1, generator=g)
    x = torch.randn(3, 24, 7, generator=g)
    cond = _cond(3, 7, g)
    other = cond.keyframes.clone()
    other[..., -1] = 5.0
    cond2 = Conditioning(cond.text, cond.text_mask, other, cond.keyframe_mask, cond.drop)
    t = torch.tensor([10, 10, 10])
    with torch.no_grad():
        torch.testing.assert_close(net(x, t, cond), net(x, t, cond2))


def test_hold_flags_of_real_sequences():
    local = np.zeros((2, 10, 5))
    local[..., 2] = 1.0
    local[0, :4, 2] = np.linspace(2.0, 1.0, 4)  # 4 frames of motion: arrives at frame 3
    flags = hold_flags(local)
    assert flags[0].tolist() == [1, 1, 1] + [-1] * 7
    assert flags[1].tolist() == [-1] * 10  # static: held throughout


def test_hold_start_reads_the_flag():
    f = np.array(
        [
            [1, 1, 1, -1, -1, -1, -1, 0.3],  # last frame ignored (inpainting pins it)
            [1, -1, 1, 1, -1, -1, -1, -1],  # a blip before the real end
            [-1] * 8,
            [1] * 8,
            [1, 1, 1, 1, 1, 1, 1, -1],
        ],
        dtype=float,
    )
    assert hold_start(f).tolist() == [3, 4, 0, 7, 7]


def test_hold_padding_is_still_and_meets_the_end_keyframe():
    t = 40
    local = np.zeros((3, t, 5))
    local[..., 2] = np.linspace(2.0, 1.0, t)  # keeps creeping to the end
    start = np.array([20, 20, 1])
    kf = np.zeros((3, 2, 5))
    kf[:, 1, 2] = 1.2
    kf[:, 0] = local[:, 0]
    mask = np.array([[False, False], [True, True], [True, True]])
    out = hold_padding(local, start, kf, mask)
    np.testing.assert_array_equal(out[0, 20:], np.repeat(local[0, 20:21], 20, 0))
    np.testing.assert_array_equal(out[0, :21], local[0, :21])
    np.testing.assert_allclose(out[1, 20:], np.repeat(kf[1, 1:2], 20, 0))  # held at the keyframe
    corr = abs(kf[1, 1, 2] - local[1, 20, 2])  # 0.29, faded over t // 5 = 8 frames
    creep = 1.0 / (t - 1)  # the move's own step per frame
    # a cosine step of height c over w frames moves at most c * pi / (2 w) a frame: no jump
    assert np.abs(np.diff(out[1, :, 2])).max() <= corr * np.pi / 16 + creep
    longer = hold_padding(local, start, kf, mask, window=16)
    assert np.abs(np.diff(longer[1, :, 2])).max() <= corr * np.pi / 32 + creep
    np.testing.assert_array_equal(out[1, :12], local[1, :12])  # before the window: untouched
    np.testing.assert_array_equal(longer[1, :4], local[1, :4])
    # the window never reaches back past frame 0: a hold at frame 5 fades over 5 frames
    early = hold_padding(local, np.array([0, 5, 0]), kf, mask)
    np.testing.assert_array_equal(early[1, 0], local[1, 0])
    np.testing.assert_allclose(early[1, 5:], np.repeat(kf[1, 1:2], t - 5, 0))
    with pytest.raises(InputError, match="fade window"):
        hold_padding(local, start, kf, mask, window=0)
    np.testing.assert_array_equal(out[2], local[2])  # too early to fade past the start keyframe


def test_held_from_drops_a_hold_the_end_keyframe_leaves_no_room_for():
    both, end_only, none = [True, True], [False, True], [True, False]
    mask = np.array([both, both, both, end_only, end_only, none, both])
    start = np.array([0, 15, 16, 14, 15, 3, 299])
    # fade 300 // 20 = 15 frames before the hold, after frame 0 when the start is pinned too
    assert held_from(start, mask, 300).tolist() == [299, 299, 16, 299, 15, 3, 299]
    assert held_from(start, mask, 300, fade=2).tolist() == [299, 15, 16, 14, 15, 3, 299]
    assert held_from(start, None, 300).tolist() == start.tolist()
    assert held_from([5], [both], 300).dtype == np.int64


def test_held_from_drops_a_hold_that_stops_short_of_the_end_keyframe():
    t = 100
    local = np.zeros((3, t, 5))
    local[..., 2] = 1.0  # the camera 1 h in front, held from frame 50 in every row
    kf = np.zeros((3, 2, 5))
    kf[:, 1, 2] = [1.2, 1.4, 2.0]  # 0.2 / 1.2 is inside the 0.25 tolerance, 0.4 / 1.4 outside
    mask = np.ones((3, 2), bool)
    start = np.full(3, 50)
    assert held_from(start, mask, t, local=local, kf_local=kf).tolist() == [50, 99, 99]
    assert held_from(start, mask, t).tolist() == [50, 50, 50]  # without the frames: room only
    mask[:, 1] = False  # no end keyframe: the hold is the network's
    assert held_from(start, mask, t, local=local, kf_local=kf).tolist() == [50, 50, 50]


@pytest.fixture(scope="module")
def hold_pipe(tmp_path_factory, tiny_run, tiny_dataset, embedding_cache):
    """The tiny model grown by the hold channel and fine-tuned a few steps."""
    from cinecam.model.config import get_config
    from cinecam.pipeline import CameraPipeline
    from cinecam.train.loop import Trainer, prepare_data

    cfg = get_config("tiny")
    cfg = dataclasses.replace(
        cfg, denoiser=dataclasses.replace(cfg.denoiser, channels=7, hold_channel=True)
    ).replace_train(steps=12)
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    assert data.features.shape[-1] == 7 and set(data.features[..., 6].unique().tolist()) == {-1, 1}
    out = tmp_path_factory.mktemp("hold") / "run"
    Trainer(cfg, data, out, init_from=tiny_run / "checkpoint.safetensors").run()
    return CameraPipeline.from_pretrained(out, cache=embedding_cache)


def test_generated_padding_is_exactly_still(hold_pipe):
    from cinecam.data.motion import motion_length

    cond = hold_pipe.conditioning(["The camera pushes in fast."] * 8)
    g = torch.Generator().manual_seed(0)
    res = hold_pipe.sample_local(cond, SamplingConfig(steps=4, seam_filter=0), g)
    x = res.local
    for i, n in enumerate(res.motion_length):
        if 0 < n < x.shape[1]:  # held from its arrival frame n - 1 on
            np.testing.assert_array_equal(
                x[i, n - 1 :], np.repeat(x[i, n - 1 : n], x.shape[1] - n + 1, 0)
            )
    np.testing.assert_array_equal(res.motion_length, motion_length(x))
    # the seam filter eases the move into the same held pose: the still tail is exact and
    # starts where it did
    res_f = hold_pipe.sample_local(cond, SamplingConfig(steps=4), torch.Generator().manual_seed(0))
    still = lambda row: len(row) - np.argmax(np.any(row[::-1] != row[-1], axis=1))  # noqa: E731
    for i in range(len(x)):
        assert still(res_f.local[i]) == still(x[i])
        np.testing.assert_array_equal(res_f.local[i, still(x[i]) :], x[i, still(x[i]) :])
    # an end keyframe is met exactly, and the padding holds it
    end = np.array([0.1, 0.05, 0.6, 0.2, 0.0])
    cond = hold_pipe.conditioning(
        ["The camera pushes in fast."] * 8, None, np.repeat(end[None], 8, 0)
    )
    res = hold_pipe.sample_local(cond, SamplingConfig(steps=4), torch.Generator().manual_seed(1))
    np.testing.assert_allclose(res.local[:, -1], np.repeat(end[None], 8, 0), atol=1e-9)
    for mode in ("inpaint", "condition"):  # and through the user-facing call
        shots = hold_pipe(
            "The camera pushes in fast.",
            num_samples=2,
            steps=3,
            sampling=hold_pipe.sampling.replace(keyframe_mode=mode),
            end_keyframe=end,
            seed=2,
        )
        for s in shots:
            s.validate()
            np.testing.assert_allclose(s.local[-1], end, atol=1e-9)


def test_raw_keyframes_hold_the_reached_pose(hold_pipe):
    """``snap_keyframes=False`` (the evaluator's raw KF dist) must not pin the end keyframe."""
    end = np.array([0.1, 0.05, 0.6, 0.2, 0.0])
    cond = hold_pipe.conditioning(["The camera pushes in."] * 8, None, np.repeat(end[None], 8, 0))
    g = torch.Generator().manual_seed(1)
    raw = SamplingConfig(steps=4, snap_keyframes=False, keyframe_projection=0)
    raw = hold_pipe.sample_local(cond, raw, g).local
    assert not np.allclose(raw[:, -1], end[None], atol=1e-6)


def test_still_onto_keyframes_eases_out_holds_and_eases_in():
    t = 100
    local = np.zeros((2, t, 5))
    local[..., 2] = np.linspace(1.0, 3.0, t)  # padding that drifts; the mid-shot pose is held
    kf = np.zeros((2, 2, 5))
    kf[:, 0, 2], kf[:, 1, 2] = 0.5, 4.0
    kf[:, :, 3] = 0.2
    mask = np.array([[True, True], [False, True]])
    out = still_onto_keyframes(local, kf, mask)
    np.testing.assert_allclose(out[0, [0, -1]], kf[0])
    mid = local[:, t // 2]
    np.testing.assert_array_equal(out[:, 20:80], np.repeat(mid[:, None], 60, 1))  # T/5 window
    np.testing.assert_array_equal(out[1, :80], np.repeat(mid[1:2], 80, 0))  # no start keyframe
    z = out[0, :, 2]
    assert np.all(np.diff(z[:21]) >= 0) and np.all(np.diff(z[79:]) >= 0)  # eases, no overshoot
    # a cosine step starts and ends at rest: the first and last moves are the smallest
    steps = np.diff(z[:21])
    assert steps[0] < steps[10] and steps[-1] < steps[10]
    with pytest.raises(InputError, match="fade window"):
        still_onto_keyframes(local, kf, mask, window=51)
