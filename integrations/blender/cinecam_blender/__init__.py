"""cinecam for Blender: generate a camera move from a prompt, or import one, as a keyed camera.

- File > Import > cinecam camera (.json / .glb / .gltf): one sample (numbered from 1) of a
  cinecam file as a camera with its location, rotation (roll included) and lens keyed per frame,
  and a character stand-in; glTF goes through Blender's importer with cinecam's timing.
- View3D > Sidebar > cinecam: prompt, samples, seconds, seed, optional start / end framings
  taken from the current scene camera, the active object (or armature) as the character, and
  Generate, which runs the installed ``cinecam generate`` (its path is set in the add-on's
  preferences, else ``cinecam`` on PATH) and imports the result; Previous / Next step through
  its samples.
- Both ask before changing the scene's frame rate and range (the "Set scene timing" option,
  shown in a confirmation dialog when they differ); keys start at the scene's start frame.

Axes and lens conversion: :mod:`.shot`; building the scene: :mod:`.importer`; running cinecam:
:mod:`.generate`.
"""

bl_info = {
    "name": "cinecam",
    "author": "cinecam",
    "version": (0, 2, 0),
    "blender": (4, 2, 0),
    "location": "View3D > Sidebar > cinecam; File > Import > cinecam camera",
    "description": "Generate camera moves from film language with cinecam, or import them",
    "category": "Camera",
}

import os  # noqa: E402

import bpy  # noqa: E402  (bl_info must come first for Blender's add-on scanner)
from bpy.props import (  # noqa: E402
    BoolProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)
from bpy_extras.io_utils import ImportHelper  # noqa: E402

from . import generate, shot  # noqa: E402
from .importer import import_gltf, import_shot  # noqa: E402

__all__ = ["import_gltf", "import_shot", "register", "unregister"]

_TIMING_HELP = (
    "Set the scene's frame rate, frame range (from its start frame) and aspect to the shot's; "
    "off: keep the scene's and key the shot at its own duration"
)


def _addon_prefs(context):
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon is not None else None


class CinecamPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    executable: StringProperty(
        name="cinecam executable",
        description="Path of the cinecam command (e.g. /path/to/.venv/bin/cinecam); "
        "empty: cinecam on PATH",
        subtype="FILE_PATH",
        default="",
    )

    def draw(self, context):
        self.layout.prop(self, "executable")


class CinecamSettings(bpy.types.PropertyGroup):
    prompt: StringProperty(
        name="Prompt",
        default="The camera pushes in from a long shot to a close-up. Low angle.",
    )
    num_samples: IntProperty(name="Samples", default=1, min=1, max=64)
    seconds: FloatProperty(name="Seconds", default=0.0, min=0.0, description="0: the model's")
    seed: IntProperty(name="Seed", default=0, min=0)
    use_start: BoolProperty(name="Pin start framing", default=False)
    start_keyframe: StringProperty(name="Start", default="")
    use_end: BoolProperty(name="Pin end framing", default=False)
    end_keyframe: StringProperty(name="End", default="")
    use_character: BoolProperty(
        name="Active object is the character",
        default=True,
        description="Place the shot around the active object or armature",
    )
    result: StringProperty(name="Result file", default="", subtype="FILE_PATH")
    sample: IntProperty(name="Sample", default=1, min=1)
    n_samples: IntProperty(default=0)


def _settings(context) -> CinecamSettings:
    return context.scene.cinecam


class IMPORT_OT_cinecam(bpy.types.Operator, ImportHelper):
    """Import a cinecam camera (.json sample, .glb or .gltf) as a keyed camera"""

    bl_idname = "import_scene.cinecam"
    bl_label = "Import cinecam camera"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json;*.glb;*.gltf", options={"HIDDEN"})
    sample: IntProperty(name="Sample", default=1, min=1, description="Which sample (from 1)")
    set_timing: BoolProperty(name="Set scene timing", default=False, description=_TIMING_HELP)

    def execute(self, context):
        try:
            if os.path.splitext(self.filepath)[1].lower() in (".glb", ".gltf"):
                import_gltf(context, self.filepath, set_timing=self.set_timing)
            else:
                import_shot(context, self.filepath, self.sample, set_timing=self.set_timing)
                s = _settings(context)
                s.result, s.sample = self.filepath, self.sample
                s.n_samples = shot.count_samples(self.filepath)
        except shot.ShotError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return {"FINISHED"}


class CINECAM_OT_pin_framing(bpy.types.Operator):
    """Take the start or end framing from the scene camera and the character"""

    bl_idname = "cinecam.pin_framing"
    bl_label = "From camera"
    bl_options = {"REGISTER", "UNDO"}
    which: StringProperty(default="start", options={"HIDDEN"})

    def execute(self, context):
        try:
            key = generate.framing_from_scene(context)
        except (shot.ShotError, generate.GenerateError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        s = _settings(context)
        setattr(s, f"{self.which}_keyframe", shot.keyframe_argument(key))
        setattr(s, f"use_{self.which}", True)
        return {"FINISHED"}


class CINECAM_OT_generate(bpy.types.Operator):
    """Run cinecam generate with the panel's settings and import the first sample"""

    bl_idname = "cinecam.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}
    set_timing: BoolProperty(name="Set scene timing", default=False, description=_TIMING_HELP)
    timeout_s: FloatProperty(default=600.0, options={"HIDDEN"})

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def draw(self, context):
        self.layout.label(text="Generate a camera move with cinecam?")
        self.layout.prop(self, "set_timing")

    def execute(self, context):
        s = _settings(context)
        try:
            exe = generate.find_executable(_addon_prefs(context))
            path = generate.run_generate(context, exe, s, timeout_s=self.timeout_s)
            import_shot(context, path, 1, set_timing=self.set_timing)
        except (shot.ShotError, generate.GenerateError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        s.result, s.sample, s.n_samples = path, 1, shot.count_samples(path)
        self.report({"INFO"}, f"cinecam: sample 1 of {s.n_samples} from {path}")
        return {"FINISHED"}


class CINECAM_OT_step_sample(bpy.types.Operator):
    """Show the previous or next sample of the last generated or imported file"""

    bl_idname = "cinecam.step_sample"
    bl_label = "Step sample"
    bl_options = {"REGISTER", "UNDO"}
    step: IntProperty(default=1, options={"HIDDEN"})

    def execute(self, context):
        s = _settings(context)
        if not s.result or s.n_samples < 1:
            self.report({"ERROR"}, "no cinecam result yet: Generate or import one first")
            return {"CANCELLED"}
        k = (s.sample - 1 + self.step) % s.n_samples + 1
        try:
            import_shot(context, bpy.path.abspath(s.result), k, set_timing=False)
        except shot.ShotError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        s.sample = k
        return {"FINISHED"}


class VIEW3D_PT_cinecam(bpy.types.Panel):
    bl_idname = "VIEW3D_PT_cinecam"
    bl_label = "cinecam"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "cinecam"

    def draw(self, context):
        s, col = _settings(context), self.layout.column()
        col.prop(s, "prompt", text="")
        row = col.row(align=True)
        row.prop(s, "num_samples")
        row.prop(s, "seed")
        col.prop(s, "seconds")
        col.prop(s, "use_character")
        for which in ("start", "end"):
            row = col.row(align=True)
            row.prop(s, f"use_{which}", text="")
            row.prop(s, f"{which}_keyframe")
            row.operator(
                CINECAM_OT_pin_framing.bl_idname, text="", icon="CAMERA_DATA"
            ).which = which
        col.operator(CINECAM_OT_generate.bl_idname, icon="PLAY")
        if s.n_samples:
            row = col.row(align=True)
            row.operator(CINECAM_OT_step_sample.bl_idname, text="", icon="TRIA_LEFT").step = -1
            row.label(text=f"sample {s.sample} of {s.n_samples}")
            row.operator(CINECAM_OT_step_sample.bl_idname, text="", icon="TRIA_RIGHT").step = 1


def _menu(self, context):
    self.layout.operator(IMPORT_OT_cinecam.bl_idname, text="cinecam camera (.json, .glb)")


_CLASSES = (
    CinecamPreferences,
    CinecamSettings,
    IMPORT_OT_cinecam,
    CINECAM_OT_pin_framing,
    CINECAM_OT_generate,
    CINECAM_OT_step_sample,
    VIEW3D_PT_cinecam,
)


def register():
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.cinecam = PointerProperty(type=CinecamSettings)
    bpy.types.TOPBAR_MT_file_import.append(_menu)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu)
    del bpy.types.Scene.cinecam
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
