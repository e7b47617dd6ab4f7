"""``.glb`` / ``.gltf``: an animated camera and a character stand-in for any glTF 2.0 viewer.

Axes and units: glTF is right-handed, +Y up, metres, and a glTF camera looks down its local -Z
with +Y up and +X right. That is exactly cinecam's world and camera convention
(:mod:`cinecam.geometry.conventions`), so positions and rotations are written unchanged: node
translation = the world camera position (m), node rotation = the quaternion world_from_camera,
in glTF's own ``[x, y, z, w]`` order. A glTF asset faces +Z, as a cinecam character of heading 0
does, so the stand-in's rotation is the heading about +Y: ``[0, sin(psi/2), 0, cos(psi/2)]``.

The file holds:
- node ``cinecam_camera`` with a perspective camera: ``yfov`` = frame 0's vertical FOV in
  radians, ``aspectRatio`` = width / height, ``znear`` = :data:`ZNEAR_M`, no ``zfar``
  (infinite); the node rotation includes the roll;
- node ``character``: a box body (feet to the top of the head, its origin at the head centre)
  with a small "nose" box on the side it faces, following the character track;
- one animation ``cinecam_shot``: translation and rotation channels of both nodes, LINEAR, one
  key per frame at ``time = frame / fps`` seconds; when the field of view changes over the
  shot, a fifth channel animates the camera's ``yfov`` (radians) through the
  ``KHR_animation_pointer`` extension (target path ``"pointer"``, pointer
  :data:`YFOV_POINTER`; listed in ``extensionsUsed``, not required: a viewer without it shows
  frame 0's field of view);
- the shot's timing in the asset's ``extras["cinecam"]`` (:func:`timing_extras`).
Values are float32 (glTF accessors), about 1e-7 relative precision. ``.glb`` stores the buffer
in the binary chunk; ``.gltf`` embeds it as a base64 data URI so the file stands alone.
"""

from __future__ import annotations

import base64
from pathlib import Path

import numpy as np
import pygltflib as gl

from cinecam.atomic import atomic_path
from cinecam.data.trajectory import Trajectory
from cinecam.geometry.character import HEAD_HEIGHT_RATIO
from cinecam.geometry.conventions import CONVENTION_ID
from cinecam.geometry.tracks import heading_quaternion

#: Near clipping plane, metres.
ZNEAR_M = 0.01
CAMERA_NODE = "cinecam_camera"
CHARACTER_NODE = "character"
ANIMATION = "cinecam_shot"
ANIMATION_POINTER = "KHR_animation_pointer"
#: JSON pointer of the animated property: the only camera's vertical field of view.
YFOV_POINTER = "/cameras/0/perspective/yfov"


def _box(lo, hi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A box with flat normals: positions (24, 3), normals (24, 3), triangle indices (36,)."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    positions, normals, indices = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = (axis + 1) % 3, (axis + 2) % 3  # e_u x e_v = e_axis
            if sign < 0:
                u, v = v, u  # keep the winding counter-clockwise seen from outside
            corners = []
            for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = np.where(sign > 0, hi, lo).copy()
                p[u] = hi[u] if du else lo[u]
                p[v] = hi[v] if dv else lo[v]
                corners.append(p)
            base = len(positions)
            positions += corners
            n = np.zeros(3)
            n[axis] = sign
            normals += [n] * 4
            indices += [base, base + 1, base + 2, base, base + 2, base + 3]
    return np.array(positions), np.array(normals), np.array(indices, np.uint16)


def character_mesh(character_height: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The stand-in in its own frame (origin = head centre, faces +Z), metres.

    Returns:
        positions (V, 3), normals (V, 3) float64, indices (I,) uint16.
    """
    h = character_height
    top = (1.0 - HEAD_HEIGHT_RATIO) * h
    body = _box((-0.15 * h, -HEAD_HEIGHT_RATIO * h, -0.08 * h), (0.15 * h, top, 0.08 * h))
    nose = _box((-0.03 * h, -0.03 * h, 0.08 * h), (0.03 * h, 0.03 * h, 0.14 * h))
    offset = len(body[0])
    return (
        np.concatenate([body[0], nose[0]]),
        np.concatenate([body[1], nose[1]]),
        np.concatenate([body[2], nose[2] + offset]).astype(np.uint16),
    )


class _Blob:
    """Accumulates 4-byte-aligned buffer views and their accessors."""

    def __init__(self, doc: gl.GLTF2):
        self.doc, self.data = doc, bytearray()

    def add(self, array: np.ndarray, accessor_type: str, target: int | None = None, bounds=False):
        array = np.ascontiguousarray(array)
        component = gl.UNSIGNED_SHORT if array.dtype == np.uint16 else gl.FLOAT
        if component == gl.FLOAT:
            array = array.astype(np.float32)
        offset = len(self.data)
        self.data += array.tobytes()
        self.data += b"\0" * (-len(self.data) % 4)
        self.doc.bufferViews.append(
            gl.BufferView(buffer=0, byteOffset=offset, byteLength=array.nbytes, target=target)
        )
        flat = array.reshape(len(array), -1)  # (count, components)
        accessor = gl.Accessor(
            bufferView=len(self.doc.bufferViews) - 1,
            componentType=component,
            count=len(array),
            type=accessor_type,
        )
        if bounds:
            accessor.min = [float(v) for v in flat.min(0)]
            accessor.max = [float(v) for v in flat.max(0)]
        self.doc.accessors.append(accessor)
        return len(self.doc.accessors) - 1


def timing_extras(traj: Trajectory) -> dict:
    """The asset's ``extras["cinecam"]``: conventions id and the shot's timing (glTF has no
    frame rate): ``fps``, ``frame_start`` = 0, ``frame_end`` = N - 1, ``n_frames``; frame n is
    at time n / fps. The cinecam Blender add-on reads it to set the scene's rate and range."""
    return {
        "conventions": CONVENTION_ID,
        "fps": float(traj.fps),
        "frame_start": 0,
        "frame_end": traj.n_frames - 1,
        "n_frames": traj.n_frames,
    }


def build_gltf(traj: Trajectory) -> tuple[gl.GLTF2, bytes]:
    """The glTF document and its binary buffer for one (validated) trajectory."""
    poses, track = traj.world(), traj.character()
    n = traj.n_frames
    doc = gl.GLTF2(asset=gl.Asset(version="2.0", generator="cinecam"))
    doc.extras = {"cinecam": timing_extras(traj)}
    blob = _Blob(doc)

    camera_q = poses.quaternion / np.linalg.norm(poses.quaternion, axis=-1, keepdims=True)
    char_q = heading_quaternion(track.heading)
    times = blob.add(np.arange(n) / float(traj.fps), gl.SCALAR, bounds=True)
    cam_t = blob.add(poses.position, gl.VEC3)
    cam_r = blob.add(camera_q, gl.VEC4)
    char_t = blob.add(track.head, gl.VEC3)
    char_r = blob.add(char_q, gl.VEC4)
    yfov = np.radians(np.asarray(poses.fov_deg, np.float64))  # (N,)
    animated_fov = bool(np.ptp(yfov) > 0)
    fov_out = blob.add(yfov, gl.SCALAR) if animated_fov else None
    positions, normals, indices = character_mesh(float(traj.character_height))
    pos = blob.add(positions, gl.VEC3, gl.ARRAY_BUFFER, bounds=True)
    nrm = blob.add(normals, gl.VEC3, gl.ARRAY_BUFFER)
    idx = blob.add(indices, gl.SCALAR, gl.ELEMENT_ARRAY_BUFFER)

    doc.cameras = [
        gl.Camera(
            name=CAMERA_NODE,
            type="perspective",
            perspective=gl.Perspective(
                yfov=float(yfov[0]),
                aspectRatio=float(traj.aspect),
                znear=ZNEAR_M,
            ),
        )
    ]
    doc.meshes = [
        gl.Mesh(
            name="character_stand_in",
            primitives=[
                gl.Primitive(attributes=gl.Attributes(POSITION=pos, NORMAL=nrm), indices=idx)
            ],
        )
    ]
    doc.nodes = [
        gl.Node(
            name=CAMERA_NODE,
            camera=0,
            translation=[float(v) for v in poses.position[0]],
            rotation=[float(v) for v in camera_q[0]],
        ),
        gl.Node(
            name=CHARACTER_NODE,
            mesh=0,
            translation=[float(v) for v in track.head[0]],
            rotation=[float(v) for v in char_q[0]],
        ),
    ]
    doc.scenes = [gl.Scene(name="cinecam", nodes=[0, 1])]
    doc.scene = 0
    samplers, channels = [], []
    for node, path, output in ((0, "translation", cam_t), (0, "rotation", cam_r),
                               (1, "translation", char_t), (1, "rotation", char_r)):  # fmt: skip
        samplers.append(gl.AnimationSampler(input=times, output=output, interpolation="LINEAR"))
        channels.append(
            gl.AnimationChannel(
                sampler=len(samplers) - 1, target=gl.AnimationChannelTarget(node=node, path=path)
            )
        )
    if animated_fov:
        samplers.append(gl.AnimationSampler(input=times, output=fov_out, interpolation="LINEAR"))
        pointer = {ANIMATION_POINTER: {"pointer": YFOV_POINTER}}
        channels.append(
            gl.AnimationChannel(
                sampler=len(samplers) - 1,
                target=gl.AnimationChannelTarget(path="pointer", extensions=pointer),
            )
        )
        doc.extensionsUsed = [ANIMATION_POINTER]
    doc.animations = [gl.Animation(name=ANIMATION, samplers=samplers, channels=channels)]
    return doc, bytes(blob.data)


def write_gltf(traj: Trajectory, path: Path) -> None:
    """Write ``.glb`` (binary) or ``.gltf`` (JSON, embedded buffer), atomically, after validation."""
    traj.validate()
    doc, data = build_gltf(traj)
    if Path(path).suffix.lower() == ".glb":
        doc.buffers = [gl.Buffer(byteLength=len(data))]
        doc.set_binary_blob(data)
        with atomic_path(path) as tmp:
            doc.save_binary(str(tmp))
    else:
        uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode("ascii")
        doc.buffers = [gl.Buffer(byteLength=len(data), uri=uri)]
        with atomic_path(path) as tmp:
            doc.save_json(str(tmp))
