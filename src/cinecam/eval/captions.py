"""What a free-text caption lets cinecam check: the move and the properties the reader finds.

A reference clip's caption (an imported E.T. / DataDoP caption, or any set's sentences) is read
with the prompt reader in the film grammar (:func:`cinecam.text.reader.read_prompt`) and turned
into a :class:`CaptionCheck`:

- the move for :func:`cinecam.eval.moves.check_move`, when the reading names exactly one move
  the checks know (a film movement or class, its orbit direction and amount). A reading with
  several moves ("as he moves right, the camera trucks left" can read as truck_right +
  truck_left), or the still camera the reader assumes when a caption names no move, is not
  checkable: the clip counts as an *unreadable caption*.
- the labels of :func:`cinecam.eval.attributes.attribute_matches` for every property the reading
  names that the attribute checks score: ``scale_start``, ``scale_end``, ``angle`` (the paper's
  five ranges; "top_shot" / "worms_eye" are moves, checked as such), ``view_start``,
  ``view_end``, ``screen_x``, ``screen_y`` and ``velocity`` (the reader's ``speed``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from cinecam.data.synthetic import properties as P
from cinecam.errors import InputError
from cinecam.eval.moves import split_movement
from cinecam.text import lexicon as lx
from cinecam.text.reader import normalise, read_prompt

#: Reading fields scored by the attribute checks -> the names each check knows.
_ATTRIBUTE_NAMES = {
    "scale_start": tuple(P.SCALES),
    "scale_end": tuple(P.SCALES),
    "angle": tuple(P.ANGLES),
    "view_start": tuple(P.VIEWS),
    "view_end": tuple(P.VIEWS),
    "screen_x": tuple(P.SCREEN_X),
    "screen_y": tuple(P.SCREEN_Y),
}

#: The lexicon's phrases for a still camera ("static", "locked off", "doesn't move", ...).
_STATIC_RX = [
    re.compile(rf"(?<!\S)(?:{p})(?!\S)")
    for term in lx.TERMS
    if term.kind == "static"
    for p in term.patterns
]


def names_static(text: str) -> bool:
    """True when ``text`` says the camera is still (a lexicon phrase for a static camera), as
    opposed to naming no move at all (which the reader also reads as a still camera)."""
    joined = " ".join(normalise(text))
    return any(rx.search(joined) for rx in _STATIC_RX)


@dataclass(frozen=True)
class CaptionCheck:
    """What one caption lets the checks score.

    Attributes:
        caption: the text read.
        movement: the film movement to check (a fine name such as "pan_left" or a class), or
            None when the caption is unreadable for the move checks.
        direction: an orbit's turning way ("clockwise" / "counter_clockwise") or None.
        amount: an orbit's amount ("quarter" / "half" / "full") or None.
        labels: attribute labels (keys of :data:`cinecam.eval.attributes.ATTRIBUTES`).
        move_class: the film class of ``movement`` (None with it).
    """

    caption: str
    movement: str | None
    direction: str | None = None
    amount: str | None = None
    labels: dict = field(default_factory=dict)
    move_class: str | None = None


def caption_check(caption: str) -> CaptionCheck:
    """The :class:`CaptionCheck` of one caption (film-grammar reading); a caption with no words
    gives an unreadable check with no labels."""
    try:
        reading = read_prompt(caption, grammar="film")
    except InputError:
        return CaptionCheck(caption, None)
    labels = {}
    for key, names in _ATTRIBUTE_NAMES.items():
        value = getattr(reading, key)
        if value in names:
            labels[key] = value
    if reading.speed in P.VELOCITIES:
        labels["velocity"] = reading.speed
    moves = reading.movement
    movement = moves[0] if len(moves) == 1 else None
    if movement == "static" and reading.angle in ("top_shot", "worms_eye"):
        movement = reading.angle  # a film move said as an angle ("a top shot of her")
    elif movement == "static" and not names_static(caption):
        movement = None  # the reader's default, not the caption's word
    klass = None
    if movement is not None:
        try:
            klass = split_movement(movement)[0]
        except InputError:
            movement = None
    return CaptionCheck(
        caption,
        movement,
        reading.direction if klass == "orbit" else None,
        reading.amount if klass == "orbit" else None,
        labels,
        klass,
    )
