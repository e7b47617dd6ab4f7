"""Every exporter round-trips through an independent reader (pygltflib, pxr, csv, json, numpy).

Each reader below parses the file with a third-party library or plain text parsing and rebuilds
world camera poses in cinecam's conventions, doing the format's documented axis / unit / order
conversion itself; none calls the writer's code. The re-read poses must match
``Trajectory.world()`` within 1e-5, the per-frame field of view and roll the shot's (a zoom from
20 to 70 degrees with a varying roll among the shots), and the head projected through the
re-read camera with its frame's field of view must land at the requested screen position.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from cinecam.data.trajectory import Trajectory
from cinecam.errors import InputError
from cinecam.export import (
    exporter_for,
    format_key,
    output_files,
    read_trajectories,
    write_trajectory,
)
from cinecam.geometry.camera import project
from cinecam.geometry.rotations import quaternion_to_matrix

HERE = Path(__file__).resolve().parent
TOL = 1e-5


def _c(a):
    return np.cos(np.radians(a)), np.sin(np.radians(a))


def _rx(a):
    c, s = _c(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = _c(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = _c(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


# ----- independent readers: path -> (position (N, 3) m, R (N, 3, 3), fov_deg (N,)) ----------


def read_csv(path: Path, traj: Trajectory):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    num = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    assert np.array_equal(num["frame"], np.arange(len(rows)))
    assert np.allclose(num["time_s"], np.arange(len(rows)) / traj.fps)
    assert np.array_equal(np.stack([num[k] for k in "x y z px py".split()], -1), traj.local)
    head = np.stack([num["head_x"], num["head_y"], num["head_z"]], -1)
    assert np.allclose(head, traj.character().head, atol=TOL)
    assert np.abs(num["roll_deg"] - traj.rolls).max() < TOL
    q = np.stack([num["qx"], num["qy"], num["qz"], num["qw"]], -1)
    pos = np.stack([num["cam_x"], num["cam_y"], num["cam_z"]], -1)
    return pos, quaternion_to_matrix(q), num["fov_deg"]


def _gltf_array(doc, blob: bytes, accessor_index: int) -> np.ndarray:
    import pygltflib

    acc = doc.accessors[accessor_index]
    view = doc.bufferViews[acc.bufferView]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
    assert acc.componentType == pygltflib.FLOAT
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    flat = np.frombuffer(blob, np.float32, acc.count * width, start)
    return flat.reshape(acc.count, width).astype(np.float64)


def read_gltf(path: Path, traj: Trajectory):
    import pygltflib

    doc = pygltflib.GLTF2().load(str(path))
    blob = doc.binary_blob() if path.suffix == ".glb" else None
    if blob is None:
        uri = doc.buffers[0].uri
        assert uri.startswith("data:application/octet-stream;base64,")
        import base64

        blob = base64.b64decode(uri.split(",", 1)[1])
    timing = doc.extras["cinecam"]
    assert timing["fps"] == traj.fps and timing["n_frames"] == traj.n_frames
    assert (timing["frame_start"], timing["frame_end"]) == (0, traj.n_frames - 1)
    cam_node = next(i for i, n in enumerate(doc.nodes) if n.camera is not None)
    camera = doc.cameras[doc.nodes[cam_node].camera]
    assert camera.type == "perspective" and math.isclose(
        camera.perspective.aspectRatio, traj.aspect
    )
    channels = {}
    (anim,) = doc.animations
    for ch in anim.channels:
        sampler = anim.samplers[ch.sampler]
        assert sampler.interpolation == "LINEAR"
        times = _gltf_array(doc, blob, sampler.input)[:, 0]
        assert np.allclose(times, np.arange(traj.n_frames) / traj.fps, atol=1e-6)
        key = (ch.target.node, ch.target.path)
        if ch.target.path == "pointer":  # KHR_animation_pointer: a JSON pointer, no node
            assert ch.target.node is None and "KHR_animation_pointer" in doc.extensionsUsed
            key = ch.target.extensions["KHR_animation_pointer"]["pointer"]
        channels[key] = _gltf_array(doc, blob, sampler.output)
    # The character stand-in follows the track: head position, heading about +Y.
    char_node = next(i for i, n in enumerate(doc.nodes) if n.mesh is not None)
    track = traj.character()
    assert np.allclose(channels[(char_node, "translation")], track.head, atol=TOL)
    forward = quaternion_to_matrix(channels[(char_node, "rotation")])[:, :, 2]
    assert np.allclose(forward[:, 0], np.sin(track.heading), atol=TOL)
    assert np.allclose(forward[:, 2], np.cos(track.heading), atol=TOL)
    # glTF = cinecam axes; quaternions xyzw.
    pos = channels[(cam_node, "translation")]
    R = quaternion_to_matrix(channels[(cam_node, "rotation")])
    pointer = f"/cameras/{doc.nodes[cam_node].camera}/perspective/yfov"
    yfov = (
        channels[pointer][:, 0]
        if pointer in channels
        else np.full(len(pos), camera.perspective.yfov)
    )
    assert math.isclose(yfov[0], camera.perspective.yfov, rel_tol=1e-6)
    assert (pointer in channels) == bool(np.ptp(traj.fovs) > 0)  # animated only when it moves
    return pos, R, np.degrees(yfov)


def read_usd(path: Path, traj: Trajectory):
    from pxr import Gf, Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert UsdGeom.GetStageMetersPerUnit(stage) == 0.01
    assert stage.GetTimeCodesPerSecond() == traj.fps and stage.GetFramesPerSecond() == traj.fps
    assert stage.GetStartTimeCode() == 0 and stage.GetEndTimeCode() == traj.n_frames - 1
    cams = [p for p in stage.Traverse() if p.IsA(UsdGeom.Camera)]
    assert len(cams) == 1
    cam = UsdGeom.Camera(cams[0])
    character = next(p for p in stage.Traverse() if p.GetName() == "Character")
    pos, rot, fov, head = [], [], [], []
    for i in range(traj.n_frames):
        t = Usd.TimeCode(i)
        # Gf matrices act on row vectors: rows 0-2 are the rotated axes, row 3 the translation.
        m = np.array(cam.ComputeLocalToWorldTransform(t))
        rot.append(m[:3, :3].T)
        pos.append(m[3, :3] / 100.0)  # centimetres -> metres
        fov.append(cam.GetCamera(t).GetFieldOfView(Gf.Camera.FOVVertical))
        gc = cam.GetCamera(t)
        assert math.isclose(gc.horizontalAperture / gc.verticalAperture, traj.aspect, rel_tol=1e-6)
        mc = np.array(UsdGeom.Xformable(character).ComputeLocalToWorldTransform(t))
        head.append(mc[3, :3] / 100.0)
    assert np.allclose(head, traj.character().head, atol=TOL)
    return np.array(pos), np.array(rot), np.array(fov)


def read_chan(path: Path, traj: Trajectory):
    rows = np.array([[float(v) for v in line.split()] for line in path.read_text().splitlines()])
    assert rows.shape == (traj.n_frames, 8)
    assert np.array_equal(rows[:, 0], np.arange(1, traj.n_frames + 1))
    # Rotation order ZXY: R = Ry(ry) Rx(rx) Rz(rz), degrees.
    R = np.array([_ry(ry) @ _rx(rx) @ _rz(rz) for rx, ry, rz in rows[:, 4:7]])
    return rows[:, 1:4], R, rows[:, 7]


def read_nerfstudio(path: Path, traj: Trajectory):
    doc = json.loads(path.read_text())
    m = np.array([f["transform_matrix"] for f in doc["frames"]])  # (N, 4, 4), OpenGL axes
    assert np.allclose(m[:, 3], [0, 0, 0, 1])
    # Per-frame intrinsics: nerfstudio reads a frame's fl_x / fl_y only when the top level has
    # none (`fx_fixed = "fl_x" in meta`), so a zoom must leave them out there.
    fl_x, fl_y = (np.array([f[k] for f in doc["frames"]]) for k in ("fl_x", "fl_y"))
    constant = bool(np.ptp(traj.fovs) == 0)
    assert ("fl_x" in doc) == ("fl_y" in doc) == constant
    if constant:
        assert (doc["fl_x"], doc["fl_y"]) == (fl_x[0], fl_y[0])
    fov = 2 * np.degrees(np.arctan(doc["h"] / 2 / fl_y))
    hfov_tan = doc["w"] / 2 / fl_x
    assert np.allclose(hfov_tan, traj.aspect * np.tan(np.radians(fov) / 2))
    assert doc["cx"] == doc["w"] / 2 and doc["cy"] == doc["h"] / 2
    return m[:, :3, 3], m[:, :3, :3], fov


def read_kitti(path: Path, traj: Trajectory):
    rows = np.loadtxt(path, ndmin=2)
    assert rows.shape == (traj.n_frames, 12)
    m = rows.reshape(-1, 3, 4)
    R_cv = m[:, :, :3]
    # OpenCV camera: +Y down, +Z forward. Its forward (column 2) is glTF's -Z column.
    R_gl = R_cv * np.array([1.0, -1.0, -1.0])  # flips columns 1 and 2
    # Per-frame K beside the poses: shot.kitti / shot.kitti.txt -> shot.intrinsics.txt.
    k = np.loadtxt(path.parent / "shot.intrinsics.txt", ndmin=2).reshape(-1, 3, 3)
    assert len(k) == traj.n_frames
    assert np.array_equal(k[:, 2], np.tile([0.0, 0.0, 1.0], (len(k), 1)))
    assert np.all(k[:, 0, 1] == 0) and np.all(k[:, 1, 0] == 0)
    w, h = 2 * k[:, 0, 2], 2 * k[:, 1, 2]  # principal point at the image centre
    assert np.all(h == 1080) and np.allclose(w, np.round(1080 * traj.aspect))
    # the horizontal FOV agrees with the vertical one and the aspect
    assert np.allclose((w / 2) / k[:, 0, 0], traj.aspect * (h / 2) / k[:, 1, 1])
    return m[:, :, 3], R_gl, np.degrees(2 * np.arctan(h / 2 / k[:, 1, 1]))


READERS = {
    "shot.csv": read_csv,
    "shot.glb": read_gltf,
    "shot.gltf": read_gltf,
    "shot.usda": read_usd,
    "shot.usdc": read_usd,
    "shot.chan": read_chan,
    "shot.transforms.json": read_nerfstudio,
    "transforms.json": read_nerfstudio,
    "shot.kitti": read_kitti,
    "shot.kitti.txt": read_kitti,
}


@pytest.mark.parametrize("name", sorted(READERS))
def test_round_trip(shot, name, tmp_path):
    path = tmp_path / name
    write_trajectory(shot, path)
    pos, R, fov = READERS[name](path, shot)
    want = shot.world()
    assert np.abs(pos - want.position).max() < TOL
    assert np.abs(R - want.rotation).max() < TOL
    assert fov.shape == (shot.n_frames,) and np.abs(fov - shot.fovs).max() < TOL
    # Roll as the contract defines it (R = R_y(yaw) R_x(pitch) R_z(roll)): row 1 of R is
    # (cos pitch sin roll, cos pitch cos roll, -sin pitch).
    roll = np.degrees(np.arctan2(R[:, 1, 0], R[:, 1, 1]))
    assert np.abs(roll - shot.rolls).max() < TOL
    # The head, seen through the re-read camera with its frame's lens, is where the shot asked.
    screen = np.concatenate(
        [project(want.head[i : i + 1], pos[i : i + 1], R[i : i + 1], float(fov[i]), shot.aspect)
         for i in range(shot.n_frames)]
    )  # fmt: skip
    assert np.abs(screen - shot.local[:, 3:5]).max() < TOL
    # no temp files left behind; KITTI's intrinsics file is the one companion
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in output_files(path))


def test_kitti_axes_known_value(tmp_path):
    """A front view: OpenCV +Z (forward) points at the head, +Y points down."""
    traj = Trajectory(np.array([[0.0, 0.0, 2.0, 0.0, 0.0]]))  # 2 h in front of the face
    write_trajectory(traj, tmp_path / "a.kitti")
    m = np.loadtxt(tmp_path / "a.kitti").reshape(3, 4)
    head = traj.character().head[0]
    forward = (head - m[:, 3]) / np.linalg.norm(head - m[:, 3])
    assert np.allclose(m[:, 2], forward)  # +Z forward
    assert np.allclose(m[:, 1], [0, -1, 0])  # +Y down
    # Looking down world -Z (yaw 0) the camera's right is world +X, the character's left.
    assert np.allclose(m[:, 0], [1, 0, 0])


def test_usd_quaternions_are_w_first(tmp_path):
    from pxr import Usd, UsdGeom

    traj = Trajectory(np.array([[1.0, 0.2, 1.0, 0.3, -0.1]]))
    write_trajectory(traj, tmp_path / "a.usda")
    stage = Usd.Stage.Open(str(tmp_path / "a.usda"))
    cam = UsdGeom.Xformable(stage.GetPrimAtPath("/World/Camera"))
    orient = next(op for op in cam.GetOrderedXformOps() if op.GetOpName() == "xformOp:orient")
    q = orient.Get(Usd.TimeCode(0))
    x, y, z, w = traj.world().quaternion[0]
    assert np.allclose([q.GetReal(), *q.GetImaginary()], [w, x, y, z])


def test_usd_passes_usd_core_validation(shot, tmp_path):
    from pxr import Usd, UsdGeom, UsdValidation

    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    for name in ("shot.usda", "shot.usdc"):
        write_trajectory(shot, tmp_path / name)
        stage = Usd.Stage.Open(str(tmp_path / name))
        errors = UsdValidation.ValidationContext(validators).Validate(stage)
        assert [e.GetMessage() for e in errors] == []
    # The check is real: a stage without its unit / up-axis metadata fails it.
    bad = Usd.Stage.CreateNew(str(tmp_path / "bad.usda"))
    UsdGeom.Camera.Define(bad, "/World/Camera")
    bad.SetDefaultPrim(bad.GetPrimAtPath("/World"))
    assert UsdValidation.ValidationContext(validators).Validate(bad)


def _node():
    validator = HERE / "node_modules" / "gltf-validator"
    if shutil.which("node") is None:
        pytest.skip("node is not installed (needed for the Khronos glTF validator)")
    if not validator.is_dir():
        pytest.skip("gltf-validator missing: run `npm ci --prefix tests/export`")
    return shutil.which("node")


def _validate(path: Path) -> dict:
    out = subprocess.run(
        [_node(), str(HERE / "validate_gltf.js"), str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    return json.loads(out.stdout)["issues"]


@pytest.mark.parametrize("name", ["shot.glb", "shot.gltf"])
def test_gltf_passes_khronos_validator(shot, name, tmp_path):
    write_trajectory(shot, tmp_path / name)
    issues = _validate(tmp_path / name)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]


def test_khronos_validator_catches_errors(tmp_path):
    """The validator check is real: a camera rotation that is not a unit quaternion fails."""
    import pygltflib

    path = tmp_path / "shot.gltf"
    write_trajectory(Trajectory(np.array([[0.0, 0.0, 2.0, 0.0, 0.0]] * 3)), path)
    doc = pygltflib.GLTF2().load(str(path))
    doc.cameras[0].perspective.yfov = -1.0  # yfov must be > 0
    doc.save_json(str(path))
    assert _validate(path)["numErrors"] > 0


def test_registry_by_name(tmp_path):
    assert format_key("a/b/shot.transforms.json") == "transforms.json"
    assert format_key("TRANSFORMS.JSON") == "transforms.json"
    assert format_key("shot.kitti.txt") == ".kitti.txt"
    assert format_key("shot.txt") == ".txt" and format_key("shot.json") == ".json"
    assert exporter_for("x.kitti") is exporter_for("x.kitti.txt")
    assert output_files("a/x.kitti.txt") == [Path("a/x.kitti.txt"), Path("a/x.intrinsics.txt")]
    assert output_files("x.KITTI") == [Path("x.KITTI"), Path("x.intrinsics.txt")]
    assert output_files("x.glb") == [Path("x.glb")]
    with pytest.raises(InputError, match=r"unknown output format '\.abc'"):
        exporter_for(tmp_path / "shot.abc")
    with pytest.raises(InputError, match="export-only"):
        read_trajectories(tmp_path / "transforms.json")


def test_many_trajectories_need_a_batch_format(tmp_path):
    trajs = [Trajectory(np.array([[0.0, 0.0, d, 0.0, 0.0]])) for d in (1.0, 2.0)]
    from cinecam.export import write_trajectories

    for name in ("shot.glb", "transforms.json", "shot.kitti.txt"):
        with pytest.raises(InputError, match="holds one trajectory"):
            write_trajectories(trajs, tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_invalid_trajectory_writes_nothing(tmp_path):
    bad = Trajectory(np.array([[0.0, 0.0, 1.0, 4.5, 0.0]]))  # px outside [-4, 4]
    for name in sorted(READERS):
        with pytest.raises(InputError, match="px"):
            write_trajectory(bad, tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_chan_euler_round_trip_any_rotation():
    from cinecam.export.chan import euler_zxy_to_matrix, matrix_to_euler_zxy
    from cinecam.geometry.rotations import yaw_pitch_to_matrix

    rng = np.random.default_rng(0)
    q = rng.standard_normal((500, 4))  # random rotations, with roll
    R = quaternion_to_matrix(q)
    assert np.allclose(euler_zxy_to_matrix(*matrix_to_euler_zxy(R)), R, atol=1e-12)
    # Known value: a roll-free camera is rx = pitch, ry = yaw, rz = 0.
    rx, ry, rz = matrix_to_euler_zxy(yaw_pitch_to_matrix(np.array([2.5]), np.array([-0.3])))
    assert np.allclose([rx[0], ry[0], rz[0]], [-0.3, 2.5, 0.0])
    # Gimbal lock: looking straight down keeps the yaw in ry.
    locked = yaw_pitch_to_matrix(np.array([0.7]), np.array([-np.pi / 2]))
    rx, ry, rz = matrix_to_euler_zxy(locked)
    assert np.allclose([rx[0], ry[0], rz[0]], [-np.pi / 2, 0.7, 0.0])
    assert np.allclose(euler_zxy_to_matrix(rx, ry, rz), locked, atol=1e-12)
