"""Filmmaker prompts: hand-written requests, and whether each sample does what the words say.

:data:`FILMMAKER_PROMPTS` are prompts as a user types them (plain movements, directions, a
start or end framing, speeds, the README's quick-start prompt, casual lower-case text), each
with the labels its words name, in the keys of the synthetic metadata (``movement``,
``direction``, ``scale_start``, ``scale_end``, ``angle``, ``view_start``, ``screen_x``,
``velocity``). :func:`score_prompt` checks every sample of one prompt: the movement with the
movement classifier, each named property with the geometric checks of
:mod:`cinecam.eval.attributes` (directions with :func:`~cinecam.eval.attributes.turn_direction`),
and whether a sample meets *all* of them (``named_pct``). The ``prompts`` protocol of
:mod:`cinecam.eval.protocols` runs them.
"""

from __future__ import annotations

import numpy as np

from cinecam.errors import InputError

QUICK_START = (
    "The camera pushes in from a long shot to a close-up. Low angle. "
    "The character is on the left of the frame."
)
_QUICK = {
    "movement": "push_in",
    "scale_start": "long",
    "scale_end": "close_up",
    "angle": "low",
    "screen_x": "left",
}
_PUSH_CLOSE = {"movement": "push_in", "scale_end": "close_up"}
_PULL_LONG = {"movement": "pull_out", "scale_end": "long"}

#: (prompt, the labels its words name).
FILMMAKER_PROMPTS: tuple[tuple[str, dict], ...] = (
    # one plain movement each
    ("The camera stays still.", {"movement": "static"}),
    ("The camera pushes in.", {"movement": "push_in"}),
    ("The camera pulls back.", {"movement": "pull_out"}),
    ("The camera pans.", {"movement": "pan"}),
    ("The camera booms up.", {"movement": "boom_up"}),
    ("The camera orbits around the character.", {"movement": "orbit"}),
    # the way a pan or an orbit turns
    ("The camera pans to the left.", {"movement": "pan", "direction": "left"}),
    ("The camera pans to the right.", {"movement": "pan", "direction": "right"}),
    ("The camera pans from right to left.", {"movement": "pan", "direction": "left"}),
    ("The camera pans from left to right.", {"movement": "pan", "direction": "right"}),
    (
        "The camera orbits clockwise around the character.",
        {"movement": "orbit", "direction": "clockwise"},
    ),
    (
        "The camera orbits counter-clockwise around the character.",
        {"movement": "orbit", "direction": "counter_clockwise"},
    ),
    ("The camera circles to the left around him.", {"movement": "orbit", "direction": "clockwise"}),
    (
        "The camera circles to the right around him.",
        {"movement": "orbit", "direction": "counter_clockwise"},
    ),
    # framings, angles and views at the start or the end
    (QUICK_START, _QUICK),
    (
        "The camera pushes in from a long shot to a close-up.",
        {k: _QUICK[k] for k in ("movement", "scale_start", "scale_end")},
    ),
    ("The camera pushes in to a close-up.", _PUSH_CLOSE),
    ("The camera pulls out to a long shot.", _PULL_LONG),
    (
        "The camera pans to the right, long shot.",
        {"movement": "pan", "direction": "right", "scale_start": "long"},
    ),
    ("The camera booms up. Long shot.", {"movement": "boom_up", "scale_start": "long"}),
    (
        "The camera pans to the left, low angle.",
        {"movement": "pan", "direction": "left", "angle": "low"},
    ),
    ("The camera orbits around him, front view.", {"movement": "orbit", "view_start": "front"}),
    (
        "The camera orbits around him. Shot from behind.",
        {"movement": "orbit", "view_start": "back"},
    ),
    # speeds, in a clause of their own or inside the movement's
    (
        "Slow pan from the left to the right, long shot.",
        {"movement": "pan", "direction": "right", "scale_start": "long", "velocity": "slow"},
    ),
    (
        "slow push in from a long shot to a close-up, low angle, character on the left of the "
        "frame",
        {**_QUICK, "velocity": "slow"},
    ),
    ("The camera slowly pushes in to a close-up.", {**_PUSH_CLOSE, "velocity": "slow"}),
    ("A fast push in to a close-up.", {**_PUSH_CLOSE, "velocity": "fast"}),
    (
        "The camera quickly pans to the left.",
        {"movement": "pan", "direction": "left", "velocity": "fast"},
    ),
    ("The camera pushes in to a close-up, slowly.", {**_PUSH_CLOSE, "velocity": "slow"}),
    (
        "The camera pans to the left. Fast.",
        {"movement": "pan", "direction": "left", "velocity": "fast"},
    ),
    (
        "The camera pulls out to a long shot, nice and slow.",
        {**_PULL_LONG, "velocity": "slow"},
    ),
    # a move's end framing, whatever its speed
    (f"{QUICK_START} The camera moves slowly.", {**_QUICK, "velocity": "slow"}),
    ("The camera pushes in to a close-up. The move is rapid.", {**_PUSH_CLOSE, "velocity": "fast"}),
    (
        "The camera pulls out to a long shot. The camera moves slowly.",
        {**_PULL_LONG, "velocity": "slow"},
    ),
)


def score_prompt(local, labels: dict, classifier) -> dict:
    """How the samples of one prompt meet its words.

    Args:
        local: (K, F, 5) samples of the prompt.
        labels: what the prompt names (keys of the synthetic metadata; ``movement`` required).
        classifier: the movement classifier (:class:`cinecam.eval.classifier.MovementClassifier`).

    Returns:
        ``{"metrics": {"movement_pct", "named_pct"}, "attributes": {property: {"accuracy",
        "correct", "count"}}}``: the share of samples the classifier takes for the named
        movement, the share that meet the movement and every named property, and each named
        property's own accuracy.
    """
    from cinecam.eval.attributes import attribute_matches
    from cinecam.eval.classifier import labels_from_meta, predict

    x = np.asarray(local, dtype=np.float64)
    if "movement" not in labels:
        raise InputError(f"prompt labels {labels} name no movement")
    k = x.shape[0]
    moved = predict(classifier, x) == labels_from_meta([labels], classifier.classes)[0]
    matches = attribute_matches(x, [labels] * k)
    every = np.asarray(moved, dtype=bool).copy()
    attrs = {}
    for prop, got in matches.items():
        if got[0] is None:
            continue
        ok = got.astype(bool)
        every &= ok
        attrs[prop] = {"accuracy": float(ok.mean()), "correct": int(ok.sum()), "count": k}
    return {
        "metrics": {
            "movement_pct": 100.0 * float(np.mean(moved)),
            "named_pct": 100.0 * float(np.mean(every)),
        },
        "attributes": attrs,
    }
