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
        ("keyframe_noise", -0.1),
        ("keyframe_noise", math.nan),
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
        ("input_perturbation", -0.1),
        ("input_perturbation", 1.5),
        ("input_perturbation", math.nan),
        ("path_weight", -1.0),
        ("path_weight", math.nan),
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
        "keyframe_noise": 0.0,
        "smooth_strides": (1, 4, 16),
        "high_noise_share": 1.0,
        "high_noise_from": 0.0,
        "start_weight": 0.0,
        "end_weight": 0.0,
        "input_perturbation": 1.0,
        "path_weight": 0.0,
    }
    assert set(good) == set(TRAIN_RULES)
    cfg = get_config("tiny").replace_train(**good)
    assert all(train_value_problem(k, getattr(cfg.train, k)) is None for k in good)
    assert train_value_problem("seed", -5) is None  # a field without a rule is not checked
