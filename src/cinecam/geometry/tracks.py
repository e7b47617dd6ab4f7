"""Character track files: JSON, CSV and BVH motion capture, resampled to a trajectory's frames.

CONVENTIONS (see :mod:`cinecam.geometry.conventions`)
-----------------------------------------------------
World: right-handed, +Y up, metres. A track gives, per sample, the head centre (world metres)
and the heading psi: the character faces ``(sin psi, 0, cos psi)``; 0 faces +Z. Files state
headings in DEGREES (as the ``--character-heading`` flag does); in memory they are radians.

File formats
------------
JSON::

    {"fps": 30.0,                              optional: the samples' rate; without it there
                                               is one sample per trajectory frame
     "frames": [{"head": [x, y, z], "heading_deg": 90.0}, ...]}

CSV: a header row naming the columns ``head_x, head_y, head_z, heading_deg`` (any order; other
columns are ignored), optionally ``time_s`` (seconds, strictly increasing), then one row per
sample. Without ``time_s`` each row is one trajectory frame.

BVH (motion capture): the HIERARCHY's joints with OFFSET / CHANNELS / End Site and the MOTION
block (``Frames:``, ``Frame Time:``, one line of channel values per frame). The head centre is
the world position of the head joint's origin (the joint named "Head", any case, else the first
joint whose name contains "head", or the one named by ``head_joint``). The heading is the root
joint's forward axis (its rotated +Z) projected on the ground; a rig whose rest pose faces
another way needs its file re-exported facing +Z. Rotation channels compose in the order they
are listed (``Zrotation Xrotation Yrotation`` is ``R_z @ R_x @ R_y``), a child's global transform
is its parent's times ``T(offset + position channels) @ R``. BVH axes are taken as cinecam's
(+Y up, as in CMU, Mixamo and most exporters); lengths are multiplied by ``scale``, default
:data:`BVH_DEFAULT_SCALE` (centimetres to metres).

Resampling: samples with times (JSON ``fps``, CSV ``time_s``, BVH ``Frame Time``) are linearly
interpolated at the trajectory's frame times ``n / fps`` (the heading unwrapped first, so it
never spins the long way round). A track may end up to half a frame of the shot
(:data:`COVER_TOLERANCE_FRAMES`) before the shot's last frame time: a file of exactly the shot's
length whose times are rounded (a BVH ``Frame Time: 0.0333333``) covers it, and the frames past
its last sample take that sample (times are clamped; nothing is extrapolated). A track that ends
earlier than that is an error. Per-frame tracks must have at least as many samples as the shot.

Every error is an :class:`InputError` of one line naming the file and the line, frame or field.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cinecam.errors import InputError
from cinecam.geometry.character import CharacterTrack
from cinecam.geometry.rotations import rot_x, rot_y, rot_z
from cinecam.structured_files import MAX_DATA_BYTES, MAX_DEPTH, excerpt, parse_json, read_text

#: Metres per BVH length unit unless told otherwise (most BVH exporters write centimetres).
BVH_DEFAULT_SCALE = 0.01
#: Track file extensions :func:`load_track` reads.
TRACK_EXTENSIONS = (".json", ".csv", ".bvh")
CSV_COLUMNS = ("head_x", "head_y", "head_z", "heading_deg")
#: Slack (seconds) when checking that a track starts at the shot's start.
TIME_EPS_S = 1e-9
#: How far, in frames of the shot, a timed track may end before the shot's last frame time and
#: still cover it (its last sample is held over that gap): rounded frame times of a file of the
#: shot's length land well within it; a track a frame or more short is refused.
COVER_TOLERANCE_FRAMES = 0.5
#: Most BVH joints, channels per joint, and frame values (frames x channels) read.
MAX_BVH_JOINTS = 2000
MAX_BVH_VALUES = 50_000_000


def heading_quaternion(heading) -> np.ndarray:
    """``[x, y, z, w]`` rotations about +Y by ``heading`` radians; (N,) -> (N, 4).

    ``R_y(psi)`` turns +Z (an asset's front) to the character's forward ``(sin psi, 0, cos psi)``.
    """
    half = np.asarray(heading, np.float64) / 2.0
    zero = np.zeros_like(half)
    return np.stack([zero, np.sin(half), zero, np.cos(half)], -1)


@dataclass(frozen=True)
class TrackSamples:
    """A character track as read from a file, before resampling.

    Attributes:
        head: (M, 3) head centres, world metres.
        heading: (M,) radians.
        times_s: (M,) strictly increasing sample times in seconds, or None when each sample is
            one trajectory frame.
        source: the file name, for messages.
    """

    head: np.ndarray
    heading: np.ndarray
    times_s: np.ndarray | None
    source: str

    def to_frames(self, n_frames: int, fps: float) -> CharacterTrack:
        """The track at a trajectory's ``n_frames`` frame times ``n / fps`` (seconds).

        Times past the track's last sample, by at most :data:`COVER_TOLERANCE_FRAMES` of a
        frame, are clamped to it.

        Raises:
            InputError: the track starts after 0 s, or ends more than half a frame before the
                shot's last frame time (or, per-frame, has fewer samples than the shot).
        """
        if self.times_s is None:
            if len(self.head) < n_frames:
                raise InputError(
                    f"{self.source}: track has {len(self.head)} frames but the shot has {n_frames}"
                )
            return CharacterTrack(self.head[:n_frames], self.heading[:n_frames])
        t = np.arange(n_frames) / float(fps)  # (N,) seconds
        start, end = float(self.times_s[0]), float(self.times_s[-1])
        if start > TIME_EPS_S:
            raise InputError(f"{self.source}: track starts at {start:g} s, the shot at 0 s")
        if t[-1] > end + COVER_TOLERANCE_FRAMES / float(fps) + TIME_EPS_S:
            raise InputError(
                f"{self.source}: track lasts {end:g} s but the shot needs {t[-1]:g} s "
                f"({n_frames} frames at {fps:g} fps)"
            )
        t = np.minimum(t, end)  # within half a frame of the end: the last sample, held
        head = np.stack([np.interp(t, self.times_s, self.head[:, k]) for k in range(3)], -1)
        heading = np.interp(t, self.times_s, np.unwrap(self.heading))
        return CharacterTrack(head, heading)


def _finite(values: np.ndarray, where: str) -> np.ndarray:
    if not np.all(np.isfinite(values)):
        raise InputError(f"{where}: a value is not finite (NaN or inf)")
    return values


def _check_times(times: np.ndarray, where: str) -> np.ndarray:
    bad = np.flatnonzero(np.diff(times) <= 0)
    if bad.size:
        raise InputError(f"{where}: times must increase, sample {int(bad[0]) + 1} does not")
    return times


def _read_text(path: Path) -> str:
    if not path.is_file():
        raise InputError(f"{path}: no such track file")
    return read_text(path, "track file", MAX_DATA_BYTES)


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where} must be a number, got {excerpt(value)}")
    return float(value)


def read_track_json(path, scale: float = 1.0) -> TrackSamples:
    """Read a JSON track (module docstring); positions are multiplied by ``scale`` (m / unit)."""
    path = Path(path)
    doc = parse_json(_read_text(path), str(path))
    frames = doc.get("frames") if isinstance(doc, dict) else None
    if not isinstance(frames, list) or not frames:
        raise InputError(f"{path}: expected an object with a non-empty list 'frames'")
    head, heading = [], []
    for i, f in enumerate(frames):
        where = f"{path}: frame {i}"
        if not isinstance(f, dict):
            raise InputError(f"{where}: expected an object with 'head' and 'heading_deg'")
        h = f.get("head")
        if not (isinstance(h, list) and len(h) == 3):
            raise InputError(f"{where}: 'head' must be a list of 3 numbers (metres)")
        head.append([_number(v, f"{where}: 'head'") for v in h])
        heading.append(math.radians(_number(f.get("heading_deg"), f"{where}: 'heading_deg'")))
    times = None
    if "fps" in doc:
        fps = _number(doc["fps"], f"{path}: 'fps'")
        if not (math.isfinite(fps) and fps > 0):
            raise InputError(f"{path}: 'fps' must be a positive number, got {fps}")
        times = np.arange(len(frames)) / fps
    head = _finite(np.array(head) * scale, f"{path}")
    return TrackSamples(head, _finite(np.array(heading), f"{path}"), times, str(path))


def read_track_csv(path, scale: float = 1.0) -> TrackSamples:
    """Read a CSV track (module docstring); positions are multiplied by ``scale`` (m / unit)."""
    path = Path(path)
    rows = list(csv.reader(_read_text(path).splitlines()))
    rows = [(k, r) for k, r in enumerate(rows, start=1) if any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{path}: empty track file (expected a header row)")
    header = [c.strip().lower() for c in rows[0][1]]
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise InputError(
            f"{path} line {rows[0][0]}: header lacks column '{missing[0]}' "
            f"(needs {', '.join(CSV_COLUMNS)}, optional time_s)"
        )
    wanted = [*CSV_COLUMNS, "time_s"] if "time_s" in header else list(CSV_COLUMNS)
    columns = [header.index(c) for c in wanted]
    values = []
    for k, r in rows[1:]:
        if len(r) != len(header):
            raise InputError(f"{path} line {k}: expected {len(header)} values, got {len(r)}")
        try:
            values.append([float(r[c]) for c in columns])
        except ValueError:
            bad = next(r[c] for c in columns if not _is_float(r[c]))
            raise InputError(f"{path} line {k}: {excerpt(bad.strip())} is not a number") from None
    if not values:
        raise InputError(f"{path}: no samples after the header")
    data = _finite(np.array(values), f"{path}")  # (M, 4 or 5)
    times = _check_times(data[:, 4], f"{path}") if data.shape[1] == 5 else None
    return TrackSamples(data[:, :3] * scale, np.radians(data[:, 3]), times, str(path))


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


# ----- BVH ----------------------------------------------------------------------------------


@dataclass
class _Joint:
    name: str
    parent: int
    offset: np.ndarray
    channels: list[str]
    first_channel: int = 0


_CHANNELS = {"xposition", "yposition", "zposition", "xrotation", "yrotation", "zrotation"}


_ROTATIONS = {"xrotation": rot_x, "yrotation": rot_y, "zrotation": rot_z}


class _BvhTokens:
    """Whitespace tokens of the HIERARCHY part, each with its line number."""

    def __init__(self, lines: list[str], path: Path, first_line: int):
        self.path, self.items, self.pos = path, [], 0
        for k, line in enumerate(lines, start=first_line):
            self.items += [(tok, k) for tok in line.replace("{", " { ").replace("}", " } ").split()]

    def next(self, expected: str | None = None) -> tuple[str, int]:
        if self.pos >= len(self.items):
            raise InputError(f"{self.path}: unexpected end of HIERARCHY (missing '}}' or MOTION?)")
        tok, line = self.items[self.pos]
        self.pos += 1
        if expected is not None and tok.upper() != expected.upper():
            raise InputError(f"{self.path} line {line}: expected '{expected}', got {tok!r}")
        return tok, line

    def numbers(self, n: int) -> np.ndarray:
        out = []
        for _ in range(n):
            tok, line = self.next()
            if not _is_float(tok):
                raise InputError(f"{self.path} line {line}: {excerpt(tok)} is not a number")
            out.append(float(tok))
        return np.array(out)


def _parse_joint(
    tokens: _BvhTokens, joints: list[_Joint], parent: int, n_channels: int, depth: int = 1
) -> int:
    name, line = tokens.next()
    if depth > MAX_DEPTH:
        raise InputError(f"{tokens.path} line {line}: joints nest more than {MAX_DEPTH} deep")
    if len(joints) >= MAX_BVH_JOINTS:
        raise InputError(f"{tokens.path} line {line}: more than {MAX_BVH_JOINTS} joints")
    tokens.next("{")
    tokens.next("OFFSET")
    joint = _Joint(name, parent, tokens.numbers(3), [], n_channels)
    index = len(joints)
    joints.append(joint)
    tok, line = tokens.next()
    if tok.upper() == "CHANNELS":
        count_tok, line = tokens.next()
        if count_tok not in ("0", "1", "2", "3", "4", "5", "6"):
            raise InputError(
                f"{tokens.path} line {line}: CHANNELS count {excerpt(count_tok)} is not a "
                "number from 0 to 6"
            )
        for _ in range(int(count_tok)):
            ch, line = tokens.next()
            if ch.lower() not in _CHANNELS:
                raise InputError(f"{tokens.path} line {line}: unknown channel {excerpt(ch)}")
            joint.channels.append(ch.lower())
        n_channels += len(joint.channels)
        tok, line = tokens.next()
    while tok.upper() != "}":
        if tok.upper() == "JOINT":
            n_channels = _parse_joint(tokens, joints, index, n_channels, depth + 1)
        elif tok.upper() == "END":
            tokens.next("Site")
            tokens.next("{")
            tokens.next("OFFSET")
            tokens.numbers(3)
            tokens.next("}")
        else:
            raise InputError(
                f"{tokens.path} line {line}: expected JOINT, End Site or '}}', got {excerpt(tok)}"
            )
        tok, line = tokens.next()
    return n_channels


def _parse_motion(lines: list[str], start: int, n_channels: int, path: Path):
    """(values (F, C), frame_time_s) from the MOTION block whose header is at ``lines[start]``."""
    body = [(k, line.strip()) for k, line in enumerate(lines[start + 1 :], start=start + 2)]
    body = [(k, line) for k, line in body if line]
    if len(body) < 2 or not body[0][1].lower().startswith("frames:"):
        raise InputError(f"{path} line {start + 2}: expected 'Frames: N' after MOTION")
    if not body[1][1].lower().startswith("frame time:"):
        raise InputError(f"{path} line {body[1][0]}: expected 'Frame Time: seconds'")
    try:
        n_frames = int(body[0][1].split(":", 1)[1])
        frame_time = float(body[1][1].split(":", 1)[1])
    except ValueError:
        raise InputError(f"{path} line {body[0][0]}: bad 'Frames' or 'Frame Time' value") from None
    if not (frame_time > 0 and math.isfinite(frame_time)):
        raise InputError(f"{path} line {body[1][0]}: 'Frame Time' must be positive seconds")
    rows = body[2:]
    if n_frames < 1 or len(rows) != n_frames:
        raise InputError(f"{path}: 'Frames: {n_frames}' but the file has {len(rows)} frame lines")
    if n_frames * max(n_channels, 1) > MAX_BVH_VALUES:
        raise InputError(
            f"{path}: {n_frames} frames x {n_channels} channels is more than the "
            f"{MAX_BVH_VALUES:,} values cinecam reads"
        )
    values = np.empty((n_frames, n_channels))
    for f, (k, line) in enumerate(rows):
        tokens = line.split()
        if len(tokens) != n_channels:
            raise InputError(f"{path} line {k}: expected {n_channels} numbers, got {len(tokens)}")
        try:
            values[f] = [float(t) for t in tokens]
        except ValueError:
            bad = next(t for t in tokens if not _is_float(t))
            raise InputError(f"{path} line {k}: {excerpt(bad)} is not a number") from None
    return _finite(values, f"{path}: MOTION"), frame_time


def _find_head(joints: list[_Joint], head_joint: str | None, path: Path) -> int:
    names = [j.name for j in joints]
    if head_joint is not None:
        if head_joint not in names:
            raise InputError(f"{path}: no joint named {head_joint!r} (joints: {', '.join(names)})")
        return names.index(head_joint)
    exact = [i for i, n in enumerate(names) if n.lower() == "head"]
    partial = [i for i, n in enumerate(names) if "head" in n.lower()]
    if not (exact or partial):
        raise InputError(
            f"{path}: no head joint (no name contains 'head'; joints: {', '.join(names)})"
        )
    return (exact or partial)[0]


def read_track_bvh(
    path, scale: float = BVH_DEFAULT_SCALE, head_joint: str | None = None
) -> TrackSamples:
    """Read a BVH file's head joint position and root heading per frame (module docstring).

    Args:
        path: the .bvh file.
        scale: metres per BVH length unit (default centimetres).
        head_joint: the joint whose origin is the head centre; default found by name.
    """
    path = Path(path)
    lines = _read_text(path).splitlines()
    motion = next((k for k, line in enumerate(lines) if line.strip().upper() == "MOTION"), None)
    if not lines or lines[0].strip().upper() != "HIERARCHY":
        raise InputError(f"{path} line 1: a BVH file starts with 'HIERARCHY'")
    if motion is None:
        raise InputError(f"{path}: no MOTION section")
    tokens = _BvhTokens(lines[1:motion], path, first_line=2)
    tokens.next("ROOT")
    joints: list[_Joint] = []
    n_channels = _parse_joint(tokens, joints, -1, 0)
    if tokens.pos != len(tokens.items):
        tok, line = tokens.items[tokens.pos]
        raise InputError(
            f"{path} line {line}: unexpected {tok!r} after the ROOT joint (one ROOT only)"
        )
    values, frame_time = _parse_motion(lines, motion, n_channels, path)

    # Only the head's chain of ancestors matters (the root gives the heading): memory is
    # O(frames x chain length), whatever the number of other joints.
    head_index = _find_head(joints, head_joint, path)
    chain = [head_index]
    while joints[chain[-1]].parent >= 0:
        chain.append(joints[chain[-1]].parent)
    n = len(values)
    rot = pos = root_rot = None  # global rotation (F, 3, 3) and position (F, 3), file units
    for j in reversed(chain):
        joint = joints[j]
        t_local = np.broadcast_to(joint.offset, (n, 3)).copy()  # (F, 3)
        r_local = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()  # (F, 3, 3)
        for c, channel in enumerate(joint.channels):
            v = values[:, joint.first_channel + c]
            if channel.endswith("position"):
                t_local[:, "xyz".index(channel[0])] += v
            else:
                r_local = r_local @ _ROTATIONS[channel](np.radians(v))
        if rot is None:
            rot, pos, root_rot = r_local, t_local, r_local
        else:
            pos = pos + np.einsum("fij,fj->fi", rot, t_local)
            rot = rot @ r_local
    head = pos * scale  # (F, 3) metres
    forward = root_rot[:, :, 2]  # root's rotated +Z, (F, 3)
    if np.any(np.hypot(forward[:, 0], forward[:, 2]) < 1e-9):
        raise InputError(f"{path}: the root faces straight up or down; its heading is undefined")
    heading = np.arctan2(forward[:, 0], forward[:, 2])
    return TrackSamples(head, heading, np.arange(n) * frame_time, str(path))


# ----- entry points -------------------------------------------------------------------------


def load_track(path, scale: float | None = None, head_joint: str | None = None) -> TrackSamples:
    """Read a track file by extension (.json, .csv, .bvh).

    Args:
        path: the file.
        scale: metres per file length unit; default 1 for JSON / CSV (metres) and
            :data:`BVH_DEFAULT_SCALE` for BVH.
        head_joint: BVH only: the head joint's name.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if scale is not None and not (math.isfinite(scale) and scale > 0):
        raise InputError(f"track scale {scale} must be a positive number (metres per unit)")
    if suffix == ".json":
        return read_track_json(path, 1.0 if scale is None else scale)
    if suffix == ".csv":
        return read_track_csv(path, 1.0 if scale is None else scale)
    if suffix == ".bvh":
        return read_track_bvh(path, BVH_DEFAULT_SCALE if scale is None else scale, head_joint)
    raise InputError(
        f"{path}: unknown track file type '{path.suffix}' (known: {', '.join(TRACK_EXTENSIONS)})"
    )


def read_character_track(
    path, n_frames: int, fps: float, scale: float | None = None, head_joint: str | None = None
) -> CharacterTrack:
    """A track file resampled to ``n_frames`` frames at ``fps``: (n_frames,) poses."""
    return load_track(path, scale, head_joint).to_frames(n_frames, fps)
