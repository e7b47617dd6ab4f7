"""Splitting a user's prompt into the short sentences the model was trained on.

The synthetic captions are one short sentence per property ("The camera shoots the character at
a low angle.", "The camera moves slowly."), and the model embeds each sentence separately (a set
of condition tokens). A user writes one run-on description; :func:`split_clauses` cuts it back
into clauses on sentence punctuation, commas, new lines and the sequencers "and then" / "then".

A mean-pooled sentence embedding barely sees word order, so a clause that states a change
("The camera moves from a long shot to a close-up.") embeds almost the same whichever way round
it goes; :func:`split_transition` cuts it into the change's two ends ("The camera moves from a
long shot." / "to a close-up."), whose embeddings name the start and the end (docs/MODEL.md,
"Text as clause tokens", has the probe's figures). A model trained with
``text_clauses="transitions"`` (:data:`CLAUSE_MODES`) gets the cut applied to its training
sentences and to every prompt, and the rules of :func:`condition_clauses` rewrite a prompt into
the captions' own sentences (docs/MODEL.md, "The prompt front end").
"""

from __future__ import annotations

import re

from cinecam.data.synthetic.templates import (
    ANGLE_START_PHRASES,
    DIRECTION_PHRASES,
    SCALE_NOUNS,
    VELOCITY_WORDS,
    VIEW_WORDS,
)
from cinecam.errors import InputError

# Periods between digits ("1.5 seconds") are not sentence ends.
_SPLIT = re.compile(
    r"[;!?,\n\r]|(?<!\d)\.|\.(?!\d)|\band\s+then\b|\bthen\b",
    flags=re.IGNORECASE,
)
_LEADING_AND = re.compile(r"^and\s+", flags=re.IGNORECASE)

#: How a model turns a description into condition tokens: "sentences" (one token per sentence or
#: clause; a config's default) or "transitions" (a clause stating a change is also cut into
#: its start and its end, :func:`split_transition`).
CLAUSE_MODES = ("sentences", "transitions")

_END_VERB = r"(?:ends?|ending|finish(?:es|ing)?|winds?\s+up|lands?)\b"
# "... from A (round / going) to B": the start keeps the sentence's head, the end is "to B".
_FROM_TO = re.compile(
    r"^(?P<a>.*?\bfrom\s+\S.*?)\s+(?:round\s+|going\s+|over\s+)?to\s+(?P<b>\S.*)$",
    flags=re.IGNORECASE,
)
# "... A and ends / finishes B" and "Starting A, it ends up B".
_AND_END = re.compile(
    rf"^(?P<a>.+?)(?:\s+and|\s*,)\s+(?P<b>(?:(?:it|we|the\s+\w+)\s+)?{_END_VERB}.*)$",
    flags=re.IGNORECASE,
)
# "A close-up to a long shot." / "A close-up going to a long shot.": a framing, then "to".
_SHOT_TO = re.compile(
    r"^(?P<a>(?:an?|the)\s+[\w\s-]*?\b(?:shot|close-?up|closeup|ECU|MCU|CU|ELS))"
    r"\s+(?:going\s+)?to\s+(?P<b>(?:an?|the)\s+\S.*)$",
    flags=re.IGNORECASE,
)
_TERMINAL = re.compile(r"[.!?]+$")
#: A user's movement words, the one vocabulary of every rule below: a name -> the word's forms,
#: as regex alternatives without groups. Each rule names the words it is about
#: (:func:`_movement_words`), and the rules differ on purpose: "moves away from him" names what it
#: leaves, not a start framing, so "move in" is not a movement head; "tracks him" is a movement
#: (the start rule must not take it for a pan's lone move) but it names no way to cut.
MOVEMENT_WORDS = {
    "push in": r"push(?:es|ing|ed)?\s+in",
    "pull out": r"pull(?:s|ing|ed)?\s+(?:out|back)",
    "dolly": r"doll(?:y|ies|ying|ied)",
    "track in": r"track(?:s|ing|ed)?\s+(?:in|out|back)",
    "track": r"track\w*",
    "zoom": r"zoom(?:s|ing|ed)?",
    "move in": r"mov(?:e|es|ing|ed)\s+(?:in|out|closer|away|back)",
    "move up": r"mov(?:e|es|ing|ed)\s+(?:up|down|around)",
    "pan": r"pan(?:s|ning|ned)?|swivel(?:s|s?ing|led|ed)?",
    "boom": r"boom(?:s|ing|ed)?|cran(?:e|es|ing|ed)|jib(?:s|bing|bed)?",
    "rise": r"ris(?:e|es|ing)|lower(?:s|ing)?",
    "orbit": r"orbit(?:s|ing|ed)?|circl(?:e|es|ing|ed)|arc(?:s|ing|ed)?",
    "still": r"stays?\s+still|static|locks?\s+off",
}


def _movement_words(*names: str) -> str:
    """One regex group matching any form of the named :data:`MOVEMENT_WORDS`."""
    return "(?:" + "|".join(MOVEMENT_WORDS[n] for n in names) + ")"


# A user's "The camera pushes in from a long shot": a movement and a start framing in one
# clause. The captions never say both in one sentence, so the movement becomes its own clause.
_MOVEMENT_HEAD = re.compile(
    r"^(?P<m>.*\b"
    + _movement_words("push in", "pull out", "dolly", "orbit", "pan", "boom", "track in", "zoom")
    + r"\b[\w\s-]*?)\s+(?P<f>from\s+\S.*)$",
    flags=re.IGNORECASE,
)

# A user's "The camera pushes in to a close-up": a movement and the framing it ends on in one
# clause, with no start. Whole, the model read it as a shot held on that framing (a push-in "to a
# close-up" started on one); the captions say the end in a clause of its own ("to a close-up.").
_MOVEMENT_TO = re.compile(
    r"^(?P<m>.*\b"
    + _movement_words("push in", "pull out", "dolly", "track in", "zoom", "move in")
    + r"\b[\w\s-]*?)\s+(?:in)?to\s+"
    r"(?P<b>(?:an?|the)\s+[\w\s-]*?\b(?:shot|close-?up|closeup|ECU|MCU|CU|ELS|LS|MS|wide))$",
    flags=re.IGNORECASE,
)


# A user's "The camera pans from left to right": for a pan, "from left to right" names the way
# the view turns (the captions' "It pans to the right."), not a start and an end view; without
# this rule _FROM_TO would cut it into "From left." / "to right.", which the model reads as views.
_PAN_FROM_TO = re.compile(
    r"^(?P<m>.*?\b(?:" + MOVEMENT_WORDS["pan"] + r"|whip(?:s|ping|ped)?)\b.*?)"
    r"\s+(?:from\s+)?(?:the\s+)?(?P<a>left|right)(?:\s+side)?\s+(?:over\s+)?to\s+(?:the\s+)?"
    r"(?P<b>left|right)(?:\s+side)?\b(?P<rest>.*)$",
    flags=re.IGNORECASE,
)

# A user's "slow push in", "The camera slowly pans left", "A fast push in to a close-up": the
# speed inside the movement clause. The captions state it in a sentence of its own ("The camera
# moves slowly.", "A slow move."), and a mean-pooled embedding of "slow push in." is mostly
# "push in." (experiments/results/prompt_cuts.json, its "without the velocity rule" rows;
# experiments/, at 179469c). The velocity word leaves the clause and becomes the captions' own
# velocity sentence. The words are the captions' own
# (:data:`~cinecam.data.synthetic.templates.VELOCITY_WORDS`), adverbs and adjectives.
_VELOCITY_LABEL = {
    word.lower(): (label, kind)
    for label, forms in VELOCITY_WORDS.items()
    for kind, words in zip(("adverb", "adjective"), forms)
    for word in words
}
_VELOCITY_WORD = re.compile(
    r"(?<![\w-])(?P<w>"
    + "|".join(re.escape(w).replace(r"\ ", r"\s+") for w in sorted(_VELOCITY_LABEL, key=len)[::-1])
    + r")(?![\w-])",
    flags=re.IGNORECASE,
)
# The movement a clause must still name once the velocity word is gone ("The camera moves
# slowly." names none and stays whole): any but a bare "track" and a still camera.
_MOVEMENT_WORD = re.compile(
    r"\b" + _movement_words(*(n for n in MOVEMENT_WORDS if n not in ("track", "still"))) + r"\b",
    flags=re.IGNORECASE,
)


# A user's speed as a clause of its own ("The camera pushes in to a close-up, slowly.", "Pan left.
# Fast!", "nice and slow"): the words left once the velocity word is gone, when they say nothing
# else. Such a clause becomes the captions' velocity sentence, as the velocity rule's speed does.
_BARE_VELOCITY_REST = re.compile(
    r"^(?:(?:very|really|quite|rather|pretty|super|so|nice|and|but|yet|,)\s*)*[.!?]*$",
    flags=re.IGNORECASE,
)


def _velocity_sentence(word: str, end: str) -> str:
    """The captions' velocity sentence for velocity ``word`` (lower case), ending ``end``."""
    if _VELOCITY_LABEL[word][1] == "adjective":
        article = "An" if word[0] in "aeiou" else "A"
        return f"{article} {word} move{end}"
    return f"The camera moves {word}{end}"


def split_velocity(clause: str) -> list[str]:
    """Move a velocity word out of a movement clause into the captions' velocity sentence.

    A clause that names a movement and its speed ("slow push in", "The camera slowly pans
    left.") gives the movement without the word, then "A slow move." (an adjective) or "The
    camera moves slowly." (an adverb), with the clause's final punctuation. A clause that is only
    a speed ("slowly.", "Fast!", "very slow", "nice and slow") becomes that sentence alone. A
    clause with no velocity word, with other words but no movement once the word is gone, or with
    two words of different speeds comes back whole.

    Example:
        >>> split_velocity("slow push in")
        ['push in', 'A slow move']
        >>> split_velocity("The camera slowly pans to the left.")
        ['The camera pans to the left.', 'The camera moves slowly.']
        >>> split_velocity("The camera moves slowly.")
        ['The camera moves slowly.']
        >>> split_velocity("slowly.")
        ['The camera moves slowly.']
    """
    found = list(_VELOCITY_WORD.finditer(clause))
    if not found:
        return [clause]
    speeds = {_VELOCITY_LABEL[" ".join(m.group("w").lower().split())][0] for m in found}
    if len(speeds) != 1:
        return [clause]
    rest = _VELOCITY_WORD.sub(" ", clause)
    rest = re.sub(r"\s+([.!?,])", r"\1", " ".join(rest.split()))
    rest = re.sub(r"^(?:and|,)\s+|\s+(?:and|,)$|\s+and(?=[.!?]$)", "", rest)
    stop = _TERMINAL.search(clause)
    end = stop.group(0) if stop else ""
    word = " ".join(found[0].group("w").lower().split())
    if _BARE_VELOCITY_REST.match(rest):
        return [_velocity_sentence(word, end)]
    if not _MOVEMENT_WORD.search(rest):
        return [clause]
    if clause[:1].isupper():
        rest = rest[:1].upper() + rest[1:]
    return [rest, _velocity_sentence(word, end)]


def split_clauses(prompt: str) -> list[str]:
    """Split ``prompt`` into clauses, in order, stripped, empties dropped.

    A clause that starts with a bare "and" (", and low angle") loses it.

    Example:
        >>> split_clauses("slow push in from a long shot to a close-up, low angle, "
        ...               "character on the left of the frame")
        ['slow push in from a long shot to a close-up', 'low angle', 'character on the left of the frame']

    Raises:
        InputError: ``prompt`` is not a string or holds no words.
    """
    if not isinstance(prompt, str):
        raise InputError(f"prompt: expected text, got {type(prompt).__name__}")
    clauses = []
    for part in _SPLIT.split(prompt):
        part = _LEADING_AND.sub("", " ".join(part.split()))
        if part and part.lower() != "and":
            clauses.append(part)
    if not clauses:
        raise InputError(f"prompt {prompt[:40]!r}: is empty; describe the shot in words")
    return clauses


def split_transition(clause: str) -> list[str]:
    """Cut a clause that states a change into its start and its end; others come back whole.

    The parts keep the clause's final punctuation. A user's clause that also names the movement
    ("The camera pushes in from a long shot to a close-up.") gives three: the movement, the
    start, the end; no training caption does (the captions state each property in its own
    sentence), which a test checks. A movement that names only where it ends ("The camera pushes
    in to a close-up.") gives two: the movement and "to a close-up.". Sentences that merely
    contain "to"
    ("The camera pans to the left.", "It turns to follow him.") have no "from" or leading
    framing and are left alone.

    A pan "from left to right" (or "right to left") names the way it turns, and becomes one
    clause: "The camera pans to the right.".

    Example:
        >>> split_transition("The camera pans from left to right.")
        ['The camera pans to the right.']
        >>> split_transition("The camera moves from a long shot to a close-up.")
        ['The camera moves from a long shot.', 'to a close-up.']
        >>> split_transition("We begin from behind and finish from the front.")
        ['We begin from behind.', 'finish from the front.']
        >>> split_transition("The camera pushes in to a close-up.")
        ['The camera pushes in.', 'to a close-up.']
        >>> split_transition("The camera pans to the left.")
        ['The camera pans to the left.']
    """
    text = clause.strip()
    moved = split_velocity(text)
    if len(moved) > 1:
        return split_transition(moved[0]) + moved[1:]
    if moved != [text]:  # a bare speed: the captions' velocity sentence
        return moved
    stop = _TERMINAL.search(text)
    end = stop.group(0) if stop else ""
    body = text[: len(text) - len(end)].rstrip()
    pan = _PAN_FROM_TO.match(body)
    if pan and pan.group("a").lower() != pan.group("b").lower():
        return [f"{pan.group('m').strip()} to the {pan.group('b').lower()}{pan.group('rest')}{end}"]
    for rule, lead in ((_AND_END, ""), (_FROM_TO, "to "), (_SHOT_TO, "to ")):
        m = rule.match(body)
        if m:
            a, b = m.group("a").strip(" ,"), m.group("b").strip()
            head = _MOVEMENT_HEAD.match(a) if rule is _FROM_TO else None
            if head:
                f = head.group("f")
                return [head.group("m").strip() + end, f[0].upper() + f[1:] + end, lead + b + end]
            return [a + end, lead + b + end]
    move = _MOVEMENT_TO.match(body)
    if move:
        return [move.group("m").strip() + end, "to " + move.group("b").strip() + end]
    return [clause]


def check_clause_mode(mode: str, what: str = "text clause mode") -> str:
    """``mode`` if it is one of :data:`CLAUSE_MODES`; else InputError naming ``what``."""
    if mode not in CLAUSE_MODES:
        raise InputError(f"{what} {mode!r}: expected one of {', '.join(CLAUSE_MODES)}")
    return mode


# A user's "The camera pans to the right, long shot." or "The camera orbits him, front view.": a
# move that changes a property names it in the captions only at the start ("It starts on a long
# shot.", "It starts from the front."; `LABEL_FRAMES` in `data/synthetic/generator.py`: a pan's
# framing, angle and view, a boom's framing and angle, an orbit's view). A bare "long shot." or
# "front view." is the captions' phrasing of a property held all through, which a model reads as
# another movement: a pan with "long shot." as an orbit, a boom with it as a push-in, an orbit
# with "front view." as a pull-out (experiments/results/prompt_cuts.json, its "without the start
# rule" rows; experiments/, at 179469c).
#: movement (its words: :data:`MOVEMENT_WORDS`) -> the properties its captions state at the start only
_START_ONLY = {"pan": ("scale", "angle", "view"), "boom": ("scale", "angle"), "orbit": ("view",)}
_MOVEMENT_OF = {
    name: re.compile(rf"\b{_movement_words(name)}\b", flags=re.IGNORECASE) for name in _START_ONLY
}
_OTHER_MOVEMENT = re.compile(
    rf"\b{_movement_words('push in', 'pull out', 'dolly', 'zoom', 'track', 'still')}\b",
    flags=re.IGNORECASE,
)
#: framing phrase without its article (lower case) -> the captions' noun phrase
_SCALE_NP = {np.split(" ", 1)[1].lower(): np for nps in SCALE_NOUNS.values() for np in nps}
_BARE_SCALE = re.compile(
    r"^(?:(?:an?|the)\s+)?(?P<np>"
    + "|".join(re.escape(k) for k in sorted(_SCALE_NP, key=len, reverse=True))
    + r")(?P<end>[.!?]*)$",
    flags=re.IGNORECASE,
)
_BARE_ANGLE = re.compile(
    r"^(?:(?:an?|the)\s+)?(?P<a>low|high|eye[\s-]level)(?:[\s-]angle)?(?:\s+shot)?(?P<end>[.!?]*)$",
    flags=re.IGNORECASE,
)
#: a view's name as a user writes it ("front", "rear", "front left", "left side") -> label
_VIEW_LABEL = {"front": "front", "back": "back", "rear": "back"}
for _side in ("left", "right"):
    _VIEW_LABEL.update({_side: _side, f"{_side} side": _side, f"{_side} profile": _side})
    for _end, _label in (("front", "front"), ("back", "back"), ("rear", "back")):
        _VIEW_LABEL[f"{_side} {_end}"] = _VIEW_LABEL[f"{_end} {_side}"] = f"{_side}_{_label}"
#: the captions' own view phrases ("from behind", "from the left side", "in left profile", ...)
_VIEW_FROM = {v for froms, _ in VIEW_WORDS.values() for v in froms}
# "front view.", "A rear view.", "Left side view", "Shot from behind." (not a bare "From the
# front.", which is already the captions' start clause)
_BARE_VIEW = re.compile(
    r"^(?:(?:an?|the)\s+)?(?P<name>"
    + "|".join(re.escape(k) for k in sorted(_VIEW_LABEL, key=len, reverse=True))
    + r")[\s-]+view(?P<end>[.!?]*)$"
    r"|^(?:shot|seen|viewed|filmed)\s+(?P<vf>"
    + "|".join(re.escape(v) for v in sorted(_VIEW_FROM, key=len, reverse=True))
    + r")(?P<end2>[.!?]*)$",
    flags=re.IGNORECASE,
)


def _start_phrase(clause: str, props: tuple[str, ...]) -> str:
    """``clause`` in the captions' start phrasing if it is only a framing, an angle or a view
    (among ``props``); else ``clause``."""
    c = clause.strip()
    m = _BARE_SCALE.match(c) if "scale" in props else None
    if m:
        return f"It starts on {_SCALE_NP[m.group('np').lower()]}{m.group('end')}"
    m = _BARE_ANGLE.match(c) if "angle" in props else None
    if m:
        word = m.group("a").lower()
        label = "eye_level" if word.startswith("eye") else word
        return ANGLE_START_PHRASES[label][0].replace("{cam}", "The camera")[:-1] + m.group("end")
    m = _BARE_VIEW.match(c) if "view" in props else None
    if m and m.group("name"):
        label = _VIEW_LABEL[" ".join(m.group("name").lower().split())]
        return f"It starts {VIEW_WORDS[label][0][0]}{m.group('end')}"
    if m:
        return f"It starts {m.group('vf')}{m.group('end2')}"
    return clause


def start_framing(clauses: list[str]) -> list[str]:
    """For a pan, a boom or an orbit, a bare framing, angle or view becomes a start phrasing.

    A prompt with one movement among a pan, a boom and an orbit (and no other movement) has each
    clause that is only a property its captions state at the start (a pan's framing, angle and
    view, a boom's framing and angle, an orbit's view: "long shot.", "ECU", "low angle.", "front
    view.", "Shot from behind.") rewritten the captions' way: "It starts on a long shot.", "The
    camera starts at a low angle.", "It starts from the front.". Other prompts, and other
    clauses, come back as they are.

    Example:
        >>> start_framing(["The camera pans to the right.", "long shot."])
        ['The camera pans to the right.', 'It starts on a long shot.']
        >>> start_framing(["The camera orbits him.", "front view."])
        ['The camera orbits him.', 'It starts from the front.']
        >>> start_framing(["The camera orbits him.", "long shot."])
        ['The camera orbits him.', 'long shot.']
    """
    text = " ".join(clauses)
    moves = [name for name, words in _MOVEMENT_OF.items() if words.search(text)]
    if len(moves) != 1 or _OTHER_MOVEMENT.search(text):
        return list(clauses)
    props = _START_ONLY[moves[0]]
    return [_start_phrase(c, props) for c in clauses]


# A user's "The camera orbits clockwise around the character." or "The camera pans left.": the
# way the move turns, said inside the movement clause only. Every caption of a pan or an orbit
# states it in a sentence of its own ("It turns clockwise.", "It pans to the left."; half of them
# in the movement sentence too), and a mean-pooled embedding of "orbits clockwise" is mostly
# "orbits" (docs/MODEL.md, "The prompt front end", has what the added sentence gains).
#: a pan or an orbit anywhere in a prompt: where :func:`name_direction` looks further
_TURNING_MOVE = re.compile(rf"\b{_movement_words('orbit', 'pan')}\b", flags=re.IGNORECASE)
#: (movement, direction label, its words in a movement clause); an orbit "to the left" is the
#: camera travelling to its own left, clockwise seen from above (data/synthetic/templates.py)
_TURN_WORD = tuple(
    (m, label, re.compile(rf"\b(?:{words})\b", flags=re.IGNORECASE))
    for m, label, words in (
        ("orbit", "counter_clockwise", r"counter[\s-]?clockwise|anti[\s-]?clockwise"),
        ("orbit", "clockwise", r"clockwise"),
        ("orbit", "counter_clockwise", r"to\s+(?:the|its)\s+right|rightwards?"),
        ("orbit", "clockwise", r"to\s+(?:the|its)\s+left|leftwards?"),
        ("pan", "left", r"(?:to\s+(?:the|its)\s+)?left(?:wards?)?"),
        ("pan", "right", r"(?:to\s+(?:the|its)\s+)?right(?:wards?)?"),
    )
)


def _turn_named(clause: str) -> tuple[str, str] | None:
    """(movement, direction) a pan or orbit clause names, or None (no such move, no direction
    word, or words of both ways)."""
    moves = [m for m in ("orbit", "pan") if _MOVEMENT_OF[m].search(clause)]
    if len(moves) != 1:
        return None
    found, rest = set(), clause
    for m, label, words in _TURN_WORD:  # in order, each match taken out of the rest:
        if m == moves[0] and words.search(rest):  # "counter-clockwise" is not also "clockwise"
            found.add(label)
            rest = words.sub(" ", rest)
    return (moves[0], found.pop()) if len(found) == 1 else None


def name_direction(clauses: list[str]) -> list[str]:
    """A pan or an orbit whose way is named only inside its movement clause gets the captions'
    direction sentence added.

    A prompt whose clauses hold one pan or orbit clause naming its way ("The camera orbits
    clockwise around him.", "The camera pans left.") and no clause the captions' direction
    templates read ("It turns clockwise.") gets that sentence appended: "It turns clockwise.",
    "It turns counter-clockwise.", "It pans to the left.", "It pans to the right." (the first
    of each direction's caption phrases). Every caption of a directed move already has its
    direction sentence, so no caption sequence changes (docs/MODEL.md, "The prompt front end").

    Example:
        >>> name_direction(["The camera orbits clockwise around him."])
        ['The camera orbits clockwise around him.', 'It turns clockwise.']
        >>> name_direction(["The camera pans to the left.", "It pans to the left."])
        ['The camera pans to the left.', 'It pans to the left.']
    """
    from cinecam.data.synthetic.captions import read_sentence

    if not _TURNING_MOVE.search(" ".join(clauses)):
        return list(clauses)
    if any(read_sentence("direction", c.strip()) for c in clauses):
        return list(clauses)
    named = {t for t in map(_turn_named, clauses) if t is not None}
    if len(named) != 1:
        return list(clauses)
    ((_, direction),) = named
    return [*clauses, DIRECTION_PHRASES[direction][0]]


def cut_sentence(sentence: str, mode: str) -> list[str]:
    """One sentence's clauses for a model of clause ``mode``, without the rules that read a
    whole prompt (:func:`start_framing`, :func:`name_direction`): a caption sentence stays the
    captions' own (for prompts built from a description's caption sentences)."""
    return [sentence] if check_clause_mode(mode) == "sentences" else split_transition(sentence)


def condition_clauses(clauses: list[str], mode: str) -> list[str]:
    """The clauses a model of clause ``mode`` (:data:`CLAUSE_MODES`) embeds, one token each."""
    if check_clause_mode(mode) == "sentences":
        return list(clauses)
    return name_direction(start_framing([part for c in clauses for part in cut_sentence(c, mode)]))


# -- is it camera language? ------------------------------------------------------------------
#: Words of the captions too common in any English (or in other languages: "a", "on", "in") to
#: say that a prompt speaks the captions' camera language.
_COMMON_WORDS = frozenset(
    "about above along and does doesn even for from gets goes going has his him its just keep "
    "keeps little lots neither nor not one two three four five six seven eight nine ten zero "
    "only see sees seen the with very come comes first time place put part takes whole mostly "
    "roughly bit dead super style so".split()
)
_WORD = re.compile(r"[^\W\d_]+")
_MOVEMENT_FORMS = re.compile(r"\b" + _movement_words(*MOVEMENT_WORDS) + r"\b", re.IGNORECASE)
_VOCABULARY: frozenset[str] | None = None


def caption_vocabulary() -> frozenset[str]:
    """The words (lower case, three letters or more) of every caption template and held-out
    phrasing (:mod:`cinecam.data.synthetic.templates`), less :data:`_COMMON_WORDS`."""
    global _VOCABULARY
    if _VOCABULARY is None:
        from cinecam.data.synthetic import templates

        words: set[str] = set()

        def walk(value):
            if isinstance(value, str):
                words.update(w.lower() for w in _WORD.findall(re.sub(r"\{\w+\}", " ", value)))
            elif isinstance(value, dict):
                for k, v in value.items():
                    walk(k)
                    walk(v)
            elif isinstance(value, (tuple, list, set, frozenset)):
                for v in value:
                    walk(v)

        for name, value in vars(templates).items():
            if name.isupper():
                walk(value)
        _VOCABULARY = frozenset(w for w in words if len(w) >= 3) - _COMMON_WORDS
    return _VOCABULARY


def reads_as_camera_language(clauses: list[str]) -> bool:
    """Whether some clause holds a word of the captions' vocabulary (:func:`caption_vocabulary`)
    or a movement word's form (:data:`MOVEMENT_WORDS`): the model was trained on English camera
    language only, and a prompt without one of its words ("banana spaceship", another language)
    conditions it on nothing it learnt."""
    vocabulary = caption_vocabulary()
    for clause in clauses:
        if _MOVEMENT_FORMS.search(clause):
            return True
        if any(w.lower() in vocabulary for w in _WORD.findall(clause)):
            return True
    return False
