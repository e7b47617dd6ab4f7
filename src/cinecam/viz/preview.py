"""Preview videos: an overview of the camera moving around the character, beside the shot itself.

Each frame is ``W x H`` pixels: a banner on top (the prompt and a frame counter), the overview on
the left (a fixed third-person camera, placed above and to the front-left of the character, that
sees the whole path, the travelled part of it and the current camera frustum), and the view
through the trajectory's camera on the right, letterboxed to the trajectory's aspect, with a
white cross where the trajectory asks for the head and the horizon as a thin yellow line (the
camera's roll is its tilt). The banner's counter ends with the frame's lens
(:func:`cinecam.viz.render.lens_text`: vertical fov in degrees, the focal length on a 24 mm
vertical aperture, roll); the frustum in the overview is as wide as that frame's fov.

MP4 is encoded by the ffmpeg binary bundled with ``imageio-ffmpeg`` (H.264, yuv420p; no system
ffmpeg); GIF by Pillow. Both are written atomically. Everything runs headless on the CPU.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from cinecam.atomic import atomic_path, check_output_path
from cinecam.data.trajectory import Trajectory
from cinecam.errors import InputError
from cinecam.geometry.character import HEAD_HEIGHT_RATIO, character_axes
from cinecam.viz.render import (
    CharacterPose,
    Polyline,
    ViewCamera,
    frame_camera,
    framing_view,
    frustum_lines,
    lens_text,
    look_at_camera,
    render_view,
)

PREVIEW_SUFFIXES = (".mp4", ".gif")
DEFAULT_SIZE = (1280, 400)
#: Overview camera's vertical field of view, degrees.
OVERVIEW_FOV_DEG = 50.0
BANNER_COLOR = (28, 30, 36)
PATH_COLOR = (90, 90, 100)
TRAVELLED_COLOR = (235, 140, 30)
FRUSTUM_COLOR = (210, 30, 40)


@dataclass(frozen=True)
class PreviewLayout:
    """Pixel layout of a preview frame of ``size`` (W, H): banner height and the two panels as
    (left, top, width, height) boxes; the camera view is letterboxed to ``aspect``."""

    size: tuple[int, int]
    banner: int
    overview: tuple[int, int, int, int]
    view: tuple[int, int, int, int]

    @classmethod
    def make(cls, size: tuple[int, int], aspect: float) -> PreviewLayout:
        w, h = size
        banner = max(18, h // 12)
        half = w // 2
        body = h - banner
        vw, vh = w - half, body
        if vw / vh > aspect:  # pillarbox
            vw = int(round(vh * aspect))
        else:  # letterbox
            vh = int(round(vw / aspect))
        left = half + (w - half - vw) // 2
        top = banner + (body - vh) // 2
        return cls(size, banner, (0, banner, half, body), (left, top, vw, vh))


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` -> (W, H); both even (H.264 needs even sizes) and in [64, 4096]."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise InputError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 1280x400") from None
    check_size((w, h))
    return w, h


def check_size(size: tuple[int, int]) -> None:
    w, h = size
    if not (64 <= w <= 4096 and 64 <= h <= 4096):
        raise InputError(f"size {w}x{h}: width and height must be in [64, 4096]")
    if w % 2 or h % 2:
        raise InputError(f"size {w}x{h}: width and height must be even (H.264 video)")


def overview_camera(traj: Trajectory, aspect: float) -> ViewCamera:
    """A fixed camera that sees every camera position and the character, from above-front-left."""
    poses, track = traj.world(), traj.character()
    h = traj.character_height
    feet = track.head - np.array([0.0, HEAD_HEIGHT_RATIO * h, 0.0])
    pts = np.concatenate([poses.position, track.head, feet])  # (K, 3)
    right, up, forward = (a[0] for a in character_axes(track.heading[:1]))
    direction = 0.6 * forward - 0.55 * right + 0.58 * up
    position, target = framing_view(
        pts, math.radians(OVERVIEW_FOV_DEG), aspect, direction, margin=1.15
    )
    return look_at_camera(position, target, OVERVIEW_FOV_DEG, aspect)


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow without FreeType sizes
        return ImageFont.load_default()


def frame_indices(n_frames: int, traj_fps: float, fps: float | None) -> np.ndarray:
    """Trajectory frames shown at a video rate ``fps`` (default: the trajectory's), real time."""
    if fps is None or fps >= traj_fps:
        return np.arange(n_frames)
    if not (fps > 0 and math.isfinite(fps)):
        raise InputError(f"--fps must be a positive number, got {fps}")
    return np.unique(
        np.round(np.arange(0.0, n_frames, traj_fps / fps)).astype(int).clip(0, n_frames - 1)
    )


def preview_frames(
    traj: Trajectory, size: tuple[int, int] = DEFAULT_SIZE, frames=None
) -> Iterator[np.ndarray]:
    """Yield (H, W, 3) uint8 preview frames, one per trajectory frame in ``frames`` (default all)."""
    traj.validate()
    check_size(size)
    layout = PreviewLayout.make(size, traj.aspect)
    poses, track = traj.world(), traj.character()
    ox, oy, ow, oh = layout.overview
    vx, vy, vw, vh = layout.view
    over_cam = overview_camera(traj, ow / oh)
    depth = 0.1 * max(float(np.ptp(poses.position, axis=0).max()), 1.0)
    font = _font(max(10, layout.banner * 3 // 5))
    prompt = " ".join((traj.prompt or "(no prompt)").split())
    n = traj.n_frames
    fovs, rolls = traj.fovs, traj.rolls  # (N,) degrees each
    frames = range(n) if frames is None else frames
    for i in frames:
        i = int(i)
        pose = CharacterPose(track.head[i], float(track.heading[i]), traj.character_height)
        cam = frame_camera(poses, i)
        overlays = [Polyline(poses.position, PATH_COLOR, 1)]
        if i > 0:
            overlays.append(Polyline(poses.position[: i + 1], TRAVELLED_COLOR, 3))
        overlays += [Polyline(line, FRUSTUM_COLOR, 2) for line in frustum_lines(cam, depth)]
        left = render_view(over_cam, (ow, oh), pose, overlays)
        right = render_view(cam, (vw, vh), pose, target=tuple(traj.local[i, 3:5]), horizon=True)
        canvas = np.zeros((size[1], size[0], 3), np.uint8)
        canvas[: layout.banner] = BANNER_COLOR
        canvas[oy : oy + oh, ox : ox + ow] = left
        canvas[vy : vy + vh, vx : vx + vw] = right
        img = Image.fromarray(canvas)
        draw = ImageDraw.Draw(img)
        counter = f"frame {i + 1}/{n}  {i / traj.fps:5.2f} s  {lens_text(fovs[i], rolls[i])}"
        cw = draw.textlength(counter, font=font)
        text = _fit(draw, prompt, font, size[0] - cw - 24)
        ty = max(0, (layout.banner - font.size) // 2) if hasattr(font, "size") else 2
        draw.text((8, ty), text, fill=(240, 240, 240), font=font)
        draw.text((size[0] - cw - 8, ty), counter, fill=(255, 210, 120), font=font)
        yield np.asarray(img)


def _fit(draw: ImageDraw.ImageDraw, text: str, font, width: float) -> str:
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "...", font=font) > width:
        text = text[:-1]
    return text + "..."


def write_preview(
    traj: Trajectory,
    path,
    size: tuple[int, int] = DEFAULT_SIZE,
    fps: float | None = None,
    progress: Callable[[Iterable[int]], Iterable[int]] | None = None,
) -> Path:
    """Write a preview video of ``traj`` atomically.

    Args:
        traj: the shot.
        path: ``.mp4`` (H.264 via imageio-ffmpeg's bundled ffmpeg) or ``.gif`` (Pillow).
        size: (W, H) pixels, both even.
        fps: video frame rate; default the trajectory's. A lower rate skips frames so the video
            still plays in real time.
        progress: wraps the sequence of trajectory frames drawn (it has ``len``), e.g.
            ``functools.partial(tqdm, desc="preview", unit="frame")``; None: nothing reported.

    Returns:
        the written path.
    """
    path = check_output_path(path)
    suffix = path.suffix.lower()
    if suffix not in PREVIEW_SUFFIXES:
        raise InputError(
            f"{path}: unknown preview type '{path.suffix}' (use {', '.join(PREVIEW_SUFFIXES)})"
        )
    check_size(size)
    traj.validate()
    idx = frame_indices(traj.n_frames, float(traj.fps), fps)
    rate = float(traj.fps) if fps is None or fps >= traj.fps else float(fps)
    frames = preview_frames(traj, size, idx if progress is None else progress(idx))
    with atomic_path(path) as tmp:
        if suffix == ".mp4":
            _write_mp4(frames, tmp, size, rate)
        else:
            _write_gif(frames, tmp, rate)
    return path


def _write_mp4(frames, path: Path, size: tuple[int, int], fps: float) -> None:
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(
        str(path),
        size,
        fps=fps,
        codec="libx264",
        pix_fmt_out="yuv420p",
        macro_block_size=2,
        output_params=["-f", "mp4", "-movflags", "+faststart"],
    )
    writer.send(None)  # start ffmpeg
    try:
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
    finally:
        writer.close()


def _write_gif(frames, path: Path, fps: float) -> None:
    images = [
        Image.fromarray(f).quantize(colors=128, method=Image.Quantize.MEDIANCUT) for f in frames
    ]
    duration = max(20, int(round(1000.0 / fps / 10.0)) * 10)  # GIF delays are in 1/100 s
    images[0].save(
        path, format="GIF", save_all=True, append_images=images[1:], duration=duration, loop=0
    )
