"""Run under a Python with ``bpy``: register the cinecam add-on and drive its operators headless.

``python blender_addon_probe.py import OUT.json BATCH.json SHOT.glb``: registers the add-on,
imports sample 2 of BATCH keeping the scene's timing (24 fps, frames 10 .. 250), again setting
it, steps to the next samples, and asks for a sample the file lacks; then imports SHOT.glb with
the add-on's operator (cinecam's timing from the glTF's extras) in a fresh 24 fps scene.

``python blender_addon_probe.py generate OUT.json CINECAM``: a scene with a 1.8 m box as the
active object and a camera aimed at its head; pins the start framing from that camera and runs
Generate (2 samples, 2 s) with the add-on's executable preference set to CINECAM (first to a
missing path, for the error message).

``python blender_addon_probe.py extension OUT.json ZIP``: installs ZIP as a Blender extension
into the user repository (under $HOME) and enables it.

Each writes what it saw as JSON to OUT. Used by test_blender.py.
"""

import json
import sys
from pathlib import Path

import bpy
from mathutils import Vector

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "integrations" / "blender"))
import cinecam_blender  # noqa: E402  (the extension probe installs its own copy)


def _register():
    """Enable the package as Blender enables an add-on (register() and its preferences)."""
    import addon_utils

    mod = addon_utils.enable("cinecam_blender", default_set=True, handle_error=None)
    assert mod is cinecam_blender and "cinecam_blender" in bpy.context.preferences.addons
    return mod


def _keys(id_block, path):
    action = id_block.animation_data.action
    curves = getattr(action, "fcurves", None)
    if curves is None:
        curves = [c for la in action.layers for st in la.strips for bag in st.channelbags
                  for c in bag.fcurves]  # fmt: skip
    curve = next(c for c in curves if c.data_path == path)
    return [k.co[0] for k in curve.keyframe_points]


def _scene_state(scene):
    return {"fps": scene.render.fps / scene.render.fps_base,
            "range": [scene.frame_start, scene.frame_end]}  # fmt: skip


def _camera_state(scene):
    cam = bpy.data.objects["cinecam_camera"]
    state = {
        "scene": _scene_state(scene),
        "key_frames": _keys(cam, "location"),
        "lens_key_frames": _keys(cam.data, "lens"),
        "sample": scene.cinecam.sample,
        "n_samples": scene.cinecam.n_samples,
    }
    n = len(state["key_frames"])
    matrices, lens = [], []
    for i in range(n):
        scene.frame_set(scene.frame_start + i)
        matrices.append([list(r) for r in cam.matrix_world])
        lens.append(cam.data.lens)
    state["matrices"], state["lens_mm"] = matrices, lens
    return state


def probe_import(out, batch, glb):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _register()
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.frame_start, scene.frame_end = 10, 250
    got = {"registered": {
        "panel": hasattr(bpy.types, "VIEW3D_PT_cinecam"),
        "import": hasattr(bpy.ops.import_scene, "cinecam"),
        "generate": hasattr(bpy.ops.cinecam, "generate"),
        "step": hasattr(bpy.ops.cinecam, "step_sample"),
    }}  # fmt: skip
    bpy.ops.import_scene.cinecam(filepath=batch, sample=2, set_timing=False)
    got["import_keep"] = _camera_state(scene)
    bpy.ops.import_scene.cinecam(filepath=batch, sample=2, set_timing=True)
    got["import_set"] = _camera_state(scene)
    steps = []
    for _ in range(2):
        bpy.ops.cinecam.step_sample(step=1)
        steps.append(scene.cinecam.sample)
    got["steps"] = steps
    got["cameras"] = sum(o.type == "CAMERA" for o in scene.objects)
    cam = bpy.data.objects["cinecam_camera"]
    scene.frame_set(scene.frame_start)
    got["after_steps_location"] = list(cam.matrix_world.translation)
    try:
        bpy.ops.import_scene.cinecam(filepath=batch, sample=4)
        got["bad_sample_error"] = ""
    except RuntimeError as exc:  # operator errors surface as RuntimeError headless
        got["bad_sample_error"] = str(exc)
    bpy.ops.wm.read_factory_settings(use_empty=True)  # this disables add-ons: enable it again
    _register()
    scene = bpy.context.scene
    bpy.ops.import_scene.cinecam(filepath=glb, set_timing=True)
    matrices = []
    for i in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(i)
        matrices.append([list(r) for r in scene.camera.matrix_world])
    got["gltf"] = {"scene": _scene_state(scene), "camera": scene.camera.type, "matrices": matrices}
    Path(out).write_text(json.dumps(got))


def probe_generate(out, exe):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _register()
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 1920, 1080
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(1.0, 2.0, 0.9))
    body = bpy.context.active_object
    body.scale = (0.5, 0.3, 1.8)
    body.rotation_euler = (0.0, 0.0, 0.4)
    bpy.context.view_layer.update()
    head = Vector((1.0, 2.0, 0.9 * 1.8))  # cinecam's head centre: 0.9 x height over the feet
    cam_data = bpy.data.cameras.new("user_camera")
    cam_data.sensor_fit, cam_data.sensor_height = "VERTICAL", 24.0
    cam_data.lens = 12.0 / 0.41421356237309503  # 45 degrees vertical
    cam = bpy.data.objects.new("user_camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = (1.8, -1.2, 1.9)
    cam.rotation_mode = "QUATERNION"
    cam.rotation_quaternion = (head - cam.location).to_track_quat("-Z", "Y")
    scene.camera = cam
    bpy.context.view_layer.objects.active = body
    bpy.context.view_layer.update()
    prefs = bpy.context.preferences.addons["cinecam_blender"].preferences
    s = scene.cinecam
    s.prompt, s.num_samples, s.seconds, s.seed = "The camera pushes in. Medium shot.", 2, 2.0, 3
    bpy.ops.cinecam.pin_framing(which="start")
    got = {"start_keyframe": [float(v) for v in s.start_keyframe.split(",")],
           "camera_matrix": [list(r) for r in cam.matrix_world]}  # fmt: skip
    # the end framing: closer, a 35 mm lens (37.85 degrees on 24 mm) and 12 degrees of roll
    from mathutils import Quaternion

    cam.location = (1.5, 0.2, 1.7)
    aim = (head - cam.location).to_track_quat("-Z", "Y")
    cam.rotation_quaternion = aim @ Quaternion((0.0, 0.0, 1.0), 0.20943951023931956)
    cam_data.lens = 35.0
    bpy.context.view_layer.update()
    bpy.ops.cinecam.pin_framing(which="end")
    got["end_keyframe"] = [float(v) for v in s.end_keyframe.split(",")]
    got["end_camera_matrix"] = [list(r) for r in cam.matrix_world]
    prefs.executable = "/nonexistent/cinecam"
    try:
        bpy.ops.cinecam.generate(set_timing=True)
        got["missing"] = ""
    except RuntimeError as exc:
        got["missing"] = str(exc).split("Error: ", 1)[-1].strip()
    prefs.executable = exe
    got["result"] = sorted(bpy.ops.cinecam.generate(set_timing=True))
    new = bpy.data.objects["cinecam_camera"]
    got["n_samples"], got["sample"] = s.n_samples, s.sample
    got["n_keys"] = len(_keys(new, "location"))
    got["lens_keys"] = len(_keys(new.data, "lens"))
    doc = json.loads(Path(bpy.path.abspath(s.result)).read_text())
    first = doc["trajectories"][0] if "trajectories" in doc else doc
    got["first_local"] = first["frames"][0]["local"]
    got["last_frame"] = first["frames"][-1]
    Path(out).write_text(json.dumps(got))


def probe_extension(out, zip_path):
    result = bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True
    )
    got = {
        "result": sorted(result),
        "addons": [k for k in bpy.context.preferences.addons.keys() if "cinecam" in k],
        "panel": hasattr(bpy.types, "VIEW3D_PT_cinecam"),
    }
    Path(out).write_text(json.dumps(got))


if __name__ == "__main__":
    mode, out, *args = sys.argv[1:]
    probes = {"import": probe_import, "generate": probe_generate, "extension": probe_extension}
    probes[mode](out, *args)
