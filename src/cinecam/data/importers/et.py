"""Reader of the E.T. dataset ("E.T. the Exceptional Trajectories", Courant et al., ECCV 2024).

What is read, and where the format was taken from (robincourant/the-exceptional-trajectories,
commit 9ebd295; robincourant/DIRECTOR, commit 04b4954, its loaders of the same folders):

* ``DIR/traj/<clip>.txt``: one line per frame, 12 numbers = the 3x4 pose [R | t] row by row
  (KITTI layout: written by ``np.savetxt(trajectory[:, :3].reshape(N, -1))`` in
  scripts/processing/dataset_processing.py and scripts/misc/dataset_shifting.py, read with
  ``evo ... read_kitti_poses_file`` in DIRECTOR src/datasets/modalities/trajectory_dataset.py).
  The poses are read as CAMERA-TO-WORLD: dataset_shifting.py subtracts the character's origin
  from t, and visualization/rerun_viz.py (and DIRECTOR utils/rerun.py) place the camera at t
  with rotation R. (The processing scripts call the array ``w2c_poses`` after
  ``invert_cams`` of SLAHMR's poses; the consumers above all treat it as camera-to-world.)
* Axes: the world is declared ``rr.ViewCoordinates.RIGHT_HAND_Y_DOWN`` (rerun_viz.py), so
  world up = -Y; the camera is OpenCV (+X right, +Y down, looking down +Z: rerun's default
  ``Pinhole`` axes, and src/processing/alignment.py projects with ``K @ [R | t]`` and depth
  along +Z). Converted here with S = diag(1, -1, -1) (world: a half turn about X, +Y up) and
  F = diag(1, -1, -1) (camera: OpenCV -> glTF): R_cinecam = S R F, t_cinecam = S t.
  Unit: metres (SLAHMR's SMPL bodies). (DIRECTOR's statistics agree with a Y-down world:
  configs/dataset/standardization/0300.yaml has the first camera at y -0.27 m from the hip
  centre on average, i.e. above it.)
* DIR is the downloaded ``et-data`` folder (DIRECTOR configs/config.yaml ``data_dir:
  ./et-data``), whose split files (``mixed_train_split.txt``, ``mixed_test_split.txt``: one clip
  id a line; ``{set_name}_{split}_split.txt`` in trajectory_dataset.py) can be passed as
  ``--clips``.
* ``DIR/char/<clip>.npy``: (N, 3) the character's centre per frame (DIRECTOR
  char_dataset.py reads ``char/``; ``char_raw/`` holds the unshifted ones). It is the midpoint
  of the SMPL hip vertices 808 and 4297, Kalman-smoothed (src/processing/cleaning.py,
  ``clean_trajectories``): the HIP centre. The head centre is taken :data:`HIP_TO_HEAD`
  character heights above it (cinecam's head at 0.9 h, hips at 0.5 h: an assumption, the
  release has no head joint). A clip whose ``char_raw`` positions are all zero has no
  character (dataset_processing.py skips ``raw_char.sum() == 0``).
  ``traj/`` is used with ``char/`` and ``traj_raw/`` with ``char_raw/``, never mixed (the
  first pair is shifted so the first character position is the origin).
* ``DIR/intrinsics/<clip>.npy``: (fx, fy, cx, cy) in pixels, (4,) or one row per frame
  (rerun_viz.py ``load_intrinsics``); the image is (2 cx) x (2 cy) pixels (rerun_viz.py and
  alignment.py take width = 2 cx, height = 2 cy), so fov_v = 2 atan(cy / fy) per frame and aspect = (cx / fx) / (cy / fy) of the first frame
  (the ratio of the half-view tangents, = cx / cy for square pixels).
* ``DIR/caption/<clip>.txt``: the caption (DIRECTOR configs/dataset/caption/caption.yaml
  ``raw_caption_dir: caption``), one text: the clip's one training sentence.
* Frame rate: not stated in the release; :data:`ET_FPS` = 24 (the repositories' dynamics
  helper ``compute_t_dynamics(..., fps=24.0)``, GenDoP dataset/scripts/helper/camera.py, a copy
  of E.T.'s helper/camera.py). ``--source-fps`` overrides it.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from cinecam.data.importers.common import SkipClip, SourceClip, check_finite
from cinecam.errors import InputError
from cinecam.geometry import DEFAULT_CHARACTER_HEIGHT_M

#: Head centre above the given hip centre, in character heights (0.9 h - 0.5 h).
HIP_TO_HEAD = 0.4
#: Assumed source frame rate (frames per second).
ET_FPS = 24.0
#: World and camera axis flips (module docstring).
FLIP = np.diag([1.0, -1.0, -1.0])
#: (trajectory folder, character folder) pairs, in order of preference.
PAIRS = (("traj", "char"), ("traj_raw", "char_raw"))


def detect(folder: Path) -> tuple[str, str] | None:
    """The (trajectory, character) folder pair of an E.T. copy at ``folder``, or None."""
    for traj, char in PAIRS:
        if (folder / traj).is_dir() and any((folder / traj).glob("*.txt")):
            return traj, char
    return None


def clip_ids(folder: Path) -> list[str]:
    """Sorted clip ids (trajectory file stems)."""
    pair = detect(folder)
    if pair is None:
        raise InputError(
            f"{folder}: not an E.T. folder (no traj/ or traj_raw/ with <clip>.txt poses)"
        )
    return sorted(p.stem for p in (folder / pair[0]).glob("*.txt") if p.is_file())


def _load(path: Path, what: str, text: bool = False):
    if not path.is_file():
        raise SkipClip("unreadable", f"{what} {path.name} is missing")
    try:
        if text:
            return path.read_text(encoding="utf-8")
        if path.suffix == ".txt":
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # an empty file: shape (0, 0), refused below
                return np.loadtxt(path, dtype=np.float64, ndmin=2)
        return np.asarray(np.load(path, allow_pickle=False), np.float64)
    except (OSError, ValueError, TypeError, UnicodeDecodeError) as exc:
        raise SkipClip("unreadable", f"{what} {path.name}: {str(exc).splitlines()[0]}") from None


def read_clip(
    folder: Path,
    clip: str,
    source_fps: float | None = None,
    character_height: float = DEFAULT_CHARACTER_HEIGHT_M,
) -> SourceClip:
    """One E.T. clip as a :class:`SourceClip` (module docstring); SkipClip if it cannot be."""
    if not clip or "/" in clip or clip in (".", ".."):
        raise SkipClip("unreadable", f"clip id {clip!r} is not a file name")
    traj_dir, char_dir = detect(folder) or PAIRS[0]
    poses = _load(folder / traj_dir / f"{clip}.txt", "poses")
    if poses.shape[1] != 12 or len(poses) == 0:
        raise SkipClip("unreadable", f"poses have {poses.shape[1]} numbers per line, not 12")
    n = len(poses)
    char = _load(folder / char_dir / f"{clip}.npy", "character positions")
    if char.shape != (n, 3):
        raise SkipClip(
            "unreadable", f"{n} poses but character positions of shape {tuple(char.shape)}"
        )
    intr = _load(folder / "intrinsics" / f"{clip}.npy", "intrinsics").reshape(-1, 4)
    if len(intr) not in (1, n):
        raise SkipClip("unreadable", f"{len(intr)} intrinsics rows for {n} poses")
    caption = _load(folder / "caption" / f"{clip}.txt", "caption", text=True).strip()
    check_finite("the camera poses", poses)
    check_finite("the character positions", char)
    check_finite("the intrinsics", intr)
    if char_dir == "char_raw" and not np.any(char):
        raise SkipClip("no_character", "every character position is zero")
    if not caption:
        raise SkipClip("no_caption", "the caption file is empty")
    fx, fy, cx, cy = (np.broadcast_to(intr[:, j], (n,)) for j in range(4))
    if min(fx.min(), fy.min(), cx.min(), cy.min()) <= 0:
        raise SkipClip("unreadable", "intrinsics must have positive fx, fy, cx and cy")
    m = poses.reshape(n, 3, 4)
    rotation = FLIP @ m[:, :, :3] @ FLIP  # (N, 3, 3) world +Y up, glTF camera axes
    position = m[:, :, 3] @ FLIP  # (N, 3) = (FLIP @ t) per row
    hip = char @ FLIP
    head = hip + np.array([0.0, HIP_TO_HEAD * character_height, 0.0])
    return SourceClip(
        clip_id=clip,
        rotation=rotation,
        position=position,
        fov_deg=np.degrees(2.0 * np.arctan(cy / fy)),
        aspect=float(cx[0] * fy[0] / (cy[0] * fx[0])),  # tan(half h fov) / tan(half v fov)
        head=head,
        fps=float(source_fps or ET_FPS),
        captions={"caption": caption},
        sentences=[caption],
        character_height=character_height,
        extra={
            "source": "et",
            "character_point": f"{char_dir}: hip centre + {HIP_TO_HEAD} h",
        },
    )
