"""The film grammar: the moves that film crews name, with the lens, roll and a walking character.

Grammar ``"film"`` of :mod:`cinecam.data.synthetic.generator` (``"paper"`` is the paper's six
movements, unchanged). Every sequence draws a move uniformly over :data:`FILM_MOVEMENT_CLASSES`
(a directed class then draws its direction, 50/50), the appendix properties (angle, scale, view,
screen position, velocity) inside the ranges of :mod:`cinecam.data.synthetic.properties` where
they apply, and, with probability :data:`HANDHELD_PROBABILITY`, the handheld style layer of
:mod:`cinecam.data.synthetic.handheld`.

Output per sequence: ``local`` (F, 5) relative to the CURRENT head and heading, ``lens`` (F, 2)
(fov_deg vertical, roll_deg), ``track`` (F, 4) (head x, y, z in h in the first-frame character
frame, heading change in radians; zeros for a standing character), ``length`` and the meta
labels (``movement``, ``movement_class``, ``direction``, ``amount``, properties, ``at``,
``handheld``, ``character``, ``sentences``). The geometry of each move is listed in
docs/DATA.md ("Film grammar"); the camera's rotation convention is that of
:mod:`cinecam.data.synthetic.film_geometry` (CONTRACT42's roll convention).

Moves whose camera turns in the world (pan, tilt, truck with the orientation held, pedestal,
pull out and tilt down) are made by animating yaw / pitch and projecting the head with the
rotated camera, so the head moves in the frame; its screen position stays inside
|px|, |py| <= :data:`SCREEN_LIMIT`.

Walking: the character walks straight ahead at :data:`WALK_SPEED_H` = 1.4 m/s / 1.8 m = 0.78 h/s
(times a factor in [0.85, 1.15]) during the motion frames and then stands.

Determinism: chunk k of a seed draws from ``SeedSequence(seed, spawn_key=(k, 1))`` and always a
full chunk (as the paper grammar, on its own stream).
"""

from __future__ import annotations

import math

import numpy as np

from cinecam.data.synthetic import film_geometry as fg
from cinecam.data.synthetic import handheld as hh
from cinecam.data.synthetic import movements as mv
from cinecam.data.synthetic import properties as props
from cinecam.data.synthetic.captions import Picker, property_sentences, render
from cinecam.data.synthetic.film_templates import (
    AMOUNT_WORDS,
    FACE_TO_FEET_PHRASES,
    FEET_TO_FACE_PHRASES,
    FILM_MOVEMENT_PHRASES,
    HANDHELD_PHRASES,
    ORBIT_DIRECTION_WORDS,
)
from cinecam.geometry.conventions import DEFAULT_ASPECT, DEFAULT_FOV_DEG, TWO_PI

#: Evaluation classes of the film grammar; a class id is the index here.
FILM_MOVEMENT_CLASSES = (
    "static",
    "push_in",
    "pull_out",
    "truck",
    "pan",
    "tilt",
    "pedestal",
    "orbit",
    "zoom_in",
    "zoom_out",
    "dolly_zoom",
    "dutch",
    "roll",
    "top_shot",
    "worms_eye",
    "truck_push_in",
    "orbit_boom_up",
    "pull_out_tilt_down",
    "follow",
    "lead",
    "track_alongside",
    "walk_past",
)
#: class -> its directions (fine movement = class + "_" + direction, except orbits, whose
#: direction is a label and whose amount is quarter / half / full).
FILM_DIRECTIONS: dict[str, tuple[str, str]] = {
    "truck": ("left", "right"),
    "pan": ("left", "right"),
    "tilt": ("up", "down"),
    "pedestal": ("up", "down"),
    "orbit": ("clockwise", "counter_clockwise"),
    "dolly_zoom": ("in", "out"),
    "roll": ("left", "right"),
    "truck_push_in": ("left", "right"),
    "orbit_boom_up": ("clockwise", "counter_clockwise"),
    "track_alongside": ("left", "right"),
}
_FINE_BY_DIRECTION = {c for c in FILM_DIRECTIONS if c not in ("orbit", "orbit_boom_up")}
#: Fine movement names of the film grammar (``meta["movement"]``).
FILM_MOVEMENTS = tuple(
    f"{c}_{d}" if c in _FINE_BY_DIRECTION else c
    for c in FILM_MOVEMENT_CLASSES
    for d in (FILM_DIRECTIONS[c] if c in _FINE_BY_DIRECTION else (None,))
)
ORBIT_AMOUNTS: dict[str, float] = {"quarter": 0.5 * math.pi, "half": math.pi, "full": TWO_PI}
#: Relative spread of an orbit's turn around its nominal amount.
ORBIT_AMOUNT_SPREAD = 0.05
#: Walking speed (character heights per second): 1.4 m/s for a 1.8 m character.
WALK_SPEED_H = 1.4 / 1.8
HANDHELD_PROBABILITY = 0.2
SCREEN_LIMIT = fg.SCREEN_LIMIT
#: Head screen positions the generator keeps (inside SCREEN_LIMIT with room for the shake).
_SCREEN_KEEP = 3.5
#: The floor is 0.9 h below the head; a worm's-eye camera stays this far above it.
FLOOR_Y = -0.9
FLOOR_MARGIN = 0.05

_ALL = {k: "all" for k in ("angle", "scale_start", "scale_end", "view_start", "view_end")}
_ALL |= {"screen_x": "all", "screen_y": "all"}
_FIRST = {**_ALL, "angle": "first", "scale_start": "first", "scale_end": None}
_FIRST |= {"view_start": "first", "view_end": None, "screen_y": "first"}
_TURN = {**_ALL, "scale_end": None, "view_end": None, "screen_x": None, "screen_y": "first"}
#: class -> label -> frames it describes ("all", "first", "end"; None: not stated).
FILM_LABEL_FRAMES: dict[str, dict[str, str | None]] = {
    "static": _ALL,
    "push_in": {**_ALL, "scale_start": "first", "scale_end": "end"},
    "pull_out": {**_ALL, "scale_start": "first", "scale_end": "end"},
    "truck": {**_FIRST, "screen_x": None},
    "pan": _TURN,
    "tilt": _TURN,
    "pedestal": {**_FIRST, "view_start": "all", "view_end": "all", "screen_x": None},
    "orbit": {**_ALL, "view_start": "first", "view_end": "end"},
    "zoom_in": {**_ALL, "scale_start": "first", "scale_end": "end"},
    "zoom_out": {**_ALL, "scale_start": "first", "scale_end": "end"},
    "dolly_zoom": _ALL,
    "dutch": _ALL,
    "roll": _ALL,
    "top_shot": {**_ALL, "angle": None, "view_start": None, "view_end": None},
    "worms_eye": {**_ALL, "angle": None},
    "truck_push_in": {**_FIRST, "screen_y": "all", "scale_end": "end"},
    "orbit_boom_up": {**_FIRST, "screen_y": "all", "view_end": "end"},
    "pull_out_tilt_down": {**_TURN, "angle": "first", "scale_start": "first", "scale_end": "end"},
    "follow": _ALL,
    "lead": _ALL,
    "track_alongside": _ALL,
    "walk_past": {**_FIRST, "screen_y": "all"},
}
_STILL = ("static", "dutch", "top_shot", "worms_eye")
_WALKING = ("follow", "lead", "track_alongside", "walk_past")
_TAN_DEFAULT = math.tan(math.radians(DEFAULT_FOV_DEG) / 2.0)


def film_movement_class(name: str) -> int:
    """Film class id (index into :data:`FILM_MOVEMENT_CLASSES`) of a fine film movement name."""
    for i, c in enumerate(FILM_MOVEMENT_CLASSES):
        if name == c or (
            c in _FINE_BY_DIRECTION and name in {f"{c}_{d}" for d in FILM_DIRECTIONS[c]}
        ):
            return i
    raise ValueError(f"movement {name!r} is not a film movement")


def generate_film_chunk(chunk: int, seed: int, frames: int, chunk_size: int, base_frames: int):
    """One chunk of the film grammar.

    Returns:
        (local float32 (C, F, 5), lens float32 (C, F, 2), track float32 (C, F, 4),
        length int32 (C,), meta list of C dicts).
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(chunk, 1)))
    c = chunk_size
    fps = 30.0 * frames / base_frames
    nc = len(FILM_MOVEMENT_CLASSES)
    ci = {name: i for i, name in enumerate(FILM_MOVEMENT_CLASSES)}

    # 1. discrete draws, always the same amount per chunk
    cls = rng.integers(0, nc, c)
    second = rng.random(c) < 0.5  # the second direction of a directed class
    variant = rng.random(c) < 0.5  # truck: orbit-free panning variant; tilt: feet <-> face
    amount_i = rng.integers(0, len(ORBIT_AMOUNTS), c)
    angle = rng.integers(0, len(props.ANGLES), c)
    scale = rng.integers(0, len(props.SCALES), c)
    scale_b = rng.integers(0, len(props.SCALES) - 1, c)
    scale_b = scale_b + (scale_b >= scale)
    view = rng.integers(0, len(props.VIEWS), c)
    sx = rng.integers(0, len(props.SCREEN_X), c)
    sy = rng.integers(0, len(props.SCREEN_Y), c)
    vel = rng.integers(0, len(props.VELOCITIES), c)
    side = rng.random(c) < 0.5
    handheld = rng.random(c) < HANDHELD_PROBABILITY
    u = rng.uniform(0.0, 1.0, (c, 8))  # per-move continuous parameters in [0, 1)
    jit = rng.uniform(-1.0, 1.0, (c, 3))
    signal = hh.shake(rng, c, frames, fps)  # (C, F, 6)
    pick = Picker(rng)

    is_c = {name: cls == i for name, i in ci.items()}
    # constrained properties of some moves
    names = list(props.VIEWS)
    vidx = {n: i for i, n in enumerate(names)}
    view = np.where(is_c["follow"], vidx["back"], view)
    view = np.where(is_c["lead"], vidx["front"], view)
    view = np.where(is_c["track_alongside"], np.where(second, vidx["right"], vidx["left"]), view)
    view = np.where(
        is_c["walk_past"], np.where(side, vidx["right_front"], vidx["left_front"]), view
    )
    feet = is_c["tilt"] & variant
    eye = list(props.ANGLES).index("eye_level")
    # eye level: from a steep angle the push in would end nearly above the head, where an
    # upright camera cannot keep an off-centre framing
    angle = np.where(feet | is_c["walk_past"] | is_c["truck_push_in"], eye, angle)
    scales = list(props.SCALES)
    s_med, s_long = scales.index("medium"), scales.index("long")
    scale = np.where(is_c["walk_past"], np.where(side, s_med, s_long), scale)
    scale = np.where(feet, s_long, scale)  # from a full shot the feet and the face are 1 tilt apart
    # moves that travel far keep a closer start; top shots and worm's eyes are not too close
    scale = np.where(is_c["pull_out_tilt_down"], np.minimum(scale, s_med), scale)
    scale = np.where(is_c["top_shot"], np.clip(scale, s_med, len(scales) - 1), scale)
    scale = np.where(is_c["truck"] | is_c["truck_push_in"], np.minimum(scale, s_long), scale)
    s_mcu = scales.index("medium_close_up")  # a truck and push in ends 0.1 h away or more
    scale = np.where(is_c["truck_push_in"], np.maximum(scale, s_mcu), scale)
    lo_s, hi_s = np.minimum(scale, scale_b), np.maximum(scale, scale_b)
    scale0 = np.where(is_c["push_in"], hi_s, np.where(is_c["pull_out"], lo_s, scale))
    scale1 = np.where(is_c["push_in"], lo_s, np.where(is_c["pull_out"], hi_s, scale0))
    sx = np.where(feet, list(props.SCREEN_X).index("center"), sx)

    phi = props.draw_uniform(rng, props.range_table(props.ANGLES)[angle])
    d0 = props.draw_uniform(rng, props.range_table(props.SCALES)[scale0])
    d1 = props.draw_uniform(rng, props.range_table(props.SCALES)[scale1])
    # a push in / pull out changes the distance by at least 20% (adjacent scales can be closer)
    d1 = np.where(is_c["push_in"], np.minimum(d1, 0.8 * d0), d1)
    d1 = np.where(is_c["pull_out"], np.minimum(np.maximum(d1, 1.25 * d0), 3.99), d1)
    nominal = np.array(list(props.VIEWS.values()))[view]
    theta0 = np.mod(nominal + jit[:, 0] * props.VIEW_JITTER * (1 - props.DRAW_INSET), TWO_PI)
    px0 = props.draw_uniform(rng, props.range_table(props.SCREEN_X)[sx])
    py0 = props.draw_uniform(rng, props.range_table(props.SCREEN_Y)[sy])
    vel_lo = np.array([lo for lo, _ in props.VELOCITIES.values()])[vel]
    vel_hi = np.array([hi for _, hi in props.VELOCITIES.values()])[vel]
    motion_300 = rng.integers(vel_lo, vel_hi + 1)

    # top shot / worm's eye positions
    phi = np.where(is_c["top_shot"], 0.06 * math.pi * u[:, 7], phi)
    worm_phi = (0.82 + 0.12 * u[:, 7]) * math.pi
    phi = np.where(is_c["worms_eye"], worm_phi, phi)
    worm_dmax = (-FLOOR_Y - FLOOR_MARGIN) / np.abs(np.cos(worm_phi))
    d0 = np.where(is_c["worms_eye"], 0.45 + (worm_dmax - 0.45) * u[:, 6], d0)
    top = is_c["top_shot"] | is_c["worms_eye"]
    # straight above, an upright camera can put the head only on the vertical centre line and
    # not above the centre (it would have to pitch past -90 degrees)
    px0 = np.where(top, 0.0, px0)  # (from below likewise, on the centre line)
    py0 = np.where(is_c["top_shot"], 0.3 * np.abs(jit[:, 2]), np.where(top, 0.3 * jit[:, 2], py0))

    # walking moves: duration from the normal / slow ranges, no velocity label
    walk_len = rng.integers(160, 301, c)
    walk_speed = WALK_SPEED_H * (0.85 + 0.3 * u[:, 5])
    z_start = d0 * np.sin(phi) * np.cos(theta0)
    past = z_start + (0.6 + 0.6 * u[:, 4]) * d0  # walk_past: the walk that passes the camera
    past_len = np.clip(np.rint(past / walk_speed * 30.0), 60, 300).astype(np.int64)
    walking = np.isin(cls, [ci[m] for m in _WALKING])
    motion_300 = np.where(walking, walk_len, motion_300)
    motion_300 = np.where(is_c["walk_past"], past_len, motion_300)
    still = np.isin(cls, [ci[m] for m in _STILL])
    motion_300 = np.where(still, base_frames, motion_300)
    length = np.where(still, frames, np.maximum(np.rint(motion_300 * frames / base_frames), 2))
    length = length.astype(np.int32)
    s = mv.motion_progress(length, frames)  # (C, F)

    # 2. geometry, per class
    local = np.empty((c, frames, 5))
    lens = np.empty((c, frames, 2))
    lens[..., 0] = DEFAULT_FOV_DEG
    lens[..., 1] = 0.0
    track = np.zeros((c, frames, 4))
    amount = np.array(list(ORBIT_AMOUNTS), dtype=object)[amount_i]
    direction = np.full(c, None, dtype=object)
    for name, dirs in FILM_DIRECTIONS.items():
        sel = is_c[name]
        direction[sel] = np.where(second[sel], dirs[1], dirs[0])
    extra = np.zeros(c, bool)  # tilt: feet <-> face sentence applies
    a = (d0, phi, theta0, px0, py0)

    def put(name, fn):
        sel = is_c[name]
        if sel.any():
            fn(sel)

    def still_move(sel):
        local[sel] = mv.static_motion(*(x[sel] for x in a), s[sel])

    for name in _STILL:
        put(name, still_move)

    def dutch(sel):
        sign = np.where(second[sel], 1.0, -1.0)
        lens[sel, :, 1] = (sign * (10.0 + 20.0 * u[sel, 0]))[:, None]

    put("dutch", dutch)

    def dolly(sel):
        local[sel] = mv.dolly_motion(d0[sel], d1[sel], *(x[sel] for x in a[1:]), s[sel])

    put("push_in", dolly)
    put("pull_out", dolly)

    def orbit(sel):
        sign = np.where(direction[sel] == "clockwise", 1.0, -1.0)
        nominal = np.array([ORBIT_AMOUNTS[k] for k in amount[sel]])
        turn = sign * nominal * (1.0 + ORBIT_AMOUNT_SPREAD * jit[sel, 1])
        local[sel] = mv.orbit_motion(
            d0[sel], phi[sel], theta0[sel], turn, px0[sel], py0[sel], s[sel]
        )

    put("orbit", orbit)

    def zoom(sel, tighter: bool):
        f0 = 35.0 + 25.0 * u[sel, 0]
        ratio = 0.3 + 0.3 * u[sel, 1]  # tan(f1/2) / tan(f0/2)
        if not tighter:
            f0 = 15.0 + 15.0 * u[sel, 0]
            ratio = 1.0 / ratio
        t0 = np.tan(np.radians(f0) / 2)
        t1 = t0 * ratio
        inv = (1.0 - s[sel]) / t0[:, None] + s[sel] / t1[:, None]  # focal length linear
        lens[sel, :, 0] = np.degrees(2.0 * np.arctan(1.0 / inv))
        local[sel] = mv.static_motion(*(x[sel] for x in a), s[sel])

    put("zoom_in", lambda sel: zoom(sel, True))
    put("zoom_out", lambda sel: zoom(sel, False))

    def dolly_zoom(sel):
        inward = direction[sel] == "in"
        ratio = np.where(inward, 0.45 + 0.25 * u[sel, 0], 1.0 / (0.45 + 0.25 * u[sel, 0]))
        dd0 = np.where(inward, np.maximum(d0[sel], 0.3), np.minimum(d0[sel], 1.75))
        dd1 = dd0 * ratio
        f0 = np.where(inward, 25.0 + 15.0 * u[sel, 1], 50.0 + 20.0 * u[sel, 1])
        k = dd0 * np.tan(np.radians(f0) / 2)
        dist = (1.0 - s[sel]) * dd0[:, None] + s[sel] * dd1[:, None]
        lens[sel, :, 0] = np.degrees(2.0 * np.arctan(k[:, None] / dist))
        local[sel] = mv.dolly_motion(dd0, dd1, phi[sel], theta0[sel], px0[sel], py0[sel], s[sel])
        d0[sel] = dd0

    put("dolly_zoom", dolly_zoom)

    def roll(sel):
        sign = np.where(direction[sel] == "left", 1.0, -1.0)
        r0 = 10.0 * jit[sel, 1]
        r1 = r0 + sign * (20.0 + 25.0 * u[sel, 0])
        lens[sel, :, 1] = (1.0 - s[sel]) * r0[:, None] + s[sel] * r1[:, None]
        local[sel] = mv.static_motion(*(x[sel] for x in a), s[sel])

    put("roll", roll)

    # moves that turn the camera in the world or hold its orientation: shot-frame geometry
    head0 = np.zeros(3)

    def start_camera(sel):
        xyz = fg_xyz(d0[sel], phi[sel], theta0[sel])
        cam = np.stack([-xyz[:, 0], xyz[:, 1], xyz[:, 2]], axis=-1)  # shot frame
        yaw, pitch = fg.solve_yaw_pitch(
            cam, head0, px0[sel], py0[sel], DEFAULT_FOV_DEG, 0.0, fallback_yaw=0.0
        )
        return cam, yaw, pitch

    def finish(sel, cam, yaw, pitch):
        """Local frames of cameras (n, F, 3) turned by (n, F) yaw / pitch (head at rest)."""
        R = fg.rotation(yaw, pitch, 0.0)
        px, py, _ = fg.project(np.broadcast_to(head0, cam.shape), cam, R, DEFAULT_FOV_DEG)
        out = np.empty(cam.shape[:2] + (5,))
        out[..., :3] = fg.local_from_shot(cam, np.zeros(cam.shape[:2] + (4,)))
        out[..., 3], out[..., 4] = px, py
        local[sel] = out

    def lerp(v0, v1, sel):
        return (1.0 - s[sel]) * v0[:, None] + s[sel] * v1[:, None]

    def pan(sel):
        cam, yaw0, pitch0 = start_camera(sel)
        sign = np.where(direction[sel] == "left", 1.0, -1.0)  # yaw > 0 turns left
        alpha0 = np.arctan(px0[sel] * fg.tan_halves(DEFAULT_FOV_DEG)[0])  # head right of axis
        want = np.radians(15.0 + 25.0 * u[sel, 0])
        room = np.arctan(_SCREEN_KEEP * 0.8 * fg.tan_halves(DEFAULT_FOV_DEG)[0]) - sign * alpha0
        turn = sign * np.minimum(want, room)
        n = cam.shape[0]
        camf = np.broadcast_to(cam[:, None], (n, frames, 3))
        finish(sel, camf, lerp(yaw0, yaw0 + turn, sel), np.repeat(pitch0[:, None], frames, 1))

    put("pan", pan)

    def tilt(sel):
        cam, yaw0, pitch0 = start_camera(sel)
        n = cam.shape[0]
        up = direction[sel] == "up"
        sign = np.where(up, 1.0, -1.0)
        turn = np.radians(10.0 + 15.0 * u[sel, 0])
        tv = fg.tan_halves(DEFAULT_FOV_DEG)[1]
        # generic: the head moves by the tilt, kept inside the screen (|offset| <= lim)
        beta0 = pitch0 - np.arctan(py0[sel] * tv)  # elevation of the head seen from the camera
        lim = np.arctan(_SCREEN_KEEP * 0.8 * tv)
        p_end = np.clip(pitch0 + sign * turn, beta0 - lim, beta0 + lim)
        # feet <-> face: one end frames the feet (0.9 h below the head) at mid-frame
        fsel = feet[sel]
        feet_pos = cam.copy()
        feet_pos[:] = (0.0, FLOOR_Y, 0.0)
        _, p_feet = fg.solve_yaw_pitch(cam, feet_pos, 0.0, 0.0, DEFAULT_FOV_DEG, 0.0)
        p_face = pitch0
        a0 = np.where(fsel, np.where(up, p_feet, p_face), pitch0)
        a1 = np.where(fsel, np.where(up, p_face, p_feet), p_end)
        camf = np.broadcast_to(cam[:, None], (n, frames, 3))
        finish(sel, camf, np.repeat(yaw0[:, None], frames, 1), lerp(a0, a1, sel))
        # the sentence "from his feet to his face" needs the head outside the frame at one end
        ends = local[sel][:, [0, -1], 4]
        extra[np.flatnonzero(sel)] = fsel & (ends.min(axis=1) < -1.05)

    put("tilt", tilt)

    def truck(sel, push: bool):
        cam, yaw0, pitch0 = start_camera(sel)
        n = cam.shape[0]
        right = np.stack([np.cos(yaw0), np.zeros(n), -np.sin(yaw0)], axis=-1)  # camera +X
        sign = np.where(direction[sel] == "right", 1.0, -1.0)
        R0 = fg.rotation(yaw0, pitch0, 0.0)
        pc = np.einsum("nji,nj->ni", R0, head0 - cam)
        depth = -pc[:, 2]
        th = fg.tan_halves(DEFAULT_FOV_DEG)[0]
        held = variant[sel] & (not push)
        # held orientation: the head slides across by `slide` screen units (truck right: left)
        slide = np.minimum(0.8 + 0.8 * u[sel, 0], _SCREEN_KEEP - sign * (-px0[sel]))
        delta_held = slide * th * depth
        horiz = np.hypot(cam[:, 0], cam[:, 2])
        spread = (0.2 + 0.15 * u[sel, 0]) if push else (0.4 + 0.4 * u[sel, 0])
        delta_pan = spread * np.maximum(horiz, 0.15)
        cap = np.sqrt(np.maximum(3.9**2 - d0[sel] ** 2, 0.01))
        delta = np.where(held, delta_held, np.minimum(delta_pan, cap))
        path = cam[:, None] + (s[sel] * (sign * delta)[:, None])[..., None] * right[:, None]
        if push:
            toward = -np.stack([cam[:, 0], np.zeros(n), cam[:, 2]], axis=-1)
            path = path + (s[sel] * (0.55 + 0.2 * u[sel, 1])[:, None])[..., None] * toward[:, None]
        out = np.empty((n, frames, 5))
        out[..., :3] = fg.local_from_shot(path, np.zeros((n, frames, 4)))
        out[..., 3] = px0[sel][:, None]
        out[..., 4] = py0[sel][:, None]
        local[sel] = out
        hsel = np.flatnonzero(sel)[held]
        if hsel.size:
            hpath = path[held]
            R = np.broadcast_to(R0[held][:, None], hpath.shape[:2] + (3, 3))
            px, py, _ = fg.project(np.broadcast_to(head0, hpath.shape), hpath, R, DEFAULT_FOV_DEG)
            local[hsel, :, 3], local[hsel, :, 4] = px, py
        is_held[np.flatnonzero(sel)] = held

    is_held = np.zeros(c, bool)
    put("truck", lambda sel: truck(sel, False))
    put("truck_push_in", lambda sel: truck(sel, True))

    def pedestal(sel):
        cam, yaw0, pitch0 = start_camera(sel)
        sign = np.where(direction[sel] == "up", 1.0, -1.0)
        rise = sign * (0.3 + 0.4 * u[sel, 0]) * d0[sel]
        R0 = fg.rotation(yaw0, pitch0, 0.0)
        for _ in range(4):  # halve the rise until the head stays on the kept screen
            end = cam + rise[:, None] * np.array([0.0, 1.0, 0.0])
            px, py, depth = fg.project(np.broadcast_to(head0, end.shape), end, R0, DEFAULT_FOV_DEG)
            bad = (np.abs(py) > _SCREEN_KEEP) | (depth < 0.05)
            rise = np.where(bad, rise / 2, rise)
        path = cam[:, None] + (s[sel] * rise[:, None])[..., None] * np.array([0.0, 1.0, 0.0])
        finish(
            sel, path, np.repeat(yaw0[:, None], frames, 1), np.repeat(pitch0[:, None], frames, 1)
        )

    put("pedestal", pedestal)

    def orbit_boom(sel):
        sign = np.where(direction[sel] == "clockwise", 1.0, -1.0)
        turn = sign * (0.4 + 0.4 * u[sel, 0]) * math.pi
        r = d0[sel] * np.sin(phi[sel])
        y0 = d0[sel] * np.cos(phi[sel])
        top_y = r / math.tan(mv.BOOM_PHI_LIMITS[0])
        rise = np.minimum((0.3 + 0.4 * u[sel, 1]) * d0[sel], 0.99 * (top_y - y0))
        theta = theta0[sel][:, None] + s[sel] * turn[:, None]
        out = np.empty((len(r), frames, 5))
        out[..., 0] = r[:, None] * np.sin(theta)
        out[..., 1] = y0[:, None] + s[sel] * rise[:, None]
        out[..., 2] = r[:, None] * np.cos(theta)
        out[..., 3] = px0[sel][:, None]
        out[..., 4] = py0[sel][:, None]
        local[sel] = out

    put("orbit_boom_up", orbit_boom)

    def pull_tilt(sel):
        cam, yaw0, pitch0 = start_camera(sel)
        k = 1.0 + (0.4 + 0.6 * u[sel, 0])[:, None] * s[sel]  # distance factor
        path = cam[:, None] * k[..., None]
        tv = fg.tan_halves(DEFAULT_FOV_DEG)[1]
        beta0 = pitch0 - np.arctan(py0[sel] * tv)  # elevation of the head
        lim = np.arctan(_SCREEN_KEEP * 0.8 * tv)
        down = np.minimum(np.radians(8.0 + 12.0 * u[sel, 1]), lim - (beta0 - pitch0))
        finish(sel, path, np.repeat(yaw0[:, None], frames, 1), lerp(pitch0, pitch0 - down, sel))

    put("pull_out_tilt_down", pull_tilt)

    def walk(sel):
        dist = walk_speed[sel][:, None] * (s[sel] * (length[sel] - 1)[:, None]) / fps
        track[sel, :, 2] = dist
        local[sel] = mv.static_motion(*(x[sel] for x in a), s[sel])

    for name in ("follow", "lead", "track_alongside"):
        put(name, walk)

    def walk_past(sel):
        dist = walk_speed[sel][:, None] * (s[sel] * (length[sel] - 1)[:, None]) / fps
        track[sel, :, 2] = dist
        base = mv.static_motion(*(x[sel] for x in a), s[sel])
        base[..., 2] -= dist  # the camera stays put: local z falls as the head walks on
        local[sel] = base

    put("walk_past", walk_past)

    # 3. labels from the clean geometry, then the handheld layer
    d_eff = np.linalg.norm(local[..., :3], axis=-1) * np.tan(np.radians(lens[..., 0]) / 2)
    d_eff = d_eff / _TAN_DEFAULT
    end = np.clip(length - 1, 0, frames - 1)
    rows = np.arange(c)
    d_first, d_end = d_eff[:, 0], d_eff[rows, end]
    phi_first = np.arccos(np.clip(local[:, 0, 1] / np.linalg.norm(local[:, 0, :3], axis=-1), -1, 1))
    theta_first = np.mod(np.arctan2(local[:, 0, 0], local[:, 0, 2]), TWO_PI)
    theta_end = np.mod(np.arctan2(local[rows, end, 0], local[rows, end, 2]), TWO_PI)
    lab_angle = props.classify_angle(phi_first)
    lab_s0, lab_s1 = props.classify_scale(d_first), props.classify_scale(d_end)
    lab_v0, lab_v1 = props.classify_view(theta_first), props.classify_view(theta_end)
    lab_sx = props.classify_screen_x(local[:, 0, 3])
    lab_sy = props.classify_screen_y(local[:, 0, 4])
    if handheld.any():
        hl, hn = local[handheld], lens[handheld]
        hh.apply_shake(
            hl, hn, signal[handheld], DEFAULT_ASPECT, np.linalg.norm(hl[..., :3], axis=-1)
        )
        local[handheld], lens[handheld] = hl, hn
        length[handheld] = frames  # a handheld camera never settles

    vel_names = list(props.VELOCITIES)
    meta = []
    for i in range(c):
        klass = FILM_MOVEMENT_CLASSES[cls[i]]
        at = dict(FILM_LABEL_FRAMES[klass])
        fine = f"{klass}_{direction[i]}" if klass in _FINE_BY_DIRECTION else klass
        if klass == "truck" and not is_held[i]:
            at["screen_x"] = "all"
        moving_cam = not (klass in _STILL or klass in _WALKING)
        labels = {
            "movement": fine,
            "movement_class": int(cls[i]),
            "direction": direction[i],
            "amount": amount[i] if klass == "orbit" else None,
            "angle": lab_angle[i],
            "scale_start": lab_s0[i],
            "scale_end": lab_s1[i] if at["scale_end"] and lab_s1[i] != lab_s0[i] else None,
            "view_start": lab_v0[i],
            "view_end": lab_v1[i] if at["view_end"] == "end" else None,
            "screen_x": lab_sx[i],
            "screen_y": lab_sy[i],
            "velocity": vel_names[vel[i]] if moving_cam else None,
            "seconds": round(float(motion_300[i]) / 30.0, 3),
            "at": at,
            "handheld": bool(handheld[i]),
            "character": "walking" if klass in _WALKING else "standing",
            "feet_to_face": bool(extra[i]),
        }
        sentences = _film_sentences(labels, pick)
        labels["sentences"] = [t for t, _ in sentences]
        labels["sentence_properties"] = [p for _, p in sentences]
        meta.append(labels)
    return (
        local.astype(np.float32),
        lens.astype(np.float32),
        track.astype(np.float32),
        length,
        meta,
    )


def fg_xyz(d, phi, theta) -> np.ndarray:
    """(N, 3) local positions from spherical (d, phi, theta) (the paper's formula)."""
    from cinecam.geometry.conventions import spherical_to_cartesian

    return spherical_to_cartesian(d, phi, theta)


def _film_sentences(labels: dict, pick: Picker) -> list[tuple[str, str]]:
    """(sentence, property) pairs of a film sequence: the move (with direction and amount),
    the handheld style, then the properties (as the paper's sentences)."""
    m = labels["movement"]
    if labels["feet_to_face"] and pick.chance(0.6):
        table = FEET_TO_FACE_PHRASES if m == "tilt_up" else FACE_TO_FEET_PHRASES
        move = render(pick.choice(table), pick)
    else:
        slots = {}
        if labels["direction"] in ORBIT_DIRECTION_WORDS:
            slots["dir"] = ORBIT_DIRECTION_WORDS[labels["direction"]]
        if labels["amount"] is not None:
            slots["amt"] = AMOUNT_WORDS[labels["amount"]]
        move = render(pick.choice(FILM_MOVEMENT_PHRASES[m]), pick, **slots)
    out = [(move, "movement")]
    if labels["handheld"]:
        out.append((render(pick.choice(HANDHELD_PHRASES), pick), "handheld"))
    out += [(t, p) for p, t in property_sentences(labels, pick)]
    return out
