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


def test_oversampled_sequences_are_drawn_factor_times_as_often():
    from cinecam.train.batching import sequence_weights

    meta = [{"movement": "orbit" if i < 4 else "pan"} for i in range(16)]
    w = sequence_weights(meta, (("movement", "orbit", 3.0),))
    assert w.tolist() == [3.0] * 4 + [1.0] * 12
    _, b = _batcher(weights=w)
    x0, _ = b.sample(20_000, torch.Generator().manual_seed(2))
    feats = b.features
    drawn = (x0[:, None, 0, 0] == feats[None, :, 0, 0]).float().sum(0)  # (16,) draws per row
    share = drawn[:4].sum().item() / drawn.sum().item()
    assert abs(share - 12 / 24) < 0.02  # 4 rows x 3 of a total weight 24
    assert drawn[4:].min().item() > 0


def test_uniform_draws_are_unchanged_without_rules():
    from cinecam.train.batching import sequence_weights

    assert sequence_weights([{"movement": "pan"}], ()) is None
    _, a = _batcher()
    _, b = _batcher(weights=None)
    xa, _ = a.sample(32, torch.Generator().manual_seed(3))
    xb, _ = b.sample(32, torch.Generator().manual_seed(3))
    assert torch.equal(xa, xb)


def test_matching_rules_multiply_and_a_rule_matching_nothing_is_refused():
    from cinecam.errors import InputError
    from cinecam.train.batching import sequence_weights

    meta = [{"movement": "orbit", "angle": "low"}, {"movement": "orbit", "angle": "high"}]
    w = sequence_weights(meta, (("movement", "orbit", 2.0), ("angle", "low", 1.5)))
    assert w.tolist() == [3.0, 2.0]
    with pytest.raises(InputError, match="movement=orbitt"):
        sequence_weights(meta, (("movement", "orbitt", 2.0),))


def test_a_sentence_rule_matches_the_whole_phrase_in_any_caption_sentence():
    from cinecam.errors import InputError
    from cinecam.train.batching import parse_oversample, sequence_weights

    meta = [
        {"sentences": ["The camera pans.", "Opening framing: a wide shot."]},
        {"sentences": ["Opening framing: A Wide Shot."]},  # any case
        {"sentences": ["Opening framing: a very wide shot."]},  # a longer phrase: no
        {"sentences": ["It starts on a close-up."]},
        {"sentences": ["It starts on a medium close-up."]},  # not "a close-up"
        {"sentences": ["It starts on a close-up-ish shot."]},  # inside a compound: no
        {"movement": "pan"},  # no sentences at all
    ]
    rules = parse_oversample("sentence=a wide shot:2,sentence=a close-up:3,movement=pan:5")
    assert rules[0] == ("sentence", "a wide shot", 2.0)
    w = sequence_weights(meta, rules)
    assert w.tolist() == [2.0, 2.0, 1.0, 3.0, 1.0, 1.0, 5.0]
    with pytest.raises(InputError, match="sentence=a wyde shot"):
        sequence_weights(meta, (("sentence", "a wyde shot", 2.0),))


def test_a_joined_rule_matches_only_the_sequences_that_meet_every_condition():
    import json

    from cinecam.errors import InputError
    from cinecam.model.config import RunConfig, get_config
    from cinecam.train.batching import parse_oversample, sequence_weights

    meta = [
        {"movement": "pan", "scale_start": "extreme_long", "sentences": ["A long shot."]},
        {"movement": "pan", "scale_start": "long", "sentences": ["A long shot."]},
        {"movement": "orbit", "scale_start": "extreme_long", "sentences": []},
        {"movement": "orbit", "scale_start": "long", "sentences": ["A long shot."]},
    ]
    rules = parse_oversample(
        "movement=pan&scale_start=extreme_long:4,movement=orbit&sentence=a long shot:3,movement=pan:2"
    )
    assert rules[0] == ("movement&scale_start", "pan&extreme_long", 4.0)
    # the first rule hits sequence 0 only, the second sequence 3 only; the plain rule multiplies
    assert sequence_weights(meta, rules).tolist() == [8.0, 2.0, 1.0, 3.0]
    # it is stored as one (key, value, factor) triple, so a run's config keeps it
    cfg = get_config("tiny").replace_train(oversample=rules)
    assert RunConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))).train.oversample == rules
    # in meta[1:3] each condition matches a sequence, but none meets both: refused, naming it
    with pytest.raises(InputError, match="movement=pan&scale_start=extreme_long: no training"):
        sequence_weights(meta[1:3], parse_oversample("movement=pan&scale_start=extreme_long:2"))


@pytest.mark.parametrize(
    "text",
    [
        "movement=orbit",
        "movement:3",
        "=orbit:3",
        "movement=orbit:0",
        "movement=orbit:nan",
        "movement=pan&:3",
        "movement=pan&scale_start:3",
        "&movement=pan:3",
    ],
)
def test_malformed_oversample_rules_are_refused(text):
    from cinecam.errors import InputError
    from cinecam.train.batching import parse_oversample

    with pytest.raises(InputError, match="KEY=VALUE:FACTOR"):
        parse_oversample(text)


def test_oversample_rules_parse_and_survive_the_checkpoint_config():
    import json

    from cinecam.model.config import RunConfig, get_config
    from cinecam.train.batching import parse_oversample

    rules = parse_oversample("movement=orbit:3, angle=low:1.5")
    assert rules == (("movement", "orbit", 3.0), ("angle", "low", 1.5))
    cfg = get_config("tiny").replace_train(oversample=rules)
    back = RunConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back.train.oversample == rules
    old = cfg.to_dict()
    del old["train"]["oversample"]
    assert RunConfig.from_dict(old).train.oversample == ()


def test_conditions_parse_like_an_oversample_rule_and_mark_the_batch_just_drawn():
    from cinecam.errors import InputError
    from cinecam.train.batching import (
        TrainingBatcher,
        condition_mask,
        parse_conditions,
        parse_oversample,
    )

    assert parse_conditions("movement=pan&scale_start=extreme_long") == (
        "movement&scale_start",
        "pan&extreme_long",
    )
    assert parse_conditions("movement=pan") == parse_oversample("movement=pan:2")[0][:2]
    for bad in ("movement", "movement=", "=pan", "movement=pan&", ""):
        with pytest.raises(InputError, match="path_only wants KEY=VALUE"):
            parse_conditions(bad)
    meta = [{"movement": "pan"}, {"movement": "orbit"}, {"movement": "pan"}]
    mask = condition_mask(meta, "movement", "pan", flag="path_only")
    assert mask.tolist() == [True, False, True]
    with pytest.raises(InputError, match="path_only movement=boom: no training sequence"):
        condition_mask(meta, "movement", "boom", flag="path_only")
    # the batcher gives the drawn sequences' marks
    n, t, c, e = 3, 8, 6, 4
    b = TrainingBatcher(
        torch.arange(n, dtype=torch.float32)[:, None, None].expand(n, t, c).clone(),
        torch.zeros(n, 1, dtype=torch.long),
        torch.zeros(1, e),
        slots=1,
        path_mask=mask,
    )
    assert b.path_weights() is None  # nothing drawn yet
    x0, _ = b.sample(16, torch.Generator().manual_seed(0))
    drawn = x0[:, 0, 0].long()  # each sequence's features hold its index
    assert b.path_weights().tolist() == [float(mask[i]) for i in drawn.tolist()]
    unmasked = TrainingBatcher(x0[:3], torch.zeros(3, 1, dtype=torch.long), torch.zeros(1, e), 1)
    unmasked.sample(4, torch.Generator().manual_seed(0))
    assert unmasked.path_weights() is None
