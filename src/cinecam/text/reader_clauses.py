"""A reading rewritten as the caption sentences a grammar's models were trained on.

For grammar "paper" (the shipped models) the sentences are those of
:mod:`cinecam.data.synthetic.templates`: one movement sentence (plus the turning direction's
sentence for a pan or an orbit), then angle, scale, view, screen x, screen y, velocity and
duration, each in the phrasing the generator uses for that move (``LABEL_FRAMES``: a pan's or a
boom's framing is stated at the start, "It starts on a long shot.", a push-in's as a change).
Each is a fixed template (the first phrasing fit for it) with the subject "the character",
so the same reading always gives the same sentences. For grammar "film" the movement sentence
comes from ``data/synthetic/film_templates.py`` and the properties follow
``film.FILM_LABEL_FRAMES``.

What a grammar's models cannot make is returned as "not supported by this model: ..." lines:
for "paper", every move outside its six (truck, tilt, zoom, dolly zoom, roll, dutch, top shot,
worm's eye, a walking character), a second move of a compound, handheld, the lens and roll.
"""

from __future__ import annotations

import re

from cinecam.data.synthetic import templates as tp

_SLOTS = {
    "cam": "The camera",
    "obj": "the character",
    "nom": "the character",
    "pos": "the character's",
    "Nom": "The character",
    "Pos": "The character's",
}
#: paper move -> index of the movement phrase used (a clear, common one)
_PAPER_PHRASE = {
    "static": 0,
    "push_in": 1,
    "pull_out": 1,
    "pan": 1,
    "boom_up": 0,
    "boom_down": 0,
    "orbit": 1,
}
_PAPER_NAME = {
    "pedestal_up": "boom_up",
    "pedestal_down": "boom_down",
    "pan_left": "pan",
    "pan_right": "pan",
}
_ANGLES = ("high", "eye_level", "low")
_VIEW_ORDER = (
    "front",
    "right_front",
    "right",
    "right_back",
    "back",
    "left_back",
    "left",
    "left_front",
)
_EIGHTHS = {"quarter": 2, "half": 4}
NOT_BY_MODEL = "not supported by this model: "


def fill(template: str, **slots: str) -> str:
    """``template`` with its slots filled: the subject and camera (:data:`_SLOTS`) and
    ``slots``; the first letter upper case."""
    values = {**_SLOTS, **slots}

    def one(m: re.Match) -> str:
        name = m.group(1)
        if name in values:
            return values[name]
        low = values[name.lower()]
        return low[:1].upper() + low[1:]

    text = re.sub(r"\{(\w+)\}", one, template)
    return text[:1].upper() + text[1:]


_MOVE_WORDS = {
    "static": "still camera",
    "push_in": "push in",
    "pull_out": "pull out",
    "dolly_zoom_in": "dolly zoom (in)",
    "dolly_zoom_out": "dolly zoom (out)",
    "track_alongside_left": "track alongside (left)",
    "track_alongside_right": "track alongside (right)",
    "worms_eye": "worm's eye",
}


def move_words(name: str) -> str:
    """A canonical move name in words ("push_in" -> "push in")."""
    return _MOVE_WORDS.get(name, name.replace("_", " "))


_words = move_words


def _seconds(s: float) -> str:
    n = max(1, int(s + 0.5))
    return f"{n} second" if n == 1 else f"{n} seconds"


def _end_view(start: str, direction: str | None, amount: str | None) -> str | None:
    """The view an orbit of ``amount`` ends on from ``start`` (clockwise seen from above is
    theta increasing: front -> right -> back), or None when it cannot be said."""
    if start is None or direction is None or amount not in _EIGHTHS:
        return None
    step = _EIGHTHS[amount] * (1 if direction == "clockwise" else -1)
    return _VIEW_ORDER[(_VIEW_ORDER.index(start) + step) % 8]


def property_clauses(r: dict, at: dict, moving: bool) -> list[str]:
    """The angle, scale, view, screen, velocity and duration sentences of reading ``r`` (a dict
    of :class:`~cinecam.text.reader.Reading` fields) for a move whose labels describe the frames
    ``at`` (``LABEL_FRAMES``: "all", "first", "end" or None)."""
    out = []
    if r["angle"] in _ANGLES and at.get("angle"):
        table = tp.ANGLE_PHRASES if at["angle"] == "all" else tp.ANGLE_START_PHRASES
        out.append(fill(table[r["angle"]][0]))
    s0, s1 = r["scale_start"], r["scale_end"]
    np0 = tp.SCALE_NOUNS[s0][0] if s0 else None
    np1 = tp.SCALE_NOUNS[s1][0] if s1 else None
    if at.get("scale_end") == "end" and (s0 or s1):
        if s0 and s1:
            out.append(fill(tp.SCALE_CHANGE_PHRASES[0], np0=np0, np1=np1))
        elif s0:
            out.append(fill(tp.SCALE_START_PHRASES[0], np=np0))
        else:  # the end only: the clause cutter's own end fragment ("to a close-up.")
            out.append(f"to {np1}.")
    elif s0 and at.get("scale_start") == "all":
        out.append(fill(tp.SCALE_PHRASES[2], np=np0))
    elif s0 and at.get("scale_start"):
        out.append(fill(tp.SCALE_START_PHRASES[0], np=np0))
    v0, v1 = r["view_start"], r["view_end"]
    if v1 and not v0 and at.get("view_end") == "end":  # the end only: "to the back."
        out.append(f"to {tp.VIEW_WORDS[v1][1][0]}.")
    if v0 and at.get("view_start"):
        if v1 and at.get("view_end") == "end":
            vf0, vf1 = tp.VIEW_WORDS[v0][0][0], tp.VIEW_WORDS[v1][0][0]
            out.append(fill(tp.VIEW_CHANGE_PHRASES[4], vf0=vf0, vf1=vf1))
        elif at["view_start"] == "all":
            out.append(fill(tp.VIEW_PHRASES[1], vf=tp.VIEW_WORDS[v0][0][0]))
        else:
            out.append(fill(tp.VIEW_START_PHRASES[0], vf=tp.VIEW_WORDS[v0][0][0]))
    if r["screen_x"] and at.get("screen_x"):
        out.append(fill(tp.SCREEN_X_PHRASES[r["screen_x"]][0]))
    if r["screen_y"] and at.get("screen_y"):
        table = tp.SCREEN_Y_PHRASES if at["screen_y"] == "all" else tp.SCREEN_Y_START_PHRASES
        out.append(fill(table[r["screen_y"]][0]))
    if moving and r["speed"]:
        adv, adj = tp.VELOCITY_WORDS[r["speed"]]
        out.append(fill(tp.VELOCITY_PHRASES[0], adv=adv[0], adj=adj[0]))
    if r["seconds"] is not None:
        table = tp.DURATION_PHRASES if moving else tp.STATIC_DURATION_PHRASES
        out.append(fill(table[0], sec=_seconds(r["seconds"])))
    return out


def _paper(r: dict) -> tuple[list[str], list[str]]:
    from cinecam.data.synthetic.generator import LABEL_FRAMES

    limits = []
    moves = list(r["movement"])
    kept = next((m for m in moves if _PAPER_NAME.get(m, m) in LABEL_FRAMES), None)
    for m in moves:
        if m != kept:
            why = " (one move at a time)" if kept and _PAPER_NAME.get(m, m) in LABEL_FRAMES else ""
            limits.append(NOT_BY_MODEL + _words(m) + why)
    name = _PAPER_NAME.get(kept, kept) if kept else None
    out = []
    if name is not None:
        out.append(fill(tp.MOVEMENT_PHRASES[name][_PAPER_PHRASE[name]]))
        direction = r["direction"] if name == "orbit" else None
        if kept in ("pan_left", "pan_right"):
            direction = kept[4:]
        if direction:
            out.append(fill(tp.DIRECTION_PHRASES[direction][0]))
    if r["amount"]:
        end = _end_view(r["view_start"], r["direction"], r["amount"]) if name == "orbit" else None
        if end and r["view_end"] is None:
            r = {**r, "view_end": end}
        elif not (name == "orbit" and r["view_end"]):
            limits.append(
                NOT_BY_MODEL
                + f"an orbit of a {r['amount']} turn"
                + (" (say the start view and the direction)" if name == "orbit" else "")
            )
    if r["angle"] in ("top_shot", "worms_eye"):
        limits.append(NOT_BY_MODEL + _words(r["angle"]).replace("_", " "))
    if r["handheld"]:
        limits.append(NOT_BY_MODEL + "handheld")
    if r["focal_mm"] is not None:
        limits.append(NOT_BY_MODEL + f"a {r['focal_mm']:g} mm lens (the models keep 45 degrees)")
    if r["roll_deg"] is not None:
        limits.append(NOT_BY_MODEL + "a dutch angle (roll)")
    at = LABEL_FRAMES[name] if name else LABEL_FRAMES["static"]
    if r["scale_end"] and at.get("scale_end") != "end" and name is not None:
        limits.append(NOT_BY_MODEL + f"a change of framing during a {_words(kept or 'static')}")
        r = {**r, "scale_end": None}
    out += property_clauses(r, at, moving=name not in (None, "static"))
    return out, limits


def _film(r: dict) -> tuple[list[str], list[str]]:
    try:
        from cinecam.data.synthetic import film
        from cinecam.data.synthetic import film_templates as ft
    except ImportError:  # the film grammar lands with issue 42's generator
        from cinecam.errors import InputError

        raise InputError("grammar film: this install has no film grammar captions") from None
    limits = []
    moves = list(r["movement"])
    fine = FILM_NAME.get(frozenset(moves)) if len(moves) > 1 else None
    if fine is None:
        fine = moves[0]
        limits += [NOT_BY_MODEL + _words(m) + " (with " + _words(fine) + ")" for m in moves[1:]]
    if fine == "static" and r["angle"] in ("top_shot", "worms_eye"):
        fine = r["angle"]
    elif fine == "static" and r["roll_deg"] is not None:
        fine = "dutch"
    out = []
    phrases = ft.FILM_MOVEMENT_PHRASES.get(fine)
    if phrases is None:
        limits.append(NOT_BY_MODEL + f"{_words(fine)} without a direction")
    elif fine in ("orbit", "orbit_boom_up"):  # a way or an amount not said is left out
        dirs = ft.ORBIT_DIRECTION_WORDS[r["direction"]][0] if r["direction"] else ""
        amt = ft.AMOUNT_WORDS[r["amount"]][0] if r["amount"] else ""
        text = fill(phrases[0], amt=amt, dir=dirs)
        out.append(re.sub(r"\s+([,.])", r"\1", re.sub(r"\s{2,}", " ", text)).replace(",.", "."))
    else:
        out.append(fill(phrases[0]))
    if r["handheld"]:
        out.append(fill(ft.HANDHELD_PHRASES[0]))
    cls = film.FILM_MOVEMENT_CLASSES[film.film_movement_class(fine)] if phrases else "static"
    at = film.FILM_LABEL_FRAMES[cls]
    out += property_clauses(r, at, moving=cls not in ("static", "dutch", "top_shot", "worms_eye"))
    return out, limits


FILM_NAME = {
    frozenset({"truck_left", "push_in"}): "truck_push_in_left",
    frozenset({"truck_right", "push_in"}): "truck_push_in_right",
    frozenset({"orbit", "pedestal_up"}): "orbit_boom_up",
    frozenset({"pull_out", "tilt_down"}): "pull_out_tilt_down",
}


def caption_clauses(r: dict) -> tuple[list[str], list[str]]:
    """(caption sentences, "not supported by this model: ..." lines) of reading fields ``r``
    for grammar ``r["grammar"]``."""
    return (_paper if r["grammar"] == "paper" else _film)(r)
