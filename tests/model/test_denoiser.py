import pytest
import torch

from cinecam.errors import InputError
from cinecam.model import CameraDenoiser, Conditioning, DenoiserConfig

CFG = DenoiserConfig(
    frames=20, patch=5, width=32, layers=2, heads=2, ff_mult=2, text_dim=16, max_sentences=4
)


def make_cond(b, s=4, drop=False):
    g = torch.Generator().manual_seed(0)
    return Conditioning(
        torch.randn(b, s, 16, generator=g),
        torch.tensor([[True] * (1 + i % s) + [False] * (s - 1 - i % s) for i in range(b)]),
        torch.randn(b, 2, 6, generator=g),
        torch.ones(b, 2, dtype=torch.bool),
        torch.full((b,), drop),
    )


def perturb(model):
    with torch.no_grad():
        for p in model.parameters():
            p.add_(torch.randn_like(p) * 0.05)


def test_shapes_and_batch_independence():
    torch.manual_seed(0)
    m = CameraDenoiser(CFG).eval()
    perturb(m)
    x = torch.randn(3, 20, 6)
    t = torch.tensor([0, 500, 999])
    cond = make_cond(3)
    out = m(x, t, cond)
    assert out.shape == (3, 20, 6)
    one = m(x[1:2], t[1:2], cond._map(lambda v: v[1:2]))
    assert torch.allclose(out[1:2], one, atol=1e-5)


def test_condition_changes_output_and_drop_ignores_it():
    torch.manual_seed(0)
    m = CameraDenoiser(CFG).eval()
    perturb(m)
    x, t = torch.randn(2, 20, 6), torch.tensor([100, 100])
    a, b = make_cond(2), make_cond(2)
    b = Conditioning(b.text + 1.0, b.text_mask, b.keyframes + 1.0, b.keyframe_mask, b.drop)
    assert not torch.allclose(m(x, t, a), m(x, t, b))
    # dropped rows see the learned null condition only: text and keyframes do not matter
    assert torch.allclose(m(x, t, a.null()), m(x, t, b.null()), atol=1e-6)


def test_padding_sentences_are_ignored():
    torch.manual_seed(0)
    m = CameraDenoiser(CFG).eval()
    perturb(m)
    x, t = torch.randn(1, 20, 6), torch.tensor([10])
    c = make_cond(1)  # one real sentence, three padding slots
    c2 = Conditioning(c.text.clone(), c.text_mask, c.keyframes, c.keyframe_mask, c.drop)
    c2.text[:, 1:] = 99.0
    assert torch.allclose(m(x, t, c), m(x, t, c2), atol=1e-6)


def test_bad_config_and_shape():
    with pytest.raises(InputError, match="multiple of patch"):
        DenoiserConfig(frames=21, patch=5)
    m = CameraDenoiser(CFG)
    with pytest.raises(InputError, match="sequences"):
        m(torch.randn(1, 19, 6), torch.tensor([1]), make_cond(1))


def test_conditioning_cat_pads_slots():
    a, b = make_cond(2, s=2), make_cond(3, s=4)
    c = Conditioning.cat([a, b])
    assert c.text.shape == (5, 4, 16) and c.text_mask[:2, 2:].sum() == 0


def test_keyframes_in_null_keeps_keyframes_in_the_null_condition():
    """With ``keyframes_in_null`` guidance's null branch drops the text but still sees keyframes."""
    import dataclasses

    torch.manual_seed(0)
    m = CameraDenoiser(dataclasses.replace(CFG, keyframes_in_null=True)).eval()
    perturb(m)
    x, t = torch.randn(2, 20, 6), torch.tensor([100, 100])
    a = make_cond(2)
    other_text = Conditioning(a.text + 1.0, a.text_mask, a.keyframes, a.keyframe_mask, a.drop)
    other_kf = Conditioning(a.text, a.text_mask, a.keyframes + 1.0, a.keyframe_mask, a.drop)
    # the text is ignored by the null condition...
    assert torch.allclose(m(x, t, a.null()), m(x, t, other_text.null()), atol=1e-6)
    # ...the keyframes are not
    assert not torch.allclose(m(x, t, a.null()), m(x, t, other_kf.null()), atol=1e-4)
    # and with no keyframes given, the null condition is the fully unconditional one
    none = Conditioning(a.text, a.text_mask, a.keyframes, torch.zeros_like(a.keyframe_mask), a.drop)
    none2 = Conditioning(
        a.text + 1.0, a.text_mask, a.keyframes + 1.0, torch.zeros_like(a.keyframe_mask), a.drop
    )
    assert torch.allclose(m(x, t, none.null()), m(x, t, none2.null()), atol=1e-6)


def test_legacy_config_loads_without_the_field():
    """Checkpoints written before ``keyframes_in_null`` existed keep their old null condition."""
    d = {k: v for k, v in CFG.__dict__.items() if k != "keyframes_in_null"}
    assert DenoiserConfig(**d).keyframes_in_null is False
