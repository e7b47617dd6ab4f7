"""Run under a Python with ``bpy``: import camera files into Blender, dump camera matrices.

``python blender_probe.py OUT.json FPS N FILE...``: for each FILE (.glb / .gltf / .usda / .usdc /
.fbx through Blender's importers, .json through the cinecam add-on) a fresh empty scene at FPS
starting at frame 0 is made, the file imported, and its camera's world matrix and lens written
for frames 0 .. N-1, with the sensor size and fit, the scene's rate and range, the actions
(FBX takes) and the stand-in mesh's world positions. Used by test_blender.py; it uses no
cinecam code besides the add-on.
"""

import json
import sys
from pathlib import Path

import bpy

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "integrations" / "blender"))
import cinecam_blender  # noqa: E402


def probe(path: str, fps: float, n: int) -> dict:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = round(fps), round(fps) / fps
    scene.frame_start = 0
    suffix = Path(path).suffix.lower()
    if suffix in (".glb", ".gltf"):
        bpy.ops.import_scene.gltf(filepath=path)
    elif suffix in (".usda", ".usdc"):
        bpy.ops.wm.usd_import(filepath=path)
    elif suffix == ".fbx":
        import addon_utils

        addon_utils.enable("io_scene_fbx", default_set=True)
        bpy.ops.import_scene.fbx(filepath=path, anim_offset=0.0)  # its default shifts keys by 1
    else:
        cinecam_blender.import_shot(bpy.context, path, set_timing=True)
    cams = [o for o in scene.objects if o.type == "CAMERA"]
    assert len(cams) == 1, [o.name for o in scene.objects]
    cam = cams[0]
    meshes = [o for o in scene.objects if o.type == "MESH"]
    matrices, lens, mesh_origin = [], [], []
    for i in range(n):
        scene.frame_set(i)
        matrices.append([list(row) for row in cam.matrix_world])
        lens.append(cam.data.lens)
        if meshes:
            mesh_origin.append(list(meshes[0].matrix_world.translation))
    return {
        "matrices": matrices,
        "lens_mm": lens,
        "sensor_mm": [cam.data.sensor_width, cam.data.sensor_height],
        "sensor_fit": cam.data.sensor_fit,
        "scene_fps": scene.render.fps / scene.render.fps_base,
        "frame_range": [scene.frame_start, scene.frame_end],
        "actions": sorted(a.name for a in bpy.data.actions),
        "action_ranges": sorted({tuple(a.frame_range) for a in bpy.data.actions}),
        "meshes": [o.name for o in meshes],
        "mesh_origin": mesh_origin,
    }


def main(argv):
    out, fps, n, files = argv[0], float(argv[1]), int(argv[2]), argv[3:]
    result = {Path(f).name: probe(f, fps, n) for f in files}
    Path(out).write_text(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1:])
