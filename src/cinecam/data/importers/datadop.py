"""Reader of the DataDoP dataset (GenDoP, Zhang et al., ICCV 2025).

What is read, and where the format was taken from (3DTopia/GenDoP: dataset/dataset.md,
commit 51c949a, "Dataset Format"; dataset/scripts/Dataset_DataDoP.py, commit f085315,
``pose_clean_normalize`` and ``get_captions``; evaluate/CLaTr/src/datasets/modalities/
trajectory_dataset.py, commit 66d2e8b, ``get_traj``):

* ``DIR/<VideoID>/<ShotID>_transforms_cleaning.json``: ``{"w", "h", "fl_x", "fl_y", "cx",
  "cy", "frames": [{"transform_matrix": 4x4, "monst3r_im_id": k}, ...]}``, 120 frames
  (cleaned, smoothed and resampled at t = i / 120 over the whole shot). ``transform_matrix`` is
  CAMERA-TO-WORLD with nerfstudio / OpenGL camera axes (+X right, +Y up, looking down -Z):
  MonST3R's OpenCV poses with ``matrix[:3, 1:3] *= -1`` (``convert_viser_poses_to_new_
  coordinate_system``). The clip id is ``<VideoID>/<ShotID>`` (metadata.csv's ``ClipID``,
  e.g. ``1_0000/shot_0070``).
* World: MonST3R's reconstruction frame, of arbitrary orientation and scale. It is re-expressed
  in the FIRST camera's frame (R_i' = R_0^T R_i, p_i' = R_0^T (p_i - p_0), as CLaTr's
  ``get_traj`` does with ``inverse(c2ws[0])``), whose +Y is taken as up: the assumption is
  that the first frame is level (no tilt, no roll); its pitch and roll are therefore 0.
* Lens: fov_v = 2 atan(h / (2 fl_y)) from ``h`` and ``fl_y`` (pixels), aspect = (w / fl_x) /
  (h / fl_y) (the ratio of the half-view tangents, w / h for square pixels); one lens for the
  whole shot.
* ``<ShotID>_caption.json``: ``{"Movement", "Detailed Interaction", "Concise Interaction"}``
  (the three levels, ``get_captions``). All three are kept in ``meta["captions"]``; the
  training sentences are the movement caption and the concise (directorial) one, each of which
  describes the whole shot.
* The subject: DataDoP has no character track. The "character" is the shot's subject, a
  standing person whose head is the point the first camera looks at, at the median depth of the
  central tenth of ``<ShotID>_depth.npy`` (MonST3R's first-frame depth, same unit as the
  poses; dataset.md "Depth map (initial frame)"). Without a depth map it is the point nearest
  to every camera's view axis (least squares), where those axes converge (they span at least
  :data:`MIN_CONVERGENCE_DEG`) and it lies in front of every camera; otherwise the clip is
  skipped (``no_character``). It stands still, facing the first camera (heading_source
  "camera"). Scale: the subject is :data:`SUBJECT_DISTANCE` character heights from the first
  camera (a medium shot; MonST3R's scale is arbitrary, so the scale of the shot is an
  assumption; ``--subject-distance`` changes it).
* Frame rate: the 120 frames span the shot (``StartTime`` to ``EndTime`` of
  ``DIR/metadata.csv`` where that file is there: fps = 120 / duration); without it
  :data:`DATADOP_FPS` (or ``--source-fps``).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from cinecam.data.importers.common import SkipClip, SourceClip, check_finite, check_rigid
from cinecam.errors import InputError

SUFFIX = "_transforms_cleaning.json"
#: Source frame rate when metadata.csv does not give the shot's duration.
DATADOP_FPS = 24.0
#: Distance of the subject from the first camera, character heights.
SUBJECT_DISTANCE = 1.0
#: The view axes must turn by at least this much for their meeting point to be the subject.
MIN_CONVERGENCE_DEG = 5.0
CAPTION_KEYS = {
    "movement": "Movement",
    "detailed": "Detailed Interaction",
    "concise": "Concise Interaction",
}


def detect(folder: Path) -> bool:
    """Whether ``folder`` holds DataDoP shots (``<VideoID>/<ShotID>_transforms_cleaning.json``)."""
    return folder.is_dir() and any(folder.glob(f"*/*{SUFFIX}"))


def clip_ids(folder: Path) -> list[str]:
    """Sorted clip ids ``<VideoID>/<ShotID>``."""
    if not detect(folder):
        raise InputError(f"{folder}: not a DataDoP folder (no <VideoID>/<ShotID>{SUFFIX} files)")
    return sorted(f"{p.parent.name}/{p.name[: -len(SUFFIX)]}" for p in folder.glob(f"*/*{SUFFIX}"))


def _seconds(text: str) -> float:
    """'HH:MM:SS.mmm' (or plain seconds) -> seconds."""
    parts = [float(x) for x in text.strip().split(":")]
    return sum(v * 60.0**k for k, v in enumerate(reversed(parts)))


def read_durations(folder: Path) -> dict[str, float]:
    """Shot durations in seconds from ``DIR/metadata.csv`` (ClipID or VideoID, StartTime,
    EndTime); empty when the file is not there. Rows that do not parse are left out."""
    path = folder / "metadata.csv"
    if not path.is_file():
        return {}
    out = {}
    try:
        with open(path, newline="", encoding="utf-8") as f:
            for row in csv.DictReader(f):
                key = row.get("ClipID") or row.get("VideoID")
                try:
                    span = _seconds(row["EndTime"]) - _seconds(row["StartTime"])
                except (KeyError, ValueError, AttributeError):
                    continue
                if key and span > 0:
                    out[key.strip()] = span
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None
    return out


def _subject(
    rotation: np.ndarray, position: np.ndarray, depth_path: Path
) -> tuple[np.ndarray, str]:
    """The subject's head (3,) in the first-camera world, and how it was found."""
    if depth_path.is_file():
        try:
            depth = np.asarray(np.load(depth_path, allow_pickle=False), np.float64)
        except (OSError, ValueError) as exc:
            raise SkipClip("unreadable", f"depth {depth_path.name}: {exc}") from None
        depth = depth.reshape(depth.shape[-2:]) if depth.ndim >= 2 else depth
        if depth.ndim != 2:
            raise SkipClip("unreadable", f"depth {depth_path.name} is not an image")
        hh, ww = depth.shape
        centre = depth[
            int(hh * 0.45) : max(int(hh * 0.55), int(hh * 0.45) + 1),
            int(ww * 0.45) : max(int(ww * 0.55), int(ww * 0.45) + 1),
        ]
        good = centre[np.isfinite(centre) & (centre > 0)]
        if good.size:
            d = float(np.median(good))
            return position[0] - d * rotation[0][:, 2], "first-frame centre depth"
    axes = -rotation[:, :, 2]  # (N, 3) view directions
    proj = np.eye(3) - axes[:, :, None] * axes[:, None, :]  # (N, 3, 3)
    a = proj.sum(0)
    if np.linalg.eigvalsh(a)[0] < len(axes) * math.sin(math.radians(MIN_CONVERGENCE_DEG)) ** 2 / 4:
        raise SkipClip("no_character", "no depth map and the view axes do not converge")
    point = np.linalg.solve(a, np.einsum("nij,nj->i", proj, position))
    if (np.einsum("ni,ni->n", point - position, axes) <= 0).any():
        raise SkipClip("no_character", "the view axes meet behind a camera")
    return point, "view axes"


def _captions(path: Path) -> dict:
    if not path.is_file():
        raise SkipClip("no_caption", f"{path.name} is missing")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise SkipClip("unreadable", f"{path.name}: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise SkipClip("unreadable", f"{path.name}: expected a JSON object")
    return {
        k: data[v].strip()
        for k, v in CAPTION_KEYS.items()
        if isinstance(data.get(v), str) and data[v].strip()
    }


def _number(data: dict, key: str, name: str) -> float:
    value = data.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SkipClip("unreadable", f"{name}: {key!r} is missing or not a number")
    return float(value)


def read_clip(
    folder: Path,
    clip: str,
    source_fps: float | None = None,
    subject_distance: float = SUBJECT_DISTANCE,
    durations: dict | None = None,
) -> SourceClip:
    """One DataDoP shot as a :class:`SourceClip` (module docstring); SkipClip if it cannot be."""
    video, _, shot = clip.partition("/")
    if not (video and shot) or "/" in shot or video in (".", ".."):
        raise SkipClip("unreadable", f"clip id {clip!r} is not <VideoID>/<ShotID>")
    base = folder / video
    path = base / f"{shot}{SUFFIX}"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise SkipClip("unreadable", f"{path.name}: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict) or not isinstance(data.get("frames"), list):
        raise SkipClip("unreadable", f"{path.name}: no 'frames' list")
    try:
        c2w = np.array([f["transform_matrix"] for f in data["frames"]], np.float64)
    except (TypeError, KeyError, ValueError):
        raise SkipClip("unreadable", f"{path.name}: a frame has no 4x4 transform_matrix") from None
    if c2w.ndim != 3 or c2w.shape[1:] not in ((4, 4), (3, 4)) or len(c2w) == 0:
        raise SkipClip("unreadable", f"{path.name}: transform_matrix must be 4x4")
    h_px, fl_y = _number(data, "h", path.name), _number(data, "fl_y", path.name)
    w_px, fl_x = _number(data, "w", path.name), _number(data, "fl_x", path.name)
    check_finite("the camera poses", c2w)
    check_finite("the intrinsics", [h_px, fl_y, w_px, fl_x])
    if min(h_px, fl_y, w_px, fl_x) <= 0:
        raise SkipClip("unreadable", f"{path.name}: w, h, fl_x and fl_y must be positive")
    check_rigid(c2w[:, :3, :3])
    captions = _captions(base / f"{shot}_caption.json")
    sentences = [captions[k] for k in ("movement", "concise") if k in captions]
    if not sentences:
        raise SkipClip("no_caption", "the caption file has no movement or concise caption")
    r0, p0 = c2w[0, :3, :3], c2w[0, :3, 3]
    rotation = r0.T @ c2w[:, :3, :3]  # (N, 3, 3) in the first camera's frame
    position = (c2w[:, :3, 3] - p0) @ r0  # (N, 3) = r0^T (p - p0) per row
    head, how = _subject(rotation, position, base / f"{shot}_depth.npy")
    n = len(c2w)
    dist0 = float(np.linalg.norm(head - position[0]))
    if not dist0 > 0:
        raise SkipClip("too_close", "the subject is at the first camera")
    span = (durations or {}).get(clip)
    fps = float(source_fps) if source_fps else (n / span if span else DATADOP_FPS)
    return SourceClip(
        clip_id=clip,
        rotation=rotation,
        position=position,
        fov_deg=np.full(n, math.degrees(2.0 * math.atan(h_px / (2.0 * fl_y)))),
        aspect=w_px * fl_y / (h_px * fl_x),  # tan(half h fov) / tan(half v fov)
        head=np.repeat(head[None], n, 0),
        fps=fps,
        captions=captions,
        sentences=sentences,
        character_height=dist0 / float(subject_distance),
        extra={
            "source": "datadop",
            "character_point": f"subject from {how}, {subject_distance:g} h from the first camera",
        },
    )
