"""``.usda`` / ``.usdc``: a ``UsdGeom.Camera`` with time samples and the character's path.

Axes and units:
- The stage is +Y up (``upAxis = "Y"``) like cinecam's world, so axes are unchanged; it is in
  CENTIMETRES (``metersPerUnit = 0.01``, the DCC default), so every position is metres x 100.
- USD's camera looks down its local -Z with +Y up, as cinecam's (glTF) camera does: the
  rotation world_from_camera is written unchanged, but USD quaternions are w-first:
  cinecam ``[x, y, z, w]`` becomes ``Gf.Quatd(w, Gf.Vec3d(x, y, z))``.
- Lens values are in tenths of a scene unit, i.e. millimetres on a centimetre stage:
  ``verticalAperture`` = :data:`SENSOR_HEIGHT_MM` (fixed), ``horizontalAperture`` = aspect x
  that, and ``focalLength = verticalAperture / 2 / tan(fov_v / 2)`` with one time sample per
  frame (its default value is frame 0's), so each frame's vertical FOV is exact.
- Roll is part of the camera's orient (cinecam's quaternion includes it).
- Time: ``timeCodesPerSecond = framesPerSecond = fps``; frame n is time code n, from
  ``startTimeCode = 0`` to ``endTimeCode = N - 1``.

Prims: ``/World`` (the default prim) holds ``/World/Camera`` (translate + orient xform ops, both
double precision, one time sample per frame) and ``/World/Character``, an Xform following the
head track (translate = head centre, orient = heading about +Y) with a capsule body and a small
"nose" cube on the side it faces. ``.usda`` is text, ``.usdc`` the binary crate; usd-core picks
the encoding from the (temporary) file's extension.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pxr import Gf, Usd, UsdGeom

from cinecam.atomic import atomic_path
from cinecam.data.trajectory import Trajectory
from cinecam.geometry.character import HEAD_HEIGHT_RATIO
from cinecam.geometry.conventions import focal_length_mm
from cinecam.geometry.tracks import heading_quaternion

#: Centimetres per metre: the stage's unit is the centimetre.
CM_PER_M = 100.0
#: Vertical aperture (sensor height) in millimetres.
SENSOR_HEIGHT_MM = 24.0
#: Clipping range, centimetres.
CLIPPING_RANGE_CM = (1.0, 1.0e6)
CAMERA_PATH = "/World/Camera"
CHARACTER_PATH = "/World/Character"


def _quat(q_xyzw) -> Gf.Quatd:
    x, y, z, w = (float(v) for v in q_xyzw)
    return Gf.Quatd(w, Gf.Vec3d(x, y, z))  # USD is w-first


def _animated_xform(prim: UsdGeom.Xformable, position_cm: np.ndarray, quat_xyzw: np.ndarray):
    translate = prim.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble)
    orient = prim.AddOrientOp(UsdGeom.XformOp.PrecisionDouble)
    for i in range(len(position_cm)):
        time = Usd.TimeCode(float(i))
        translate.Set(Gf.Vec3d(*(float(v) for v in position_cm[i])), time)
        orient.Set(_quat(quat_xyzw[i]), time)


def _character(stage: Usd.Stage, traj: Trajectory) -> None:
    track = traj.character()
    h_cm = float(traj.character_height) * CM_PER_M
    root = UsdGeom.Xform.Define(stage, CHARACTER_PATH)
    _animated_xform(root, track.head * CM_PER_M, heading_quaternion(track.heading))
    body = UsdGeom.Capsule.Define(stage, f"{CHARACTER_PATH}/Body")
    radius = 0.15 * h_cm
    body.CreateAxisAttr(UsdGeom.Tokens.y)
    body.CreateRadiusAttr(radius)
    body.CreateHeightAttr(h_cm - 2.0 * radius)  # cylinder part; the caps make it h tall
    body.CreateExtentAttr(
        [Gf.Vec3f(-radius, -h_cm / 2, -radius), Gf.Vec3f(radius, h_cm / 2, radius)]
    )
    centre = (0.5 - HEAD_HEIGHT_RATIO) * h_cm  # body centre below the head centre
    body.AddTranslateOp().Set(Gf.Vec3d(0.0, centre, 0.0))
    nose = UsdGeom.Cube.Define(stage, f"{CHARACTER_PATH}/Nose")
    nose.CreateSizeAttr(0.06 * h_cm)
    nose.CreateExtentAttr([Gf.Vec3f(-0.03 * h_cm), Gf.Vec3f(0.03 * h_cm)])
    nose.AddTranslateOp().Set(Gf.Vec3d(0.0, 0.0, radius + 0.03 * h_cm))


def build_stage(traj: Trajectory, path) -> Usd.Stage:
    """A new stage at ``path`` (not saved) holding the camera and character of ``traj``."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, UsdGeom.LinearUnits.centimeters)
    stage.SetTimeCodesPerSecond(float(traj.fps))
    stage.SetFramesPerSecond(float(traj.fps))
    stage.SetStartTimeCode(0.0)
    stage.SetEndTimeCode(float(traj.n_frames - 1))
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    stage.GetRootLayer().documentation = "cinecam camera trajectory (cinecam-v1 conventions)"

    poses = traj.world()
    camera = UsdGeom.Camera.Define(stage, CAMERA_PATH)
    camera.CreateProjectionAttr(UsdGeom.Tokens.perspective)
    camera.CreateVerticalApertureAttr(SENSOR_HEIGHT_MM)
    camera.CreateHorizontalApertureAttr(float(traj.aspect) * SENSOR_HEIGHT_MM)
    focal = focal_length_mm(np.asarray(poses.fov_deg, np.float64), SENSOR_HEIGHT_MM)  # (N,)
    focal_attr = camera.CreateFocalLengthAttr(float(focal[0]))
    for i, value in enumerate(focal):
        focal_attr.Set(float(value), Usd.TimeCode(float(i)))
    camera.CreateClippingRangeAttr(Gf.Vec2f(*CLIPPING_RANGE_CM))
    _animated_xform(camera, poses.position * CM_PER_M, poses.quaternion)
    _character(stage, traj)
    return stage


def write_usd(traj: Trajectory, path: Path) -> None:
    """Write ``.usda`` or ``.usdc`` (by extension), atomically, after validation."""
    traj.validate()
    with atomic_path(path) as tmp:
        tmp.unlink()  # usd-core's CreateNew refuses an existing file
        stage = build_stage(traj, tmp)
        stage.GetRootLayer().Save()
        del stage
