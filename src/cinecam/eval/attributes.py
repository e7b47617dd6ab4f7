"""Geometric attribute accuracy: does a trajectory's geometry match the words of its prompt?

Beyond the paper's movement classifier, every property word of a prompt is checked directly in
the geometry: the share of sequences whose camera lies in that word's range (the property
table of :mod:`cinecam.data.synthetic.properties`, paper appendix A) at the frames the word
describes. The quantities:

    angle                    polar angle phi
    scale_start, scale_end   distance d; with a lens, the effective distance
                             d tan(fov / 2) / tan(22.5 deg) (the film grammar's labels: a zoom
                             changes the shot scale; at 45 degrees it is d itself)
    view_start, view_end     azimuth theta
    screen_x, screen_y       px, py
    velocity                 the motion length (:func:`motion_length`): frames of motion before
                             the static padding, scaled to 30 fps frames of a 300-frame sequence
    direction                the way an orbit goes round or a pan turns (:func:`turn_direction`),
                             from the first frame to the last

The frames come from the label's ``at`` entry (the synthetic metadata's ``meta["at"]``):
``"all"`` every frame must be in range, ``"first"`` the first frame, ``"end"`` the frames from
the (detected) end of the motion on. Without ``at`` the defaults of :data:`ATTRIBUTES` apply
(start properties: first frame; end properties: end; others: first frame).

Labels are per-sequence dicts with the metadata keys above (value: the property's name, e.g.
``"close_up"``); a missing key or None means the prompt did not ask for that property.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from cinecam.data.motion import check_batch, motion_length
from cinecam.data.synthetic import properties as P
from cinecam.errors import InputError
from cinecam.geometry.conventions import DEFAULT_FOV_DEG, cartesian_to_spherical


@dataclass(frozen=True)
class AttributeSpec:
    """How one property word is checked: the quantity, the frame, and the range classifier."""

    key: str  # metadata key holding the requested name
    quantity: str  # "phi", "d", "theta", "px", "py", "motion_length" or "direction"
    frame: str  # default frames: "first", "end" or "all" (unused for the last two)
    classify: Callable | None  # values -> names (None outside every range); None: direction


ATTRIBUTES: dict[str, AttributeSpec] = {
    "angle": AttributeSpec("angle", "phi", "first", P.classify_angle),
    "scale_start": AttributeSpec("scale_start", "d", "first", P.classify_scale),
    "scale_end": AttributeSpec("scale_end", "d", "end", P.classify_scale),
    "view_start": AttributeSpec("view_start", "theta", "first", P.classify_view),
    "view_end": AttributeSpec("view_end", "theta", "end", P.classify_view),
    "screen_x": AttributeSpec("screen_x", "px", "first", P.classify_screen_x),
    "screen_y": AttributeSpec("screen_y", "py", "first", P.classify_screen_y),
    "velocity": AttributeSpec("velocity", "motion_length", "", P.classify_velocity),
    "direction": AttributeSpec("direction", "direction", "", None),  # turn_direction
}

#: The least turn that names a direction: an orbit's azimuth change (radians) and a pan's travel
#: along the camera's local z relative to its start distance; every generated orbit and pan turns
#: more (real data scores 100%, tests/eval/test_attributes.py).
MIN_ORBIT_TURN = math.radians(10.0)
MIN_PAN_TRAVEL = 0.1


def turn_direction(local, movements: Sequence[str | None]) -> np.ndarray:
    """The way each sequence turns, read as its requested movement, first frame to last.

    An orbit's direction is the sign of its unwrapped azimuth change (> 0: "clockwise" seen
    from above, the generator's convention); a pan's is the side its view turns towards, from
    the start position's local x and the travel along local z
    (:func:`cinecam.data.synthetic.movements.pan_direction`). A turn smaller than
    :data:`MIN_ORBIT_TURN` / :data:`MIN_PAN_TRAVEL` names no direction (None), so a camera that
    stays put never passes; other movements give None.

    Args:
        local: (N, F, 5) trajectories in character heights.
        movements: N movement names ("orbit", "pan", ...), the movement each was asked for.

    Returns:
        (N,) object array of "clockwise" / "counter_clockwise" / "left" / "right" / None.
    """
    from cinecam.data.synthetic.movements import pan_direction

    x = check_batch(local)
    if len(movements) != x.shape[0]:
        raise InputError(f"{len(movements)} movements for {x.shape[0]} trajectories")
    d, _, theta = cartesian_to_spherical(x[..., :3])
    turn = np.unwrap(theta, axis=1)
    turn = turn[:, -1] - turn[:, 0]
    travel = x[:, -1, 2] - x[:, 0, 2]
    pan = pan_direction(x[:, 0, 0], travel)
    out = np.full(x.shape[0], None, dtype=object)
    for i, m in enumerate(movements):
        if m == "orbit" and abs(turn[i]) >= MIN_ORBIT_TURN:
            out[i] = "clockwise" if turn[i] > 0 else "counter_clockwise"
        elif m == "pan" and abs(travel[i]) >= MIN_PAN_TRAVEL * max(d[i, 0], 1e-6):
            out[i] = pan[i]
    return out


def _lens_factor(x: np.ndarray, lens) -> np.ndarray:
    """(N, F) tan(fov / 2) / tan(22.5 deg), exactly 1 at 45 degrees."""
    lens = np.asarray(lens, dtype=np.float64)
    if lens.shape != (*x.shape[:2], 2):
        raise InputError(f"lens must have shape {(*x.shape[:2], 2)}, got {lens.shape}")
    fov = lens[..., 0]
    factor = np.tan(np.radians(fov) / 2) / math.tan(math.radians(DEFAULT_FOV_DEG) / 2)
    return np.where(fov == DEFAULT_FOV_DEG, 1.0, factor)


def lens_motion_length(local, lens=None, tol: float = 0.01) -> np.ndarray:
    """(N,) frames of motion of the camera or its lens: :func:`motion_length` of the frames
    and, with a lens, of the frames whose positions are scaled to the effective distance (a
    zoom moves as a push-in would), whichever is longer; without a lens (or at 45 degrees
    throughout) :func:`motion_length` itself."""
    x = check_batch(local)
    length = motion_length(x, tol)
    if lens is None:
        return length
    factor = _lens_factor(x, lens)
    if np.all(factor == 1.0):
        return length
    eff = x.copy()
    eff[..., :3] *= factor[..., None]
    return np.maximum(length, motion_length(eff, tol))


def effective_distance(local, lens=None) -> np.ndarray:
    """(N, F) the distance a shot scale is read from: ``d`` for (N, F, 5) frames, times
    ``tan(fov / 2) / tan(22.5 deg)`` with a lens (N, F, 2) (fov_deg, roll_deg); frames at
    45 degrees keep ``d`` exactly (the paper grammar's scales are unchanged)."""
    x = check_batch(local)
    d = np.linalg.norm(x[..., :3], axis=-1)
    return d if lens is None else d * _lens_factor(x, lens)


def _values(x: np.ndarray, quantity: str, lens=None) -> np.ndarray:
    """(N, F) values of a geometric quantity of (N, F, 5) frames (``d``: effective, with a
    lens (N, F, 2))."""
    if quantity in ("px", "py"):
        return x[..., 3 if quantity == "px" else 4]
    if quantity == "d":
        return effective_distance(x, lens)
    d, phi, theta = cartesian_to_spherical(x[..., :3])
    return {"d": d, "phi": phi, "theta": theta}[quantity]


def _frame_mask(at: str, lengths: np.ndarray, frames: int, where: str) -> np.ndarray:
    """(N, F) bool: the frames a label describes."""
    n = np.arange(frames)[None, :]  # (1, F)
    if at == "all":
        return np.ones((len(lengths), frames), bool)
    if at == "first":
        return np.broadcast_to(n == 0, (len(lengths), frames))
    if at == "end":
        return n >= np.maximum(lengths - 1, 0)[:, None]
    raise InputError(f"{where}: 'at' must be 'all', 'first' or 'end', got {at!r}")


def _label_mask(label: dict, spec: AttributeSpec, lengths, i: int, frames: int) -> np.ndarray:
    """(F,) bool: the frames sequence ``i``'s label describes for ``spec`` (its ``at`` entry,
    else the spec's default)."""
    at = (label.get("at") or {}).get(spec.key) or spec.frame
    return _frame_mask(at, lengths[i : i + 1], frames, f"sequence {i} {spec.key}")[0]


def _matches(x, labels, rows, spec, lengths, tol, lens=None) -> np.ndarray:
    """(len(rows),) bool: does each row's geometry match its requested name?"""
    want = np.array([labels[i][spec.key] for i in rows], dtype=object)
    if spec.quantity == "motion_length":
        got = np.atleast_1d(np.asarray(spec.classify(lengths[rows], frames=x.shape[1]), object))
        return got == want
    if spec.quantity == "direction":
        return turn_direction(x[rows], [labels[i].get("movement") for i in rows]) == want
    values = _values(x[rows], spec.quantity, None if lens is None else lens[rows])  # (R, F)
    got = np.asarray(spec.classify(values, tol=tol), dtype=object).reshape(values.shape)
    ok = np.empty(len(rows), bool)
    for r, i in enumerate(rows):
        mask = _label_mask(labels[i], spec, lengths, i, x.shape[1])
        ok[r] = bool(np.all(got[r][mask] == want[r]))
    return ok


def attribute_matches(
    local,
    labels: Sequence[dict | None],
    tol: float = 1e-6,
    motion_tol: float = 0.01,
    lens=None,
) -> dict[str, np.ndarray]:
    """Per property: whether each sequence that requested it matches the requested word.

    Args:
        local: (N, F, 5) trajectories in character heights.
        labels: N dicts of requested property names (keys of :data:`ATTRIBUTES`; None or a
            missing key = not requested), or None for a sequence without labels.
        tol: slack on the range boundaries (radians, character heights, screen units).
        motion_tol: ``tol`` of :func:`motion_length` for the velocity check.
        lens: (N, F, 2) (fov_deg, roll_deg) or None (45 degrees): shot scales are read from
            the :func:`effective_distance`, the end of the motion from
            :func:`lens_motion_length` (a zoom's end is where its lens stops).

    Returns:
        ``{property: (N,) object array}`` for every property of :data:`ATTRIBUTES`: True /
        False where the sequence requested the property, None where it did not.
    """
    x = check_batch(local)
    labels = list(labels)
    if len(labels) != x.shape[0]:
        raise InputError(f"{len(labels)} label rows for {x.shape[0]} trajectories")
    lengths = lens_motion_length(x, lens, motion_tol)  # checks the lens's shape
    if lens is not None:
        lens = np.asarray(lens, dtype=np.float64)
    out = {}
    for prop, spec in ATTRIBUTES.items():
        rows = [i for i, lab in enumerate(labels) if lab and lab.get(spec.key) is not None]
        got = np.full(x.shape[0], None, dtype=object)
        if rows:
            ok = _matches(x, labels, rows, spec, lengths, tol, lens)
            got[rows] = [bool(v) for v in ok]
        out[prop] = got
    return out


def attribute_accuracy(
    local,
    labels: Sequence[dict | None],
    tol: float = 1e-6,
    motion_tol: float = 0.01,
    lens=None,
) -> dict[str, dict]:
    """Per property: the share of sequences whose geometry matches the requested word.

    Args: as :func:`attribute_matches`.

    Returns:
        ``{property: {"accuracy": float in [0, 1] (NaN if count == 0), "correct": int,
        "count": int}}`` for every property of :data:`ATTRIBUTES`.
    """
    out = {}
    for prop, got in attribute_matches(local, labels, tol, motion_tol, lens).items():
        asked = [v for v in got if v is not None]
        correct, count = int(sum(asked)), len(asked)
        out[prop] = {
            "accuracy": correct / count if count else float("nan"),
            "correct": correct,
            "count": count,
        }
    return out


def scale_overshoot(
    local,
    labels: Sequence[dict | None],
    key: str = "scale_start",
    motion_tol: float = 0.01,
    lens=None,
) -> np.ndarray:
    """How far each sequence's camera distance leaves the range of its requested shot scale.

    Per sequence: the largest relative overshoot over the frames the label describes (its
    ``at`` entry, as :func:`attribute_accuracy` reads it): ``d / high - 1`` above the range,
    ``low / d - 1`` below, 0 inside. A miss with a small overshoot is a camera just across a
    range boundary; a large one is a different shot size.

    Args:
        local: (N, F, 5) trajectories in character heights.
        labels: N label dicts (or None).
        key: ``"scale_start"`` or ``"scale_end"``.
        motion_tol: ``tol`` of :func:`motion_length` (the frames of ``"end"``).
        lens: (N, F, 2) or None: the distance is the :func:`effective_distance`.

    Returns:
        (N,) float64; NaN for sequences that did not request ``key``.
    """
    if key not in ("scale_start", "scale_end"):
        raise InputError(f"key must be 'scale_start' or 'scale_end', got {key!r}")
    x = check_batch(local)
    labels = list(labels)
    if len(labels) != x.shape[0]:
        raise InputError(f"{len(labels)} label rows for {x.shape[0]} trajectories")
    spec = ATTRIBUTES[key]
    lengths = lens_motion_length(x, lens, motion_tol)
    d = _values(x, "d", lens)  # (N, F)
    out = np.full(x.shape[0], np.nan)
    for i, lab in enumerate(labels):
        if not lab or lab.get(key) is None:
            continue
        lo, hi = P.SCALES[lab[key]]
        di = d[i][_label_mask(lab, spec, lengths, i, x.shape[1])]
        out[i] = float(np.max(np.maximum(np.maximum(di / hi - 1.0, lo / di - 1.0), 0.0)))
    return out
