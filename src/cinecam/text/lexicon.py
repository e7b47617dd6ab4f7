"""The prompt reader's lexicon: every film term it understands, as data (rules: ``text.reader``).

Two kinds of entry, both with the vocabulary group they are listed under (``cinecam vocabulary``
and docs/VOCABULARY.md are made from these tables, a test keeps them equal):

* :data:`TERMS` -- fixed phrases. ``patterns`` are regular expressions over the reader's
  normalised text (lower case, one space between tokens, hyphens as spaces, "85mm" as "85 mm",
  "4s" as "4 seconds", every counter-clockwise spelling as "counterclockwise"); each match states
  one fact ``(kind, value)``. Overlapping matches: the longest wins ("dutch tilt" over "tilt").
* :data:`VERBS` -- movement verbs whose move depends on the direction word that follows them
  ("move in" / "move away" / "move up" / "move around"); ``moves`` maps a direction class of
  :data:`PARTICLES` to a canonical move, ``None`` giving the move of a verb said alone.

Canonical move names are those of the film grammar (``data/synthetic/film.py``): static,
push_in, pull_out, truck_left / truck_right, pan_left / pan_right, tilt_up / tilt_down,
pedestal_up / pedestal_down (boom, crane, jib), orbit (with a turning direction and an amount),
zoom_in / zoom_out, dolly_zoom_in / dolly_zoom_out, roll_left / roll_right, follow, lead,
track_alongside_left / track_alongside_right, walk_past; a name without its direction ("pan",
"truck", "tilt", "roll", "dolly_zoom") when the prompt names none. Directions: a truck / pan
"left" is the camera's own left; an orbit "to the left" / "clockwise" travels to the camera's own
left (clockwise seen from above, as the captions say); a roll "left" is counter-clockwise (the
camera's top goes left); a view "from the right" is the character's right.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Vocabulary groups, in the order ``cinecam vocabulary`` lists them.
GROUPS = (
    "moves",
    "amounts and turning directions",
    "framings",
    "angles",
    "views",
    "screen",
    "lens",
    "roll",
    "speed",
    "duration",
    "style",
    "negation",
    "not supported yet",
)


@dataclass(frozen=True)
class Term:
    """A fixed phrase: ``patterns`` (regexes over normalised text) state ``(kind, value)``.

    ``term`` is how the vocabulary lists it, ``example`` a prompt that uses it.
    """

    group: str
    term: str
    kind: str
    value: str | float | None
    patterns: tuple[str, ...]
    example: str


@dataclass(frozen=True)
class Verb:
    """A movement verb: its ``forms`` (regex alternatives), the move each direction class that
    follows it gives (``moves``; key None = the verb alone), listed as ``term`` with ``example``."""

    group: str
    term: str
    forms: str
    moves: dict
    example: str


def _t(group, term, kind, value, patterns, example) -> Term:
    return Term(group, term, kind, value, tuple(patterns), example)


_PERSON = r"(?:him|her|them|the \w+|his \w+|her \w+)"


def _diagonal(names: str) -> str:
    """A three-quarter view's phrases: "from the front left", "a left front view", "a front-left
    three-quarter angle", "three quarter view from her front left"."""
    owner = r"(?:(?:a|the|her|his|their|the \w+'s) )?"
    return (
        rf"(?:from )?{owner}(?:{names})(?: three quarter)?(?: view| side| angle)?"
        rf"|three quarter (?:view |angle )?from {owner}(?:{names})"
        + (rf"|from behind on the {names.split()[-1]}" if names.startswith("back") else "")
    )


# ---------------------------------------------------------------------------------------------
# Direction words after a verb: class -> regex alternatives (normalised text).
PARTICLES: dict[str, str] = {
    "in": r"in closer|in|closer|nearer|forwards?|towards?|inwards?|onto|into",
    "out": r"out|away|back|backwards?|further away|farther away|further|farther|outwards?|off",
    "up": r"up|upwards?|higher|skywards?",
    "down": r"down|downwards?|lower",
    "left": r"to the left|to its left|to our left|to camera left|left|leftwards?",
    "right": r"to the right|to its right|to our right|to camera right|right|rightwards?",
    "around": r"all the way around|all the way round|around|round",
    "clockwise": r"clockwise|cw",
    "counterclockwise": r"counterclockwise|ccw",
}

VERBS: tuple[Verb, ...] = (
    Verb(
        "moves",
        "move / go / come / travel / drift / glide / ease / creep / inch / get / head",
        r"mov(?:e|es|ing|ed)|go(?:es|ing)?|went|com(?:e|es|ing)|travel(?:s|ling|ing|led)?"
        r"|drift(?:s|ing|ed)?|glid(?:e|es|ing)|eas(?:e|es|ing)|creep(?:s|ing)?|inch(?:es|ing)?"
        r"|get(?:s|ting)?|bring(?:s|ing)?|step(?:s|ping)?|float(?:s|ing)?",
        {
            "in": "push_in",
            "out": "pull_out",
            "up": "pedestal_up",
            "down": "pedestal_down",
            "around": "orbit",
            "left": "truck_left",
            "right": "truck_right",
        },
        "come in closer to the actor",
    ),
    Verb(
        "moves",
        "push / push in / dolly in / track in",
        r"push(?:es|ing|ed)?",
        {None: "push_in", "in": "push_in", "out": "pull_out"},
        "push in to his face",
    ),
    Verb(
        "moves",
        "pull out / pull back / dolly out / track out",
        r"pull(?:s|ing|ed)?|back(?:s|ing|ed)?|retreat(?:s|ing|ed)?|withdraw(?:s|ing)?",
        {None: "pull_out", "out": "pull_out", "in": "push_in"},
        "pull back from his face to a wide shot",
    ),
    Verb(
        "moves",
        "approach / close in",
        r"approach(?:es|ing|ed)?",
        {None: "push_in"},
        "we approach her slowly",
    ),
    Verb(
        "moves",
        "dolly (in, out, left, right; alone: in)",
        r"doll(?:y|ies|ying|ied)",
        {
            "in": "push_in",
            "out": "pull_out",
            "left": "truck_left",
            "right": "truck_right",
            None: "push_in",
        },
        "dolly in from a wide to a close-up",
    ),
    Verb(
        "moves",
        "track (in, out, left, right)",
        r"track(?:s|ing|ed)?",
        {"in": "push_in", "out": "pull_out", "left": "truck_left", "right": "truck_right"},
        "track in to a close-up",
    ),
    Verb(
        "moves",
        "truck / crab / slide / sidestep (left, right)",
        r"truck(?:s|ing|ed)?|crab(?:s|bing|bed)?|slid(?:e|es|ing)|sidestep(?:s|ping)?"
        r"|side step(?:s|ping)?|strafe(?:s|ing)?",
        {None: "truck", "left": "truck_left", "right": "truck_right"},
        "crab left past the woman",
    ),
    Verb(
        "moves",
        "pan / swivel / swing / pivot / turn / rotate (left, right)",
        r"pan(?:s|ning|ned)?|swivel(?:s|ling|led|ing|ed)?|swing(?:s|ing)?|pivot(?:s|ing|ed)?"
        r"|turn(?:s|ing|ed)?|rotat(?:e|es|ing|ed)|spin(?:s|ning)?|sweeps?",
        {
            None: "pan",
            "left": "pan_left",
            "right": "pan_right",
            "around": "orbit",
            "clockwise": "orbit",
            "counterclockwise": "orbit",
        },
        "pan left to follow him",
    ),
    Verb(
        "moves",
        "tilt (up, down)",
        r"tilt(?:s|ing|ed)?|nod(?:s|ding)?",
        {None: "tilt", "up": "tilt_up", "down": "tilt_down"},
        "tilt down to his feet",
    ),
    Verb(
        "moves",
        "pedestal / ped / boom / crane / jib (up, down)",
        r"pedestal(?:s|ling|ing)?|ped|boom(?:s|ing|ed)?|cran(?:e|es|ing|ed)|jib(?:s|bing|bed)?",
        {None: "pedestal_up", "up": "pedestal_up", "down": "pedestal_down"},
        "boom down on the man",
    ),
    Verb(
        "moves",
        "rise / raise / lift / elevate / ascend / climb",
        r"ris(?:e|es|ing)|rais(?:e|es|ing)|lift(?:s|ing)?|elevat(?:e|es|ing)|ascend(?:s|ing)?"
        r"|climb(?:s|ing)?|hoist(?:s|ing)?",
        {None: "pedestal_up", "up": "pedestal_up"},
        "the camera rises slowly",
    ),
    Verb(
        "moves",
        "lower / sink / drop / descend / dip",
        r"lower(?:s|ing)?|sink(?:s|ing)?|drop(?:s|ping)?|descend(?:s|ing)?|dip(?:s|ping)?",
        {None: "pedestal_down", "down": "pedestal_down"},
        "sink down to the actor's feet",
    ),
    Verb(
        "moves",
        "orbit / circle / arc / revolve / loop",
        r"orbit(?:s|ing|ed)?|circl(?:e|es|ing|ed)|arc(?:s|ing|ed)?|revolv(?:e|es|ing)"
        r"|loop(?:s|ing)?",
        {None: "orbit"},
        "circle the man clockwise",
    ),
    Verb(
        "moves",
        "zoom (in, out)",
        r"zoom(?:s|ing|ed)?",
        {None: "zoom_in", "in": "zoom_in", "out": "zoom_out"},
        "zoom out from his face",
    ),
    Verb(
        "moves",
        "roll (left, right, clockwise, counter-clockwise)",
        r"roll(?:s|ing|ed)?",
        {
            None: "roll",
            "left": "roll_left",
            "counterclockwise": "roll_left",
            "right": "roll_right",
            "clockwise": "roll_right",
        },
        "roll right as he falls",
    ),
    Verb(
        "moves",
        "follow / chase / tail / trail",
        r"follow(?:s|ing|ed)?|chas(?:e|es|ing)|tail(?:s|ing)?|trail(?:s|ing)?",
        {None: "follow"},
        "follow the woman from behind",
    ),
    Verb(
        "moves",
        "lead",
        r"lead(?:s|ing)?",
        {None: "lead"},
        "lead the actor as she walks",
    ),
)

# ---------------------------------------------------------------------------------------------
TERMS: tuple[Term, ...] = (
    # -- moves said as fixed phrases -----------------------------------------------------------
    _t(
        "moves",
        "static / still / locked off / fixed / tripod",
        "static",
        "static",
        [
            r"static|still|stationary|motionless|locked off|lock(?:s|ed)? off|locked|fixed|frozen"
            r"|tripod|sticks|stays? put|stay(?:s|ing)? (?:in place|planted|where it is)"
            r"|hold(?:s|ing)?(?: the frame| the shot| on)?|held|keeps? still|never moves?"
            r"|does not budge|doesn't budge|no (?:camera )?(?:movement|motion|move)"
            r"|(?:don't|do not|doesn't|does not|never) move(?: the camera)?"
            r"|without moving(?: the camera)?"
        ],
        "don't move the camera, close-up of the actor",
    ),
    _t(
        "moves",
        "close in / close the distance",
        "move",
        "push_in",
        [r"clos(?:e|es|ing) (?:in|the distance|the gap)"],
        "close in on him",
    ),
    _t(
        "moves",
        "whip pan / swish pan (fast)",
        "speed",
        "fast",
        [r"whip(?= pan)|swish(?= pan)"],
        "whip pan right to the door",
    ),
    _t(
        "moves",
        "crash zoom / snap zoom (fast)",
        "speed",
        "fast",
        [r"crash(?= zoom)|snap(?= zoom)"],
        "a crash zoom on the hero",
    ),
    _t("moves", "punch in", "move", "zoom_in", [r"punch(?:es|ing)? in"], "punch in on the singer"),
    _t(
        "moves",
        "dolly zoom / vertigo / zolly / contra zoom / trombone shot",
        "move",
        "dolly_zoom",
        [
            r"dolly zoom(?! in| out)|vertigo(?: effect| shot| zoom)?|zolly|contra zoom|trombone shot"
            r"|hitchcock zoom"
        ],
        "vertigo effect on the man",
    ),
    _t(
        "moves",
        "dolly zoom in (push in, zoom out)",
        "move",
        "dolly_zoom_in",
        [r"dolly zoom in(?:wards?)?"],
        "a dolly zoom in on the hero",
    ),
    _t(
        "moves",
        "dolly zoom out (pull out, zoom in)",
        "move",
        "dolly_zoom_out",
        [r"dolly zoom out(?:wards?)?"],
        "a dolly zoom out from the hero",
    ),
    _t(
        "moves",
        "reverse dolly",
        "move",
        "pull_out",
        [r"reverse dolly"],
        "a reverse dolly away from the hero",
    ),
    _t("moves", "barrel roll", "move", "roll", [r"barrel roll"], "a slow barrel roll to the right"),
    _t(
        "moves",
        "tracking shot alongside / beside (on the left, on the right)",
        "move",
        "track_alongside",
        [r"alongside|side tracking|beside " + _PERSON + r"(?= (?:on|as|while))"],
        "track alongside the man on his left",
    ),
    _t(
        "moves",
        "leading shot / walk backwards in front of",
        "move",
        "lead",
        [
            r"(?:walk(?:s|ing)?|mov(?:e|es|ing)|go(?:es|ing)?) backwards? (?:in front of|ahead of)"
            r"|in front of " + _PERSON + r" as (?:he|she|they) (?:walks?|comes?|moves?)"
        ],
        "we walk backwards in front of him",
    ),
    _t(
        "moves",
        "reverse tracking shot / tracking backwards (leading)",
        "move",
        "lead",
        [r"reverse tracking(?: shot)?|track(?:s|ing)? backwards? (?:in front of|ahead of)"],
        "a reverse tracking shot of the woman",
    ),
    _t(
        "moves",
        "from left to right / from right to left (the way a pan or truck goes)",
        "sweep",
        None,
        [r"from (?:the )?(?P<a>left|right) (?:side )?to (?:the )?(?P<b>left|right)(?: side)?"],
        "truck from right to left",
    ),
    _t(
        "moves",
        "tracking shot / steadicam follow",
        "move",
        "follow",
        [r"tracking shot|steadicam follow"],
        "a steadicam follow behind the actor",
    ),
    _t(
        "moves",
        "walks past / walks by the camera",
        "move",
        "walk_past",
        [r"(?:walk|stroll|run|pass|go|come)(?:s|ing|es)? (?:past|by)(?: the camera| us| it)?"],
        "the actor walks past the camera",
    ),
    _t(
        "moves",
        "lateral / sideways",
        "lateral",
        None,
        [r"laterally|lateral(?: move)?|sideways|sidewise"],
        "travel laterally to the left",
    ),
    _t(
        "moves",
        "around (a person)",
        "around",
        None,
        [r"(?:all the way )?a?round(?= " + _PERSON + r")"],
        "we go around the dancer",
    ),
    # -- amounts and turning directions ------------------------------------------------------
    _t(
        "amounts and turning directions",
        "a quarter turn / 90 degrees",
        "amount",
        "quarter",
        [r"quarter(?: turn| circle| orbit| of the way| way)?|90 degrees?|ninety degrees?"],
        "a quarter turn around the woman, to the right",
    ),
    _t(
        "amounts and turning directions",
        "half / halfway / 180 degrees",
        "amount",
        "half",
        [
            r"half(?: turn| circle| orbit| a circle| way)?|halfway|half way"
            r"|180(?: degrees?)?|one hundred and eighty degrees?"
        ],
        "go halfway around the actor",
    ),
    _t(
        "amounts and turning directions",
        "all the way around / a full 360 / full circle",
        "amount",
        "full",
        [
            r"all the way a?round|full(?: 360| circle| turn| orbit| revolution)?"
            r"|360(?: degrees?)?|complete (?:circle|turn|orbit)"
        ],
        "orbit a full circle around the man",
    ),
    _t(
        "amounts and turning directions",
        "seen from above (how a turning way is seen)",
        "known",
        None,
        [r"(?:as )?seen from above|(?:as )?viewed from above"],
        "orbit the man clockwise, seen from above",
    ),
    _t(
        "amounts and turning directions",
        "starts out / ends up (which end of the shot)",
        "known",
        None,
        [r"start(?:s|ing)? out|end(?:s|ing)? up|winds? up|finish(?:es|ing)? up"],
        "it starts out from the front and ends up behind him",
    ),
    _t(
        "amounts and turning directions",
        "clockwise",
        "turn",
        "clockwise",
        [r"clockwise|cw"],
        "orbit her clockwise",
    ),
    _t(
        "amounts and turning directions",
        "counter-clockwise / anticlockwise",
        "turn",
        "counter_clockwise",
        [r"counterclockwise|ccw"],
        "arc shot, counter-clockwise, slow",
    ),
    # -- framings (shot scale) -------------------------------------------------------------------
    _t(
        "framings",
        "extreme close-up / ECU / XCU",
        "scale",
        "extreme_close_up",
        [r"extreme(?:ly)? close ?(?:up|shot)?|ecu|xcu|ecus|extreme closeup|big close up|bcu"],
        "an ECU of the actor",
    ),
    _t(
        "framings",
        "close-up / CU / tight / close on",
        "scale",
        "close_up",
        [r"close ?up|closeup|close shot|close on|cu|tight(?: shot)?|(?:a )?close (?=of )"],
        "a CU of the woman",
    ),
    _t(
        "framings",
        "medium close-up / MCU / head and shoulders / chest up / bust shot",
        "scale",
        "medium_close_up",
        [
            r"medium close ?up|medium closeup|mcu|head and shoulders(?: shot)?|chest up|bust shot"
            r"|from the chest up"
        ],
        "an MCU of the detective",
    ),
    _t(
        "framings",
        "medium shot / mid shot / MS / waist up / cowboy shot",
        "scale",
        "medium",
        [
            r"medium(?: shot)?|mid ?shot|mid|ms|waist up|from the waist up|half body(?: shot)?"
            r"|cowboy shot|american shot"
        ],
        "a medium shot of the man",
    ),
    _t(
        "framings",
        "long shot / full shot / wide shot / full body / head to toe",
        "scale",
        "long",
        [
            r"long shot|full shot|full body(?: shot)?|wide(?: shot)?|ls|ws|fs|head to toe"
            r"|whole body|full length"
        ],
        "a wide shot, pan right",
    ),
    _t(
        "framings",
        "extreme long shot / extreme wide / ELS / EWS / establishing shot",
        "scale",
        "extreme_long",
        [
            r"extreme(?:ly)? (?:long|wide)(?: shot)?|els|ews|xls|xws|very wide(?: shot)?"
            r"|establishing shot|very long shot|tiny in (?:the )?frame"
        ],
        "an establishing shot of the hero",
    ),
    _t(
        "framings",
        "her eyes (a target: extreme close-up)",
        "target",
        "extreme_close_up",
        [r"(?:(?:his|her|their|the) )?eyes"],
        "slow push to her eyes",
    ),
    _t(
        "framings",
        "his face (a target: close-up)",
        "target",
        "close_up",
        [r"(?:(?:his|her|their|the) )?face"],
        "push in to his face",
    ),
    _t(
        "framings",
        "his feet (a target: low, wide)",
        "target",
        "feet",
        [r"(?:(?:his|her|their|the) )?feet(?: level)?"],
        "sink down to the actor's feet",
    ),
    # -- angles --------------------------------------------------------------------------------
    _t(
        "angles",
        "high angle / from above / looking down on",
        "angle",
        "high",
        [
            r"high(?: angle)?(?: shot)?|from above|looking down (?:on|at)|look(?:s|ing)? down"
            r"|(?:placed |starts |is )above " + _PERSON + r"(?: ,)?(?: looking down)?"
        ],
        "a high angle on the actor",
    ),
    _t(
        "angles",
        "eye level / eye line / straight on / neither up nor down",
        "angle",
        "eye_level",
        [
            r"eye level|eye height|eye line|eyeline|neither up nor down|straight on|level with "
            + _PERSON
            + r"|(?:looks?|looking) straight at "
            + _PERSON
            + r"|level with "
            + _PERSON
            + r"|neutral angle|level with (?:his|her|their|the \w+'s) eyes"
            r"|(?:at )?(?:his|her|their|the \w+'s) eye height"
        ],
        "eye level, pan left",
    ),
    _t(
        "angles",
        "low angle / from below / looking up at",
        "angle",
        "low",
        [
            r"low(?: angle)?(?: shot)?|from below|looking up (?:at|to)|look(?:s|ing)? up at"
            r"|(?:placed |starts |is )below " + _PERSON + r"(?: ,)?(?: looking up)?"
        ],
        "a low angle close-up",
    ),
    _t(
        "angles",
        "top shot / bird's eye / overhead / top down / god's eye",
        "angle",
        "top_shot",
        [
            r"top (?:down )?shot|top down|bird's eye(?: view| shot)?|birds eye(?: view| shot)?"
            r"|birdseye|(?:directly |straight )?overhead(?: shot)?|god's eye(?: view)?|gods eye(?: view)?"
            r"|(?:looking|look|looks) straight down(?: at| on)?|straight down"
        ],
        "a top shot of the man",
    ),
    _t(
        "angles",
        "worm's eye / from the floor looking up",
        "angle",
        "worms_eye",
        [
            r"worm's eye(?: view| shot| angle)?|worms eye(?: view| shot| angle)?"
            r"|from the (?:floor|ground)(?: looking (?:straight )?up(?: at)?)?"
            r"|(?:looking|look|looks) straight up(?: at)?"
        ],
        "a worm's eye shot of the woman",
    ),
    # -- views ---------------------------------------------------------------------------------
    _t(
        "views",
        "from the front / front view / head-on / frontal",
        "view",
        "front",
        [
            r"from (?:the )?front|front(?:al)? view|frontal(?: shot)?|head on|face on|facing the camera"
            r"|in front of "
            + _PERSON
            + r"|from straight ahead|(?:from |to |in )?(?:his|her|their) front|(?:round )?to (?:the|a) front(?:al)?(?: view)?"
        ],
        "a frontal shot of the boy",
    ),
    _t(
        "views",
        "from behind / back view / rear view",
        "view",
        "back",
        [
            r"from (?:directly )?behind|behind "
            + _PERSON
            + r"|from (?:the|his|her|their) (?:back|rear)|(?:round )?to (?:the|a|his|her|their) (?:back|rear)(?: view)?"
            r"|(?:back|rear) view|the back of (?:his|her|their) head"
        ],
        "the camera is behind him, static",
    ),
    _t(
        "views",
        "from the front left / left front three-quarter",
        "view",
        "left_front",
        [_diagonal("front left|left front")],
        "from his front left, medium shot",
    ),
    _t(
        "views",
        "from the front right / right front three-quarter",
        "view",
        "right_front",
        [_diagonal("front right|right front")],
        "a right front three quarter view of the man",
    ),
    _t(
        "views",
        "from the back left / behind and to the left / left shoulder",
        "view",
        "left_back",
        [
            _diagonal("back left|left back|left rear|rear left")
            + r"|behind (?:and )?(?:to )?(?:the |his |her )?left|behind (?:his|her|their) left shoulder"
            r"|(?:over )?(?:his|her|their|the|the \w+'s) left shoulder"
        ],
        "behind and to the left of the man",
    ),
    _t(
        "views",
        "from the back right / behind and to the right / right shoulder",
        "view",
        "right_back",
        [
            _diagonal("back right|right back|right rear|rear right")
            + r"|behind (?:and )?(?:to )?(?:the |his |her )?right"
            r"|behind (?:his|her|their) right shoulder|(?:over )?(?:his|her|their|the|the \w+'s) right shoulder"
        ],
        "over the man's right shoulder",
    ),
    _t(
        "views",
        "over the shoulder / OTS",
        "view",
        "ots",
        [r"over the shoulder(?: shot)?|ots"],
        "an OTS shot, static",
    ),
    _t(
        "views",
        "from her left / left side / left profile",
        "side",
        "left",
        [
            r"(?:from|on|off to) (?:the |his |her |their |the \w+'s )?left(?: side| profile)?|left (?:side|profile)"
            r"(?: view)?|side on from the left|in left profile|(?:an? )?left view"
        ],
        "shot from the left side",
    ),
    _t(
        "views",
        "from his right / right side / right profile",
        "side",
        "right",
        [
            r"(?:from|on|off to) (?:the |his |her |their |the \w+'s )?right(?: side| profile)?|right (?:side|profile)"
            r"(?: view)?|side on from the right|in right profile|(?:an? )?right view"
        ],
        "we see him from the right, side on",
    ),
    _t(
        "views",
        "profile / side on",
        "profile",
        None,
        [r"profile(?: shot)?|side on"],
        "a profile shot of the actor",
    ),
    # -- screen position -----------------------------------------------------------------------
    _t(
        "screen",
        "frame left / on the left of the frame / left third",
        "screen_x",
        "left",
        [
            r"(?:frame|screen|camera) left|left of (?:the )?(?:frame|screen|picture|image|centre"
            r"|center)|(?:on|in|at|to|toward|towards) the left(?: side| third| half| edge)?"
            r"(?: of (?:the )?(?:frame|screen|picture|image|shot|composition))|left third"
            r"|left weighted|(?:is|sits|stands|framed|placed|put \w+) (?:on the )?left(?: third| side| half)?"
            r"|(?:keep|frame|put|place|compose|position)s? (?:him|her|them|the \w+) (?:on |to |toward |towards )?(?:the )?left"
            r"|off cent(?:re|er) to the left|left of cent(?:re|er)"
        ],
        "he sits frame left",
    ),
    _t(
        "screen",
        "frame right / on the right of the frame / right third",
        "screen_x",
        "right",
        [
            r"(?:frame|screen|camera) right|right of (?:the )?(?:frame|screen|picture|image|centre"
            r"|center)|(?:on|in|at|to|toward|towards) the right(?: side| third| half| edge)?"
            r"(?: of (?:the )?(?:frame|screen|picture|image|shot|composition))|right third"
            r"|right weighted|(?:is|sits|stands|framed|placed|put \w+) (?:on the )?right(?: third| side| half)?"
            r"|(?:keep|frame|put|place|compose|position)s? (?:him|her|them|the \w+) (?:on |to |toward |towards )?(?:the )?right"
            r"|off cent(?:re|er) to the right|right of cent(?:re|er)"
        ],
        "long lens, she is frame right",
    ),
    _t(
        "screen",
        "centred / in the centre / dead centre",
        "screen_x",
        "center",
        [
            r"(?:dead |horizontally )?(?:centred|centered|center|centre)(?: of (?:the )?frame)?"
            r"|(?:centred|centered) left to right|(?:at )?the horizontal (?:centre|center|middle)"
            r"(?: of (?:the )?(?:frame|screen|image))?|in the (?:horizontal )?cent(?:re|er) of the frame(?: ,)? left to right"
            r"|in the central third(?: ,)? left to right|neither left nor right(?: in the frame)?"
            r"|in the (?:middle|center|centre)(?: of (?:the )?(?:frame|screen|picture|image))?"
        ],
        "keep the actor centred",
    ),
    _t(
        "screen",
        "high in the frame / near the top / little headroom",
        "screen_y",
        "top",
        [
            r"high in (?:the )?(?:frame|shot|picture|image)|(?:at|near) the top(?: of (?:the )?"
            r"(?:frame|screen|picture|image))?|upper (?:third|part|half)|top of (?:the )?frame"
            r"|(?:little|no) head ?room"
        ],
        "a close-up with his head high in the frame",
    ),
    _t(
        "screen",
        "low in the frame / near the bottom / lots of headroom",
        "screen_y",
        "bottom",
        [
            r"low in (?:the )?(?:frame|shot|picture|image)|(?:at|near) the bottom(?: of (?:the )?"
            r"(?:frame|screen|picture|image))?|lower (?:third|part|half)|bottom of (?:the )?frame"
            r"|(?:lots of|plenty of|much) (?:head ?room|room above)(?: (?:his|her|their) head)?"
        ],
        "her face low in frame, static",
    ),
    _t(
        "screen",
        "vertically centred / mid-height",
        "screen_y",
        "middle",
        [
            r"vertically (?:centred|centered)|(?:at )?mid height|halfway up(?: the frame)?"
            r"|(?:centred|centered) top to bottom|in the middle of the (?:frame|screen|image)(?: ,)? vertically"
            r"|(?:at )?the vertical middle(?: of (?:the )?(?:frame|screen|image))?"
            r"|level with the frame's midline|headroom is balanced"
        ],
        "he is vertically centred",
    ),
    # -- lens ----------------------------------------------------------------------------------
    _t(
        "lens",
        "an 85mm lens (focal length, 24 mm sensor height)",
        "focal_mm",
        None,
        [r"(?P<n>\d+(?:\.\d+)?) mm(?: lens)?"],
        "an 85mm close-up",
    ),
    _t(
        "lens",
        "a 30 degree field of view / fov",
        "fov",
        None,
        [
            r"(?P<n>\d+(?:\.\d+)?) degrees? (?:field of view|fov|lens)"
            r"|(?:field of view|fov) (?:of )?(?P<m>\d+(?:\.\d+)?)(?: degrees?)?"
        ],
        "a 30 degree field of view, static",
    ),
    _t(
        "lens",
        "wide angle lens (16 mm)",
        "focal_mm",
        16.0,
        [r"wide angle(?: lens)?|wide lens|short lens"],
        "a wide angle lens, pan left",
    ),
    _t(
        "lens",
        "fisheye (8 mm)",
        "focal_mm",
        8.0,
        [r"fish ?eye(?: lens)?"],
        "a fisheye close-up",
    ),
    _t(
        "lens",
        "normal lens (50 mm)",
        "focal_mm",
        50.0,
        [r"normal lens|standard lens"],
        "a normal lens, medium shot",
    ),
    _t(
        "lens",
        "telephoto / long lens (135 mm)",
        "focal_mm",
        135.0,
        [r"telephoto(?: lens)?|tele lens|long lens"],
        "a telephoto medium shot",
    ),
    # -- roll ----------------------------------------------------------------------------------
    _t(
        "roll",
        "dutch angle / canted / tilted horizon (15 degrees; or N degrees)",
        "dutch",
        15.0,
        [
            r"dutch(?: angle| tilt| shot)?|cant(?:ed)?(?: angle| frame| shot)?|oblique angle"
            r"|(?:tilted|slanted|crooked) (?:horizon|frame)"
        ],
        "a dutch angle on the villain",
    ),
    _t(
        "roll",
        "the horizon tilts / tips",
        "known",
        None,
        [r"(?:the )?horizon (?:tilts|tips|slants|turns|rolls)"],
        "roll left, the horizon tilts",
    ),
    _t(
        "roll",
        "N degrees (a dutch angle's roll)",
        "degrees",
        None,
        [r"(?:of |at |by )?(?P<n>-?\d+(?:\.\d+)?) degrees?"],
        "a dutch angle of 20 degrees",
    ),
    # -- speed ---------------------------------------------------------------------------------
    _t(
        "speed",
        "fast / quick / rapid / swift / brisk",
        "speed",
        "fast",
        [
            r"(?:at a )?(?:brisk|quick|fast|rapid|hurried) pace|fast|faster|quick(?:ly)?|rapid(?:ly)?|swift(?:ly)?|brisk(?:ly)?|hurried(?:ly)?|speedy"
        ],
        "pan left quickly",
    ),
    _t(
        "speed",
        "normal speed / steady / moderate",
        "speed",
        "normal",
        [
            r"(?:at )?(?:a |an )?(?:normal|regular|moderate|medium|average|steady|even|measured) (?:speed|pace)"
            r"|steadily|steady|moderate|measured|regular|normal|ordinary paced|neither fast nor slow"
            r"|at a steady pace|moderately"
        ],
        "pan left at normal speed",
    ),
    _t(
        "speed",
        "slow / gentle / gradual / unhurried",
        "speed",
        "slow",
        [
            r"(?:at a )?(?:slow|gentle|leisurely|relaxed|lazy) pace|slow(?:ly)?|gentl[ey]|gradual(?:ly)?|leisurely|unhurried|nice and slow|sluggish|relaxed|at a relaxed pace|lingering"
        ],
        "slow push in on her",
    ),
    # -- duration ------------------------------------------------------------------------------
    _t(
        "duration",
        "over 4 seconds / for 3 s / a five second shot",
        "seconds",
        None,
        [
            r"(?:over |for |in |during |about |around |roughly )*(?P<n>\d+(?:\.\d+)?|one|two|three"
            r"|four|five|six|seven|eight|nine|ten|eleven|twelve|fifteen|twenty|thirty|sixty|ninety)"
            r" seconds?"
        ],
        "pan right over 3 seconds",
    ),
    # -- style ---------------------------------------------------------------------------------
    _t(
        "style",
        "handheld / shaky cam / on the shoulder / documentary style",
        "handheld",
        True,
        [
            r"hand ?held|shaky(?: cam| camera)?|on the shoulder|shoulder (?:rig|mounted)"
            r"|documentary style|jittery|wobbly"
        ],
        "a handheld push in",
    ),
    _t(
        "style",
        "steadicam / gimbal / smooth",
        "smooth",
        None,
        [r"steadicam|steady ?cam|gimbal|smooth(?:ly)?"],
        "a smooth steadicam pan left",
    ),
    # -- negation --------------------------------------------------------------------------------
    _t(
        "negation",
        "no / not / don't / never / without / instead of (a move)",
        "negation",
        None,
        [r"no|not|don't|dont|do not|does not|doesn't|never|without|instead of|rather than|nor"],
        "no zoom, just a medium of him",
    ),
    # -- film terms cinecam cannot do yet -------------------------------------------------------
    _t(
        "not supported yet",
        "rack focus / pull focus / focus pull",
        "unsupported",
        "rack focus",
        [r"rack focus|pull(?:ing)? focus|focus pull(?:er)?|racks focus"],
        "a rack focus during the push in",
    ),
    _t(
        "not supported yet",
        "depth of field / bokeh / shallow focus",
        "unsupported",
        "depth of field",
        [r"(?:shallow |deep )?depth of field|bokeh|shallow focus|deep focus|out of focus|focus"],
        "a close-up with bokeh",
    ),
    _t(
        "not supported yet",
        "twice / more than one full turn",
        "unsupported",
        "more than one turn",
        [r"twice|two (?:full )?(?:turns|circles|orbits|times around)|(?:\w+ )?times around"],
        "orbit the woman twice",
    ),
    _t(
        "not supported yet",
        "split diopter",
        "unsupported",
        "split diopter",
        [r"split diopter"],
        "a split diopter close-up",
    ),
    _t(
        "not supported yet",
        "two-shot / group shot (cinecam frames one character)",
        "unsupported",
        "two-shot",
        [r"two shot|2 shot|three shot|group shot"],
        "a two shot, static",
    ),
    _t(
        "not supported yet",
        "insert / cutaway (a detail, not the character)",
        "unsupported",
        "insert",
        [r"insert(?: shot)?|cutaway"],
        "an insert shot of the key",
    ),
    _t(
        "not supported yet",
        "POV / point of view shot",
        "unsupported",
        "point of view",
        [r"pov(?: shot)?|point of view(?: shot)?"],
        "a POV shot of her",
    ),
    _t(
        "not supported yet",
        "reverse shot / shot reverse shot",
        "unsupported",
        "reverse shot",
        [r"(?:shot )?reverse shot|reverse angle"],
        "a reverse angle, static",
    ),
    _t(
        "not supported yet",
        "cut / match cut / jump cut / dissolve / fade / iris / wipe",
        "unsupported",
        "edit",
        [
            r"(?:match |jump |smash )?cut(?:s|ting)?(?: to)?|dissolve(?:s)?|fade(?:s)? (?:in|out)"
            r"|iris (?:in|out)|wipe"
        ],
        "cut to a close-up",
    ),
    _t(
        "not supported yet",
        "drone / aerial / helicopter shot",
        "unsupported",
        "drone",
        [r"drone(?: shot)?|aerial(?: shot)?|helicopter(?: shot)?"],
        "an aerial shot of the hero",
    ),
    _t(
        "not supported yet",
        "slow motion / time lapse / hyperlapse / freeze frame",
        "unsupported",
        "frame rate effect",
        [r"slow motion|slo mo|slowmo|time ?lapse|hyper ?lapse|freeze frame|speed ramp"],
        "a time lapse of the actor",
    ),
    _t(
        "not supported yet",
        "snorricam / body rig",
        "unsupported",
        "snorricam",
        [r"snorricam|snorri cam|body rig"],
        "snorricam, static",
    ),
    _t(
        "not supported yet",
        "tilt shift / lens flare / split screen / picture in picture",
        "unsupported",
        "image effect",
        [
            r"tilt shift|lens flares?|split screen|picture in picture|black and white|grainy"
            r"|sepia|colou?r grad(?:e|ing)|vignette"
        ],
        "a split screen close-up",
    ),
    _t(
        "not supported yet",
        "long take / oner",
        "unsupported",
        "long take",
        [r"long take|oner|one take|single take"],
        "a long take with a crash zoom",
    ),
)

#: Words the reader knows that state nothing: grammar, the camera, the character (one person,
#: named any way). They are never reported as ignored.
FILLER_WORDS = frozenset(
    """a an the of to on in into onto at with for from by over about around as so and or but
    then while it its it's is are be been being was were this that these those there here we us
    our ourselves i me my i'd i'm you your let let's lets please can could would should will
    shall want like need just really very quite bit slightly little all also same time now
    again still more much some way keep keeps kept make makes stay stays staying shot shots
    camera cameras cam lens frame framed framing picture image screen view angle move movement
    take begin begins start starts starting end ends ending finish finishes until till
    along across one real actually instead she he her him his hers
    they them their himself herself themselves someone character subject person actor actress
    man woman girl boy kid child hero heroine villain soldier detective dancer runner boxer
    skater guy lady figure protagonist talent player old young lonely who what when where
    that's there's it's which past see sees seen watch walk walks walking comes forward run runs running jog jogs jogging away only get need head sits sit stands stand way shoots shoot shooting films film filming frames sees changes change switches switch opens open opening begins lasts last takes runs roughly around about or so appears placed remains stays us motion first viewed horizontally vertically neutral round
    tightens widens spot pace towards toward rightwards leftwards slight use using put""".split()
)


def vocabulary() -> dict[str, list[tuple[str, str]]]:
    """Every term the reader understands, by group (:data:`GROUPS`): (term, example prompt)."""
    out: dict[str, list[tuple[str, str]]] = {g: [] for g in GROUPS}
    for entry in (*VERBS, *TERMS):
        out[entry.group].append((entry.term, entry.example))
    return out


def vocabulary_markdown() -> str:
    """docs/VOCABULARY.md: the vocabulary as Markdown (``cinecam vocabulary --markdown``)."""
    lines = [
        "# The prompt vocabulary",
        "",
        "Every term `cinecam generate` understands in a prompt, with an example prompt each.",
        "Generated by `cinecam vocabulary --markdown` from `src/cinecam/text/lexicon.py`",
        "(a test checks that this page matches it). Anything else in a prompt is reported as",
        '"ignored"; the last group is understood but reported as "not supported yet". The',
        "shipped models (grammar `paper`) make only the paper's six moves: the reader reports",
        'the others as "not supported by this model".',
    ]
    for group, entries in vocabulary().items():
        lines += ["", f"## {group[:1].upper() + group[1:]}", "", "| term | example |", "|---|---|"]
        lines += [f"| {term} | `{example}` |" for term, example in entries]
    return "\n".join(lines) + "\n"
