"""The training loss: the parameterisation's MSE plus temporal differences at several strides."""

import dataclasses
import json

import pytest
import torch

from cinecam.diffusion.schedules import NoiseSchedule, ScheduleConfig
from cinecam.errors import InputError
from cinecam.model.config import RunConfig, get_config
from cinecam.train.loop import diffusion_loss

F_, C_ = 60, 6


class Fixed(torch.nn.Module):
    """An x0-predicting 'model' that always answers ``x0 + err``: the loss sees a known error."""

    def __init__(self, x0, err):
        super().__init__()
        self.out = x0 + err

    def forward(self, x_t, t, cond):
        return self.out


def _loss(err, strides, smooth_weight=2.0, x0=None, frame_weights=None):
    x0 = torch.zeros(4, F_, C_) if x0 is None else x0
    schedule = NoiseSchedule.from_config(ScheduleConfig(kind="cosine"))
    g = torch.Generator().manual_seed(0)
    return float(
        diffusion_loss(
            Fixed(x0, err),
            x0,
            None,
            schedule,
            "x0",
            g,
            smooth_weight,
            strides,
            frame_weights=frame_weights,
        )
    )


def _by_hand(err, strides, w=2.0):
    total = err.pow(2).mean()
    for k in strides:
        dv = err[:, k:] - err[:, :-k]
        total = total + w / k * dv.pow(2).mean() * F_ / 10.0
    return float(total)


def test_each_stride_adds_its_weighted_difference_term():
    g = torch.Generator().manual_seed(1)
    x0 = torch.randn(4, F_, C_, generator=g)
    err = 0.1 * torch.randn(4, F_, C_, generator=g)
    for strides in [(1,), (1, 4), (1, 4, 16), (2,)]:
        assert _loss(err, strides, x0=x0) == pytest.approx(_by_hand(err, strides), rel=1e-5)
    # Stride 1 alone is the loss every earlier run was trained with.
    assert _loss(err, (1,), x0=x0) == pytest.approx(
        float(err.pow(2).mean() + 2.0 * (err[:, 1:] - err[:, :-1]).pow(2).mean() * 6.0), rel=1e-5
    )
    # A stride as long as the sequence has no differences and is skipped.
    assert _loss(err, (1, F_), x0=x0) == pytest.approx(_by_hand(err, (1,)), rel=1e-5)


def test_long_strides_penalise_a_slow_drift_more_than_jitter():
    """Two errors of the same MSE: a slow creep of the held frames and frame-to-frame jitter.
    Stride-1 differences barely see the creep; strides 4 and 16 do."""
    n = torch.arange(F_, dtype=torch.float32)
    drift = (n / (F_ - 1) - 0.5)[None, :, None].expand(4, F_, C_).clone()
    jitter = torch.randn(4, F_, C_, generator=torch.Generator().manual_seed(2))
    jitter = jitter * drift.pow(2).mean().sqrt() / jitter.pow(2).mean().sqrt()
    assert drift.pow(2).mean() == pytest.approx(float(jitter.pow(2).mean()), rel=1e-5)
    gain_drift = _loss(drift, (1, 4, 16)) - _loss(drift, (1,))
    gain_jitter = _loss(jitter, (1, 4, 16)) - _loss(jitter, (1,))
    mse = float(drift.pow(2).mean())
    assert _loss(drift, (1,)) - mse < 0.05 * mse  # first differences barely see the creep
    assert gain_drift > 0.3 * mse  # strides 4 and 16 see it
    assert gain_jitter > gain_drift  # and still weigh jitter (all strides see white noise)


def test_strides_survive_the_checkpoint_config_and_old_configs_default_to_one():
    cfg = get_config("tiny").replace_train(smooth_strides=(1, 4, 16))
    back = RunConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back == cfg and back.train.smooth_strides == (1, 4, 16)
    old = cfg.to_dict()
    del old["train"]["smooth_strides"]
    assert RunConfig.from_dict(old).train.smooth_strides == (1,)
    assert dataclasses.replace(cfg.train, smooth_strides=(1,)) == get_config("tiny").train


def test_high_noise_share_draws_from_the_top_and_share_zero_is_the_old_draw():
    from cinecam.train.loop import sample_timesteps

    # share 0 is exactly the uniform draw every earlier run made (same generator state after)
    g1, g2 = torch.Generator().manual_seed(3), torch.Generator().manual_seed(3)
    assert torch.equal(sample_timesteps(64, 1000, g1), torch.randint(0, 1000, (64,), generator=g2))
    assert torch.equal(torch.rand(4, generator=g1), torch.rand(4, generator=g2))
    # share 1: every timestep in [ceil(0.95 T), T)
    t = sample_timesteps(5000, 1000, torch.Generator().manual_seed(0), (1.0, 0.95))
    assert int(t.min()) >= 950 and int(t.max()) <= 999
    # share 0.5 from 0.9: half from the top tenth, plus the uniform half's own tenth
    t = sample_timesteps(20000, 1000, torch.Generator().manual_seed(0), (0.5, 0.9))
    assert float((t >= 900).float().mean()) == pytest.approx(0.55, abs=0.02)
    assert int(t.min()) == 0
    # a start at the very top still draws a valid timestep
    t = sample_timesteps(10, 1000, torch.Generator().manual_seed(0), (1.0, 0.9999))
    assert bool((t == 999).all())


def test_high_noise_settings_survive_the_checkpoint_config_and_old_configs_default_to_uniform():
    cfg = get_config("tiny").replace_train(high_noise_share=0.5, high_noise_from=0.95)
    back = RunConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back.train.high_noise_share == 0.5 and back.train.high_noise_from == 0.95
    old = cfg.to_dict()
    del old["train"]["high_noise_share"], old["train"]["high_noise_from"]
    assert RunConfig.from_dict(old).train.high_noise_share == 0.0


def test_start_weight_weighs_the_first_frames_and_zero_is_the_old_loss():
    from cinecam.train.loop import start_frame_weights

    assert start_frame_weights(300, 0.0) is None  # every earlier run's loss
    w = start_frame_weights(300, 8.0)
    assert w.shape == (300,) and float(w.mean()) == pytest.approx(1.0, rel=1e-6)
    # the ramp covers the first 15 frames (a 20th), frame 0 weighs 9 times a later frame
    assert float(w[0] / w[20]) == pytest.approx(9.0, rel=1e-5)
    assert float(w[14] / w[20]) > 1.0 and float(w[15]) == pytest.approx(float(w[299]))
    assert bool((w[1:16] <= w[:15]).all())
    assert float(start_frame_weights(60, 8.0)[0] / start_frame_weights(60, 8.0)[10]) == 9.0
    # an error on frame 0 costs more than the same error on a held frame; uniform weights
    # reproduce the plain MSE
    w60 = start_frame_weights(F_, 8.0)
    early, late = torch.zeros(4, F_, C_), torch.zeros(4, F_, C_)
    early[:, 0], late[:, 40] = 0.3, 0.3
    assert _loss(early, (1,), 0.0, frame_weights=w60) > 5 * _loss(
        late, (1,), 0.0, frame_weights=w60
    )
    err = 0.1 * torch.randn(4, F_, C_, generator=torch.Generator().manual_seed(5))
    assert _loss(err, (1, 4), frame_weights=torch.ones(F_)) == pytest.approx(_loss(err, (1, 4)))


def test_end_weight_gives_every_shot_end_the_same_extra_weight_however_long_it_holds():
    from cinecam.train.loop import end_frame_weights, start_frame_weights

    t = 60
    hold = torch.ones(3, t)
    hold[0, 54:] = -1.0  # a slow move: 6 held frames
    hold[1, 18:] = -1.0  # a fast one: 42 held frames
    hold[2, :] = -1.0  # a static shot: held everywhere
    w = end_frame_weights(hold, 8.0)
    assert w.shape == (3, t) and float(w.mean()) == pytest.approx(1.0, rel=1e-6)
    # each moving shot's held frames gain 8 * K (K = 3 frames) over its moving frames' weight
    for i in (0, 1):
        held, base = hold[i] < 0, float(w[i, 0])
        assert float((w[i, held] - base).sum()) == pytest.approx(8.0 * 3 * base, rel=1e-5)
        assert float(w[i, ~held].std()) < 1e-6
    assert float(w[2].std()) < 1e-6  # a static shot: spread evenly over the whole shot
    # so a slow move's held frame gains 7 times what a fast one's does
    assert float(w[0, -1] - w[0, 0]) == pytest.approx(7.0 * float(w[1, -1] - w[1, 0]), rel=1e-5)
    # with the start weights: their product, still of mean 1
    ws = end_frame_weights(hold, 8.0, start_frame_weights(t, 8.0))
    assert float(ws.mean()) == pytest.approx(1.0, rel=1e-6)
    assert float(ws[0, 0] / ws[0, 10]) == pytest.approx(9.0, rel=1e-5)
    # in the loss, (B, T) weights: an error on the slow shot's held end costs more
    x0, err = torch.zeros(3, F_, C_), torch.zeros(3, F_, C_)
    err[0, -1] = 0.3
    plain = _loss(err, (1,), 0.0, x0=x0)
    weighted = _loss(err, (1,), 0.0, x0=x0, frame_weights=w)
    assert weighted == pytest.approx(float(w[0, -1]) * plain, rel=1e-5) and weighted > 3 * plain
    assert _loss(err, (1,), 0.0, x0=x0, frame_weights=torch.ones(3, F_)) == pytest.approx(plain)


@pytest.mark.parametrize(
    "field, value", [("start_weight", 8.0), ("end_weight", 8.0), ("path_weight", 2.0)]
)
def test_a_loss_setting_survives_the_checkpoint_config_and_old_configs_default_to_off(field, value):
    cfg = get_config("tiny").replace_train(**{field: value})
    back = RunConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert getattr(back.train, field) == value
    old = cfg.to_dict()
    del old["train"][field]
    assert getattr(RunConfig.from_dict(old).train, field) == 0.0


@pytest.mark.parametrize("field", ["keyframe_noise", "input_perturbation"])
def test_a_removed_setting_is_read_at_its_old_default_and_refused_otherwise(field):
    """Checkpoints made before a setting was removed store it; at 0 (all of them) it is read
    and dropped, any other value is a one-line refusal."""
    old = get_config("tiny").to_dict()
    old["train"][field] = 0.0
    assert RunConfig.from_dict(old) == get_config("tiny")
    old["train"][field] = 0.1
    with pytest.raises(InputError, match=f"{field} is no longer a training setting"):
        RunConfig.from_dict(old)


def _features(local):
    """Standardised features of (B, T, 5) local frames under a fixed normaliser."""
    from cinecam.data.representation import Normaliser

    norm = Normaliser(mean=(0.0, 0.0, 0.0, 0.5, 0.0, 0.0), std=(1.0, 0.6, 0.5, 0.6, 0.3, 0.3))
    return torch.as_tensor(norm.encode(local), dtype=torch.float32), norm


def _pan(d0, drift, frames=40):
    """(1, frames, 5) a pan from the camera's side (x = d0): z slides from -d0 to d0, and x
    drifts sideways by ``drift`` times d0 over the shot (0: the data's pan)."""
    import numpy as np

    s = np.linspace(0.0, 1.0, frames)
    local = np.zeros((1, frames, 5))
    local[0, :, 0] = d0 * (1.0 + drift * s)
    local[0, :, 2] = d0 * (2 * s - 1)
    return local


def test_path_loss_is_zero_on_the_true_path_and_the_same_drift_costs_the_same_at_every_scale():
    from cinecam.train.loop import path_loss

    costs = []
    for d0 in (0.2, 3.0):  # a close-up and a long shot
        x0, norm = _features(_pan(d0, 0.0))
        drifted, _ = _features(_pan(d0, 0.1))
        assert float(path_loss(x0, x0, norm, (1, 4, 16))) == pytest.approx(0.0, abs=1e-9)
        costs.append(float(path_loss(drifted, x0, norm, (1, 4, 16))))
    assert costs[0] > 0
    assert costs[0] == pytest.approx(costs[1], rel=0.02)  # relative to the distance
    # more drift costs more; a prediction far off the data's range stays finite
    x0, norm = _features(_pan(1.0, 0.0))
    more, _ = _features(_pan(1.0, 0.3))
    drifted, _ = _features(_pan(1.0, 0.1))
    assert float(path_loss(more, x0, norm, (4,))) > float(path_loss(drifted, x0, norm, (4,)))
    wild = x0.clone()
    wild[..., 0] = 1e4  # log d of e^10000
    assert torch.isfinite(path_loss(wild, x0, norm, (1,)))


def test_path_weight_adds_the_path_loss_and_needs_the_normaliser():
    from cinecam.train.loop import path_loss

    schedule = NoiseSchedule.from_config(ScheduleConfig(kind="cosine"))
    x0, norm = _features(_pan(1.0, 0.0))
    err = _features(_pan(1.0, 0.2))[0] - x0
    model = Fixed(x0, err)

    def loss(**kw):
        g = torch.Generator().manual_seed(0)
        return float(diffusion_loss(model, x0, None, schedule, "x0", g, 0.0, (1, 4), **kw))

    base = loss()
    with_path = loss(path_weight=3.0, normaliser=norm)
    assert with_path == pytest.approx(base + 3.0 * float(path_loss(x0 + err, x0, norm, (1, 4))))
    assert loss(path_weight=0.0, normaliser=norm) == pytest.approx(base)
    with pytest.raises(ValueError, match="normaliser"):
        loss(path_weight=1.0)


def test_a_path_mask_keeps_the_term_of_the_marked_sequences_only():
    from cinecam.train.loop import path_loss

    x0 = torch.cat([_features(_pan(1.0, 0.0))[0], _features(_pan(0.5, 0.0))[0]])  # (2, T, C)
    norm = _features(_pan(1.0, 0.0))[1]
    pred = torch.cat([_features(_pan(1.0, 0.2))[0], _features(_pan(0.5, 0.1))[0]])
    whole = float(path_loss(pred, x0, norm, (1, 4)))
    ones = float(path_loss(pred, x0, norm, (1, 4), torch.ones(2)))
    first = float(path_loss(pred, x0, norm, (1, 4), torch.tensor([1.0, 0.0])))
    second = float(path_loss(pred, x0, norm, (1, 4), torch.tensor([0.0, 1.0])))
    assert ones == pytest.approx(whole)  # no mask = a mask of ones
    assert first + second == pytest.approx(whole)  # the batch mean counts the others as 0
    assert first > second > 0  # the first drifts twice as far
    assert float(path_loss(pred, x0, norm, (1, 4), torch.zeros(2))) == 0.0
    # diffusion_loss hands the mask on: a mask of zeros is the loss without the path term
    schedule = NoiseSchedule.from_config(ScheduleConfig(kind="cosine"))
    model = Fixed(x0, pred - x0)

    def loss(**kw):
        g = torch.Generator().manual_seed(0)
        return float(diffusion_loss(model, x0, None, schedule, "x0", g, 0.0, (1, 4), **kw))

    base = loss()
    assert loss(path_weight=2.0, normaliser=norm, path_mask=torch.zeros(2)) == pytest.approx(base)
    masked = loss(path_weight=2.0, normaliser=norm, path_mask=torch.tensor([1.0, 0.0]))
    assert masked == pytest.approx(base + 2.0 * first)
