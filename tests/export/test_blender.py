"""Blender (the ``bpy`` module) reads back cinecam's .glb, .usda, .fbx and add-on imports: camera
world matrices, lens and the head's projection match cinecam's cameras on every frame.

``bpy`` (~800 MB, Python 3.11, numpy < 2) lives in its own environment: the tests run scripts
with the first of: this interpreter if it has ``bpy``, the interpreter named by
``CINECAM_BPY_PYTHON``, or ``.venv-bpy/bin/python`` (``scripts/test.sh`` builds it); without any
they are skipped with a message. Blender stores matrices in float32, hence the 1e-4 tolerance
(metres; rotation entries; screen units; degrees).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cinecam.data.trajectory import Trajectory, save_trajectories, with_params
from cinecam.export import write_trajectory
from cinecam.geometry.camera import project
from cinecam.geometry.character import CharacterTrack

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
ADDON = ROOT / "integrations" / "blender" / "cinecam_blender"
TOL = 1e-4
#: cinecam world (+Y up) -> Blender world (+Z up): (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def _bpy_python() -> str | None:
    if importlib.util.find_spec("bpy") is not None:
        return sys.executable
    for candidate in (os.environ.get("CINECAM_BPY_PYTHON"), ROOT / ".venv-bpy" / "bin" / "python"):
        if candidate and Path(candidate).is_file():
            return str(candidate)
    return None


def _need_bpy() -> str:
    python = _bpy_python()
    if python is None:
        pytest.skip("bpy is not importable: build .venv-bpy (python3.11 -m venv .venv-bpy && "
                    ".venv-bpy/bin/pip install bpy 'numpy<2') or set CINECAM_BPY_PYTHON")  # fmt: skip
    return python


def _run(python: str, *args, timeout=300) -> subprocess.CompletedProcess:
    proc = subprocess.run([python, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def test_addon_zip_builds(tmp_path):
    out = tmp_path / "addon.zip"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "build_blender_addon.py"), "-o", str(out)],
                   check=True, capture_output=True, timeout=60)  # fmt: skip
    names = zipfile.ZipFile(out).namelist()
    want = sorted(f"cinecam_blender/{p.name}" for p in ADDON.glob("*.py"))
    assert [n for n in names if n.endswith(".py")] == want
    assert "bl_info" in zipfile.ZipFile(out).read("cinecam_blender/__init__.py").decode()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["addon.zip"]


def test_extension_manifest():
    """A Blender 4.2+ extension manifest whose version is the add-on's bl_info version."""
    manifest = tomllib.loads((ADDON / "blender_manifest.toml").read_text())
    assert manifest["schema_version"] == "1.0.0" and manifest["type"] == "add-on"
    assert manifest["id"] == "cinecam" and manifest["blender_version_min"] == "4.2.0"
    for key in ("name", "tagline", "maintainer", "license"):
        assert manifest[key], key
    assert set(manifest["permissions"]) == {"files"}
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        from build_blender_addon import addon_version
    finally:
        sys.path.pop(0)
    assert manifest["version"] == addon_version()


def _check_camera(name: str, got: dict, traj: Trajectory) -> None:
    """Matrices, per-frame vertical FOV and the head's projection of one probed camera."""
    poses = traj.world()
    n = traj.n_frames
    want = np.tile(np.eye(4), (n, 1, 1))
    want[:, :3, :3], want[:, :3, 3] = poses.rotation, poses.position
    want = Y_UP_TO_Z_UP @ want  # (N, 4, 4) in Blender's world
    m = np.array(got["matrices"])  # (N, 4, 4)
    # Blender's USD importer turns the stage's centimetres into metres with a 0.01 scale on the
    # imported objects: a uniform scale, which does not change what a camera sees.
    scale = np.linalg.norm(m[:, :3, :3], axis=1)  # (N, 3) column lengths
    assert np.abs(scale - scale[:, :1]).max() < TOL, name
    m[:, :3, :3] /= scale[:, None, :]
    assert np.abs(m - want).max() < TOL, name
    # Vertical FOV: from the sensor height under VERTICAL fit; otherwise the sensor width spans
    # the image width, so its height is width / aspect.
    width, height = got["sensor_mm"]
    sensor_v = height if got["sensor_fit"] == "VERTICAL" else width / traj.aspect
    fov = np.degrees(2 * np.arctan(sensor_v / 2 / np.array(got["lens_mm"])))  # (N,)
    assert np.abs(fov - traj.fovs).max() < TOL, name
    back = np.linalg.inv(Y_UP_TO_Z_UP) @ m  # cinecam's axes
    roll = np.degrees(np.arctan2(back[:, 1, 0], back[:, 1, 1]))  # R = Ry Rx Rz(roll)
    assert np.abs(roll - traj.rolls).max() < TOL, name
    # The head through the re-read camera (back in cinecam's axes) lands where the shot says.
    screen = np.concatenate([
        project(poses.head[i : i + 1], back[i : i + 1, :3, 3], back[i : i + 1, :3, :3],
                float(fov[i]), traj.aspect)
        for i in range(n)
    ])  # fmt: skip
    assert np.abs(screen - traj.local[:, 3:5]).max() < TOL, name


@pytest.mark.slow  # starts Blender
def test_installs_as_blender_extension(tmp_path):
    """The package folder with its manifest installs and enables as a Blender 4.2+ extension."""
    python = _need_bpy()
    zip_path = tmp_path / "cinecam.zip"
    with zipfile.ZipFile(zip_path, "w") as z:
        for p in sorted(ADDON.iterdir()):
            if p.suffix in (".py", ".toml"):
                z.write(p, f"cinecam_blender/{p.name}")
    out = tmp_path / "ext.json"
    home = tmp_path / "home"
    home.mkdir()
    proc = subprocess.run(
        [python, str(HERE / "blender_addon_probe.py"), "extension", str(out), str(zip_path)],
        capture_output=True, text=True, timeout=300, env={**os.environ, "HOME": str(home)},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(out.read_text())
    assert got == {"result": ["FINISHED"], "addons": ["bl_ext.user_default.cinecam"],
                   "panel": True}  # fmt: skip


@pytest.mark.slow  # starts Blender
def test_blender_imports_match(tmp_path, make_shot, monkeypatch):
    python = _need_bpy()
    monkeypatch.setenv("CINECAM_BPY_PYTHON", python)
    monkeypatch.delenv("CINECAM_BLENDER", raising=False)
    traj = make_shot(seed=3, n=12, lens=True)  # a zoom 20 -> 70 degrees, a varying roll
    files = [tmp_path / n for n in ("shot.glb", "shot.usda", "shot.json", "shot.fbx")]
    for f in files:
        write_trajectory(traj, f)
    out = tmp_path / "probe.json"
    _run(python, HERE / "blender_probe.py", out, traj.fps, traj.n_frames, *files)
    result = json.loads(out.read_text())
    for name, got in result.items():
        _check_camera(name, got, traj)
    addon = result["shot.json"]
    assert addon["sensor_fit"] == "VERTICAL" and addon["frame_range"] == [0, traj.n_frames - 1]
    assert abs(addon["scene_fps"] - traj.fps) < 1e-9
    head_blender = (Y_UP_TO_Z_UP[:3, :3] @ traj.character().head.T).T  # (N, 3)
    for name in ("shot.json", "shot.fbx"):  # the stand-in follows the head
        assert result[name]["meshes"] == ["cinecam_camera_character"], name
        assert np.abs(np.array(result[name]["mesh_origin"]) - head_blender).max() < TOL, name
    # FBX: ONE take (Blender names the re-imported actions "<object>|<take>").
    takes = {a.split("|")[1].split(".")[0] for a in result["shot.fbx"]["actions"]}
    assert takes == {"Scene"}, result["shot.fbx"]["actions"]


@pytest.mark.slow  # starts Blender
def test_headless_script_writes_blend_and_fbx(tmp_path, make_shot):
    python = _need_bpy()
    trajs = [with_params(make_shot(seed=s, n=6, lens=True), fps=30.0) for s in (1, 2)]
    shot = tmp_path / "shot.json"
    save_trajectories(trajs, shot)
    script = ROOT / "integrations" / "blender" / "import_cinecam.py"
    _run(python, script, "--", shot, tmp_path / "out.blend", "--fbx", tmp_path / "out.fbx",
         "--sample", "2")  # fmt: skip
    assert (tmp_path / "out.blend").stat().st_size > 0
    assert (tmp_path / "out.fbx").read_bytes()[:18] == b"Kaydara FBX Binary"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.blend", "out.fbx", "shot.json"]
    out = tmp_path / "probe.json"
    # into a 24 fps scene: the FBX's 30 fps becomes the scene's, its keys are frames 0 .. 5
    _run(python, HERE / "blender_probe.py", out, 24, 6, tmp_path / "out.fbx")
    got = json.loads(out.read_text())["out.fbx"]
    assert got["scene_fps"] == 30.0 and got["action_ranges"] == [[0.0, 5.0]], got["action_ranges"]
    _check_camera("out.fbx", got, trajs[1])  # sample 2
    proc = subprocess.run([python, str(script), "--", str(shot), str(tmp_path / "x.blend"),
                           "--sample", "3"], capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 2 and "holds samples 1 to 2" in proc.stderr
    assert not (tmp_path / "x.blend").exists()


@pytest.mark.slow  # starts Blender
def test_addon_registers_imports_samples_and_steps(tmp_path, make_shot):
    """The add-on registers (operators, panel, preferences), its import operator reads sample K
    of a batch file, keys camera and lens from the scene's start frame, asks before touching the
    scene's timing, and steps through the samples; a cinecam .glb keeps its timing."""
    python = _need_bpy()
    trajs = [make_shot(seed=s, n=8, lens=True) for s in (4, 5, 6)]
    path = tmp_path / "batch.json"
    save_trajectories(trajs, path)
    glb_shot = make_shot(seed=7, n=10)
    glb_shot.fps = 30.0  # not the scene's 24
    write_trajectory(glb_shot, tmp_path / "shot.glb")
    out = tmp_path / "addon.json"
    _run(python, HERE / "blender_addon_probe.py", "import", out, path, tmp_path / "shot.glb")
    got = json.loads(out.read_text())
    assert got["registered"] == {"panel": True, "import": True, "generate": True, "step": True}
    # sample 2, scene timing kept (24 fps, 10..250): keys at 10 + i * 24 / fps
    first = got["import_keep"]
    assert first["sample"] == 2 and first["n_samples"] == 3
    assert first["scene"] == {"fps": 24.0, "range": [10, 250]}
    step = 24.0 / trajs[1].fps
    assert np.allclose(first["key_frames"], 10 + step * np.arange(8), atol=1e-4)
    assert np.allclose(first["lens_key_frames"], first["key_frames"], atol=1e-4)
    # with set_timing: the shot's rate and range from the start frame, keys every frame
    second = got["import_set"]
    assert second["scene"] == {"fps": trajs[1].fps, "range": [10, 17]}
    assert np.allclose(second["key_frames"], 10 + np.arange(8), atol=1e-6)
    second["frame_range"] = second["scene"]["range"]
    matrices = np.array(second["matrices"])  # at frames 10 .. 17
    want = Y_UP_TO_Z_UP @ np.concatenate(
        [np.concatenate([trajs[1].world().rotation, trajs[1].world().position[:, :, None]], 2),
         np.tile([[[0, 0, 0, 1.0]]], (8, 1, 1))], 1)  # fmt: skip
    assert np.abs(matrices - want).max() < TOL
    fov = np.degrees(2 * np.arctan(12.0 / np.array(second["lens_mm"])))
    assert np.abs(fov - trajs[1].fovs).max() < TOL
    # stepping: 2 -> 3 -> 1 (wraps), one camera throughout, matching that sample
    assert got["steps"] == [3, 1] and got["cameras"] == 1
    want3 = Y_UP_TO_Z_UP[:3, :3] @ trajs[0].world().position[0]
    assert np.abs(np.array(got["after_steps_location"]) - want3).max() < TOL
    assert "holds samples 1 to 3" in got["bad_sample_error"]
    # glTF: the extras' 30 fps and frames 0 .. 9 are the scene's; its camera is the scene camera
    gltf = got["gltf"]
    assert gltf["scene"] == {"fps": 30.0, "range": [0, 9]} and gltf["camera"] == "CAMERA"
    poses = glb_shot.world()
    want = Y_UP_TO_Z_UP[:3, :3] @ poses.position.T  # (3, N)
    assert np.abs(np.array(gltf["matrices"])[:, :3, 3] - want.T).max() < TOL


@pytest.mark.slow  # starts Blender and cinecam generate
def test_addon_generate_runs_cinecam(tmp_path):
    """Generate in the add-on runs the real cinecam CLI around the active object and imports the
    result; a missing executable is one clear message."""
    python = _need_bpy()
    exe = Path(sys.executable).with_name("cinecam")
    if not exe.is_file():
        pytest.skip(f"no cinecam executable beside {sys.executable}")
    out = tmp_path / "generate.json"
    _run(python, HERE / "blender_addon_probe.py", "generate", out, exe, timeout=600)
    got = json.loads(out.read_text())
    assert got["missing"].startswith("cinecam executable") and "Preferences" in got["missing"]
    assert got["result"] == ["FINISHED"], got
    assert got["n_samples"] == 2 and got["sample"] == 1
    assert got["n_keys"] >= 2 and got["lens_keys"] == got["n_keys"]
    # The framing pinned from the scene camera is that camera: placed back around the box's
    # head (1, 2, 1.62) Blender = (1, 1.62, -2) cinecam, heading 0.4 rad, it is the same pose.
    key = np.array(got["start_keyframe"])
    assert key.shape == (5,)  # a 45-degree roll-free camera: the 5-number form
    track = CharacterTrack.static(position=(1.0, 1.62, -2.0), heading=0.4, character_height=1.8)
    poses = Trajectory(key[None], character_height=1.8, track=track).world()
    m = np.linalg.inv(Y_UP_TO_Z_UP) @ np.array(got["camera_matrix"])
    assert np.abs(poses.position[0] - m[:3, 3]).max() < TOL
    assert np.abs(poses.rotation[0] - m[:3, :3]).max() < TOL
    # The end framing from a rolled 35 mm camera: 7 numbers, the same pose with that lens.
    end = np.array(got["end_keyframe"])
    assert end.shape == (7,) and abs(end[5] - np.degrees(2 * np.arctan(12 / 35))) < 1e-4
    assert abs(end[6] - 12.0) < 1e-3  # +12 degrees about the view axis: the top turns left
    poses = Trajectory(end[None, :5], character_height=1.8, track=track, lens=end[None, 5:]).world()
    m = np.linalg.inv(Y_UP_TO_Z_UP) @ np.array(got["end_camera_matrix"])
    assert np.abs(poses.position[0] - m[:3, 3]).max() < TOL
    assert np.abs(poses.rotation[0] - m[:3, :3]).max() < TOL
    # and the generated shot starts and ends there (the pipeline meets pinned keyframes
    # closely) with the pinned lens on its last frame
    assert np.abs(np.array(got["first_local"])[:5] - key).max() < 0.05
    last = got["last_frame"]
    assert np.abs(np.array(last["local"]) - end[:5]).max() < 0.05
    assert abs(last["fov_deg"] - end[5]) < 1e-3 and abs(last["roll_deg"] - end[6]) < 1e-3
