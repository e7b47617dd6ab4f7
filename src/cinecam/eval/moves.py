"""Geometric checks of the film grammar's moves, from the camera state alone.

Each check reads only a sequence's ``local`` (F, 5) (x, y, z, px, py relative to the current
head), ``lens`` (F, 2) (fov_deg, roll_deg) and ``track`` (F, 4) (the character's head in its
first-frame frame and heading change; zeros for a standing character): not the movement
classifier, not the generator's parameters. It reconstructs, per frame, the camera position in
the shot frame, its yaw / pitch (the closed-form solve of
:mod:`cinecam.data.synthetic.film_geometry` with the frame's fov and roll), the head's distance,
azimuth and polar angle, and tests the move's defining geometry (docs/DATA.md, "Film grammar"):

==================  =====================================================================
move                geometry tested
==================  =====================================================================
static              character and camera still, orientation held, lens fixed, no roll
push_in / pull_out  distance x0.85 or less / x1.15 or more along the fixed camera-head line
truck               straight, horizontal path along the camera's own right (left / right)
pan / tilt          camera fixed, yaw / pitch turns 8 degrees or more, the other held
pedestal            vertical path, orientation held (up / down)
orbit               constant distance and height, azimuth turned by the amount (quarter 90,
                    half 180, full 360 degrees, +-30) in the direction (clockwise = azimuth
                    increasing, seen from above)
zoom_in / zoom_out  camera fixed, tan(fov / 2) x0.8 or less / x1.25 or more
dolly_zoom          distance changes 20% or more while d * tan(fov / 2) holds to 3%
dutch / roll        static roll of 8 degrees or more / roll turned by 10 degrees or more
top_shot            camera within 0.1 pi of straight above the head, looking down
worms_eye           camera within 0.22 pi of straight below, above the floor, looking up
truck_push_in       lateral (camera's right) travel and distance x0.85 or less
orbit_boom_up       azimuth turned 45 degrees or more while the camera rises
pull_out_tilt_down  distance x1.2 or more while the pitch falls 5 degrees or more
follow / lead /     the character walks 0.25 h or more and the camera keeps its local
track_alongside     position behind / in front / at its side (left / right)
walk_past           the character walks past a camera fixed in the world
==================  =====================================================================

Tolerances absorb the handheld layer (:mod:`cinecam.data.synthetic.handheld`): positions to 3%
of the smallest camera-head distance, angles to 3 degrees, screen positions to 0.15.
:func:`is_handheld` detects the handheld layer itself. Frame rate ``fps`` is accepted for
the velocity-free checks' signature and used by :func:`is_handheld`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cinecam.data.synthetic import film_geometry as fg
from cinecam.data.synthetic.film import (
    FILM_DIRECTIONS,
    FILM_MOVEMENT_CLASSES,
    FILM_MOVEMENTS,
    FLOOR_Y,
    ORBIT_AMOUNTS,
)
from cinecam.errors import InputError

POS_TOL = 0.03  # of the smallest camera-head distance
ANGLE_TOL_DEG = 3.0
SCREEN_TOL = 0.15
AMOUNT_TOL_DEG = 30.0
WALK_MIN_H = 0.25
_TAN_45 = math.tan(math.radians(22.5))
#: is_handheld: median |second difference| of yaw + pitch + roll (degrees, at 30 fps steps)
#: above this is a shaking camera (the generator's handheld layer gives 0.02 or more, its
#: smooth moves 0.003 or less).
HANDHELD_ACCEL_DEG = 0.01


@dataclass(frozen=True)
class ShotState:
    """Per-frame camera state of one sequence (shot frame of film_geometry, h units).

    Attributes:
        cam, head: (F, 3) camera and head positions.
        yaw, pitch: (F,) radians, yaw unwrapped over the shot.
        fov, roll: (F,) degrees.
        dist: (F,) camera-head distance; theta: (F,) unwrapped local azimuth (radians);
        phi: (F,) local polar angle from up (radians); local: (F, 5) as given.
    """

    cam: np.ndarray
    head: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    fov: np.ndarray
    roll: np.ndarray
    dist: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    local: np.ndarray


def shot_state(local, lens=None, track=None) -> ShotState:
    """Reconstruct the :class:`ShotState` of (local (F, 5), lens (F, 2), track (F, 4)).

    ``lens`` None = 45 degrees, no roll; ``track`` None = a standing character.
    """
    local = np.asarray(local, np.float64)
    if local.ndim != 2 or local.shape[1] != 5 or len(local) < 2:
        raise InputError(f"local must have shape (F, 5) with F >= 2, got {local.shape}")
    f = len(local)
    lens = np.tile([45.0, 0.0], (f, 1)) if lens is None else np.asarray(lens, np.float64)
    track = np.zeros((f, 4)) if track is None else np.asarray(track, np.float64)
    if lens.shape != (f, 2) or track.shape != (f, 4):
        raise InputError(
            f"lens must be ({f}, 2) and track ({f}, 4), got {lens.shape}, {track.shape}"
        )
    head = fg.head_in_shot(track)
    cam = fg.camera_in_shot(local, track)
    yaw, pitch = fg.solve_yaw_pitch(
        cam, head, local[:, 3], local[:, 4], lens[:, 0], lens[:, 1], fallback_yaw=track[:, 3]
    )
    dist = np.linalg.norm(local[:, :3], axis=-1)
    theta = np.unwrap(np.arctan2(local[:, 0], local[:, 2]))
    phi = np.arccos(np.clip(local[:, 1] / np.maximum(dist, 1e-12), -1.0, 1.0))
    return ShotState(
        cam, head, np.unwrap(yaw), pitch, lens[:, 0], lens[:, 1], dist, theta, phi, local
    )


# -- predicates ------------------------------------------------------------------------------
def _deg(x) -> float:
    return float(np.degrees(x))


def _pos_tol(st: ShotState) -> float:
    return POS_TOL * float(st.dist.min()) + 1e-4


def walked(st: ShotState) -> float:
    """Distance (h) between the character's first and last head positions."""
    return float(np.linalg.norm(st.head[-1] - st.head[0]))


def _still_char(st):
    return walked(st) < 0.05


def _cam_fixed(st):
    return float(np.linalg.norm(st.cam - np.median(st.cam, axis=0), axis=-1).max()) <= _pos_tol(st)


def _orient_fixed(st):
    dy = _deg(np.abs(st.yaw - st.yaw[0]).max())
    dp = _deg(np.abs(st.pitch - st.pitch[0]).max())
    return dy <= ANGLE_TOL_DEG and dp <= ANGLE_TOL_DEG


def _fov_fixed(st):
    return float(np.ptp(st.fov)) <= 0.5


def _level(st):
    return float(np.abs(st.roll).max()) <= ANGLE_TOL_DEG


def _screen_fixed(st):
    # the tolerance is an angle: SCREEN_TOL at 45 degrees, wider in screen units on a long lens
    tol = SCREEN_TOL * max(1.0, _TAN_45 / float(np.tan(np.radians(st.fov.min()) / 2)))
    return float(np.abs(st.local[:, 3:5] - st.local[0, 3:5]).max()) <= tol


def _ordinary_angle(st):
    return bool(((st.phi > 0.15 * math.pi) & (st.phi < 0.8 * math.pi)).all())


def _ratio(st) -> float:
    return float(st.dist[-1] / st.dist[0])


def _on_line(st):
    """The camera stays on the fixed head-camera line (its direction from the head holds)."""
    u = st.local[:, :3] / st.dist[:, None]
    return _deg(np.arccos(np.clip((u * u[0]).sum(-1), -1, 1)).max()) <= ANGLE_TOL_DEG


def _displacement(st):
    return st.cam[-1] - st.cam[0]


def _right_h0(st):
    y = st.yaw[0]
    return np.array([math.cos(y), 0.0, -math.sin(y)])


def _forward_h0(st):
    y = st.yaw[0]
    return np.array([-math.sin(y), 0.0, -math.cos(y)])


def _straight(st, disp):
    n = np.linalg.norm(disp)
    rel = st.cam - st.cam[0]
    along = rel @ (disp / n)
    off = np.linalg.norm(rel - along[:, None] * (disp / n), axis=-1).max()
    return off <= 0.05 * n + _pos_tol(st)


def _local_fixed(st):
    spread = np.linalg.norm(st.local[:, :3] - np.median(st.local[:, :3], axis=0), axis=-1).max()
    return float(spread) <= _pos_tol(st) and _screen_fixed(st)


def _near_azimuth(st, target):
    err = np.abs(np.mod(st.theta - target + math.pi, 2 * math.pi) - math.pi)
    return bool((err <= 0.2 * math.pi).all())


def _turn_amount(turn_deg: float) -> str | None:
    for name, nominal in ORBIT_AMOUNTS.items():
        if abs(abs(turn_deg) - math.degrees(nominal)) <= AMOUNT_TOL_DEG:
            return name
    return None


# -- the checks: each returns the direction / amount it found, or False ----------------------
def _check_static(st):
    return (
        _still_char(st)
        and _cam_fixed(st)
        and _orient_fixed(st)
        and _fov_fixed(st)
        and _level(st)
        and _ordinary_angle(st)
    )


def _dolly_common(st):
    return _still_char(st) and _on_line(st) and _fov_fixed(st) and _level(st) and _screen_fixed(st)


def _check_push_in(st):
    return _dolly_common(st) and _ratio(st) <= 0.85


def _check_pull_out(st):
    return _dolly_common(st) and _ratio(st) >= 1.15


def _check_truck(st):
    if not (_still_char(st) and _fov_fixed(st) and _level(st)):
        return False
    disp = _displacement(st)
    n = float(np.linalg.norm(disp))
    if n < 0.15 * st.dist[0] or abs(disp[1]) > 0.1 * n or not _straight(st, disp):
        return False
    if abs(disp @ _forward_h0(st)) > 0.2 * n or not (_orient_fixed(st) or _screen_fixed(st)):
        return False
    return "right" if disp @ _right_h0(st) > 0 else "left"


def _azimuth_defined(st):
    return bool(((st.phi > 0.1 * math.pi) & (st.phi < 0.9 * math.pi)).all())


def _turning(st):
    return (
        _still_char(st)
        and _cam_fixed(st)
        and _fov_fixed(st)
        and _level(st)
        and _azimuth_defined(st)
    )


def _check_pan(st):
    dy, dp = _deg(st.yaw[-1] - st.yaw[0]), _deg(st.pitch[-1] - st.pitch[0])
    if not _turning(st) or abs(dy) < 8.0 or abs(dp) > max(ANGLE_TOL_DEG, 0.25 * abs(dy)):
        return False
    return "left" if dy > 0 else "right"


def _check_tilt(st):
    dy, dp = _deg(st.yaw[-1] - st.yaw[0]), _deg(st.pitch[-1] - st.pitch[0])
    if not _turning(st) or abs(dp) < 8.0 or abs(dy) > ANGLE_TOL_DEG:
        return False
    return "up" if dp > 0 else "down"


def _check_pedestal(st):
    if not (_still_char(st) and _fov_fixed(st) and _level(st) and _orient_fixed(st)):
        return False
    disp = _displacement(st)
    if abs(disp[1]) < 0.15 * st.dist[0] or np.hypot(disp[0], disp[2]) > 0.1 * abs(disp[1]):
        return False
    if not _straight(st, disp):
        return False
    return "up" if disp[1] > 0 else "down"


def _orbit_turn(st) -> float:
    return _deg(st.theta[-1] - st.theta[0])


def _check_orbit(st):
    if not (_still_char(st) and _fov_fixed(st) and _level(st) and _screen_fixed(st)):
        return False
    if not _azimuth_defined(st):
        return False
    if abs(_ratio(st) - 1.0) > 0.1 or np.ptp(st.cam[:, 1]) > 0.05 * st.dist.min() + 1e-4:
        return False
    if float(np.ptp(st.dist)) > 0.1 * float(st.dist.min()):
        return False
    turn = _orbit_turn(st)
    amount = _turn_amount(turn)
    if amount is None:
        return False
    return ("clockwise" if turn > 0 else "counter_clockwise", amount)


def _tan_ratio(st) -> float:
    return float(math.tan(math.radians(st.fov[-1]) / 2) / math.tan(math.radians(st.fov[0]) / 2))


def _zoom_common(st):
    return _still_char(st) and _cam_fixed(st) and _level(st) and _screen_fixed(st)


def _check_zoom_in(st):
    return _zoom_common(st) and _tan_ratio(st) <= 0.8


def _check_zoom_out(st):
    return _zoom_common(st) and _tan_ratio(st) >= 1.25


def _check_dolly_zoom(st):
    if not (_still_char(st) and _on_line(st) and _level(st) and _screen_fixed(st)):
        return False
    size = st.dist * np.tan(np.radians(st.fov) / 2)  # the head's size on screen is 1 / size
    if float(np.abs(size / size[0] - 1.0).max()) > 0.03:
        return False
    r = _ratio(st)
    return "in" if r <= 0.8 else ("out" if r >= 1.25 else False)


def _check_dutch(st):
    return (
        _still_char(st)
        and _cam_fixed(st)
        and _orient_fixed(st)
        and _fov_fixed(st)
        and float(np.ptp(st.roll)) <= ANGLE_TOL_DEG
        and float(np.abs(st.roll).min()) >= 8.0
    )


def _check_roll(st):
    if not (_still_char(st) and _cam_fixed(st) and _fov_fixed(st)):
        return False
    dr = float(st.roll[-1] - st.roll[0])
    return False if abs(dr) < 10.0 else ("left" if dr > 0 else "right")


def _check_top_shot(st):
    return (
        _still_char(st)
        and _cam_fixed(st)
        and bool((st.phi <= 0.1 * math.pi).all())
        and _deg(st.pitch.max()) <= -60.0
    )


def _check_worms_eye(st):
    return (
        _still_char(st)
        and _cam_fixed(st)
        and bool((st.phi >= 0.78 * math.pi).all())
        and bool((st.local[:, 1] >= FLOOR_Y).all())
        and _deg(st.pitch.min()) >= 30.0
    )


def _check_truck_push_in(st):
    if not (_still_char(st) and _fov_fixed(st) and _level(st) and _screen_fixed(st)):
        return False
    if _on_line(st):
        return False
    disp = _displacement(st)
    g = st.head[0] - st.cam[0]
    g = np.array([g[0], 0.0, g[2]]) / max(float(np.hypot(g[0], g[2])), 1e-12)
    lateral = float(disp @ np.array([-g[2], 0.0, g[0]]))  # along the view's right
    if abs(lateral) < 0.1 * st.dist[0] or _ratio(st) > 0.85 or abs(disp[1]) > 0.1 * abs(lateral):
        return False
    return "right" if lateral > 0 else "left"


def _check_orbit_boom_up(st):
    if not (_still_char(st) and _fov_fixed(st) and _level(st) and _screen_fixed(st)):
        return False
    turn = _orbit_turn(st)
    rise = float(st.cam[-1, 1] - st.cam[0, 1])
    if abs(turn) < 45.0 or rise < 0.15 * st.dist[0]:
        return False
    return "clockwise" if turn > 0 else "counter_clockwise"


def _check_pull_out_tilt_down(st):
    if not (_still_char(st) and _fov_fixed(st) and _level(st)):
        return False
    dy, dp = _deg(st.yaw[-1] - st.yaw[0]), _deg(st.pitch[-1] - st.pitch[0])
    return _ratio(st) >= 1.2 and dp <= -5.0 and abs(dy) <= ANGLE_TOL_DEG and _on_line(st)


def _walking_fixed(st):
    return walked(st) >= WALK_MIN_H and _local_fixed(st) and _fov_fixed(st) and _level(st)


def _check_follow(st):
    return _walking_fixed(st) and _near_azimuth(st, math.pi)


def _check_lead(st):
    return _walking_fixed(st) and _near_azimuth(st, 0.0)


def _check_track_alongside(st):
    if not _walking_fixed(st):
        return False
    if _near_azimuth(st, 0.5 * math.pi):
        return "right"
    return "left" if _near_azimuth(st, 1.5 * math.pi) else False


def _check_walk_past(st):
    if walked(st) < WALK_MIN_H or not (_cam_fixed(st) and _fov_fixed(st) and _level(st)):
        return False
    return bool(st.local[0, 2] > 0.0 and st.local[-1, 2] < 0.0)


_CHECKS = {
    "static": _check_static,
    "push_in": _check_push_in,
    "pull_out": _check_pull_out,
    "truck": _check_truck,
    "pan": _check_pan,
    "tilt": _check_tilt,
    "pedestal": _check_pedestal,
    "orbit": _check_orbit,
    "zoom_in": _check_zoom_in,
    "zoom_out": _check_zoom_out,
    "dolly_zoom": _check_dolly_zoom,
    "dutch": _check_dutch,
    "roll": _check_roll,
    "top_shot": _check_top_shot,
    "worms_eye": _check_worms_eye,
    "truck_push_in": _check_truck_push_in,
    "orbit_boom_up": _check_orbit_boom_up,
    "pull_out_tilt_down": _check_pull_out_tilt_down,
    "follow": _check_follow,
    "lead": _check_lead,
    "track_alongside": _check_track_alongside,
    "walk_past": _check_walk_past,
}
assert set(_CHECKS) == set(FILM_MOVEMENT_CLASSES)


def split_movement(movement: str) -> tuple[str, str | None]:
    """(class, direction) of a film movement name ("pan_left" -> ("pan", "left"), "orbit" ->
    ("orbit", None)); InputError for a name that is not a film movement or class."""
    if movement in _CHECKS:
        return movement, None
    for klass, dirs in FILM_DIRECTIONS.items():
        for d in dirs:
            if movement == f"{klass}_{d}":
                return klass, d
    raise InputError(f"movement {movement!r} is not a film movement ({', '.join(FILM_MOVEMENTS)})")


def check_move(
    local,
    lens=None,
    track=None,
    movement: str = "static",
    direction: str | None = None,
    amount: str | None = None,
    fps: float = 30.0,
) -> bool:
    """True when the sequence's geometry is the named move.

    Args:
        local: (F, 5); lens: (F, 2) or None (45 deg, no roll); track: (F, 4) or None.
        movement: a film class ("pan") or fine name ("pan_left"; its direction is then checked).
        direction: the direction to check (e.g. "left", "clockwise"); None: any.
        amount: an orbit's amount ("quarter", "half", "full"); None: any.
        fps: frame rate (the checks are frame-rate free; kept for a uniform signature).
    """
    klass, fine_dir = split_movement(movement)
    direction = direction if direction is not None else fine_dir
    result = _CHECKS[klass](shot_state(local, lens, track))
    if result is False or result is None:
        return False
    if isinstance(result, tuple):
        found_dir, found_amount = result
    else:
        found_dir, found_amount = (result if isinstance(result, str) else None), None
    if direction is not None and found_dir != direction:
        return False
    return amount is None or found_amount == amount


def detect_moves(local, lens=None, track=None, fps: float = 30.0) -> list[str]:
    """Every film move whose check passes, as fine names with their direction (and an orbit's
    amount as "orbit:quarter"), in :data:`FILM_MOVEMENT_CLASSES` order."""
    st = shot_state(local, lens, track)
    found = []
    for klass, fn in _CHECKS.items():
        result = fn(st)
        if result is False or result is None:
            continue
        if isinstance(result, tuple):
            found.append(f"{klass}:{result[1]}")
        elif isinstance(result, str) and klass in FILM_DIRECTIONS and klass != "orbit_boom_up":
            found.append(f"{klass}_{result}")
        else:
            found.append(klass)
    return found


def is_handheld(local, lens=None, track=None, fps: float = 30.0) -> bool:
    """True when the camera shakes: the median frame-to-frame change of the orientation's
    acceleration (second differences of yaw, pitch and roll, degrees) exceeds what a smooth
    move leaves (smooth moves are piecewise linear or eased: their second differences vanish
    except at a few kinks, which the median ignores)."""
    st = shot_state(local, lens, track)
    ang = np.stack([np.degrees(st.yaw), np.degrees(st.pitch), st.roll], axis=-1)
    acc = np.abs(np.diff(ang, 2, axis=0)).sum(-1) * (fps / 30.0) ** 2  # per (1/30 s)^2
    return float(np.median(acc)) > HANDHELD_ACCEL_DEG
