"""Run the installed ``cinecam generate`` from Blender and describe the scene to it.

The command is ``cinecam generate PROMPT -o <temp>/shot.json --num-samples N --seed S
[--seconds T] [--start-keyframe=K] [--end-keyframe=K] [--character-position X,Y,Z
--character-heading DEG --character-height H]``: keyframes are written ``--flag=value`` so a
negative first number is not read as an option; the character's head, heading and height are
in cinecam's world (+Y up), converted from the active object (see :func:`character_from_object`).
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile

from . import shot


class GenerateError(RuntimeError):
    """cinecam could not be found or run (one line for the user)."""


def find_executable(prefs=None) -> str:
    """The cinecam command: the add-on preference's path, else ``cinecam`` on PATH.

    Raises:
        GenerateError: neither exists, with what to do about it.
    """
    configured = getattr(prefs, "executable", "") if prefs is not None else ""
    if configured:
        import bpy

        path = bpy.path.abspath(configured)
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
        raise GenerateError(
            f"cinecam executable {path} not found or not executable: fix it in Edit > "
            "Preferences > Add-ons > cinecam"
        )
    found = shutil.which("cinecam")
    if found is None:
        raise GenerateError(
            "cinecam not found: install it (pip install cinecam) and set its path "
            "(e.g. /path/to/.venv/bin/cinecam) in Edit > Preferences > Add-ons > cinecam"
        )
    return found


def character_from_object(obj):
    """Head centre (Blender world, m), heading (radians about +Z, 0 faces -Y) and height (m)
    of a character object.

    An empty is the head itself (height 1.8 m). An armature's head is the midpoint of its first
    bone whose name contains "head"; otherwise, and for other objects, the head centre is at
    cinecam's HEAD_HEIGHT_RATIO of the world bounding box's height, over its centre. The
    heading is where the object's local -Y points, projected on the ground.
    """
    from mathutils import Vector

    m = obj.matrix_world
    fwd = m.to_3x3() @ Vector((0.0, -1.0, 0.0))
    heading = math.atan2(fwd.x, -fwd.y) if math.hypot(fwd.x, fwd.y) > 1e-9 else 0.0
    if obj.type == "EMPTY":
        return tuple(m.translation), heading, 1.8
    corners = [m @ Vector(c) for c in obj.bound_box]
    lo = [min(c[k] for c in corners) for k in range(3)]
    hi = [max(c[k] for c in corners) for k in range(3)]
    height = hi[2] - lo[2]
    if height <= 1e-6:
        raise GenerateError(f"{obj.name}: has no height to use as the character")
    head = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] + shot.HEAD_HEIGHT_RATIO * height)
    if obj.type == "ARMATURE":
        bones = [b for b in obj.pose.bones if "head" in b.name.lower()]
        if bones:
            b = bones[0]
            head = tuple(m @ ((b.head + b.tail) / 2))
    return head, heading, height


def _scene_character(context):
    obj = context.active_object
    if obj is None or obj.type == "CAMERA":
        raise GenerateError("select the character (an object or armature) as the active object")
    return character_from_object(obj)


def framing_from_scene(context) -> list[float]:
    """The scene camera's keyframe (7 numbers, see :func:`shot.keyframe_from_camera`) around
    the active object as the character (or cinecam's default character when none is used)."""
    scene, s = context.scene, context.scene.cinecam
    cam = scene.camera
    if cam is None:
        raise GenerateError("the scene has no camera to take the framing from")
    if s.use_character:
        head, heading, height = _scene_character(context)
    else:
        head, heading, height = (0.0, 0.0, shot.HEAD_HEIGHT_RATIO * 1.8), 0.0, 1.8
    aspect = (scene.render.resolution_x * scene.render.pixel_aspect_x) / (
        scene.render.resolution_y * scene.render.pixel_aspect_y
    )
    data = cam.data
    if data.sensor_fit == "VERTICAL" or (data.sensor_fit == "AUTO" and aspect < 1):
        sensor_v = data.sensor_height if data.sensor_fit == "VERTICAL" else data.sensor_width
    else:
        sensor_v = data.sensor_width / aspect
    fov = shot.fov_from_focal_length(data.lens, sensor_v)
    loc, rot, _ = cam.matrix_world.decompose()
    return shot.keyframe_from_camera(tuple(loc), tuple(rot), fov, aspect, head, heading, height)


def command(context, exe: str, settings, out: str) -> list[str]:
    """The ``cinecam generate`` command line for the panel's settings."""
    s = settings
    if not s.prompt.strip():
        raise GenerateError("type a prompt first")
    cmd = [exe, "generate", s.prompt, "-o", out, "--num-samples", str(s.num_samples),
           "--seed", str(s.seed)]  # fmt: skip
    if s.seconds > 0:
        cmd += ["--seconds", repr(float(s.seconds))]
    for which in ("start", "end"):
        if getattr(s, f"use_{which}") and getattr(s, f"{which}_keyframe").strip():
            cmd.append(f"--{which}-keyframe={getattr(s, f'{which}_keyframe').strip()}")
    if s.use_character:
        head, heading, height = _scene_character(context)
        x, y, z = shot.z_up_to_y_up(head)
        cmd += [f"--character-position={x!r},{y!r},{z!r}",
                f"--character-heading={math.degrees(heading)!r}",
                "--character-height", repr(float(height))]  # fmt: skip
    return cmd


def run_generate(context, exe: str, settings, timeout_s: float = 600.0) -> str:
    """Run cinecam generate; returns the path of the JSON it wrote (in a new temp folder).

    Raises:
        GenerateError: cinecam failed (its last error line) or ran past ``timeout_s``.
    """
    out = os.path.join(tempfile.mkdtemp(prefix="cinecam-"), "shot.json")
    cmd = command(context, exe, settings, out)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise GenerateError(f"cinecam generate ran past {timeout_s:.0f} s") from None
    except OSError as exc:
        raise GenerateError(f"cannot run {exe}: {exc.strerror}") from None
    if proc.returncode != 0 or not os.path.isfile(out):
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        raise GenerateError(lines[-1] if lines else f"cinecam exited with {proc.returncode}")
    return out
