"""Anchored guidance: the guidance extrapolates from some of a prompt's clauses, not from the
null condition (``Conditioning.anchored``, ``CameraPipeline.sample_local(guidance_anchor=...)``)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from cinecam.errors import InputError
from cinecam.model import Conditioning
from cinecam.text.clauses import CLAUSE_ROLES

MOVEMENT, END, OTHER = (CLAUSE_ROLES.index(r) for r in ("movement", "end", "other"))


def _cond(roles):
    b, s = len(roles), max(len(r) for r in roles)
    mask = torch.zeros(b, s, dtype=torch.bool)
    codes = torch.zeros(b, s, dtype=torch.long)
    for i, r in enumerate(roles):
        mask[i, : len(r)] = True
        codes[i, : len(r)] = torch.tensor(r)
    return Conditioning(
        torch.randn(b, s, 4),
        mask,
        torch.zeros(b, 2, 3),
        torch.tensor([[True, False]] * b),
        torch.zeros(b, dtype=torch.bool),
        codes,
    )


def test_the_base_keeps_the_clauses_of_the_role_and_the_keyframes():
    cond = _cond([[MOVEMENT, END, OTHER], [OTHER, OTHER], [END]])
    base = cond.anchored("movement")
    assert base.text_mask.tolist() == [[True, False, False], [False, False, False], [False] * 3]
    assert base.drop.tolist() == [False, True, True]  # no movement clause: the null condition
    assert torch.equal(base.keyframe_mask, cond.keyframe_mask)  # keyframes are not dropped
    end = cond.anchored("end")
    assert end.text_mask.tolist() == [[False, True, False], [False] * 3, [True, False, False]]
    assert end.drop.tolist() == [False, True, False]
    # without roles (a reference image's tokens) the base is the null condition
    plain = Conditioning(cond.text, cond.text_mask, cond.keyframes, cond.keyframe_mask, cond.drop)
    assert plain.anchored("movement").drop.all()


def test_roles_travel_with_the_batch():
    a, b = _cond([[MOVEMENT, END]]), _cond([[OTHER, MOVEMENT, END]])
    both = Conditioning.cat([a, b])
    assert both.roles.tolist() == [[MOVEMENT, END, OTHER], [OTHER, MOVEMENT, END]]
    assert both.text_mask.tolist() == [[True, True, False], [True, True, True]]
    assert a.repeat(2).roles.shape == (2, 2)
    no_roles = Conditioning(a.text, a.text_mask, a.keyframes, a.keyframe_mask, a.drop)
    assert Conditioning.cat([a, no_roles]).roles is None
    assert no_roles.repeat(3).roles is None


@pytest.fixture(scope="module")
def pipe(tiny_run, embedding_cache):
    from cinecam.pipeline import CameraPipeline

    return CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)


def test_the_pipeline_records_each_clauses_role(pipe):
    cond = pipe.conditioning(
        ["The camera pushes in. It ends on a close-up. Low angle.", "Low angle."]
    )
    assert cond.roles[0, :3].tolist() == [MOVEMENT, END, OTHER]
    assert cond.roles[1, :1].tolist() == [OTHER]


def test_anchoring_the_only_clause_is_the_conditional_prediction(pipe):
    """A prompt of one movement clause anchored on the movement: the base is the condition
    itself, so the guided prediction is the conditional one, as at w = 1."""
    g = lambda: torch.Generator().manual_seed(3)  # noqa: E731
    kw = dict(steps=4, guidance=2.5, guidance_interval=(0, 1))
    anchored = pipe("The camera pushes in.", generator=g(), guidance_anchor="movement", **kw)[0]
    w1 = pipe("The camera pushes in.", generator=g(), **{**kw, "guidance": 1.0})[0]
    np.testing.assert_allclose(anchored.local, w1.local, atol=1e-4)
    assert anchored.extra["guidance_anchor"] == "movement"
    plain = pipe("The camera pushes in.", generator=g(), **kw)[0]
    assert plain.extra["guidance_anchor"] == "none"  # a run folder records none
    assert not np.allclose(plain.local, anchored.local)


def test_a_prompt_without_the_role_is_guided_plainly(pipe):
    g = lambda: torch.Generator().manual_seed(4)  # noqa: E731
    kw = dict(steps=4, guidance=2.0)
    plain = pipe("Low angle. The character is on the left.", generator=g(), **kw)[0]
    anchored = pipe(
        "Low angle. The character is on the left.", generator=g(), guidance_anchor="end", **kw
    )[0]
    np.testing.assert_allclose(anchored.local, plain.local, atol=1e-6)


def test_the_default_anchor_comes_from_the_model_card_and_is_checked(pipe, model_card):
    prompt, kw = "The camera pushes in. It ends on a close-up.", dict(steps=3, guidance=2.0)
    g = lambda: torch.Generator().manual_seed(5)  # noqa: E731
    explicit = pipe(prompt, generator=g(), guidance_anchor="end", **kw)[0]
    with model_card(pipe, default_guidance_anchor="end"):
        card = pipe(prompt, generator=g(), **kw)[0]
    np.testing.assert_array_equal(card.local, explicit.local)
    with model_card(pipe, default_guidance_anchor="start"):
        with pytest.raises(InputError, match="guidance anchor 'start'"):
            pipe(prompt, **kw)
    with pytest.raises(InputError, match="guidance anchor 'both' is unknown"):
        pipe(prompt, guidance_anchor="both", **kw)
