"""The Trajectory type and its files (versioned JSON, NPZ for batches).

A :class:`Trajectory` is N local 5-DoF frames ``(x, y, z, px, py)`` (see
:mod:`cinecam.geometry.conventions`), optionally a per-frame lens ``(fov_deg, roll_deg)``, plus
what is needed to place them in a world: fps, the vertical FOV (of every frame when there is no
per-frame lens), the aspect, the character height (metres per local unit) and the character track
(head centre + heading per frame; None = a character standing still at the world origin facing
+Z, head at 0.9 x height). Provenance (prompt, seed, model, motion_length) is optional.

JSON file, one trajectory (``"format": "cinecam.trajectory", "version": 2``)::

    {
      "format": "cinecam.trajectory",
      "version": 2,
      "fps": 30.0,
      "fov_deg": 45.0,                 vertical field of view of frame 0, degrees
      "aspect": 1.7777777777777777,    width / height
      "character_height": 1.8,         metres per local unit
      "conventions": {...},            CONVENTION_SUMMARY of cinecam.geometry.conventions
      "n_frames": 60,
      "provenance": {"prompt": "...", "seed": 0, "model": "...", "motion_length": 60},  optional
      "extra": {...},                  optional, free-form JSON
      "frames": [
        {"local": [x, y, z, px, py],   character heights / normalised screen
         "position": [x, y, z],        world camera position, metres
         "quaternion": [x, y, z, w],   rotation world_from_camera, glTF camera axes
         "head": [x, y, z],            world head centre, metres
         "heading": psi,               character heading, radians (faces (sin psi, 0, cos psi))
         "fov_deg": 45.0,              this frame's vertical field of view, degrees
         "roll_deg": 0.0},             this frame's roll, degrees (conventions.py: sign)
        ...
      ]
    }

Version 1 files (no per-frame ``fov_deg`` / ``roll_deg``) still read: every frame then has the
top-level ``fov_deg`` and no roll.

Only ``format``, ``version`` and each frame's ``local`` are required to read a file; missing
parameters take the defaults and a missing ``head`` / ``heading`` means the default static
character. ``position`` and ``quaternion`` are derived data for other tools: when present they
must agree with the local frame (1e-4 m, 1e-4 rad), so an edited file cannot silently disagree
with itself.

JSON batch: ``{"format": "cinecam.trajectories", "version": 2, "trajectories": [<one
trajectory object as above>, ...]}``.

NPZ (one trajectory or a batch; ``numpy.load(path, allow_pickle=False)`` reads it): arrays
``local (F, 5)``, ``position (F, 3)``, ``quaternion (F, 4)``, ``head (F, 3)``, ``heading (F,)``,
``lens (F, 2)`` (fov_deg, roll_deg; absent in version 1) for all F frames of all trajectories end
to end, ``offsets (B + 1,)`` int64 (trajectory b is
rows ``offsets[b]:offsets[b + 1]``), and ``meta``, a 0-d string array holding JSON:
``{"format": "cinecam.trajectories", "version": 2, "conventions": {...}, "trajectories":
[{"fps", "fov_deg", "aspect", "character_height", "n_frames", "provenance"?, "extra"?}, ...]}``.

Every file is written atomically; loading validates and raises :class:`InputError` with one
line naming the file and the field or frame (frames are numbered from 0).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from cinecam.atomic import atomic_path, atomic_write_text
from cinecam.errors import NPZ_READ_ERRORS, InputError
from cinecam.geometry.character import (
    CharacterTrack,
    WorldPoses,
    check_local,
    positive_number,
    world_from_local,
)
from cinecam.geometry.conventions import (
    CONVENTION_SUMMARY,
    DEFAULT_ASPECT,
    DEFAULT_CHARACTER_HEIGHT_M,
    DEFAULT_FOV_DEG,
    DEFAULT_FPS,
    check_lens,
    constant_lens,
    tan_half_fovs,
)
from cinecam.structured_files import (
    MAX_DATA_BYTES,
    check_npz_members,
    excerpt,
    parse_json,
    read_text,
)

FORMAT = "cinecam.trajectory"
BATCH_FORMAT = "cinecam.trajectories"
VERSION = 2
#: Tolerances for stored world poses against the ones derived from the local frames.
POSITION_TOLERANCE_M = 1e-4
ROTATION_TOLERANCE_RAD = 1e-4
PROVENANCE_FIELDS = ("prompt", "seed", "model", "motion_length")
_PARAMS = ("fps", "fov_deg", "aspect", "character_height")


@dataclass
class Trajectory:
    """A camera trajectory around a character.

    Attributes:
        local: (N, 5) float64 frames (x, y, z, px, py); positions in character heights.
        fps: frames per second.
        fov_deg: vertical field of view, degrees.
        aspect: image width / height.
        character_height: metres per local unit.
        track: the character's head and heading; None = static at the origin, heading 0
            (:meth:`CharacterTrack.static`).
        lens: (N, 2) float64 (fov_deg, roll_deg) per frame, or None: every frame has
            ``fov_deg`` and roll 0. When given, ``fov_deg`` is set to frame 0's field of view.
        prompt, seed, model: optional provenance of a generated trajectory.
        motion_length: optional number of frames of motion before the static padding.
        extra: free-form JSON-serialisable metadata.
    """

    local: np.ndarray
    fps: float = DEFAULT_FPS
    fov_deg: float = DEFAULT_FOV_DEG
    aspect: float = DEFAULT_ASPECT
    character_height: float = DEFAULT_CHARACTER_HEIGHT_M
    track: CharacterTrack | None = None
    lens: np.ndarray | None = None
    prompt: str | None = None
    seed: int | None = None
    model: str | None = None
    motion_length: int | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        try:
            self.local = np.asarray(self.local, np.float64)
        except (TypeError, ValueError) as exc:
            raise InputError(f"local frames are not numeric: {exc}") from None
        if self.lens is not None:
            try:
                self.lens = np.asarray(self.lens, np.float64)
            except (TypeError, ValueError) as exc:
                raise InputError(f"lens is not numeric: {exc}") from None
            if self.lens.ndim == 2 and self.lens.shape[1:] == (2,) and len(self.lens):
                self.fov_deg = float(self.lens[0, 0])

    @property
    def n_frames(self) -> int:
        return int(self.local.shape[0]) if self.local.ndim >= 1 else 0

    @property
    def lens_frames(self) -> np.ndarray:
        """(N, 2) float64 (fov_deg, roll_deg) of every frame (the constant lens when unset)."""
        if self.lens is None:
            return constant_lens(self.n_frames, float(self.fov_deg), 0.0)
        return self.lens

    @property
    def fovs(self) -> np.ndarray:
        """(N,) vertical field of view per frame, degrees."""
        return self.lens_frames[:, 0]

    @property
    def rolls(self) -> np.ndarray:
        """(N,) roll per frame, degrees."""
        return self.lens_frames[:, 1]

    @property
    def lens_animated(self) -> bool:
        """True when the field of view changes or the roll is not zero on some frame."""
        lens = self.lens_frames
        return bool(np.any(lens[:, 0] != lens[0, 0]) or np.any(lens[:, 1] != 0.0))

    @property
    def duration_s(self) -> float:
        return self.n_frames / float(self.fps)

    def character(self) -> CharacterTrack:
        """The character track over this trajectory's frames (the default one when unset)."""
        track = self.track or CharacterTrack.static(character_height=self.character_height)
        return track.frames(self.n_frames)

    def world(self) -> WorldPoses:
        """World camera poses (N frames): position metres, quaternion xyzw world_from_camera."""
        lens = self.lens_frames
        return world_from_local(
            self.local, self.character(), self.character_height, lens[:, 0], self.aspect, lens[:, 1]
        )

    def validate(self, where: str = "") -> Trajectory:
        """Check everything a file or a user can get wrong; returns self.

        Args:
            where: prefix for messages, e.g. a file name.

        Raises:
            InputError: one line, e.g. ``"frame 12: px 1.7 is outside [-1, 1]"``.
        """
        pre = f"{where}: " if where else ""
        try:
            check_local(self.local)
            for name in _PARAMS:
                positive_number(getattr(self, name), name)
            tan_half_fovs(float(self.fov_deg), float(self.aspect))
            if self.lens is not None:
                check_lens(self.lens, self.n_frames)
            if self.track is not None:
                self.track.frames(self.n_frames)
            if self.prompt is not None and not isinstance(self.prompt, str):
                raise InputError(f"prompt must be text, got {self.prompt!r}")
            if self.model is not None and not isinstance(self.model, str):
                raise InputError(f"model must be text, got {self.model!r}")
            if self.seed is not None and not _is_int(self.seed):
                raise InputError(f"seed must be an integer, got {self.seed!r}")
            if self.motion_length is not None and not (
                _is_int(self.motion_length) and 0 <= self.motion_length <= self.n_frames
            ):
                raise InputError(
                    f"motion_length must be an integer in [0, {self.n_frames}], "
                    f"got {self.motion_length!r}"
                )
            if not isinstance(self.extra, dict):
                raise InputError(f"extra must be a JSON object, got {type(self.extra).__name__}")
        except InputError as exc:
            raise InputError(pre + str(exc)) from None
        return self

    # ----- files -----------------------------------------------------------------------------

    def save(self, path) -> None:
        """Write to ``path`` (.json or .npz, atomically), after :meth:`validate`."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".json":
            self.validate()
            atomic_write_text(path, _format_single_json(_to_doc(self)))
        elif suffix == ".npz":
            save_trajectories([self], path)
        else:
            raise InputError(f"{path}: unknown trajectory file type '{path.suffix}' (.json, .npz)")

    @classmethod
    def load(cls, path) -> Trajectory:
        """Read one trajectory from a .json or .npz file (validated)."""
        trajs = load_trajectories(path)
        if len(trajs) != 1:
            raise InputError(
                f"{path}: holds {len(trajs)} trajectories, expected one (use load_trajectories)"
            )
        return trajs[0]


def save_trajectories(trajectories: Sequence[Trajectory], path) -> None:
    """Write a batch (.npz or .json, atomically); every trajectory is validated first."""
    path = Path(path)
    trajectories = list(trajectories)
    if not trajectories:
        raise InputError(f"{path}: no trajectories to write")
    for b, t in enumerate(trajectories):
        t.validate(f"trajectory {b}" if len(trajectories) > 1 else "")
    suffix = path.suffix.lower()
    if suffix == ".json":
        doc = {"format": BATCH_FORMAT, "version": VERSION}
        doc["trajectories"] = [_to_doc(t) for t in trajectories]
        try:
            text = json.dumps(doc, separators=(",", ":"), allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"{path}: trajectory metadata is not JSON-serialisable: {exc}"
            ) from None
        atomic_write_text(path, text + "\n")
    elif suffix == ".npz":
        _save_npz(trajectories, path)
    else:
        raise InputError(f"{path}: unknown trajectory file type '{path.suffix}' (.json, .npz)")


def load_trajectories(path) -> list[Trajectory]:
    """Read every trajectory of a .json (single or batch) or .npz file, validated."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".json", ".npz"):
        raise InputError(f"{path}: unknown trajectory file type '{path.suffix}' (.json, .npz)")
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    if suffix == ".json":
        return _load_json(path)
    return _load_npz(path)


# ----- JSON ---------------------------------------------------------------------------------


def _is_int(value) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool)


def _provenance(t: Trajectory) -> dict:
    prov = {k: getattr(t, k) for k in PROVENANCE_FIELDS if getattr(t, k) is not None}
    return {k: int(v) if _is_int(v) else v for k, v in prov.items()}


def _params(t: Trajectory) -> dict:
    return {name: float(getattr(t, name)) for name in _PARAMS}


def _to_doc(t: Trajectory) -> dict:
    poses = t.world()
    track = t.character()
    doc = {"format": FORMAT, "version": VERSION, **_params(t)}
    doc["conventions"] = dict(CONVENTION_SUMMARY)
    doc["n_frames"] = t.n_frames
    if prov := _provenance(t):
        doc["provenance"] = prov
    if t.extra:
        doc["extra"] = t.extra
    lens = t.lens_frames
    doc["frames"] = [
        {
            "local": t.local[i].tolist(),
            "position": poses.position[i].tolist(),
            "quaternion": poses.quaternion[i].tolist(),
            "head": track.head[i].tolist(),
            "heading": float(track.heading[i]),
            "fov_deg": float(lens[i, 0]),
            "roll_deg": float(lens[i, 1]),
        }
        for i in range(t.n_frames)
    ]
    return doc


def _format_single_json(doc: dict) -> str:
    """Indented header, one frame per line."""
    frames = doc["frames"]
    header = {k: v for k, v in doc.items() if k != "frames"}
    try:
        text = json.dumps(header, indent=2, allow_nan=False)
        lines = [json.dumps(f, allow_nan=False) for f in frames]
    except (TypeError, ValueError) as exc:
        raise InputError(f"trajectory metadata is not JSON-serialisable: {exc}") from None
    return text[:-2] + ',\n  "frames": [\n    ' + ",\n    ".join(lines) + "\n  ]\n}\n"


def _load_json(path: Path) -> list[Trajectory]:
    doc = parse_json(read_text(path, "trajectory file", MAX_DATA_BYTES), str(path))
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a JSON object at the top level")
    fmt = doc.get("format")
    if fmt == FORMAT:
        return [_from_doc(doc, f"{path}")]
    if fmt == BATCH_FORMAT:
        _check_version(doc, f"{path}")
        items = doc.get("trajectories")
        if not isinstance(items, list) or not items:
            raise InputError(f"{path}: field 'trajectories' must be a non-empty list")
        return [_from_doc(d, f"{path}: trajectory {b}") for b, d in enumerate(items)]
    raise InputError(
        f"{path}: field 'format' is {excerpt(fmt)}, expected '{FORMAT}' or '{BATCH_FORMAT}'"
    )


def _check_version(doc: dict, where: str) -> None:
    version = doc.get("version")
    if not _is_int(version):
        raise InputError(f"{where}: field 'version' must be an integer, got {excerpt(version)}")
    if version > VERSION:
        raise InputError(
            f"{where}: version {version} is newer than this cinecam reads ({VERSION}); upgrade"
        )


def _number_list(value, n: int, where: str, name: str) -> list[float]:
    ok = isinstance(value, list) and len(value) == n
    ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    if not ok:
        got = f"{len(value)} values" if isinstance(value, list) else excerpt(value)
        raise InputError(f"{where}: '{name}' must be a list of {n} numbers, got {got}")
    return [float(v) for v in value]


def _read_params(doc: dict, where: str) -> dict:
    defaults = {
        "fps": DEFAULT_FPS,
        "fov_deg": DEFAULT_FOV_DEG,
        "aspect": DEFAULT_ASPECT,
        "character_height": DEFAULT_CHARACTER_HEIGHT_M,
    }
    params = {}
    for name, default in defaults.items():
        value = doc.get(name, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{where}: field '{name}' must be a number, got {excerpt(value)}")
        params[name] = float(value)
    prov = doc.get("provenance", {})
    if not isinstance(prov, dict):
        raise InputError(f"{where}: field 'provenance' must be an object")
    params.update({k: prov.get(k) for k in PROVENANCE_FIELDS})
    extra = doc.get("extra", {})
    if not isinstance(extra, dict):
        raise InputError(f"{where}: field 'extra' must be an object")
    params["extra"] = extra
    return params


def _from_doc(doc, where: str) -> Trajectory:
    if not isinstance(doc, dict):
        raise InputError(f"{where}: expected a JSON object")
    if doc.get("format") != FORMAT:
        raise InputError(
            f"{where}: field 'format' is {excerpt(doc.get('format'))}, expected '{FORMAT}'"
        )
    _check_version(doc, where)
    params = _read_params(doc, where)
    frames = doc.get("frames")
    if not isinstance(frames, list) or not frames:
        raise InputError(f"{where}: field 'frames' must be a non-empty list")
    local, position, quaternion, head, heading, lens = [], [], [], [], [], []
    for i, f in enumerate(frames):
        fw = f"{where}: frame {i}"
        if not isinstance(f, dict):
            raise InputError(f"{fw}: expected an object with 'local'")
        local.append(_number_list(f.get("local"), 5, fw, "local"))
        if "head" in f or "heading" in f:
            head.append(_number_list(f.get("head"), 3, fw, "head"))
            psi = f.get("heading")
            if isinstance(psi, bool) or not isinstance(psi, int | float):
                raise InputError(f"{fw}: 'heading' must be a number (radians), got {excerpt(psi)}")
            heading.append(float(psi))
        if "fov_deg" in f or "roll_deg" in f:
            pair = [f.get("fov_deg", params["fov_deg"]), f.get("roll_deg", 0.0)]
            lens.append(_number_list(pair, 2, fw, "fov_deg' and 'roll_deg"))
        if "position" in f or "quaternion" in f:
            position.append(_number_list(f.get("position"), 3, fw, "position"))
            quaternion.append(_number_list(f.get("quaternion"), 4, fw, "quaternion"))
    n = len(frames)
    for name, values in (("head", head), ("position", position), ("fov_deg", lens)):
        if values and len(values) != n:
            raise InputError(f"{where}: '{name}' is given for {len(values)} of {n} frames")
    n_frames = doc.get("n_frames", n)
    if n_frames != n:
        raise InputError(
            f"{where}: field 'n_frames' is {excerpt(n_frames)} but there are {n} frames"
        )
    track = _compact_track(np.array(head), np.array(heading), where) if head else None
    lens_arr = np.array(lens) if lens else None
    traj = Trajectory(np.array(local), track=track, lens=lens_arr, **params).validate(where)
    if position:
        _check_world(traj, np.array(position), np.array(quaternion), where)
    return traj


def _compact_track(head: np.ndarray, heading: np.ndarray, where: str) -> CharacterTrack:
    """A per-frame track; a constant one becomes a one-pose (static) track."""
    try:
        track = CharacterTrack(head, heading)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    if np.all(head == head[0]) and np.all(heading == heading[0]):
        return CharacterTrack(head[:1], heading[:1])
    return track


def _check_world(traj: Trajectory, position, quaternion, where: str) -> None:
    poses = traj.world()
    err_pos = np.linalg.norm(poses.position - position, axis=-1)  # (N,)
    norm = np.linalg.norm(quaternion, axis=-1)
    bad_q = np.flatnonzero(~(norm > 1e-9))
    if bad_q.size:
        raise InputError(f"{where}: frame {int(bad_q[0])}: 'quaternion' is zero or not finite")
    dot = np.abs(np.sum(poses.quaternion * quaternion, -1)) / norm
    err_rot = 2.0 * np.arccos(np.clip(dot, -1.0, 1.0))  # (N,) radians
    for name, err, tol, unit in (
        ("position", err_pos, POSITION_TOLERANCE_M, "m"),
        ("quaternion", err_rot, ROTATION_TOLERANCE_RAD, "rad"),
    ):
        bad = np.flatnonzero(~(err <= tol))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{where}: frame {i}: '{name}' disagrees with the local frame and character "
                f"by {err[i]:.3g} {unit} (tolerance {tol:g})"
            )


# ----- NPZ ----------------------------------------------------------------------------------

_NPZ_ARRAYS = {"local": 5, "position": 3, "quaternion": 4, "head": 3, "heading": None}
#: Arrays of version 2 that a version-1 file lacks.
_NPZ_OPTIONAL = {"lens": 2}


def _save_npz(trajectories: list[Trajectory], path: Path) -> None:
    metas, arrays = [], {k: [] for k in (*_NPZ_ARRAYS, *_NPZ_OPTIONAL)}
    for t in trajectories:
        poses, track = t.world(), t.character()
        meta = {**_params(t), "n_frames": t.n_frames}
        if prov := _provenance(t):
            meta["provenance"] = prov
        if t.extra:
            meta["extra"] = t.extra
        metas.append(meta)
        arrays["local"].append(t.local)
        arrays["position"].append(poses.position)
        arrays["quaternion"].append(poses.quaternion)
        arrays["head"].append(track.head)
        arrays["heading"].append(track.heading)
        arrays["lens"].append(t.lens_frames)
    doc = {
        "format": BATCH_FORMAT,
        "version": VERSION,
        "conventions": dict(CONVENTION_SUMMARY),
        "trajectories": metas,
    }
    try:
        meta_text = json.dumps(doc, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{path}: trajectory metadata is not JSON-serialisable: {exc}") from None
    lengths = [t.n_frames for t in trajectories]
    out = {k: np.concatenate(v, axis=0) for k, v in arrays.items()}  # (F, ...) end to end
    out["offsets"] = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)  # (B + 1,)
    out["meta"] = np.array(meta_text)
    with atomic_path(path) as tmp:
        np.savez(tmp, **out)


def _load_npz(path: Path) -> list[Trajectory]:
    # shapes and sizes from the headers first: nothing is inflated before they are checked
    shapes = check_npz_members(path, MAX_DATA_BYTES, {"meta": (), "offsets": (None,)})
    _check_npz_shapes(path, shapes)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except NPZ_READ_ERRORS as exc:
        raise InputError(f"{path}: not a readable NPZ file ({type(exc).__name__})") from None
    missing = [k for k in (*_NPZ_ARRAYS, "offsets", "meta") if k not in data]
    if missing:
        raise InputError(f"{path}: not a cinecam NPZ file (missing array '{missing[0]}')")
    if data["meta"].dtype.kind != "U":
        raise InputError(f"{path}: array 'meta' is not text")
    doc = parse_json(str(data["meta"]), f"{path}: array 'meta'")
    if not isinstance(doc, dict) or doc.get("format") != BATCH_FORMAT:
        raise InputError(f"{path}: array 'meta' is not a '{BATCH_FORMAT}' header")
    _check_version(doc, str(path))
    metas = doc.get("trajectories")
    offsets = data["offsets"]
    if not isinstance(metas, list) or not metas:
        raise InputError(f"{path}: 'meta' lists no trajectories")
    total = len(data["local"])
    if (
        offsets.ndim != 1
        or offsets.dtype.kind not in "iu"
        or len(offsets) != len(metas) + 1
        or offsets[0] != 0
        or offsets[-1] != total
        or np.any(np.diff(offsets) <= 0)
    ):
        raise InputError(f"{path}: array 'offsets' does not match {len(metas)} trajectories")
    for name, width in (*_NPZ_ARRAYS.items(), *_NPZ_OPTIONAL.items()):
        if name not in data:
            continue
        shape = (total,) if width is None else (total, width)
        if data[name].shape != shape or data[name].dtype.kind not in "fiu":
            raise InputError(f"{path}: array '{name}' must be numeric with shape {shape}")
    out = []
    for b, meta in enumerate(metas):
        where = f"{path}: trajectory {b}" if len(metas) > 1 else str(path)
        if not isinstance(meta, dict):
            raise InputError(f"{where}: metadata must be an object")
        rows = slice(int(offsets[b]), int(offsets[b + 1]))
        if meta.get("n_frames", rows.stop - rows.start) != rows.stop - rows.start:
            raise InputError(f"{where}: 'n_frames' does not match 'offsets'")
        params = _read_params(meta, where)
        track = _compact_track(data["head"][rows], data["heading"][rows], where)
        lens = data["lens"][rows].astype(np.float64) if "lens" in data else None
        traj = Trajectory(data["local"][rows].astype(np.float64), track=track, lens=lens, **params)
        traj.validate(where)
        _check_world(traj, data["position"][rows], data["quaternion"][rows], where)
        out.append(traj)
    return out


def _check_npz_shapes(path: Path, shapes: dict) -> None:
    """The arrays' shapes, from their headers, agree with each other (before any is read)."""
    missing = [k for k in (*_NPZ_ARRAYS, "offsets", "meta") if k not in shapes]
    if missing:
        raise InputError(f"{path}: not a cinecam NPZ file (missing array '{missing[0]}')")
    total = (shapes["local"][0] or (None,))[0]
    for name, width in (*_NPZ_ARRAYS.items(), *_NPZ_OPTIONAL.items()):
        if name not in shapes:
            continue
        shape = (total,) if width is None else (total, width)
        if shapes[name][0] != shape or shapes[name][1].kind not in "fiu":
            raise InputError(f"{path}: array '{name}' must be numeric with shape {shape}")


def with_params(traj: Trajectory, **overrides) -> Trajectory:
    """A copy with the given fields replaced; ``None`` values are ignored. A ``fov_deg`` given
    for a trajectory with a per-frame lens replaces every frame's field of view (the roll stays)."""
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if "fov_deg" in overrides and traj.lens is not None and "lens" not in overrides:
        lens = traj.lens.copy()
        lens[:, 0] = float(overrides["fov_deg"])
        overrides["lens"] = lens
    return replace(traj, **overrides)
