"""The prompt reader: free film language in, an honest structured reading out (issue 43).

:func:`read_prompt` turns one typed string ("move in closer on his face, slowly, over 4
seconds") into a :class:`Reading`: the movement (canonical names of :mod:`cinecam.text.lexicon`,
a list for a compound move), its turning direction and amount, the start and end framing,
angle, view, screen position, lens, roll, speed and duration, plus what it did NOT understand
(``ignored``: "banana spaceship") and what it understood but cannot do (``unsupported``: "rack
focus", or for grammar "paper" every move the shipped models were not trained on: "not
supported by this model: zoom in"), and ``clauses``: the prompt rewritten into the caption
sentences the grammar's models were trained on (:mod:`cinecam.data.synthetic.templates` for
"paper", ``film_templates`` for "film"), one property a sentence.

How it reads (rules over a lexicon; docs/MODEL.md, "The prompt reader", has the figures that
chose it over the clause cutter and over nearest-caption retrieval):

1. Normalise: lower case, one space between tokens, punctuation kept as its own tokens (a clause
   boundary for direction words, never a cut: "at the actor, neither up nor down" is one fact).
2. Fixed phrases (:data:`~cinecam.text.lexicon.TERMS`) claim their tokens, longest first.
3. Movement verbs (:data:`~cinecam.text.lexicon.VERBS`) left to right take the first direction
   word that follows them in the same clause ("move ... in closer", "dolly back", "crane down").
4. Negation ("no", "don't", "without", "not") cancels the fact right after it ("no zoom").
5. The facts become the reading: framings before "to / into / until" are the end framing, after
   "from" the start; a body part is a target ("to her eyes" = extreme close-up, "to his feet" = a
   low angle for a descent); a still camera when no move is named. Tokens no rule claimed and
   that are not grammar or the character (:data:`~cinecam.text.lexicon.FILLER_WORDS`) are
   reported, in runs, as ignored.

Pure Python, offline; a prompt reads in well under a millisecond (tests/text/test_reader.py).
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field

from cinecam.errors import InputError
from cinecam.text import lexicon as lx
from cinecam.text.reader_clauses import NOT_BY_MODEL, caption_clauses, move_words

#: Grammars a reading can be made for: "paper" (the shipped models' six moves) and "film"
#: (issue 42's camera grammar, ``data/synthetic/film.py``).
GRAMMARS = ("paper", "film")
#: Moves the paper grammar's models make (a pedestal is the paper's boom).
PAPER_MOVES = (
    "static",
    "push_in",
    "pull_out",
    "pan",
    "pan_left",
    "pan_right",
    "pedestal_up",
    "pedestal_down",
    "orbit",
)
#: Longest shot the models make (seconds): 300 frames at 30 fps.
MAX_SECONDS = 10.0
_SENSOR_HEIGHT_MM = 24.0  # cinecam.geometry.conventions.SENSOR_HEIGHT_MM
_FOV_LIMITS = (5.0, 120.0)  # cinecam.geometry.conventions.FOV_LIMITS_DEG
_ROLL_LIMITS = (-90.0, 90.0)  # cinecam.geometry.conventions.ROLL_LIMITS_DEG
_NUMBERS = {
    w: i
    for i, w in enumerate(
        "zero one two three four five six seven eight nine ten eleven twelve".split()
    )
}
_NUMBERS |= {"fifteen": 15, "twenty": 20, "thirty": 30, "sixty": 60, "ninety": 90}
_BOUNDARY = frozenset('.,;:!?()"/&+') | {"and", "then", "while", "but", "as", "plus"}


@dataclass(frozen=True)
class Reading:
    """The structured reading of one prompt (:func:`read_prompt`).

    Labels use the property names of ``data/synthetic/properties.py`` (angle also "top_shot" /
    "worms_eye"); None = the prompt does not say. ``movement`` is a tuple of canonical moves in
    the order said (("static",) when none is named); ``direction`` the orbit's turning way
    ("clockwise" / "counter_clockwise"), ``amount`` its size ("quarter" / "half" / "full");
    ``focal_mm`` and ``fov_deg`` the lens (vertical fov for a 24 mm sensor height), ``roll_deg``
    a held roll (dutch angle), degrees; ``seconds`` the duration. ``negated``: moves the prompt
    rules out ("no zoom"). ``clauses``: the caption sentences of ``grammar`` it rewrites to.
    """

    text: str
    grammar: str
    movement: tuple[str, ...] = ("static",)
    direction: str | None = None
    amount: str | None = None
    scale_start: str | None = None
    scale_end: str | None = None
    angle: str | None = None
    view_start: str | None = None
    view_end: str | None = None
    screen_x: str | None = None
    screen_y: str | None = None
    focal_mm: float | None = None
    fov_deg: float | None = None
    roll_deg: float | None = None
    handheld: bool = False
    speed: str | None = None
    seconds: float | None = None
    negated: tuple[str, ...] = ()
    ignored: tuple[str, ...] = ()
    unsupported: tuple[str, ...] = ()
    clauses: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict:
        """JSON-ready dict of every field (tuples as lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    def model_clauses(self, mode: str) -> list[str]:
        """The condition sentences for a model of clause ``mode`` (``text.clauses.CLAUSE_MODES``):
        :attr:`clauses`, each cut as the model's training captions were ("transitions": "The
        camera moves from a long shot." / "to a close-up.")."""
        from cinecam.text.clauses import cut_sentence

        return [part for clause in self.clauses for part in cut_sentence(clause, mode)]

    def held_lens(self) -> tuple[float, float] | None:
        """(fov_deg, roll_deg) the prompt holds over the shot ("on a 35 mm lens", "dutch
        angle"), the one it does not name at its default (45 degrees, no roll); None when it
        names neither. The pipeline applies it to every frame (``CameraPipeline(lens=...)``)."""
        if self.fov_deg is None and self.roll_deg is None:
            return None
        fov = 45.0 if self.fov_deg is None else float(self.fov_deg)
        return fov, 0.0 if self.roll_deg is None else float(self.roll_deg)

    def check_strict(self) -> None:
        """Raise :class:`~cinecam.errors.InputError` (one line) when anything was ignored or is
        not supported (``cinecam generate --strict``)."""
        problems = [f"ignored {w!r}" for w in self.ignored] + list(self.unsupported)
        if problems:
            raise InputError(f"prompt {self.text[:40]!r}: " + "; ".join(problems))

    def summary(self) -> list[str]:
        """The lines ``cinecam generate`` prints: "reading: ...", then "ignored: ..." and
        "not supported yet: ..." when there is any."""
        parts = [" + ".join(move_words(m) for m in self.movement)]
        if self.direction:
            parts.append(self.direction.replace("_", "-"))
        if self.amount:
            parts.append(f"{self.amount} turn" if self.amount != "full" else "full 360")
        if self.scale_start or self.scale_end:
            a, b = (s.replace("_", " ") if s else "?" for s in (self.scale_start, self.scale_end))
            parts.append(f"framing {a}" + (f" -> {b}" if self.scale_end else ""))
        if self.angle:
            parts.append(f"angle {self.angle.replace('_', ' ')}")
        if self.view_start or self.view_end:
            a, b = (v.replace("_", " ") if v else "?" for v in (self.view_start, self.view_end))
            parts.append(f"view {a}" + (f" -> {b}" if self.view_end else ""))
        screen = [s for s in (self.screen_x, self.screen_y) if s]
        if screen:
            parts.append("screen " + ", ".join(screen))
        if self.focal_mm is not None:
            parts.append(f"lens {self.focal_mm:g} mm ({self.fov_deg:.1f} deg)")
        if self.roll_deg is not None:
            parts.append(f"roll {self.roll_deg:g} deg")
        if self.handheld:
            parts.append("handheld")
        if self.speed:
            parts.append(f"speed {self.speed}")
        if self.seconds is not None:
            parts.append(f"{self.seconds:g} s")
        lines = ["reading: " + "; ".join(parts)]
        if self.ignored:
            lines.append("ignored: " + ", ".join(repr(w) for w in self.ignored))
        model = [u[len(NOT_BY_MODEL) :] for u in self.unsupported if u.startswith(NOT_BY_MODEL)]
        other = [u for u in self.unsupported if not u.startswith(NOT_BY_MODEL)]
        if other:
            lines.append("not supported yet: " + "; ".join(other))
        if model:
            lines.append(NOT_BY_MODEL + "; ".join(model))
        return lines


# ---------------------------------------------------------------------------------------------
# 1. normalising


def normalise(text: str) -> list[str]:
    """The tokens of ``text``: lower case words (apostrophes kept), numbers, punctuation marks.

    Hyphens between words are spaces ("close-up" -> "close up"), "85mm" is "85 mm", "4s" /
    "4 sec" is "4 seconds", "360°" is "360 degrees", every counter-clockwise spelling is
    "counterclockwise", "pan right to left" is "pan from right to left".
    """
    return re.findall(_TOKEN, normalise_text(text))


def normalise_text(text: str) -> str:
    """``text`` lower case with the rewrites of :func:`normalise`, before tokenising."""
    t = text.lower().replace("\u2019", "'").replace("\u2018", "'").replace("`", "'")
    t = t.replace("°", " degrees ").replace("\u2013", "-").replace("\u2014", " , ")
    t = re.sub(r"(?<=[^\W_])-(?=[^\W_])", " ", t)
    t = re.sub(r"(\d)\s*mm\b", r"\1 mm", t)
    t = re.sub(r"(\d)\s*(?:s|sec|secs|seconds?)\b", r"\1 seconds", t)
    t = re.sub(r"\b(?:counter|anti)\s*clockwise\b", "counterclockwise", t)
    t = re.sub(r"\bminus\s+(?=\d)", " -", t)
    # "pan right to left": the side it goes to (the same as "from right to left")
    t = re.sub(r"\b(pans?|panning|swings?|truck(?:s|ing)?|crab(?:s|bing)?|tilts?|tilting)\s+"
               r"(left|right|up|down)\s+to\s+(?:the\s+)?(left|right|up|down)\b",
               r"\1 from \2 to \3", t)  # fmt: skip
    return re.sub(r"\bi\s*'\s*d\b", "i'd", t)


_TOKEN = r"(?:(?<=\s)-|^-)?\d+(?:\.\d+)?|[^\W\d_]+(?:'[^\W\d_]+)*|[.,;:!?()\"/&+]"


def _symbols(text: str) -> list[str]:
    """Characters the tokens leave out that are neither spaces nor hyphens nor apostrophes
    (emoji, "#", "*"): reported as ignored."""
    rest = re.sub(_TOKEN, " ", normalise_text(text))
    return [c for c in re.sub(r"[\s\-'_]", "", rest)]


# ---------------------------------------------------------------------------------------------
# 2.-4. facts


@dataclass
class _Fact:
    kind: str
    value: object
    start: int  # first token
    end: int  # one past the last token
    negated: bool = False


def _compile(pattern: str) -> re.Pattern:
    return re.compile(rf"(?<!\S)(?:{pattern})(?!\S)")


def _alternatives(pattern: str) -> list[str]:
    """The top-level alternatives of a regex (a regex takes the first that matches, the
    reader wants the longest: each is matched on its own)."""
    parts, depth, start, k = [], 0, 0, 0
    while k < len(pattern):
        c = pattern[k]
        if c == "\\":
            k += 2
            continue
        depth += c in "([" and 1 or (c in ")]" and -1 or 0)
        if c == "|" and depth == 0:
            parts.append(pattern[start:k])
            start = k + 1
        k += 1
    return [*parts, pattern[start:]]


_TERM_RX = [
    (term, [_compile(a) for p in term.patterns for a in _alternatives(p)]) for term in lx.TERMS
]
_VERB_RX = [(verb, re.compile(rf"(?:{verb.forms})$")) for verb in lx.VERBS]
_PARTICLE_RX = {k: _compile(p) for k, p in lx.PARTICLES.items()}
_AROUND = next(t for t, _ in _TERM_RX if t.kind == "around")


class _Tokens:
    """The tokens, their joined text and which token each character belongs to."""

    def __init__(self, tokens: list[str]):
        self.tokens = tokens
        self.text = " ".join(tokens)
        self.starts, pos = [], 0
        for tok in tokens:
            self.starts.append(pos)
            pos += len(tok) + 1
        self.claimed = [False] * len(tokens)

    def span(self, a: int, b: int) -> tuple[int, int]:
        """Token range [i, j) of the character range [a, b)."""
        i = self.starts.index(a)
        j = i + len(self.text[a:b].split())
        return i, j

    def free(self, i: int, j: int) -> bool:
        return not any(self.claimed[i:j])

    def claim(self, i: int, j: int) -> None:
        for k in range(i, j):
            self.claimed[k] = True


def _number(text: str) -> float:
    return float(_NUMBERS[text]) if text in _NUMBERS else float(text)


def _term_facts(tk: _Tokens) -> list[_Fact]:
    """Step 2: every fixed phrase's matches, the longest first, none overlapping."""
    found = []
    for order, (term, rxs) in enumerate(_TERM_RX):
        if term.kind == "around":
            continue
        for rx in rxs:
            for m in rx.finditer(tk.text):
                i, j = tk.span(m.start(), m.end())
                found.append((-(j - i), order, i, j, term, m))
    facts = []
    for _, _, i, j, term, m in sorted(found, key=lambda f: (f[0], f[1], f[2])):
        if not tk.free(i, j):
            continue
        tk.claim(i, j)
        value = term.value
        groups = {k: v for k, v in m.groupdict().items() if v is not None}
        if term.kind == "sweep":
            value = groups["b"] if groups["a"] != groups["b"] else None
        elif groups:
            value = _number(next(iter(groups.values())))
        facts.append(_Fact(term.kind, value, i, j))
    return facts


def _particle(tk: _Tokens, i: int, keys) -> tuple[str, int, int] | None:
    """The first direction word of a class in ``keys`` among the free tokens after token ``i``
    in its clause (within 6 tokens): (class, first token, end token), or None."""
    for k in range(i + 1, min(i + 7, len(tk.tokens))):
        if tk.tokens[k] in _BOUNDARY:
            return None
        if tk.claimed[k]:
            continue
        best = None
        for key in keys:
            m = _PARTICLE_RX[key].match(tk.text, tk.starts[k])
            if m:
                a, b = tk.span(m.start(), m.end())
                if tk.free(a, b) and (best is None or b > best[2]):
                    best = (key, a, b)
        if best:
            return best
        if any(rx.match(tk.tokens[k]) and None in v.moves for v, rx in _VERB_RX):
            return (
                None  # another move's verb (a bare "go" / "move" is no stop: "the pan goes left")
            )
    return None


def _verb_facts(tk: _Tokens) -> list[_Fact]:
    """Step 3: movement verbs, left to right, each with the direction word that follows."""
    facts = []
    for i, tok in enumerate(tk.tokens):
        if tk.claimed[i]:
            continue
        verb = next((v for v, rx in _VERB_RX if rx.match(tok)), None)
        if verb is None:
            continue
        keys = [k for k in verb.moves if k is not None]
        if "orbit" in verb.moves.values() and verb.moves.get(None) == "orbit":
            keys += ["left", "right", "clockwise", "counterclockwise", "around"]
        found = _particle(tk, i, keys) if keys else None
        if found is None and "clockwise" in verb.moves and i + 1 < len(tk.tokens):
            nxt = tk.tokens[i + 1]
            if nxt in (
                "clockwise",
                "cw",
                "counterclockwise",
                "ccw",
            ):  # the turn word is its own fact
                found = (
                    "clockwise" if nxt in ("clockwise", "cw") else "counterclockwise",
                    i + 1,
                    i + 1,
                )
        if found is None:
            move = verb.moves.get(None)
            if move is None:  # "move", "go" alone: a camera move of no known kind
                tk.claim(i, i + 1)
                facts.append(_Fact("generic", None, i, i + 1))
                continue
            tk.claim(i, i + 1)
            facts.append(_Fact("move", move, i, i + 1))
            continue
        key, a, b = found
        tk.claim(i, i + 1)
        tk.claim(a, b)
        move = verb.moves.get(key, verb.moves.get(None))
        if move in ("truck_left", "truck_right", "pan_left", "pan_right") and (
            "around" in tk.tokens[b : b + 2]
        ):
            move = "orbit"  # "travels to its right around him", "rotates rightwards around her"
            tk.claim(b, b + 1 + tk.tokens[b : b + 2].index("around"))
        facts.append(_Fact("move", move, i, b))
        if move == "orbit" and key in ("left", "right", "clockwise", "counterclockwise") and b > a:
            turn = {"left": "clockwise", "clockwise": "clockwise"}.get(key, "counter_clockwise")
            facts.append(_Fact("turn", turn, a, b))
        if key == "around" and tk.tokens[a] == "all":
            facts.append(_Fact("amount", "full", a, b))
    for rx in (_compile(p) for p in _AROUND.patterns):  # "around her" with no verb of its own
        for m in rx.finditer(tk.text):
            i, j = tk.span(m.start(), m.end())
            if tk.free(i, j):
                tk.claim(i, j)
                facts.append(_Fact("move", "orbit", i, j))
                way = _particle(tk, j - 1, ("left", "right", "clockwise", "counterclockwise"))
                if way:
                    tk.claim(way[1], way[2])
                    turn = "clockwise" if way[0] in ("left", "clockwise") else "counter_clockwise"
                    facts.append(_Fact("turn", turn, way[1], way[2]))
    return facts


_TO_SIDE = re.compile(r"(?:round )?to the (left|right)(?: side| profile)?(?!\S)")


def _view_change_facts(tk: _Tokens, facts: list[_Fact]) -> list[_Fact]:
    """ "from the front left to the right": a side after a view that starts "from" is the view
    it ends on, not a pan or a truck to the right."""
    out = []
    for f in facts:
        if (
            f.kind not in ("view", "side")
            or f.end >= len(tk.tokens)
            or "from" not in (tk.tokens[max(0, f.start - 1) : f.start + 1])
        ):
            continue
        m = _TO_SIDE.match(tk.text, tk.starts[f.end])
        if m:
            i, j = tk.span(m.start(), m.end())
            if tk.free(i, j):
                tk.claim(i, j)
                out.append(_Fact("view", m.group(1), i, j))
    return out


def _negate(facts: list[_Fact], tk: _Tokens) -> None:
    """Step 4: a negation cancels the next fact (within 3 tokens, same clause)."""
    ordered = sorted(facts, key=lambda f: f.start)
    for n, fact in enumerate(ordered):
        if fact.kind != "negation":
            continue
        for nxt in ordered[n + 1 :]:
            gap = tk.tokens[fact.end : nxt.start]
            if nxt.start - fact.end > 3 or any(t in _BOUNDARY for t in gap):
                break
            if nxt.kind in ("negation",):
                continue
            nxt.negated = True
            if nxt.kind == "generic":  # "don't move": a still camera
                nxt.kind, nxt.value, nxt.negated = "static", "static", False
                tk.claim(nxt.start, nxt.end)
            break


def _ignored(tk: _Tokens) -> list[str]:
    """Runs of tokens no rule claimed that are not grammar or the character."""
    runs, run = [], []
    for k, tok in enumerate(tk.tokens):
        word = tok.removesuffix("'s")
        unknown = not tk.claimed[k] and word not in lx.FILLER_WORDS and tok not in _BOUNDARY
        if unknown:
            run.append(tok)
        elif run and (tok in _BOUNDARY or tk.claimed[k] or tok not in ("and", "of", "the")):
            runs.append(" ".join(run))
            run = []
    if run:
        runs.append(" ".join(run))
    return runs


# ---------------------------------------------------------------------------------------------
# 5. the reading


def _marker(tk: _Tokens, fact: _Fact, window: int = 4) -> str | None:
    """ "start" / "end" when the words just before a framing or view say which end of the shot
    it is ("from a wide" / "to a close-up", "end up in front"), else None."""
    before = tk.tokens[max(0, fact.start - window) : fact.start + 1]
    for tok in reversed(before):
        if tok in ("from", "starting", "start", "starts", "begin", "begins", "opening"):
            return "start"
        if tok in (
            "to",
            "into",
            "onto",
            "until",
            "till",
            "ending",
            "end",
            "ends",
            "finish",
            "finishes",
            "finishing",
            "landing",
        ):
            return "end"
        if tok in _BOUNDARY and tok not in ("and",):
            return None
    return None


def _fov(focal_mm: float) -> float:
    return math.degrees(2.0 * math.atan(_SENSOR_HEIGHT_MM / (2.0 * focal_mm)))


#: "as the character moves right", "while she walks forward": the character's own motion (E.T.'s
#: captions start so), which the camera's move words around it must not be read from.
_CHARACTER_MOTION = re.compile(
    r"\b(?:as|while|when|whilst)\s+(?:the\s+)?(?:character|actor|actress|man|woman|hero|"
    r"subject|figure|person|boy|girl|he|she|they)\s+(?:moves?|walks?|runs?|steps?|goes|"
    r"turns?|heads?|strides?|strolls?|walking|moving|running)"
    r"(?:\s+(?:to\s+(?:the\s+|his\s+|her\s+|their\s+)?)?(?:left|right|forwards?|backwards?|"
    r"away|back|ahead|around|towards?\s+(?:the\s+)?camera))?"
)


def read_prompt(text: str, grammar: str = "paper") -> Reading:
    """The structured reading of prompt ``text`` for the models of ``grammar`` (:data:`GRAMMARS`).

    Any punctuation or none, any case. Every word is either read, reported in ``ignored``, or
    (a film term cinecam or this grammar's models cannot do) in ``unsupported``; nothing is
    silently replaced. A prompt that names no move reads as a still camera.

    Example:
        >>> r = read_prompt("slowly move in closer on his face, over 4 seconds")
        >>> r.movement, r.scale_end, r.speed, r.seconds
        (('push_in',), 'close_up', 'slow', 4.0)

    Raises:
        InputError: ``text`` is not a string or holds no words; ``grammar`` is unknown.
    """
    if not isinstance(text, str):
        raise InputError(f"prompt: expected text, got {type(text).__name__}")
    if grammar not in GRAMMARS:
        raise InputError(f"grammar {grammar!r}: expected one of {', '.join(GRAMMARS)}")
    walking = [m.group(0).strip() for m in _CHARACTER_MOTION.finditer(normalise_text(text))]
    tokens = normalise(_CHARACTER_MOTION.sub(" , ", normalise_text(text)))
    if not any(t not in _BOUNDARY for t in tokens):
        tokens = normalise(text)  # the prompt is only the character's motion: read it as typed
        walking = []
    if not any(t not in _BOUNDARY for t in tokens):
        raise InputError(f"prompt {text[:40]!r}: is empty; describe the shot in words")
    tk = _Tokens(tokens)
    facts = _term_facts(tk)
    facts += _view_change_facts(tk, facts)
    facts += _verb_facts(tk)
    _negate(facts, tk)
    facts.sort(key=lambda f: f.start)
    live = [f for f in facts if not f.negated]
    negated = tuple(
        move_words(str(f.value)) if f.kind == "move" else " ".join(tk.tokens[f.start : f.end])
        for f in facts
        if f.negated
    )
    unsupported: list[str] = []
    kinds: dict[str, list[_Fact]] = {}
    for f in live:
        kinds.setdefault(f.kind, []).append(f)

    def first(kind):
        return kinds[kind][0].value if kind in kinds else None

    # -- speed markers inside move phrases ("whip pan", "crash zoom")
    speed = first("speed")
    moves: list[str] = []
    for f in kinds.get("move", []):
        name = str(f.value)
        if name not in moves:
            moves.append(name)
    for reason in ("follow", "walk_past"):  # "pan left to follow him", "pans as he walks by"
        if reason in moves and moves.index(reason) > 0:
            moves.remove(reason)
    if "walk_past" in moves:  # "walks past the camera, which pans with him"
        moves = [m for m in moves if not m.startswith("pan")]
    sweep = first("sweep")  # "pan from left to right"
    for base in ("pan", "truck"):
        if sweep and base in moves:
            moves[moves.index(base)] = f"{base}_{sweep}"
    # "pan" said twice: "whip pan left" gives pan (from the phrase) and pan_left (the verb)
    for base in ("pan", "truck", "tilt", "roll", "dolly_zoom", "track_alongside"):
        if base in moves and any(m.startswith(base + "_") for m in moves):
            moves.remove(base)
    if "track_alongside" in moves or any(m.startswith("track_alongside") for m in moves):
        moves = [m for m in moves if m != "follow"]
    # a dolly and an opposite zoom together are a dolly zoom
    for dolly, zoom, both in (
        ("push_in", "zoom_out", "dolly_zoom_in"),
        ("pull_out", "zoom_in", "dolly_zoom_out"),
    ):
        if dolly in moves and zoom in moves:
            k = min(moves.index(dolly), moves.index(zoom))
            moves = [m for m in moves if m not in (dolly, zoom, "dolly_zoom")]
            moves.insert(k, both)
    if "dolly_zoom" in moves and ("push_in" in moves or "pull_out" in moves):
        both = "dolly_zoom_in" if "push_in" in moves else "dolly_zoom_out"
        moves = [
            both if m == "dolly_zoom" else m for m in moves if m not in ("push_in", "pull_out")
        ]
    # directions said apart from the verb ("barrel roll clockwise", "orbit ... counter-clockwise")
    turn = first("turn")
    direction = None
    if "orbit" in moves:
        direction = turn
    elif "roll" in moves and turn:
        moves[moves.index("roll")] = "roll_right" if turn == "clockwise" else "roll_left"
    # sides: "track alongside ... on her left", "ots from his left", else a profile view
    sides = [f for f in kinds.get("side", [])]
    if "track_alongside" in moves and sides:
        moves[moves.index("track_alongside")] = f"track_alongside_{sides[0].value}"
        sides = sides[1:]
    if not moves:
        moves = ["static"]
    # -- amount
    amount = first("amount")
    if amount and "orbit" not in moves:
        if moves == ["static"]:
            moves = ["orbit"]
            direction = turn
        else:
            unsupported.append(f"a {amount} turn (no orbit to turn)")
            amount = None

    # -- framings, targets, angle
    primary = moves[0]
    scale_start = scale_end = None
    closing_ends = {m.end for m in kinds.get("move", []) if m.value in ("push_in", "zoom_in")}
    for f in kinds.get("scale", []):
        where = _marker(tk, f) or ("end" if f.start in closing_ends else None)
        if where == "end" and scale_end is None:
            scale_end = str(f.value)
        elif where != "end" and scale_start is None:
            scale_start = str(f.value)
        elif scale_end is None and str(f.value) != scale_start:
            scale_end = str(f.value)
    angle = first("angle")
    tilting = any(m.startswith("tilt") for m in moves)
    for f in kinds.get("target", []):
        where = _marker(tk, f)
        value = str(f.value)
        if tilting:
            continue
        if value == "feet":
            if "pedestal_down" in moves or primary == "static":
                angle = angle or "low"
            elif scale_end is None and where != "start":
                scale_end = "long"
            continue
        closing = primary in ("push_in", "zoom_in", "dolly_zoom_in")
        changing = closing or primary in ("pull_out", "zoom_out", "dolly_zoom_out")
        if (closing and where != "start") or (changing and where == "end"):
            scale_end = scale_end or value
        else:
            scale_start = scale_start or value
    if scale_end is not None and scale_start == scale_end:
        scale_end = None
    # -- views
    view_start = view_end = None
    views = list(kinds.get("view", []))
    ots = [f for f in views if f.value == "ots"]
    views = [f for f in views if f.value != "ots"]
    if ots:
        side = sides.pop(0).value if sides else None
        views.insert(0, _Fact("view", f"{side}_back" if side else "back", ots[0].start, ots[0].end))
        views = [v for v in views if not (v.value == "back" and v is not views[0])]
    views += [_Fact("view", s.value, s.start, s.end) for s in sides]
    views.sort(key=lambda f: f.start)
    for f in views:
        if _marker(tk, f, window=1) == "end" and view_end is None:
            view_end = str(f.value)
        elif view_start is None:
            view_start = str(f.value)
        elif view_end is None and f.value != view_start:
            view_end = str(f.value)
    if view_end and moves == ["static"] and any(_marker(tk, f, window=1) == "end" for f in views):
        moves = ["orbit"]
        direction = direction or turn
    # -- lens, roll, duration
    focal_mm = fov_deg = roll_deg = None
    for f in kinds.get("focal_mm", []) + kinds.get("fov", []):
        mm = float(f.value) if f.kind == "focal_mm" else None
        fov = _fov(mm) if mm is not None and mm > 0 else float(f.value) if mm is None else 180.0
        if not _FOV_LIMITS[0] < fov < _FOV_LIMITS[1]:
            what = f"{mm:g} mm lens" if mm is not None else f"{fov:g} degree field of view"
            unsupported.append(f"{what} (field of view outside 5-120 degrees)")
            continue
        if focal_mm is None:
            focal_mm = (
                mm
                if mm is not None
                else round(_SENSOR_HEIGHT_MM / (2.0 * math.tan(math.radians(fov) / 2.0)), 2)
            )
            fov_deg = round(fov, 2)
    extra_ignored = []
    rolling = any(m.startswith("roll") for m in moves)
    if "dutch" in kinds or (rolling and "degrees" in kinds):
        roll_deg = float(kinds["dutch"][0].value) if "dutch" in kinds else None
        for f in kinds.get("degrees", []):
            roll_deg = float(f.value)
    else:
        for f in kinds.get("degrees", []):
            phrase = " ".join(tk.tokens[f.start : f.end])
            named = {90.0: "quarter", 180.0: "half", 360.0: "full"}.get(float(f.value))
            if named and amount is None and ("orbit" in moves or moves == ["static"]):
                amount, moves = named, ["orbit"] if moves == ["static"] else moves
                direction = direction or turn
            elif "orbit" in moves:
                unsupported.append(f"an orbit of {phrase} (a quarter, a half or a full turn)")
            else:
                extra_ignored.append(phrase)
    seconds = None
    for f in kinds.get("seconds", []):
        s = float(f.value)
        if not 0.0 < s <= MAX_SECONDS:
            unsupported.append(f"{s:g} seconds (shots last up to {MAX_SECONDS:g} s)")
        elif seconds is None:
            seconds = s
    if roll_deg is not None and not _ROLL_LIMITS[0] < roll_deg < _ROLL_LIMITS[1]:
        unsupported.append(f"a roll of {roll_deg:g} degrees (outside -90..90)")
        roll_deg = None
    screen_x, screen_y = first("screen_x"), first("screen_y")
    handheld = "handheld" in kinds
    for f in kinds.get("unsupported", []):
        phrase = " ".join(tk.tokens[f.start : f.end])
        if phrase not in unsupported:
            unsupported.append(phrase)
    # the character's motion is not a camera move: a film model reads it with a walking move
    # (follow, lead, alongside, walk past) and takes the walk from a track; otherwise it is said
    walks_with = any(m.startswith(("follow", "lead", "track_alongside", "walk_past")) for m in moves)
    for phrase in walking:
        if grammar == "paper":
            unsupported.append(NOT_BY_MODEL + f"the character's own motion ('{phrase}')")
        elif not walks_with:
            unsupported.append(f"the character's own motion from the text ('{phrase}'; give a track)")
    ignored = _ignored(tk) + extra_ignored + _symbols(text)

    reading = dict(
        text=text,
        grammar=grammar,
        movement=tuple(moves),
        direction=direction,
        amount=amount,
        scale_start=scale_start,
        scale_end=scale_end,
        angle=angle,
        view_start=view_start,
        view_end=view_end,
        screen_x=screen_x,
        screen_y=screen_y,
        focal_mm=focal_mm,
        fov_deg=fov_deg,
        roll_deg=roll_deg,
        handheld=handheld,
        speed=speed,
        seconds=seconds,
        negated=negated,
        ignored=tuple(ignored),
    )
    clauses, limits = caption_clauses(reading)
    return Reading(**reading, unsupported=tuple(unsupported + limits), clauses=tuple(clauses))
