import pytest
import torch

from cinecam.train.batching import TrainingBatcher


def _batcher(**kw):
    g = torch.Generator().manual_seed(0)
    feats = torch.randn(16, 12, 7, generator=g)
    sent = torch.tensor([[0, 1, -1]] * 16)
    vocab = torch.randn(2, 5, generator=g)
    return feats, TrainingBatcher(feats, sent, vocab, slots=4, keyframe_prob=1.0, **kw)


def test_keyframes_are_the_sequence_ends_without_noise():
    _, b = _batcher()
    x0, cond = b.sample(64, torch.Generator().manual_seed(1))
    assert torch.equal(cond.keyframes[:, 0], x0[:, 0])
    assert torch.equal(cond.keyframes[:, 1], x0[:, -1])


def test_keyframe_noise_perturbs_features_only_and_leaves_the_target():
    _, b = _batcher(keyframe_noise=0.5, feature_channels=6)
    x0, cond = b.sample(512, torch.Generator().manual_seed(1))
    ends = torch.stack([x0[:, 0], x0[:, -1]], dim=1)
    diff = cond.keyframes - ends
    assert torch.equal(diff[..., 6], torch.zeros_like(diff[..., 6]))  # the hold flag is exact
    # per-sequence scale uniform in [0, 0.5]: overall std sqrt(0.5^2 / 3) ~ 0.29
    assert 0.25 < diff[..., :6].std().item() < 0.33
    assert diff[..., :6].abs().max().item() < 0.5 * 6
    # start and end get independent noise, so a static shot's keyframes no longer coincide
    corr = torch.corrcoef(torch.stack([diff[:, 0, :6].reshape(-1), diff[:, 1, :6].reshape(-1)]))
    assert abs(corr[0, 1].item()) < 0.1


def test_keyframe_noise_must_be_non_negative():
    with pytest.raises(ValueError):
        _batcher(keyframe_noise=-0.1)
