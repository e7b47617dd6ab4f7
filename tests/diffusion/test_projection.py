import pytest
import torch

from cinecam.diffusion import make_sampler, model_predictions, sample
from cinecam.diffusion.projection import (
    end_projection,
    end_ramp,
    output_from_x0,
    project_denoiser,
)
from cinecam.errors import InputError


@pytest.mark.parametrize("prediction", ["eps", "x0", "v"])
def test_output_from_x0_inverts_model_predictions(cosine_schedule, prediction):
    g = torch.Generator().manual_seed(0)
    x_t, out = torch.randn(2, 8, 3, generator=g), torch.randn(2, 8, 3, generator=g)
    t = torch.tensor([10, 700])
    x0 = model_predictions(out, x_t, t, cosine_schedule, prediction).pred_x0
    back = output_from_x0(x0, x_t, t, cosine_schedule, prediction)
    torch.testing.assert_close(back, out, atol=1e-4, rtol=1e-4)


def test_end_projection_is_exact_at_the_ends_and_local():
    g = torch.Generator().manual_seed(1)
    x0 = torch.randn(3, 40, 4, generator=g, dtype=torch.float64)
    ends = torch.randn(3, 2, 4, generator=g, dtype=torch.float64)
    mask = torch.tensor([[True, True], [True, False], [False, False]])
    out = end_projection(ends, mask, window=8, channels=3)(x0)
    torch.testing.assert_close(out[0, 0, :3], ends[0, 0, :3])
    torch.testing.assert_close(out[0, -1, :3], ends[0, 1, :3])
    torch.testing.assert_close(out[1, 0, :3], ends[1, 0, :3])
    torch.testing.assert_close(out[1, -1], x0[1, -1])  # end not requested: untouched
    torch.testing.assert_close(out[2], x0[2])
    torch.testing.assert_close(out[..., 3], x0[..., 3])  # channels past `channels` kept
    torch.testing.assert_close(out[:, 8:32], x0[:, 8:32])  # only the windows move
    r = end_ramp(40, 8)
    assert r[0] == 1 and r[8] == 0 and torch.all(r[1:9] <= r[:8])  # falls monotonically


def test_projected_sampling_ends_on_the_target(cosine_schedule, oracle):
    """An oracle that knows another sequence: the projected estimate still lands on the ends,
    and the middle of the sequence is the oracle's."""
    g = torch.Generator().manual_seed(2)
    data = torch.randn(2, 30, 3, generator=g)
    ends = torch.randn(2, 2, 3, generator=g)
    mask = torch.ones(2, 2, dtype=torch.bool)
    fn = project_denoiser(
        oracle(cosine_schedule, data, "eps"),
        end_projection(ends, mask, window=5, channels=3),
        cosine_schedule,
        "eps",
    )
    smp = make_sampler("ddim", cosine_schedule, "eps")
    x = sample(fn, (2, 30, 3), smp, 20, torch.Generator().manual_seed(3))
    torch.testing.assert_close(x[:, 0], ends[:, 0], atol=2e-3, rtol=0)
    torch.testing.assert_close(x[:, -1], ends[:, 1], atol=2e-3, rtol=0)
    torch.testing.assert_close(x[:, 6:24], data[:, 6:24], atol=2e-3, rtol=0)


def test_bad_projection_inputs():
    with pytest.raises(InputError):
        end_ramp(10, 0)
    with pytest.raises(InputError):
        end_projection(torch.zeros(2, 3, 4), torch.zeros(2, 3, dtype=torch.bool), 4, 3)
