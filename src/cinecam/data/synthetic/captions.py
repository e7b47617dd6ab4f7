"""The prompt language: rendering captions from templates, zero-shot prompts, reading sentences.

The template tables (synonyms, paraphrases and the held-out zero-shot set) are data in
:mod:`cinecam.data.synthetic.templates` and are re-exported here.

A sequence's full description is one sentence per property, in this fixed order (a property that
does not apply is left out):

    movement, direction (orbit, pan), angle, scale, view, screen_x, screen_y,
    velocity (moving shots), duration

Each sentence is meaningful on its own (training shows the model any subset). A sentence
describes the frames the generator records in ``meta["at"]``: "all" frames, the "first" frame, or
the "end" (last motion frame onwards); properties that change during a shot use the start
phrasings ("It starts on a long shot.") or the change phrasings ("moves from a long shot to a
close-up"). Words follow :mod:`cinecam.data.synthetic.properties`: "right" is the character's
right; an orbit "to the left" / "clockwise" means the camera travels to its own left, which is
clockwise seen from above; a pan "left" means the view turns to the camera's left.

Film terms are used correctly: a push in / pull out is a dolly move (never "zoom": the focal
length does not change), a pan turns the camera in place, a boom / crane moves it vertically, an
orbit / arc travels around the subject.

Templates use slots: ``{cam}`` (camera noun, at the start), ``{obj}`` / ``{nom}`` / ``{pos}``
(the subject as object, subject or possessive; capitalised forms ``{Nom}``, ``{Pos}``), and
property slots (``{np}`` noun phrase, ``{vf}`` "from ..." phrase, ``{vn}`` view noun, ``{dir}``,
``{adv}``, ``{adj}``, ``{sec}``). Rendering is deterministic given the random source.

:data:`ZERO_SHOT_PHRASINGS` holds phrasings that no training template uses (documented in
docs/DATA.md); :func:`zero_shot_prompt` builds evaluation prompts from them.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from cinecam.data.synthetic.properties import ORBIT_DIRECTIONS, PAN_DIRECTIONS
from cinecam.data.synthetic.templates import (  # noqa: F401 (re-exported tables)
    ANGLE_PHRASES,
    ANGLE_START_PHRASES,
    CAMERA_NOUNS,
    CASUAL_PROBABILITY,
    DIRECTED_MOVEMENT_PHRASES,
    DIRECTION_PHRASES,
    DIRECTION_WORDS,
    DURATION_PHRASES,
    MOVEMENT_PHRASES,
    NUMBER_WORDS,
    SCALE_CHANGE_EXTRA,
    SCALE_CHANGE_PHRASES,
    SCALE_NOUNS,
    SCALE_PHRASES,
    SCALE_START_PHRASES,
    SCREEN_X_PHRASES,
    SCREEN_Y_PHRASES,
    SCREEN_Y_START_PHRASES,
    STATIC_DURATION_PHRASES,
    STATIC_TRACKING_PHRASES,
    STATIC_TRACKING_PROBABILITY,
    STATIC_TRACKING_VIEWS,
    SUBJECT_NOM,
    SUBJECT_OBJ,
    SUBJECT_POS,
    VELOCITY_PHRASES,
    VELOCITY_WORDS,
    VIEW_CHANGE_PHRASES,
    VIEW_NAMES,
    VIEW_PHRASES,
    VIEW_START_PHRASES,
    VIEW_WORDS,
    ZERO_SHOT_PHRASINGS,
    ZERO_SHOT_PROPERTIES,
)
from cinecam.errors import InputError

_SLOT = re.compile(r"\{(\w+)\}")
_SUBJECT_FORMS = {"obj": SUBJECT_OBJ, "nom": SUBJECT_NOM, "pos": SUBJECT_POS}


class Picker:
    """Deterministic choices from a pre-drawn block of random integers (fast, no per-call rng)."""

    def __init__(self, rng: np.random.Generator, size: int = 4096):
        self._rng = rng
        self._size = size
        self._pool: list[int] = []

    def index(self, n: int) -> int:
        """A uniform index in [0, n)."""
        if not self._pool:
            self._pool = self._rng.integers(0, 2**62, size=self._size).tolist()
        return self._pool.pop() % n

    def choice(self, options: Sequence[str]) -> str:
        return options[self.index(len(options))]

    def chance(self, p: float) -> bool:
        """True with probability p (to 1e-6 resolution)."""
        return self.index(1_000_000) < p * 1_000_000


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def render(template: str, pick: Picker, casual: bool = True, **slots: Sequence[str] | str) -> str:
    """Fill a template's slots with random choices and return the sentence.

    ``slots`` maps a slot name to a string or a tuple of options; the subject and camera slots
    are built in. A capitalised slot name (``{NP}``) takes a capitalised option of its lower-case
    slot (``np``). With ``casual``, a small fraction of sentences is lower-cased without the
    final full stop.
    """
    chosen: dict[str, str] = {}
    subject: list[int] = []  # one subject per sentence, so "he" and "his" agree

    def fill(match: re.Match) -> str:
        name = match.group(1)
        key = name.lower() if name not in slots else name
        if key not in chosen:
            if key in slots:
                value = slots[key]
                chosen[key] = value if isinstance(value, str) else pick.choice(value)
            elif key == "cam":
                chosen[key] = pick.choice(CAMERA_NOUNS)
            elif key in _SUBJECT_FORMS:
                if not subject:
                    subject.append(pick.index(len(SUBJECT_OBJ)))
                chosen[key] = _SUBJECT_FORMS[key][subject[0]]
            else:
                raise KeyError(f"template slot {{{name}}} has no value")
        text = chosen[key]
        return _cap(text) if name[:1].isupper() and key != name else text

    sentence = _cap(_SLOT.sub(fill, template))
    if casual and pick.chance(CASUAL_PROBABILITY):
        sentence = sentence.rstrip(".").lower()
    return sentence


def _seconds(seconds: float, pick: Picker) -> str:
    n = int(np.floor(seconds + 0.5))
    word = NUMBER_WORDS[n] if n < len(NUMBER_WORDS) and pick.chance(0.5) else str(n)
    return f"{word} second" if n == 1 else f"{word} seconds"


def describe(labels: dict, pick: Picker) -> tuple[list[str], list[str]]:
    """Full description of one sequence: (sentences, the property each sentence states).

    Args:
        labels: the sequence's meta labels (``movement``, ``direction``, ``angle``,
            ``scale_start``, ``scale_end``, ``view_start``, ``view_end``, ``screen_x``,
            ``screen_y``, ``velocity``, ``seconds``, ``at``).
        pick: the random source.
    """
    movement = labels["movement"]
    direction = labels.get("direction")
    out: list[tuple[str, str]] = []

    # 1. movement (possibly with its turning direction), then the direction on its own
    options = MOVEMENT_PHRASES[movement]
    if movement == "static" and labels["view_start"] in STATIC_TRACKING_VIEWS:
        if pick.chance(STATIC_TRACKING_PROBABILITY):
            options = STATIC_TRACKING_PHRASES
    if direction is not None and movement in DIRECTED_MOVEMENT_PHRASES and pick.chance(0.5):
        sentence = render(
            pick.choice(DIRECTED_MOVEMENT_PHRASES[movement]), pick, dir=DIRECTION_WORDS[direction]
        )
    else:
        sentence = render(pick.choice(options), pick)
    out.append(("movement", sentence))
    if direction is not None:
        out.append(("direction", render(pick.choice(DIRECTION_PHRASES[direction]), pick)))
    out += property_sentences(labels, pick)
    return [s for _, s in out], [p for p, _ in out]


def property_sentences(labels: dict, pick: Picker) -> list[tuple[str, str]]:
    """(property, sentence) pairs of the non-movement properties, in description order.

    A property whose label is None, or whose ``labels["at"]`` entry is None, is left out (the
    paper grammar states every property; the film grammar leaves out those that change or do
    not apply). Shared by both grammars' descriptions.
    """
    movement = labels["movement"]
    at = labels["at"]
    out: list[tuple[str, str]] = []
    # 2. angle
    if at.get("angle") is not None and labels.get("angle") is not None:
        table = ANGLE_PHRASES if at["angle"] == "all" else ANGLE_START_PHRASES
        out.append(("angle", render(pick.choice(table[labels["angle"]]), pick)))

    # 3. scale: constant, start only, or start -> end
    s0, s1 = labels.get("scale_start"), labels.get("scale_end")
    if at.get("scale_start") is None or s0 is None:
        pass
    elif at["scale_start"] == "all":
        out.append(("scale", render(pick.choice(SCALE_PHRASES), pick, np=SCALE_NOUNS[s0])))
    elif s1 is None:
        out.append(("scale", render(pick.choice(SCALE_START_PHRASES), pick, np=SCALE_NOUNS[s0])))
    else:
        templates = SCALE_CHANGE_PHRASES + SCALE_CHANGE_EXTRA.get(movement, ())
        if movement.startswith("zoom"):  # the lens changes the framing; the camera stays
            templates = tuple(t for t in templates if "moves" not in t)
        text = render(pick.choice(templates), pick, np0=SCALE_NOUNS[s0], np1=SCALE_NOUNS[s1])
        out.append(("scale", text))

    # 4. view: constant, start only, or start -> end
    v0, v1 = labels.get("view_start"), labels.get("view_end")
    vf0, vn0 = VIEW_WORDS[v0] if v0 is not None else (None, None)
    if at.get("view_start") is None or v0 is None:
        text = None
    elif at["view_start"] == "all":
        text = render(pick.choice(VIEW_PHRASES), pick, vf=vf0, name=VIEW_NAMES[v0])
    elif v1 is None:
        text = render(pick.choice(VIEW_START_PHRASES), pick, vf=vf0)
    else:
        vf1, vn1 = VIEW_WORDS[v1]
        text = render(pick.choice(VIEW_CHANGE_PHRASES), pick, vf0=vf0, vn0=vn0, vf1=vf1, vn1=vn1)
    if text is not None:
        out.append(("view", text))

    # 5. screen position, one sentence per axis
    if at.get("screen_x") is not None and labels.get("screen_x") is not None:
        out.append(("screen_x", render(pick.choice(SCREEN_X_PHRASES[labels["screen_x"]]), pick)))
    if at.get("screen_y") is not None and labels.get("screen_y") is not None:
        table = SCREEN_Y_PHRASES if at["screen_y"] == "all" else SCREEN_Y_START_PHRASES
        out.append(("screen_y", render(pick.choice(table[labels["screen_y"]]), pick)))

    # 6. velocity (moving shots) and duration
    if labels["velocity"] is not None:
        adv, adj = VELOCITY_WORDS[labels["velocity"]]
        out.append(("velocity", render(pick.choice(VELOCITY_PHRASES), pick, adv=adv, adj=adj)))
        templates = DURATION_PHRASES
    else:
        templates = STATIC_DURATION_PHRASES
    sec = _seconds(labels["seconds"], pick)
    out.append(("duration", render(pick.choice(templates), pick, sec=sec)))
    return out


def zero_shot_prompt(
    labels: dict, rng: np.random.Generator, properties: Sequence[str] = ZERO_SHOT_PROPERTIES
) -> list[str]:
    """A prompt in held-out phrasings for a sequence's labels (one sentence per property).

    Scale and view sentences name the start labels (true at the first frame); a property whose
    label is None (velocity of a static shot) is skipped.

    Args:
        labels: meta labels of a sequence (see :func:`describe`).
        rng: random source for the phrasing choices.
        properties: which properties to state, any of :data:`ZERO_SHOT_PROPERTIES`.
    """
    pick = Picker(rng, size=64)
    key = {"movement": "movement", "scale": "scale_start", "view": "view_start"}
    sentences = []
    for prop in properties:
        if prop not in ZERO_SHOT_PHRASINGS:
            raise InputError(
                f"zero-shot property {prop!r} is not one of {', '.join(ZERO_SHOT_PROPERTIES)}"
            )
        value = labels.get(key.get(prop, prop))
        if value is None:
            continue
        template = pick.choice(ZERO_SHOT_PHRASINGS[prop][value])
        sentences.append(render(template, pick, casual=False))
    return sentences


# ---------------------------------------------------------------------------------------------
# Reading sentences back (tests, evaluators): which label value does a training sentence state?
_PROPERTY_SLOTS = {
    "np",
    "np0",
    "np1",
    "vf",
    "vn",
    "vf0",
    "vn0",
    "vf1",
    "vn1",
    "name",
    "dir",
    "adv",
    "adj",
}


def _alternation(options: Sequence[str]) -> str:
    return "(?:" + "|".join(re.escape(o) for o in sorted(set(options), key=len, reverse=True)) + ")"


def _template_regex(template: str, slots: dict[str, dict[str, str]]) -> re.Pattern:
    """Regex of a template: subject/camera slots match any option, property slots are captured."""
    parts, pos = [], 0
    for m in _SLOT.finditer(template):
        parts.append(re.escape(template[pos : m.start()]))
        key = m.group(1).lower()
        if key == "cam":
            parts.append(_alternation(CAMERA_NOUNS))
        elif key in _SUBJECT_FORMS:
            parts.append(_alternation(_SUBJECT_FORMS[key]))
        elif key == "sec":
            parts.append(r"(?P<sec>\w+) seconds?")
        else:
            parts.append(f"(?P<{key}>{_alternation(list(slots[key]))})")
        pos = m.end()
    parts.append(re.escape(template[pos:].rstrip(".")))
    return re.compile("^" + "".join(parts) + r"\.?$", re.IGNORECASE)


def _reader_entries(prop: str) -> list[tuple[str | None, str, dict[str, dict[str, str]]]]:
    """(fixed value or None, template, slot -> {option: value}) for a property's templates."""

    def inv(table: dict, part: int | None = None) -> dict[str, str]:
        return {
            o.lower(): v
            for v, opts in table.items()
            for o in (opts if part is None else opts[part])
        }

    scale, vf, vn = inv(SCALE_NOUNS), inv(VIEW_WORDS, 0), inv(VIEW_WORDS, 1)
    names = {n.lower(): v for v, n in VIEW_NAMES.items()}
    entries: list = []
    if prop == "movement":
        for m, ts in MOVEMENT_PHRASES.items():
            entries += [(m, t, {}) for t in ts]
        entries += [("static", t, {}) for t in STATIC_TRACKING_PHRASES]
        for m, ts in DIRECTED_MOVEMENT_PHRASES.items():
            dirs = ORBIT_DIRECTIONS if m == "orbit" else PAN_DIRECTIONS
            words = {w.lower(): f"{m}:{d}" for d in dirs for w in DIRECTION_WORDS[d]}
            entries += [(None, t, {"dir": words}) for t in ts]
    elif prop == "direction":
        for d, ts in DIRECTION_PHRASES.items():
            entries += [(d, t, {}) for t in ts]
    elif prop == "angle":
        for v in ANGLE_PHRASES:
            entries += [(v, t, {}) for t in ANGLE_PHRASES[v] + ANGLE_START_PHRASES[v]]
    elif prop == "scale":
        entries += [(None, t, {"np": scale}) for t in SCALE_PHRASES + SCALE_START_PHRASES]
        changes = SCALE_CHANGE_PHRASES + tuple(t for ts in SCALE_CHANGE_EXTRA.values() for t in ts)
        entries += [(None, t, {"np0": scale, "np1": scale}) for t in changes]
    elif prop == "view":
        entries += [(None, t, {"vf": vf, "name": names}) for t in VIEW_PHRASES + VIEW_START_PHRASES]
        slots = {"vf0": vf, "vn0": vn, "vf1": vf, "vn1": vn}
        entries += [(None, t, slots) for t in VIEW_CHANGE_PHRASES]
    elif prop in ("screen_x", "screen_y"):
        tables = (
            [SCREEN_X_PHRASES] if prop == "screen_x" else [SCREEN_Y_PHRASES, SCREEN_Y_START_PHRASES]
        )
        for table in tables:
            for v, ts in table.items():
                entries += [(v, t, {}) for t in ts]
    elif prop == "velocity":
        adv = {o.lower(): v for v, (a, _) in VELOCITY_WORDS.items() for o in a}
        adj = {o.lower(): v for v, (_, b) in VELOCITY_WORDS.items() for o in b}
        entries += [(None, t, {"adv": adv, "adj": adj}) for t in VELOCITY_PHRASES]
    elif prop == "duration":
        entries += [(None, t, {}) for t in DURATION_PHRASES + STATIC_DURATION_PHRASES]
    else:
        raise InputError(f"sentence property {prop!r} is unknown")
    return entries


_READERS: dict[str, list] = {}


def read_sentence(prop: str, sentence: str) -> set[str]:
    """Label values a training sentence of property ``prop`` can state (empty: not a template).

    Values are label names ("close_up"), "start->end" pairs for change sentences
    ("long->close_up"), "movement:direction" for movement sentences naming a turn
    ("orbit:clockwise"), or the whole seconds for duration sentences ("3").
    """
    if prop not in _READERS:
        compiled = []
        for fixed, template, slots in _reader_entries(prop):
            compiled.append((fixed, _template_regex(template, slots), slots))
        _READERS[prop] = compiled
    found: set[str] = set()
    for fixed, regex, slots in _READERS[prop]:
        m = regex.match(sentence)
        if not m:
            continue
        groups = {k: v.lower() for k, v in m.groupdict().items() if v is not None}
        if fixed is not None:
            found.add(fixed)
        elif "sec" in groups:
            word = groups["sec"]
            found.add(str(NUMBER_WORDS.index(word)) if word in NUMBER_WORDS else word)
        elif "np0" in groups or "vn0" in groups or "vf0" in groups:
            k0 = next(k for k in ("np0", "vn0", "vf0") if k in groups)
            k1 = next(k for k in ("np1", "vn1", "vf1") if k in groups)
            found.add(f"{slots[k0][groups[k0]]}->{slots[k1][groups[k1]]}")
        else:
            ((key, value),) = ((k, v) for k, v in groups.items())
            found.add(slots[key][value])
    return found
