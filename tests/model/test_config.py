"""TrainConfig checks its user-set fields when it is made, for the CLI and Python callers alike."""

import math

import pytest

from cinecam.errors import InputError
from cinecam.model.config import CONFIG_NAMES, TRAIN_RULES, get_config, train_value_problem


@pytest.mark.parametrize(
    "field, bad",
    [
        ("steps", 0),
        ("steps", 2.5),
        ("batch_size", -1),
        ("batch_size", True),
        ("lr", 0.0),
        ("lr", math.inf),
        ("smooth_strides", ()),
        ("smooth_strides", (1, 0)),
        ("high_noise_share", 1.5),
        ("high_noise_share", math.nan),
        ("high_noise_from", 1.0),
        ("high_noise_from", -0.1),
        ("start_weight", -1.0),
        ("start_weight", math.inf),
        ("end_weight", -1.0),
        ("end_weight", math.nan),
        ("path_weight", -1.0),
        ("path_weight", math.nan),
        ("warmup", -1),
        ("ema_decay", 1.0),
        ("cond_drop", 1.5),
        ("augmentation", "1-to-2"),
        ("log_every", 0),
        ("seed", -5),
        ("oversample", (("movement", "pan", 0.0),)),
    ],
)
def test_a_bad_value_is_refused_with_its_field_named(field, bad):
    assert train_value_problem(field, bad) is not None
    with pytest.raises(InputError, match=f"train config: {field} must be"):
        get_config("tiny").replace_train(**{field: bad})


def test_every_named_config_and_the_edges_of_each_range_pass():
    for name in CONFIG_NAMES:
        get_config(name)  # constructing it runs the checks
    good = {
        "steps": 1,
        "batch_size": 1,
        "lr": 1e-6,
        "smooth_strides": (1, 4, 16),
        "high_noise_share": 1.0,
        "high_noise_from": 0.0,
        "start_weight": 0.0,
        "end_weight": 0.0,
        "path_weight": 0.0,
        "weight_decay": 0.0,
        "warmup": 0,
        "ema_decay": 0.0,
        "grad_clip": 1e-3,
        "cond_drop": 1.0,
        "keyframe_prob": 0.0,
        "oversample": (("movement", "pan", 2.0),),
        "augmentation": "1-to-1",
        "smooth_weight": 0.0,
        "path_only": (),
        "checkpoint_every_s": 0.0,
        "sample_every": 0,
        "log_every": 1,
        "seed": 0,
    }
    assert set(good) == set(TRAIN_RULES)
    cfg = get_config("tiny").replace_train(**good)
    assert all(train_value_problem(k, getattr(cfg.train, k)) is None for k in good)
    assert train_value_problem("no_such_field", -5) is None  # a name without a rule
