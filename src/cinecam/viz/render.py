"""A tiny software renderer: a stand-in character seen through a camera, drawn with Pillow.

CONVENTIONS (see :mod:`cinecam.geometry.conventions`)
-----------------------------------------------------
- Cameras are ``R_world_from_camera`` matrices in glTF axes (+X right, +Y up, looking down -Z)
  with a VERTICAL field of view; world is right-handed, +Y up, metres; the ground is y = 0.
- Normalised screen (px, py) in [-1, 1] maps to pixels ``u = (px + 1) / 2 * W``,
  ``v = (py + 1) / 2 * H`` (py grows downwards, as image rows do).
- The character is built in its local frame (x = its right, y = up, z = its forward, units of
  character height h, origin at the head centre) and placed with
  :func:`cinecam.geometry.character.character_axes`, exactly as the trajectory's cameras are.

The scene is a sky, a ground plane with a 1 m grid, the character (a torso box whose front face
is lighter, a legs box, a head sphere with a nose and two eyes, so the facing reads at a glance)
and optional overlays (polylines: a camera path, a frustum). Polygons are clipped against the
near plane in camera space and painted back to front; spheres are drawn as discs at their
projected centre (from :func:`cinecam.geometry.camera.project`), so the head lands exactly at the
screen position the trajectory asks for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from PIL import Image, ImageDraw

from cinecam.errors import InputError
from cinecam.geometry.camera import camera_from_world_points, project_with_depth, solve_orientation
from cinecam.geometry.character import HEAD_HEIGHT_RATIO, WorldPoses, character_axes
from cinecam.geometry.conventions import SENSOR_HEIGHT_MM, focal_length_mm, tan_half_fovs
from cinecam.geometry.rotations import yaw_pitch_to_matrix

#: Near clipping distance in metres.
NEAR_M = 0.01
#: Colours (RGB). HEAD_COLOR is used by nothing else, so tests can find the head by colour.
SKY_TOP = (150, 186, 226)
SKY_BOTTOM = (222, 233, 244)
GROUND_COLOR = (196, 190, 176)
GRID_COLOR = (160, 154, 140)
HEAD_COLOR = (236, 188, 150)
NOSE_COLOR = (200, 70, 60)
EYE_COLOR = (30, 30, 40)
TORSO_COLOR = (60, 96, 160)
TORSO_FRONT_COLOR = (110, 150, 215)
LEGS_COLOR = (70, 70, 84)
TARGET_COLOR = (255, 255, 255)
THIRDS_COLOR = (255, 255, 255)
HORIZON_COLOR = (250, 220, 60)
#: How far :func:`framing_view` puts a camera: the framed bounding sphere's radius over the sine
#: of the half field of view, times this (1: the sphere touches the view's edges).
FRAMING_MARGIN = 1.25


@dataclass(frozen=True)
class CharacterModel:
    """Sizes of the stand-in character, in character heights (local frame, head centre origin).

    Attributes:
        head_radius: radius of the head sphere.
        nose_radius, eye_radius: radii of the facing markers on the head.
        torso: (width, depth) of the torso box; it spans ``torso_y`` (top, bottom) in y.
        legs: (width, depth) of the legs box, from the torso's bottom to the feet.
    """

    head_radius: float = 0.065
    nose_radius: float = 0.014
    eye_radius: float = 0.009
    torso: tuple[float, float] = (0.24, 0.12)
    torso_y: tuple[float, float] = (-0.11, -0.45)
    legs: tuple[float, float] = (0.2, 0.1)


@dataclass(frozen=True)
class ViewCamera:
    """One camera to render through.

    Attributes:
        position: (3,) metres.
        rotation: (3, 3) R_world_from_camera, glTF axes.
        fov_deg: vertical field of view in degrees.
        aspect: width / height of the image plane.
    """

    position: np.ndarray
    rotation: np.ndarray
    fov_deg: float
    aspect: float


@dataclass(frozen=True)
class Polyline:
    """A 3D overlay: (K, 3) world points joined in order, an RGB colour and a width in pixels."""

    points: np.ndarray
    color: tuple[int, int, int]
    width: int = 2


@dataclass(frozen=True)
class CharacterPose:
    """Where the character stands: head centre (3,) metres, heading radians, height metres."""

    head: np.ndarray
    heading: float
    height: float
    model: CharacterModel = field(default_factory=CharacterModel)


def frame_camera(poses: WorldPoses, i: int) -> ViewCamera:
    """The :class:`ViewCamera` of frame ``i`` of world poses."""
    return ViewCamera(poses.position[i], poses.rotation[i], float(poses.fov_deg[i]), poses.aspect)


def lens_text(fov_deg: float, roll_deg: float, sensor_height_mm: float = SENSOR_HEIGHT_MM) -> str:
    """The lens readout of one frame, e.g. ``"fov 45.0° (29.0 mm on 24 mm) roll +0.0°"``: the
    vertical field of view in degrees, the focal length giving it on a sensor
    ``sensor_height_mm`` high (the vertical aperture the USD and Blender exports use), and the
    roll in degrees (sign of :mod:`cinecam.geometry.conventions`)."""
    focal = float(focal_length_mm(float(fov_deg), sensor_height_mm))
    return f"fov {float(fov_deg):.1f}° ({focal:.1f} mm on {sensor_height_mm:g} mm) roll {float(roll_deg):+.1f}°"


def horizon_points(cam: ViewCamera) -> np.ndarray | None:
    """Where the horizon (the vanishing line of horizontal directions) crosses the view's
    left and right edges: (2, 2) normalised screen (px, py), py down, or None when the camera
    looks straight up or down (no horizon across the frame's sides).

    A camera ray through (px, py) is ``R @ (px th, -py tv, -1)``; it is horizontal where its
    world y is 0. With roll > 0 the horizon falls to the right (py grows with px).
    """
    th, tv = tan_half_fovs(cam.fov_deg, cam.aspect)
    r = cam.rotation[1]  # world y of the camera axes
    if abs(r[1]) * tv < 1e-9:
        return None
    px = np.array([-1.0, 1.0])
    py = (r[0] * px * th - r[2]) / (r[1] * tv)
    return np.stack([px, py], -1)


def framing_view(
    points,
    fov_rad: float,
    aspect: float,
    direction=(0.55, 0.6, 0.6),
    covered: float = 0.0,
    margin: float = FRAMING_MARGIN,
):
    """(position (3,), look_at (3,)) of a roll-free browser camera that sees every point.

    It looks at the centre of the points' bounding box from ``direction`` (horizontal part
    non-zero; a unit vector is taken of it), far enough that the box's bounding sphere fits the
    narrower of the vertical field of view ``fov_rad`` and the horizontal one of the part of the
    view left uncovered, ``margin`` times its radius from the edges' planes (1: touching). ``covered`` in [0, 0.6] is the fraction of
    the view's width at its right that the control panel covers: the sphere is centred in the
    rest (camera and target move right together, the view direction stays).
    """
    pts = np.asarray(points, np.float64).reshape(-1, 3)
    lo, hi = pts.min(0), pts.max(0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.5)
    covered = min(max(float(covered), 0.0), 0.6)
    tan_v = math.tan(float(fov_rad) / 2)
    tan_h = tan_v * float(aspect)  # the whole view's half width at unit depth
    half = min(math.atan(tan_v), math.atan(tan_h * (1.0 - covered)))
    d = np.asarray(direction, np.float64)
    d = d / np.linalg.norm(d)
    dist = float(margin) * radius / math.sin(half)
    right = np.cross(-d, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    shift = covered * dist * tan_h * right  # the uncovered part's centre at the sphere's
    return centre + dist * d + shift, centre + shift


def look_at_camera(position, target, fov_deg: float, aspect: float) -> ViewCamera:
    """A roll-free camera at ``position`` (3,) looking at ``target`` (3,) (target at screen 0, 0)."""
    position = np.asarray(position, np.float64)
    target = np.asarray(target, np.float64)
    yaw, pitch = solve_orientation(position[None], target[None], np.zeros((1, 2)), fov_deg, aspect)
    return ViewCamera(position, yaw_pitch_to_matrix(yaw, pitch)[0], fov_deg, aspect)


def frustum_lines(cam: ViewCamera, depth: float) -> list[np.ndarray]:
    """Wireframe of a camera frustum ``depth`` metres deep: apex-to-corner edges and the far
    rectangle, plus a small "up" tick on the top edge; a list of (K, 3) world polylines."""
    th, tv = tan_half_fovs(cam.fov_deg, cam.aspect)
    corners_c = (
        np.array([[-th, tv, -1.0], [th, tv, -1.0], [th, -tv, -1.0], [-th, -tv, -1.0]]) * depth
    )  # (4, 3) camera axes: top-left, top-right, bottom-right, bottom-left
    tick_c = np.array([[-0.3 * th, tv, -1.0], [0.0, 1.5 * tv, -1.0], [0.3 * th, tv, -1.0]]) * depth
    to_world = lambda pc: pc @ cam.rotation.T + cam.position  # noqa: E731  (K, 3)
    corners = to_world(corners_c)
    lines = [np.stack([cam.position, c]) for c in corners]
    lines.append(np.concatenate([corners, corners[:1]]))
    lines.append(to_world(tick_c))
    return lines


def character_polygons(
    pose: CharacterPose,
) -> list[tuple[np.ndarray, tuple[int, int, int], np.ndarray]]:
    """World faces of the character's boxes: a list of ((4, 3) quad, colour, (3,) box centre)."""
    m = pose.model
    right, up, forward = (a[0] for a in character_axes(np.array([pose.heading])))
    h = float(pose.height)
    feet_y = -HEAD_HEIGHT_RATIO  # local y of the feet (head centre at 0.9 h above them)
    boxes = [
        (m.torso, m.torso_y, TORSO_COLOR, TORSO_FRONT_COLOR),
        (m.legs, (m.torso_y[1], feet_y), LEGS_COLOR, LEGS_COLOR),
    ]
    out = []
    for (w, dpt), (top, bottom), color, front_color in boxes:
        xs, zs = (-w / 2, w / 2), (-dpt / 2, dpt / 2)
        # local corners indexed [ix, iy, iz] -> world
        corner = {
            (ix, iy, iz): pose.head
            + h * (xs[ix] * right + (top, bottom)[iy] * up + zs[iz] * forward)
            for ix in (0, 1)
            for iy in (0, 1)
            for iz in (0, 1)
        }
        faces = [
            ([(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)], front_color),  # front (+z)
            ([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], color),  # back
            ([(1, 0, 0), (1, 0, 1), (1, 1, 1), (1, 1, 0)], color),  # right (+x)
            ([(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)], color),  # left
            ([(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)], color),  # top
            ([(0, 1, 0), (1, 1, 0), (1, 1, 1), (0, 1, 1)], color),  # bottom
        ]
        box_centre = pose.head + h * ((top + bottom) / 2 * up)
        for keys, c in faces:
            out.append((np.stack([corner[k] for k in keys]), c, box_centre))
    return out


def character_spheres(pose: CharacterPose) -> list[tuple[np.ndarray, float, tuple[int, int, int]]]:
    """World spheres of the head and its facing markers: ((3,) centre, radius m, colour)."""
    m = pose.model
    right, up, forward = (a[0] for a in character_axes(np.array([pose.heading])))
    h = float(pose.height)

    def at(x, y, z):
        return pose.head + h * (x * right + y * up + z * forward)

    r = m.head_radius
    return [
        (pose.head.copy(), h * r, HEAD_COLOR),
        (at(0.0, -0.15 * r, 0.95 * r), h * m.nose_radius, NOSE_COLOR),
        (at(0.38 * r, 0.25 * r, 0.85 * r), h * m.eye_radius, EYE_COLOR),
        (at(-0.38 * r, 0.25 * r, 0.85 * r), h * m.eye_radius, EYE_COLOR),
    ]


def _clip_polygon(pc: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman clip of a camera-space polygon (K, 3) to depth -z >= NEAR_M."""
    out = []
    k = len(pc)
    for i in range(k):
        a, b = pc[i], pc[(i + 1) % k]
        da, db = -a[2] - NEAR_M, -b[2] - NEAR_M
        if da >= 0:
            out.append(a)
        if (da >= 0) != (db >= 0):
            out.append(a + (b - a) * (da / (da - db)))
    return np.array(out).reshape(-1, 3)


class _Canvas:
    """Pixel mapping of one camera onto a W x H image."""

    def __init__(self, cam: ViewCamera, size: tuple[int, int]):
        self.cam = cam
        self.w, self.h = size
        self.th, self.tv = tan_half_fovs(cam.fov_deg, cam.aspect)

    def to_camera(self, pts: np.ndarray) -> np.ndarray:
        """World (K, 3) -> camera axes (K, 3)."""
        k = len(pts)
        return camera_from_world_points(
            pts, np.repeat(self.cam.position[None], k, 0), np.repeat(self.cam.rotation[None], k, 0)
        )

    def pixels(self, pc: np.ndarray) -> list[tuple[float, float]]:
        """Camera-space points in front of the near plane (K, 3) -> pixel (u, v) pairs."""
        depth = -pc[:, 2]
        px = pc[:, 0] / depth / self.th
        py = -pc[:, 1] / depth / self.tv
        return list(zip(((px + 1) / 2 * self.w).tolist(), ((py + 1) / 2 * self.h).tolist()))

    def screen_to_pixel(self, px: float, py: float) -> tuple[float, float]:
        return (px + 1) / 2 * self.w, (py + 1) / 2 * self.h


def _ground_items(canvas: _Canvas, centre: np.ndarray, extent: float = 40.0):
    cx, cz = math.floor(centre[0]), math.floor(centre[2])
    quad = np.array(
        [
            [cx - extent, 0, cz - extent],
            [cx + extent, 0, cz - extent],
            [cx + extent, 0, cz + extent],
            [cx - extent, 0, cz + extent],
        ],
        np.float64,
    )
    lines = []
    for k in range(-10, 11):
        lines.append(np.array([[cx + k, 0, cz - 10], [cx + k, 0, cz + 10]], np.float64))
        lines.append(np.array([[cx - 10, 0, cz + k], [cx + 10, 0, cz + k]], np.float64))
    return quad, lines


def _draw_polyline(draw: ImageDraw.ImageDraw, canvas: _Canvas, pts, color, width: int) -> None:
    pc = canvas.to_camera(np.asarray(pts, np.float64))
    for a, b in zip(pc[:-1], pc[1:]):
        da, db = -a[2] - NEAR_M, -b[2] - NEAR_M
        if da < 0 and db < 0:
            continue
        if da < 0:
            a = a + (b - a) * (da / (da - db))
        elif db < 0:
            b = b + (a - b) * (db / (db - da))
        (u0, v0), (u1, v1) = canvas.pixels(np.stack([a, b]))
        lim = 1e5  # keep huge coordinates of near-plane points inside Pillow's range
        draw.line(
            [tuple(np.clip((u0, v0), -lim, lim)), tuple(np.clip((u1, v1), -lim, lim))],
            fill=color,
            width=width,
        )


def render_view(
    cam: ViewCamera,
    size: tuple[int, int],
    character: CharacterPose | None = None,
    overlays: tuple[Polyline, ...] | list[Polyline] = (),
    target: tuple[float, float] | None = None,
    horizon: bool = False,
) -> np.ndarray:
    """Render the scene through ``cam``.

    Args:
        cam: the camera.
        size: (W, H) pixels; for an undistorted picture W / H should equal ``cam.aspect``.
        character: the stand-in character, or None.
        overlays: polylines drawn over the scene (camera paths, frustums).
        target: a normalised screen position (px, py) to mark with a small cross (where the
            trajectory asked for the head), or None.
        horizon: draw the horizon (:func:`horizon_points`) as a thin line, so the camera's
            roll reads as its tilt.

    Returns:
        (H, W, 3) uint8 image.
    """
    w, h = int(size[0]), int(size[1])
    if w < 8 or h < 8:
        raise InputError(f"image size {w}x{h} is too small (at least 8x8 pixels)")
    canvas = _Canvas(cam, (w, h))
    # sky: vertical gradient
    t = np.linspace(0.0, 1.0, h)[:, None]  # (H, 1)
    sky = (1 - t) * np.array(SKY_TOP) + t * np.array(SKY_BOTTOM)  # (H, 3)
    img = Image.fromarray(np.repeat(sky[:, None, :], w, 1).astype(np.uint8))
    draw = ImageDraw.Draw(img)

    centre = character.head if character is not None else cam.position
    quad, grid = _ground_items(canvas, np.asarray(centre, np.float64))
    clipped = _clip_polygon(canvas.to_camera(quad))
    if len(clipped) >= 3:
        draw.polygon(canvas.pixels(clipped), fill=GROUND_COLOR)
    for line in grid:
        _draw_polyline(draw, canvas, line, GRID_COLOR, 1)

    if character is not None:
        _draw_character(draw, canvas, character)
    for line in overlays:
        _draw_polyline(draw, canvas, line.points, line.color, line.width)
    ends = horizon_points(cam) if horizon else None
    if ends is not None and np.all(np.abs(ends[:, 1]) < 1e4):
        draw.line([canvas.screen_to_pixel(*e) for e in ends], fill=HORIZON_COLOR, width=1)
    if target is not None:
        u, v = canvas.screen_to_pixel(*target)
        s = max(3, min(w, h) // 40)
        draw.line([(u - s, v), (u + s, v)], fill=TARGET_COLOR, width=1)
        draw.line([(u, v - s), (u, v + s)], fill=TARGET_COLOR, width=1)
    return np.asarray(img)


def _draw_character(draw: ImageDraw.ImageDraw, canvas: _Canvas, pose: CharacterPose) -> None:
    items = []  # (sort depth, payload), painted far to near
    cam_pos = canvas.cam.position
    for quad, color, box_centre in character_polygons(pose):
        centre = quad.mean(0)
        if np.dot(centre - box_centre, cam_pos - centre) <= 0:
            continue  # back face of a convex box
        pc = _clip_polygon(canvas.to_camera(quad))
        if len(pc) >= 3:
            # faces sort by their farthest point, spheres by their nearest one
            items.append((float(np.max(-pc[:, 2])), ("polygon", pc, color)))
    spheres = character_spheres(pose)
    centres = np.stack([s[0] for s in spheres])  # (S, 3)
    k = len(centres)
    screen, depth = project_with_depth(
        centres,
        np.repeat(cam_pos[None], k, 0),
        np.repeat(canvas.cam.rotation[None], k, 0),
        canvas.cam.fov_deg,
        canvas.cam.aspect,
    )
    head_centre, head_key = spheres[0][0], None
    for i, ((c, r, color), (px, py), dep) in enumerate(zip(spheres, screen, depth)):
        if dep <= NEAR_M + r:
            continue
        key = float(dep - r)
        if i == 0:
            head_key = key
        else:
            if np.dot(c - head_centre, cam_pos - head_centre) <= 0:
                continue  # a marker on the far side of the head is hidden by it
            if head_key is not None:
                key = min(key, head_key - 1e-9)  # markers sit on the head: draw them after it
        r_px = r / math.sqrt(max(dep * dep - r * r, 1e-12)) / canvas.tv * canvas.h / 2
        items.append((key, ("disc", canvas.screen_to_pixel(px, py), min(r_px, 1e5), color)))
    items.sort(key=lambda it: -it[0])
    for _, payload in items:
        if payload[0] == "polygon":
            _, pc, color = payload
            draw.polygon(canvas.pixels(pc), fill=color, outline=(40, 40, 50))
        else:
            _, (u, v), r_px, color = payload
            draw.ellipse([u - r_px, v - r_px, u + r_px, v + r_px], fill=color)


def draw_thirds(image: np.ndarray, color=THIRDS_COLOR, alpha: float = 0.55) -> np.ndarray:
    """``image`` (H, W, 3) uint8 with the rule-of-thirds guides blended over it: the lines at a
    third and two thirds of its width and height (screen px, py = -1/3 and +1/3), one pixel
    wide at ``alpha`` opacity. Returns a new (H, W, 3) uint8 image."""
    out = np.asarray(image).astype(np.float64).copy()  # (H, W, 3)
    h, w = out.shape[:2]
    c = np.asarray(color, np.float64)
    for u in (w / 3, 2 * w / 3):
        col = min(w - 1, int(u))
        out[:, col] = (1 - alpha) * out[:, col] + alpha * c
    for v in (h / 3, 2 * h / 3):
        row = min(h - 1, int(v))
        out[row] = (1 - alpha) * out[row] + alpha * c
    return np.clip(np.round(out), 0, 255).astype(np.uint8)
