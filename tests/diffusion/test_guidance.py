from dataclasses import dataclass

import pytest
import torch

from cinecam.diffusion import classifier_free_guidance, guided_model_output, make_guided_denoiser


@dataclass(frozen=True)
class Cond:
    """An opaque conditioning, as the model's would be."""

    text: torch.Tensor  # (B, E)

    @staticmethod
    def cat(a: "Cond", b: "Cond") -> "Cond":
        return Cond(torch.cat([a.text, b.text], dim=0))


class CountingNet:
    """A real (non-trivial) function of x, t and the conditioning that records its batch sizes."""

    def __init__(self):
        self.batches: list[int] = []
        g = torch.Generator().manual_seed(0)
        self.w = torch.randn(3, 5, generator=g)

    def __call__(self, x, t, cond):
        self.batches.append(x.shape[0])
        assert t.shape == (x.shape[0],) and cond.text.shape[0] == x.shape[0]
        bias = (cond.text @ self.w)[:, None, :]  # (N, 1, D)
        return torch.tanh(x) * (1 + t[:, None, None] / 1000) + bias


def _inputs():
    g = torch.Generator().manual_seed(1)
    x = torch.randn(4, 6, 5, generator=g)
    t = torch.tensor([999, 10, 500, 0])
    cond = Cond(torch.randn(4, 3, generator=g))
    null = Cond(torch.zeros(4, 3))
    return x, t, cond, null


def test_formula():
    c, u = torch.tensor([3.0]), torch.tensor([1.0])
    assert classifier_free_guidance(c, u, 1.0).item() == 3.0
    assert classifier_free_guidance(c, u, 0.0).item() == 1.0
    assert classifier_free_guidance(c, u, 2.5).item() == 6.0


def test_w1_is_the_conditional_pass_alone():
    x, t, cond, null = _inputs()
    net = CountingNet()
    out = guided_model_output(net, x, t, cond, null, 1.0, Cond.cat)
    assert net.batches == [4]
    assert torch.equal(out, CountingNet()(x, t, cond))


@pytest.mark.parametrize("w", [2.0, 0.5, 7.5])
def test_other_w_is_one_doubled_pass_matching_the_formula(w):
    x, t, cond, null = _inputs()
    net = CountingNet()
    out = guided_model_output(net, x, t, cond, null, w, Cond.cat)
    assert net.batches == [8]
    ref = CountingNet()
    expect = ref(x, t, null) + w * (ref(x, t, cond) - ref(x, t, null))
    assert torch.allclose(out, expect, atol=1e-6)


def test_w0_is_the_unconditional_pass_alone():
    x, t, cond, null = _inputs()
    net = CountingNet()
    out = guided_model_output(net, x, t, cond, null, 0.0, Cond.cat)
    assert net.batches == [4] and torch.equal(out, CountingNet()(x, t, null))


def test_bound_denoiser_concats_once_and_calls_once_per_step():
    x, t, cond, null = _inputs()
    concats = []

    def counting_cat(a, b):
        concats.append(1)
        return Cond.cat(a, b)

    net = CountingNet()
    guided = make_guided_denoiser(net, cond, null, 3.0, counting_cat)
    a, b = guided(x, t), guided(x, t)
    assert concats == [1] and net.batches == [8, 8]
    assert torch.equal(a, b)
    assert torch.allclose(a, guided_model_output(CountingNet(), x, t, cond, null, 3.0, Cond.cat))
    net1 = CountingNet()
    make_guided_denoiser(net1, cond, null, 1.0, counting_cat)(x, t)
    assert net1.batches == [4] and concats == [1]


def test_default_concat_handles_tensors_only():
    x, t, cond, null = _inputs()
    calls = []

    def net(xx, tt, c):
        calls.append(c.shape)
        return xx * c.sum(dim=1)[:, None, None]

    out = guided_model_output(net, x, t, cond.text, null.text, 2.0)
    assert calls == [(8, 3)] and out.shape == x.shape
    with pytest.raises(TypeError, match="concat_fn"):
        guided_model_output(CountingNet(), x, t, cond, null, 2.0)


def test_interval_guides_only_the_rows_whose_noise_level_is_inside():
    # t = [999, 10, 500, 0]; interval (0.1, 0.9) of T = 1000 holds only t = 500
    x, t, cond, null = _inputs()
    net = CountingNet()
    out = guided_model_output(net, x, t, cond, null, 2.0, Cond.cat, interval=(0.1, 0.9))
    assert net.batches == [8]
    ref = CountingNet()
    c, u = ref(x, t, cond), ref(x, t, null)
    assert torch.allclose(out[2], (u + 2.0 * (c - u))[2], atol=1e-6)
    for row in (0, 1, 3):  # outside: the conditional prediction alone
        assert torch.allclose(out[row], c[row], atol=1e-6)
    assert not torch.allclose(out[2], c[2], atol=1e-3)


def test_interval_with_no_row_inside_is_one_conditional_pass():
    x, _, cond, null = _inputs()
    t = torch.full((4,), 999)
    net = CountingNet()
    guided = make_guided_denoiser(net, cond, null, 2.0, Cond.cat, interval=(0.1, 0.9))
    out = guided(x, t)
    assert net.batches == [4] and torch.equal(out, CountingNet()(x, t, cond))
    t_in = torch.full((4,), 500)  # every row inside: plain guidance, one doubled pass
    inside = guided(x, t_in)
    assert net.batches == [4, 8]
    assert torch.allclose(
        inside, guided_model_output(CountingNet(), x, t_in, cond, null, 2.0, Cond.cat)
    )


def test_interval_at_w0_keeps_the_conditional_rows_outside():
    x, t, cond, null = _inputs()
    out = guided_model_output(CountingNet(), x, t, cond, null, 0.0, Cond.cat, interval=(0.1, 0.9))
    ref = CountingNet()
    assert torch.allclose(out[2], ref(x, t, null)[2], atol=1e-6)
    assert torch.allclose(out[0], ref(x, t, cond)[0], atol=1e-6)


@pytest.mark.parametrize("bad", [(0.9, 0.1), (-0.1, 0.5), (0.2, 1.5), (0.5, 0.5), ("a", 1), (0.1,)])
def test_bad_intervals_are_refused(bad):
    from cinecam.diffusion.guidance import check_guidance_interval
    from cinecam.errors import InputError

    with pytest.raises(InputError, match="guidance interval"):
        check_guidance_interval(bad)


def test_frame_scale_ramps_from_w0_to_w_over_the_first_frames():
    from cinecam.diffusion.guidance import NO_START, frame_guidance_scale

    ramp = frame_guidance_scale(300, 2.0, (0.05, 1.0))  # K = 15 frames
    assert ramp.shape == (300,) and ramp[0].item() == 1.0
    assert torch.allclose(ramp[:16], 1.0 + torch.arange(16, dtype=torch.float64) / 15)
    assert torch.all(ramp[15:] == 2.0)
    assert frame_guidance_scale(300, 2.0, NO_START) is None
    assert frame_guidance_scale(300, 2.0, (0.001, 1.0)) is None  # rounds to 0 frames
    assert frame_guidance_scale(300, 2.0, (0.05, 2.0)) is None  # w0 = w: no ramp
    down = frame_guidance_scale(10, 1.0, (0.5, 3.0))  # w0 may be above w
    assert down[0].item() == 3.0 and down[5].item() == 1.0


def test_start_ramp_guides_each_frame_by_its_own_scale():
    x, t, cond, null = _inputs()  # 6 frames; t = 500 is inside (0.1, 0.9)
    net = CountingNet()
    start = (0.5, 1.0)  # K = 3 frames: frames 0, 1, 2 at scales 1, 4/3, 5/3; the rest at 2
    out = guided_model_output(
        net, x, t, cond, null, 2.0, Cond.cat, interval=(0.1, 0.9), start=start
    )
    assert net.batches == [8]
    ref = CountingNet()
    c, u = ref(x, t, cond), ref(x, t, null)
    scale = torch.tensor([1.0, 4 / 3, 5 / 3, 2.0, 2.0, 2.0])
    assert torch.allclose(out[2], (u + scale[:, None] * (c - u))[2], atol=1e-6)
    assert torch.allclose(out[2, 0], c[2, 0], atol=1e-6)  # frame 0 at w0 = 1: conditional
    for row in (0, 1, 3):  # outside the interval the ramp does not apply either
        assert torch.allclose(out[row], c[row], atol=1e-6)


def test_start_ramp_at_w1_still_runs_the_unconditional_pass():
    x, t, cond, null = _inputs()
    net = CountingNet()
    guided = make_guided_denoiser(net, cond, null, 1.0, Cond.cat, start=(0.5, 0.0))
    out = guided(x, t)
    assert net.batches == [8]
    ref = CountingNet()
    c, u = ref(x, t, cond), ref(x, t, null)
    assert torch.allclose(out[:, 0], u[:, 0], atol=1e-6)  # frame 0 at w0 = 0: unconditional
    assert torch.allclose(out[:, 3:], c[:, 3:], atol=1e-6)
    off = CountingNet()  # no ramp: w = 1 is one conditional pass, as before
    make_guided_denoiser(off, cond, null, 1.0, Cond.cat, start=(0.0, 1.0))(x, t)
    assert off.batches == [4]


@pytest.mark.parametrize(
    "bad", [(1.0, 1.0), (-0.1, 1.0), (0.05, -1.0), (0.05, float("inf")), ("a", 1), (0.1,)]
)
def test_bad_guidance_starts_are_refused(bad):
    from cinecam.diffusion.guidance import check_guidance_start
    from cinecam.errors import InputError

    with pytest.raises(InputError, match="guidance start"):
        check_guidance_start(bad)
