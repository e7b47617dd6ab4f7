"""Headless import: ``blender -b -P integrations/blender/import_cinecam.py -- shot.json
[out.blend] [--fbx out.fbx] [--sample K]`` (or ``python import_cinecam.py -- ...`` with the
``bpy`` module installed).

Makes a fresh empty scene starting at frame 0, imports sample K (from 1) of the cinecam JSON with
the add-on (keyed camera with its lens, character stand-in, scene fps and frame range 0 .. N-1),
saves ``out.blend`` and, with ``--fbx``, exports FBX for Unreal / Unity / Maya through Blender's
bundled FBX exporter: the camera and the stand-in mesh, ONE take (the scene's, not one per
action), every frame keyed exactly (no curve simplification), time = frame / fps, -Z forward /
+Y up. Every file is written to a temporary name next to it, then renamed.
"""

import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402
import cinecam_blender  # noqa: E402


def _atomic(path, write):
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(
        prefix=f".{os.path.basename(path)}.tmp-", suffix=os.path.splitext(path)[1], dir=folder
    )
    os.close(fd)
    os.remove(tmp)  # the writer creates it; over an existing file Blender would keep a .blend1
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def export_fbx(path) -> None:
    """The scene's camera and stand-in as FBX: one take, exact keys, time = frame / fps."""
    import addon_utils

    addon_utils.enable("io_scene_fbx", default_set=True)
    bpy.ops.export_scene.fbx(
        filepath=path,
        object_types={"CAMERA", "MESH"},
        use_selection=False,
        bake_anim=True,
        bake_anim_use_all_bones=False,
        bake_anim_use_nla_strips=False,
        bake_anim_use_all_actions=False,  # one take, the scene's, for every object
        bake_anim_force_startend_keying=True,
        bake_anim_step=1.0,
        bake_anim_simplify_factor=0.0,  # keep every frame's key exactly
        axis_forward="-Z",
        axis_up="Y",
        apply_scale_options="FBX_SCALE_NONE",
    )


def main(argv):
    parser = argparse.ArgumentParser(prog="import_cinecam.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("shot", help="cinecam trajectory .json")
    parser.add_argument("blend", nargs="?", default=None, help="output .blend (optional)")
    parser.add_argument("--fbx", default=None, help="also export FBX here")
    parser.add_argument("--sample", type=int, default=1, help="sample of a batch file (from 1)")
    args = parser.parse_args(argv)
    if args.blend is None and args.fbx is None:
        parser.error("give an output .blend, --fbx, or both")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.scene.frame_start = 0  # FBX time = frame / fps: cinecam frame n at n / fps
    try:
        cam = cinecam_blender.import_shot(bpy.context, args.shot, args.sample, set_timing=True)
    except cinecam_blender.shot.ShotError as exc:
        print(f"import_cinecam: error: {exc}", file=sys.stderr)
        return 2
    if args.blend:
        _atomic(args.blend, lambda tmp: bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True))
    if args.fbx:
        _atomic(args.fbx, export_fbx)
    n = bpy.context.scene.frame_end + 1
    print(
        f"import_cinecam: {cam.name}, {n} frames -> "
        + ", ".join(p for p in (args.blend, args.fbx) if p)
    )
    return 0


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    sys.exit(main(argv))
