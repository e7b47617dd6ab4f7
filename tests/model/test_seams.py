import numpy as np
import pytest
import torch

from cinecam.errors import InputError
from cinecam.model.seams import check_seam_filter, default_seam_filter, filter_seams


def _jerk(x: torch.Tensor) -> float:
    return float(torch.diff(x, n=3, dim=1).abs().mean())


def _stepped(frames=60, patch=10, step=0.02, seed=0) -> torch.Tensor:
    """A smooth move plus a small step at every patch seam (what the read-out produces)."""
    g = torch.Generator().manual_seed(seed)
    t = torch.linspace(0, 1, frames, dtype=torch.float64)
    smooth = torch.stack([torch.sin(2 * t + k) for k in range(3)], dim=-1)  # (T, 3)
    steps = (torch.arange(frames) // patch).double()[:, None] * step
    return (smooth + steps * torch.randn(3, generator=g, dtype=torch.float64))[None]


def test_default_scale_follows_the_patch():
    assert default_seam_filter(10) == 2.0
    assert default_seam_filter(4) == pytest.approx(0.8)
    assert default_seam_filter(1) == 0.0  # one token per frame: no seams


def test_seams_lose_their_jerk_and_the_ends_are_held():
    x = _stepped()
    y = filter_seams(x, 2.0, 3)
    assert _jerk(y) < 0.1 * _jerk(x)
    assert torch.equal(y[:, 0], x[:, 0]) or torch.allclose(y[:, 0], x[:, 0], atol=1e-12)
    assert torch.allclose(y[:, -1], x[:, -1], atol=1e-12)
    assert (y - x).abs().max() < 0.05  # a correction of the steps, not a new path


def test_a_path_without_jerk_is_unchanged():
    t = torch.linspace(0, 1, 300, dtype=torch.float64)
    x = torch.stack([0.3 + 2 * t, -t, 0.5 * t, t * t], dim=-1)[None]  # linear and quadratic
    y = filter_seams(x, 3.0, 4)
    assert torch.allclose(y, x, atol=1e-9)


def test_only_the_feature_channels_are_filtered():
    x = torch.cat([_stepped(), torch.sign(torch.randn(1, 60, 1, dtype=torch.float64))], dim=-1)
    y = filter_seams(x, 2.0, 3)
    assert torch.equal(y[..., 3], x[..., 3])  # the hold flag is left as it is
    assert not torch.equal(y[..., :3], x[..., :3])
    assert torch.equal(filter_seams(x, 0.0, 3), x)


def test_float32_batches_keep_their_type_and_rows_are_independent():
    x = torch.cat([_stepped(seed=1), _stepped(seed=2)]).float()
    y = filter_seams(x, 2.0, 3)
    assert y.dtype == torch.float32 and y.shape == x.shape
    assert torch.allclose(filter_seams(x[1:], 2.0, 3), y[1:], atol=1e-6)


@pytest.mark.parametrize("bad", [-1, float("nan"), float("inf"), 61, True, "x", None])
def test_bad_scales_are_refused(bad):
    with pytest.raises(InputError, match="seam filter"):
        check_seam_filter(bad, 60)


def test_good_scales_pass():
    assert check_seam_filter(0, 60) == 0.0
    assert check_seam_filter("2.5", 60) == 2.5
    assert np.isclose(check_seam_filter(np.float32(1.5), 60), 1.5)


def test_only_the_move_is_corrected_up_to_its_last_frame():
    x = torch.cat([_stepped(seed=3), _stepped(seed=4), _stepped(seed=5)])
    last = np.array([30, 59, 2])
    y = filter_seams(x, 2.0, 3, last)
    assert torch.equal(y[0, 30:], x[0, 30:])  # the arrival frame and everything after it
    assert not torch.equal(y[0, 1:30], x[0, 1:30])
    assert torch.allclose(y[1], filter_seams(x[1:2], 2.0, 3)[0])  # last = T - 1: the whole row
    assert torch.equal(y[2], x[2])  # a move of 3 frames has nothing to correct
    assert torch.allclose(y[0, 0], x[0, 0], atol=1e-12)
