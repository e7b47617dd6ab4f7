"""Build a cinecam shot in a Blender scene: the keyed camera and the character stand-in.

The camera gets one LINEAR key per cinecam frame on location, rotation_quaternion (roll
included) and its lens (``data.lens``, sensor fit VERTICAL), and becomes the scene camera. The
stand-in ``<name>_character`` is a box body (feet to the top of the head, its origin at the head
centre) with a small "nose" box on the side it faces, keyed on location and heading (rotation
about +Z), as in cinecam's glTF export.

Timing: cinecam frame ``i`` is keyed at scene frame ``frame_start + i`` when the scene's frame
rate is set to the shot's (``set_timing``: frame rate, frame range and resolution aspect); when
the scene's own rate is kept, keys land at ``frame_start + i * scene_fps / shot_fps`` so the
shot still lasts as long as it should.
"""

from __future__ import annotations

import bpy

from . import shot

#: Objects made by an import carry this custom property (the source file's path).
SOURCE_PROP = "cinecam_source"
SAMPLE_PROP = "cinecam_sample"


def scene_fps(scene) -> float:
    """The scene's frame rate in frames per second (fps / fps_base)."""
    return scene.render.fps / scene.render.fps_base


def timing_differs(scene, fps: float, n_frames: int) -> bool:
    """True when the scene's frame rate or range is not the shot's (from the scene's start)."""
    end = scene.frame_start + n_frames - 1
    return abs(scene_fps(scene) - fps) > 1e-6 or scene.frame_end != end


def set_scene_timing(scene, fps: float, n_frames: int, aspect: float | None = None) -> None:
    """Scene frame rate = ``fps``, range = frame_start .. frame_start + n_frames - 1, and (when
    ``aspect`` is given) a resolution of IMAGE_HEIGHT_PX rows at that aspect."""
    scene.render.fps = max(1, round(fps))
    scene.render.fps_base = scene.render.fps / fps
    scene.frame_end = scene.frame_start + n_frames - 1
    if aspect is not None:
        scene.render.resolution_y = shot.IMAGE_HEIGHT_PX
        scene.render.resolution_x = round(shot.IMAGE_HEIGHT_PX * aspect)
        scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0


def _box(lo, hi):
    """Vertices and quad faces of an axis-aligned box."""
    verts = [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return verts, faces


def stand_in_mesh(name: str, character_height: float):
    """The character stand-in mesh in its own frame (Blender axes, origin at the head centre,
    facing -Y): the glTF export's boxes, metres."""
    h = character_height
    top, low = (1.0 - shot.HEAD_HEIGHT_RATIO) * h, -shot.HEAD_HEIGHT_RATIO * h
    parts = [
        _box((-0.15 * h, -0.08 * h, low), (0.15 * h, 0.08 * h, top)),
        _box((-0.03 * h, -0.14 * h, -0.03 * h), (0.03 * h, -0.08 * h, 0.03 * h)),  # nose
    ]
    verts, faces = [], []
    for v, f in parts:
        faces += [tuple(i + len(verts) for i in face) for face in f]
        verts += v
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    return mesh


def _frames(scene, data, set_timing: bool) -> list[float]:
    step = 1.0 if set_timing else scene_fps(scene) / data["fps"]
    return [scene.frame_start + i * step for i in range(data["n_frames"])]


def _linear(id_block) -> None:
    anim = id_block.animation_data
    action = anim.action if anim is not None else None
    if action is None:
        return
    curves = getattr(action, "fcurves", None)
    if curves is None:  # Blender 4.4+ layered actions
        curves = [c for layer in action.layers for strip in layer.strips
                  for bag in strip.channelbags for c in bag.fcurves]  # fmt: skip
    for curve in curves:
        for key in curve.keyframe_points:
            key.interpolation = "LINEAR"


def _remove(name: str) -> None:
    obj = bpy.data.objects.get(name)
    if obj is None:
        return
    data_name = obj.data.name if obj.data is not None else None
    coll = {"CAMERA": bpy.data.cameras, "MESH": bpy.data.meshes}.get(obj.type)
    bpy.data.objects.remove(obj)
    if coll is not None and data_name in coll and coll[data_name].users == 0:
        coll.remove(coll[data_name])


def import_shot(context, path, sample: int = 1, set_timing: bool = True,
                name: str = "cinecam_camera"):  # fmt: skip
    """Import sample ``sample`` (from 1) of a cinecam trajectory JSON; returns the camera.

    An earlier import under the same ``name`` (camera and stand-in) is replaced, so stepping
    through samples keeps one camera. ``set_timing`` sets the scene's frame rate, range and
    aspect to the shot's (see the module docstring for the keys' frames either way).

    Raises:
        shot.ShotError: the file is not a cinecam trajectory or lacks the sample (one line).
    """
    data = shot.read_shot(path, sample)
    scene = context.scene
    if set_timing:
        set_scene_timing(scene, data["fps"], data["n_frames"], data["aspect"])
    frames = _frames(scene, data, set_timing)
    for old in (name, f"{name}_character", f"{name}_head"):
        _remove(old)

    cam = bpy.data.cameras.new(name)
    cam.sensor_fit = "VERTICAL"
    cam.sensor_height = shot.SENSOR_HEIGHT_MM
    cam.sensor_width = shot.SENSOR_HEIGHT_MM * data["aspect"]
    cam.clip_start = 0.01
    obj = bpy.data.objects.new(name, cam)
    scene.collection.objects.link(obj)
    obj.rotation_mode = "QUATERNION"
    for f, loc, rot, lens in zip(frames, data["location"], data["rotation"], data["lens_mm"]):
        obj.location, obj.rotation_quaternion, cam.lens = loc, rot, lens
        obj.keyframe_insert("location", frame=f)
        obj.keyframe_insert("rotation_quaternion", frame=f)
        cam.keyframe_insert("lens", frame=f)
    _linear(obj)
    _linear(cam)
    obj[SOURCE_PROP], obj[SAMPLE_PROP] = str(path), int(sample)
    scene.camera = obj

    if data["head"]:
        body = bpy.data.objects.new(
            f"{name}_character", stand_in_mesh(f"{name}_character", data["character_height"])
        )
        scene.collection.objects.link(body)
        body.rotation_mode = "XYZ"
        for f, head, psi in zip(frames, data["head"], data["heading"]):
            body.location, body.rotation_euler = head, (0.0, 0.0, psi)
            body.keyframe_insert("location", frame=f)
            body.keyframe_insert("rotation_euler", frame=f)
        _linear(body)
    scene.frame_set(scene.frame_start)
    return obj


def import_gltf(context, path, set_timing: bool = True):
    """Import a cinecam .glb / .gltf through Blender's glTF importer, keeping its timing.

    cinecam writes the shot's ``fps`` and frame range into the file's ``extras["cinecam"]``;
    Blender's importer turns key times into frames at the scene's rate and starts at frame 0, so
    with ``set_timing`` the scene's rate is set to the shot's BEFORE the import and its range to
    the shot's frames (from 0). The imported camera becomes the scene camera (returned).
    """
    timing = shot.timing_from_extras(shot.read_gltf_extras(path).get("cinecam"))
    scene = context.scene
    if timing is not None and set_timing:
        n = timing["frame_end"] - timing["frame_start"] + 1
        scene.frame_start = timing["frame_start"]
        set_scene_timing(scene, timing["fps"], n)
    before = set(bpy.data.objects)
    bpy.ops.import_scene.gltf(filepath=str(path))
    cams = [o for o in bpy.data.objects if o not in before and o.type == "CAMERA"]
    if cams:
        scene.camera = cams[0]
    return cams[0] if cams else None
