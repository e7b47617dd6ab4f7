"""E.T. and DataDoP import: fixtures written in each layout from known cinecam trajectories.

Each fixture starts from known ``local`` / lens / character values, builds the world cameras
with cinecam's own solve (``world_from_local``), writes them in the dataset's files and axes
(E.T.: camera-to-world 3x4 in OpenCV axes with a Y-down world, hip centres, (fx, fy, cx, cy);
DataDoP: nerfstudio transforms in an arbitrary world, a depth map, three captions), imports
them and compares local / lens / track with the known values.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from cinecam.commands.data_import import add_import_parser, run_import
from cinecam.data.dataset import load_dataset
from cinecam.data.importers import convert_folder, datadop, et, import_dataset
from cinecam.data.importers.common import track_from_character
from cinecam.errors import InputError
from cinecam.geometry import CharacterTrack, rot_x, rot_y, world_from_local

H = 1.8  # metres per character height (E.T.)
FLIP = np.diag([1.0, -1.0, -1.0])


def known_shot(n: int, fps: float, walking: bool, level_start: bool = False):
    """A camera around a character: (local (n, 5), lens (n, 2), head (n, 3), heading (n,))."""
    t = np.arange(n) / fps
    s = t / t[-1]
    theta = 0.3 + 0.8 * s  # an orbit to the right while pushing in
    d = 1.6 - 0.6 * s
    phi = np.full(n, 0.5 * math.pi) if level_start else 0.45 * math.pi + 0.1 * s
    local = np.stack(
        [
            d * np.sin(phi) * np.sin(theta),
            d * np.cos(phi),
            d * np.sin(phi) * np.cos(theta),
            0.2 - 0.3 * s,
            -0.1 + 0.2 * s,
        ],
        -1,
    )
    lens = np.stack([40.0 + 15.0 * s, 8.0 * np.sin(3.0 * s)], -1)
    if level_start:
        local[:, 0] = d * np.sin(0.8 * s)  # front view at frame 0 (x = 0, y = 0)
        local[:, 1] = 0.0
        local[:, 2] = d * np.cos(0.8 * s)
        local[0, 3:5] = 0.0
        lens[:, 0] = 50.0
        lens[:, 1] = 6.0 * s
    psi0 = 0.7
    heading = np.full(n, psi0)
    head = np.tile([1.0, 0.9 * H, -2.0], (n, 1))
    if walking:  # straight, 1.2 m/s, facing the way it walks
        head = head + 1.2 * t[:, None] * np.array([math.sin(psi0), 0.0, math.cos(psi0)])
    return local, lens, head, heading


def world_cameras(local, lens, head, heading, h=H):
    poses = world_from_local(
        local, CharacterTrack(head, heading), h, fov_deg=lens[:, 0], roll_deg=lens[:, 1]
    )
    return poses.rotation, poses.position


def write_et_clip(
    root,
    clip,
    local,
    lens,
    head,
    heading,
    caption="The camera circles him.",
    folders=("traj", "char"),
):
    """One clip in the E.T. layout (et.py's docstring)."""
    R, p = world_cameras(local, lens, head, heading)
    n = len(local)
    pose = np.concatenate([FLIP @ R @ FLIP, (p @ FLIP)[:, :, None]], -1)  # (n, 3, 4) OpenCV
    hip = (head - np.array([0.0, et.HIP_TO_HEAD * H, 0.0])) @ FLIP
    cy, cx = 360.0, 640.0
    fy = cy / np.tan(np.radians(lens[:, 0]) / 2)
    for sub in (*folders, "intrinsics", "caption"):
        (root / sub).mkdir(parents=True, exist_ok=True)
    np.savetxt(root / folders[0] / f"{clip}.txt", pose.reshape(n, 12), fmt="%.17g")
    np.save(root / folders[1] / f"{clip}.npy", hip)
    np.save(
        root / "intrinsics" / f"{clip}.npy", np.stack([fy, fy, np.full(n, cx), np.full(n, cy)], -1)
    )
    (root / "caption" / f"{clip}.txt").write_text(caption + "\n")


def expected_track(head, heading):
    return track_from_character(head, heading, H)


def test_et_walking_character_round_trip(tmp_path):
    n, fps = 90, 30.0
    local, lens, head, heading = known_shot(n, fps, walking=True)
    write_et_clip(tmp_path / "et", "clip_a", local, lens, head, heading)
    clips, skipped = convert_folder("et", tmp_path / "et", frames=120, fps=30.0, source_fps=fps)
    assert not skipped and len(clips) == 1
    c = clips[0]
    assert c.length == n
    np.testing.assert_allclose(c.local[:n], local, atol=1e-6)
    np.testing.assert_allclose(c.lens[:n], lens, atol=1e-6)
    track = expected_track(head, heading)
    np.testing.assert_allclose(c.track[:n], track, atol=1e-6)
    assert track[-1, 2] > 1.0 and abs(track[-1, 0]) < 1e-9  # walked forward, not sideways
    np.testing.assert_allclose(c.local[n:], np.repeat(local[-1:], 120 - n, 0), atol=1e-6)
    assert c.meta["heading_source"] == "motion"
    assert c.meta["sentences"] == ["The camera circles him."]
    assert c.meta["source_clip"] == "clip_a" and not c.meta["cropped"]


def test_et_written_set_loads_with_v2_reader(tmp_path):
    n, fps = 60, 30.0
    local, lens, head, heading = known_shot(n, fps, walking=True)
    write_et_clip(tmp_path / "et", "a", local, lens, head, heading)
    still = known_shot(n, fps, walking=False, level_start=True)
    write_et_clip(tmp_path / "et", "b", *still, caption="A static shot.")
    result = import_dataset("et", tmp_path / "et", tmp_path / "out", frames=60, source_fps=fps)
    assert result.converted == 2 and result.skipped == {}
    ds = load_dataset(tmp_path / "out")
    assert ds.info["format_version"] == 2 and ds.info["source"] == "et"
    assert ds.fps == 6.0 and ds.frames == 60
    # 60 frames at 30 fps resampled to 6 fps: every fifth frame, 12 frames of motion
    k = np.arange(12) * 5
    assert ds.length.tolist() == [12, 12]
    np.testing.assert_allclose(ds.local[0, :12], local[k].astype(np.float32), atol=1e-6)
    np.testing.assert_allclose(ds.lens[0, :12], lens[k].astype(np.float32), atol=1e-5)
    np.testing.assert_allclose(ds.track[0, :12], expected_track(head, heading)[k], atol=1e-6)
    # the standing character faces the first camera: zero track, the known local frames
    np.testing.assert_allclose(ds.track[1], 0.0, atol=1e-6)
    np.testing.assert_allclose(ds.local[1, :12], still[0][k].astype(np.float32), atol=1e-6)
    assert ds.meta[1]["heading_source"] == "camera"
    assert [m["source_clip"] for m in ds.meta] == ["a", "b"]
    assert ds.sentences == [["The camera circles him."], ["A static shot."]]


def test_et_raw_folders_and_long_clip_cropped(tmp_path):
    n, fps = 61, 12.0  # 5 s at 12 fps -> 30 fps: 151 frames, cropped to 100
    local, lens, head, heading = known_shot(n, fps, walking=True)
    write_et_clip(
        tmp_path / "et", "long", local, lens, head, heading, folders=("traj_raw", "char_raw")
    )
    clips, _ = convert_folder("et", tmp_path / "et", frames=100, fps=30.0, source_fps=fps)
    c = clips[0]
    assert c.length == 100 and c.meta["cropped"]
    np.testing.assert_allclose(c.local[::5][:20], local[::2][:20], atol=1e-6)  # t = k / 6 s


def _bad_clips(root):
    n, fps = 40, 24.0
    good = known_shot(n, fps, walking=True)
    write_et_clip(root, "good", *good)
    write_et_clip(root, "nan", *good)
    pose = np.loadtxt(root / "traj" / "nan.txt")
    pose[3, 5] = np.nan
    np.savetxt(root / "traj" / "nan.txt", pose)
    write_et_clip(root, "scaled", *good)
    pose = np.loadtxt(root / "traj" / "scaled.txt").reshape(n, 3, 4)
    pose[:, :, :3] *= 1.1
    np.savetxt(root / "traj" / "scaled.txt", pose.reshape(n, 12))
    write_et_clip(root, "nochar", *good)
    (root / "char" / "nochar.npy").unlink()
    write_et_clip(root, "short", *(a[:3] for a in good))
    turned = good[0].copy()
    turned[:, 3] = 0.0
    write_et_clip(root, "behind", turned, *good[1:])
    pose = np.loadtxt(root / "traj" / "behind.txt").reshape(n, 3, 4)
    pose[:, :, :3] = pose[:, :, :3] @ np.diag([-1.0, 1.0, -1.0])  # turned round: looks away
    np.savetxt(root / "traj" / "behind.txt", pose.reshape(n, 12), fmt="%.17g")
    write_et_clip(root, "nocaption", *good, caption="  ")


def test_bad_clips_skipped_by_reason_rest_converted(tmp_path, capsys):
    _bad_clips(tmp_path / "et")
    parser = argparse.ArgumentParser()
    add_import_parser(parser.add_subparsers())
    args = parser.parse_args(
        ["import", "et", str(tmp_path / "et"), "--out", str(tmp_path / "o"), "--frames", "60"]
    )
    assert run_import(args) == 0
    out, err = capsys.readouterr()
    assert out.strip().splitlines()[-1].startswith("imported 1 clips (0 cropped), skipped 6: ")
    for clip, reason in [
        ("nan", "not_finite"),
        ("scaled", "not_rigid"),
        ("nochar", "unreadable"),
        ("short", "too_short"),
        ("behind", "behind_camera"),
        ("nocaption", "no_caption"),
    ]:
        assert f"skip {clip}: {reason}:" in err
    ds = load_dataset(tmp_path / "o")
    assert len(ds) == 1 and ds.meta[0]["source_clip"] == "good"
    assert ds.info["import"]["skipped"] == {
        "behind_camera": 1,
        "no_caption": 1,
        "not_finite": 1,
        "not_rigid": 1,
        "too_short": 1,
        "unreadable": 1,
    }
    assert all(len(line) < 200 and "\n" not in line for line in err.splitlines())


def test_bad_folders_write_nothing(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="not an E.T. folder"):
        import_dataset("et", tmp_path / "empty", tmp_path / "o")
    write_et_clip(tmp_path / "et", "a", *known_shot(30, 24.0, walking=True))
    with pytest.raises(InputError, match="not a DataDoP folder .*looks like an E.T. folder"):
        import_dataset("datadop", tmp_path / "et", tmp_path / "o")
    with pytest.raises(InputError, match="no such folder"):
        import_dataset("et", tmp_path / "missing", tmp_path / "o")
    (tmp_path / "et" / "caption" / "a.txt").write_text("")
    with pytest.raises(InputError, match="no clip could be converted .no_caption 1"):
        import_dataset("et", tmp_path / "et", tmp_path / "o")
    assert not (tmp_path / "o").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".o")]
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("x")
    with pytest.raises(InputError, match="not empty"):
        import_dataset("et", tmp_path / "et", tmp_path / "busy")
    with pytest.raises(InputError, match="frames: 0 is outside"):  # settings are named first
        import_dataset("et", tmp_path / "et", tmp_path / "busy", frames=0)


# ----- DataDoP ----------------------------------------------------------------------------


def write_datadop_shot(
    root, video, shot, local, lens, head, heading, h, depth=True, world=None, m=None
):
    """One shot in the DataDoP layout (datadop.py's docstring), in an arbitrary world; ``m``
    (n, 4, 4) camera-to-world matrices replace the solved cameras."""
    R, p = world_cameras(local, lens, head, heading, h)
    if m is None:
        m = np.tile(np.eye(4), (len(local), 1, 1))
        m[:, :3, :3], m[:, :3, 3] = R, p
    if world is not None:
        m = world @ m
    folder = root / video
    folder.mkdir(parents=True, exist_ok=True)
    hh, ww = 90, 160
    fl_y = hh / 2 / math.tan(math.radians(lens[0, 0]) / 2)
    doc = {
        "w": ww,
        "h": hh,
        "fl_x": fl_y,
        "fl_y": fl_y,
        "cx": ww / 2,
        "cy": hh / 2,
        "frames": [
            {"transform_matrix": x.tolist(), "monst3r_im_id": i + 1} for i, x in enumerate(m)
        ],
    }
    (folder / f"{shot}{datadop.SUFFIX}").write_text(json.dumps(doc))
    caps = {
        "Movement": "The camera orbits right.",
        "Detailed Interaction": "A long text.",
        "Concise Interaction": "Circling the man.",
    }
    (folder / f"{shot}_caption.json").write_text(json.dumps(caps))
    if depth:
        d0 = float(np.linalg.norm(p[0] - head[0]))
        np.save(folder / f"{shot}_depth.npy", np.full((hh, ww), d0))


@pytest.mark.parametrize("depth", [True, False])
def test_datadop_round_trip(tmp_path, depth):
    n = 120
    local, lens, head, heading = known_shot(n, 24.0, walking=False, level_start=True)
    if not depth:  # the view axes meet at the head: it stays at the image centre
        local[:, 3:5] = 0.0
    h = 0.37  # MonST3R's arbitrary unit
    world = np.eye(4)
    world[:3, :3] = rot_y(1.1) @ rot_x(0.3)
    world[:3, 3] = [4.0, -2.0, 7.0]
    write_datadop_shot(
        tmp_path / "dd",
        "1_0000",
        "shot_0070",
        local,
        lens,
        head,
        heading,
        h,
        depth=depth,
        world=world,
    )
    (tmp_path / "dd" / "metadata.csv").write_text(
        "ClipID,YouTubeID,CropSize,StartTime,EndTime\n"
        "1_0000/shot_0070,abc,640:256:0:52,00:03:53.000,00:03:57.000\n"
    )
    d0 = float(np.linalg.norm(local[0, :3]))
    result = import_dataset(
        "datadop", tmp_path / "dd", tmp_path / "o", frames=300, subject_distance=d0
    )
    assert result.converted == 1
    ds = load_dataset(tmp_path / "o")
    meta = ds.meta[0]
    assert meta["source_fps"] == pytest.approx(30.0)  # 120 frames over 4 s
    assert meta["source_clip"] == "1_0000/shot_0070"
    assert meta["sentences"] == ["The camera orbits right.", "Circling the man."]
    assert meta["captions"]["detailed"] == "A long text."
    k = int(ds.length[0])
    assert k == 120
    np.testing.assert_allclose(ds.local[0, :k], local.astype(np.float32), atol=1e-6)
    np.testing.assert_allclose(ds.lens[0, :k], lens.astype(np.float32), atol=1e-5)
    np.testing.assert_allclose(ds.track[0], 0.0, atol=1e-6)


def test_datadop_parallel_axes_without_depth_skipped(tmp_path):
    n = 40
    local, lens, head, heading = known_shot(n, 24.0, walking=False, level_start=True)
    m = np.tile(np.eye(4), (n, 1, 1))  # a truck: the camera slides, looking the same way
    m[:, 0, 3] = np.linspace(0.0, 2.0, n)
    write_datadop_shot(tmp_path / "dd", "v", "s", local, lens, head, heading, 1.0, depth=False, m=m)
    clips, skipped = convert_folder("datadop", tmp_path / "dd")
    assert not clips and skipped == {"no_character": 1}


def test_more_skip_reasons(tmp_path):
    n, fps = 40, 24.0
    good = known_shot(n, fps, walking=True)
    root = tmp_path / "et"
    off = good[0].copy()
    off[:, 3] = np.linspace(0.5, 3.0, n)  # the head drifts out of the image
    write_et_clip(root, "off", off, *good[1:])
    write_et_clip(root, "wide", *good)
    intr = np.load(root / "intrinsics" / "wide.npy")
    intr[:, 1] = intr[:, 3] / math.tan(math.radians(65.0))  # a 130 degree vertical view
    np.save(root / "intrinsics" / "wide.npy", intr)
    clips, skipped = convert_folder("et", root, frames=60)
    assert not clips and skipped == {"out_of_frame": 1, "lens_out_of_range": 1}
    raw = tmp_path / "raw"
    write_et_clip(raw, "empty", *good, folders=("traj_raw", "char_raw"))
    np.save(raw / "char_raw" / "empty.npy", np.zeros((n, 3)))
    assert convert_folder("et", raw, frames=60)[1] == {"no_character": 1}


def test_heading_held_while_standing_then_walking(tmp_path):
    n, fps = 60, 30.0
    local, lens, head, heading = known_shot(n, fps, walking=True)
    head[:20] = head[20]  # stands for 20 frames, then walks off the way it faces
    write_et_clip(tmp_path / "et", "a", local, lens, head, heading)
    clips, _ = convert_folder("et", tmp_path / "et", frames=60, fps=30.0, source_fps=fps)
    np.testing.assert_allclose(clips[0].track[:, 3], 0.0, atol=1e-9)  # one heading throughout
    np.testing.assert_allclose(clips[0].local[:n], local, atol=1e-6)


def test_six_digit_files_import_and_overwrite(tmp_path):
    n, fps = 96, 24.0
    local, lens, head, heading = known_shot(n, fps, walking=True)
    write_et_clip(tmp_path / "et", "a", local, lens, head, heading)
    pose = np.loadtxt(tmp_path / "et" / "traj" / "a.txt")
    np.savetxt(tmp_path / "et" / "traj" / "a.txt", pose, fmt="%.6e")  # as E.T. writes them
    import_dataset("et", tmp_path / "et", tmp_path / "o", frames=60)
    with pytest.raises(InputError, match="not empty"):
        import_dataset("et", tmp_path / "et", tmp_path / "o", frames=60)
    result = import_dataset("et", tmp_path / "et", tmp_path / "o", frames=30, overwrite=True)
    ds = load_dataset(tmp_path / "o")
    assert result.converted == 1 and ds.frames == 30 and ds.fps == 3.0
    k = np.arange(int(ds.length[0])) * 8  # 24 fps -> 3 fps
    np.testing.assert_allclose(ds.local[0, : len(k)], local[k], atol=1e-4)


def test_datadop_bad_shots_skipped(tmp_path):
    n = 48
    shot = known_shot(n, 24.0, walking=False, level_start=True)
    root = tmp_path / "dd"
    write_datadop_shot(root, "v", "good", *shot, 1.0)
    write_datadop_shot(root, "v", "broken", *shot, 1.0)
    path = root / "v" / f"broken{datadop.SUFFIX}"
    path.write_text(path.read_text()[:-10])
    write_datadop_shot(root, "v", "sheared", *shot, 1.0)
    doc = json.loads((root / "v" / f"sheared{datadop.SUFFIX}").read_text())
    doc["frames"][5]["transform_matrix"][0][1] += 0.2
    (root / "v" / f"sheared{datadop.SUFFIX}").write_text(json.dumps(doc))
    write_datadop_shot(root, "w", "nocap", *shot, 1.0)
    (root / "w" / "nocap_caption.json").unlink()
    seen = []
    clips, skipped = convert_folder("datadop", root)
    result = import_dataset("datadop", root, tmp_path / "o", on_skip=lambda c, e: seen.append(c))
    assert [c.meta["source_clip"] for c in clips] == ["v/good"]
    assert skipped == {"unreadable": 1, "not_rigid": 1, "no_caption": 1}
    assert result.skipped == dict(skipped) and sorted(seen) == ["v/broken", "v/sheared", "w/nocap"]


@pytest.mark.slow  # starts worker processes
def test_workers_give_the_same_set(tmp_path):
    _bad_clips(tmp_path / "et")
    write_et_clip(tmp_path / "et", "good2", *known_shot(50, 24.0, walking=False))
    one = import_dataset("et", tmp_path / "et", tmp_path / "o1", frames=60)
    two = import_dataset("et", tmp_path / "et", tmp_path / "o2", frames=60, workers=2)
    assert one.skipped == two.skipped and one.converted == two.converted == 2
    a, b = load_dataset(tmp_path / "o1"), load_dataset(tmp_path / "o2")
    assert a.meta == b.meta
    for name in ("local", "lens", "track", "length"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_clip_list_selects_clips_in_its_order(tmp_path):
    root = tmp_path / "et"
    for name in ("a", "b", "c"):
        write_et_clip(root, name, *known_shot(40, 24.0, walking=True), caption=f"Clip {name}.")
    (tmp_path / "split.txt").write_text("c\n\na\nmissing\n../b\na\n")
    result = import_dataset("et", root, tmp_path / "o", frames=60, clip_list=tmp_path / "split.txt")
    ds = load_dataset(tmp_path / "o")
    assert [m["source_clip"] for m in ds.meta] == ["c", "a"]
    assert result.skipped == {"unreadable": 2}
    assert ds.info["clip_list"] == str((tmp_path / "split.txt").resolve())
    with pytest.raises(InputError, match="no such clip list"):
        import_dataset("et", root, tmp_path / "o2", clip_list=tmp_path / "nope.txt")
    (tmp_path / "empty.txt").write_text("\n")
    with pytest.raises(InputError, match="the clip list is empty"):
        import_dataset("et", root, tmp_path / "o2", clip_list=tmp_path / "empty.txt")
    assert not (tmp_path / "o2").exists()


def test_et_fixture_projects_as_et_projects(tmp_path):
    """The fixture's files, projected the way E.T.'s own code does (alignment.py: pixels =
    K [R^T | -R^T t] X with OpenCV axes, image 2 cx x 2 cy), put the head where cinecam says."""
    n = 30
    local, lens, head, heading = known_shot(n, 24.0, walking=True)
    write_et_clip(tmp_path, "a", local, lens, head, heading)
    pose = np.loadtxt(tmp_path / "traj" / "a.txt").reshape(n, 3, 4)
    fx, fy, cx, cy = np.load(tmp_path / "intrinsics" / "a.npy").T
    hip = np.load(tmp_path / "char" / "a.npy")
    head_et = hip + np.array([0.0, -et.HIP_TO_HEAD * H, 0.0])  # up is -Y in E.T.'s world
    R, t = pose[:, :, :3], pose[:, :, 3]
    pc = np.einsum("nji,nj->ni", R, head_et - t)  # camera coordinates, OpenCV
    assert (pc[:, 2] > 0).all()  # in front: +Z
    u = fx * pc[:, 0] / pc[:, 2] + cx
    v = fy * pc[:, 1] / pc[:, 2] + cy
    np.testing.assert_allclose((u - cx) / cx, local[:, 3], atol=1e-9)  # px: -1 left edge
    np.testing.assert_allclose((v - cy) / cy, local[:, 4], atol=1e-9)  # py: -1 top edge


def test_datadop_fixture_is_nerfstudio(tmp_path):
    """The fixture's transform_matrix is camera-to-world with OpenGL axes: the head, in front,
    is at camera z < 0 and projects with fl_y, cx, cy (y up) where cinecam says."""
    n = 20
    local, lens, head, heading = known_shot(n, 24.0, walking=False, level_start=True)
    write_datadop_shot(tmp_path, "v", "s", local, lens, head, heading, 1.0)
    doc = json.loads((tmp_path / "v" / f"s{datadop.SUFFIX}").read_text())
    m = np.array([f["transform_matrix"] for f in doc["frames"]])
    pc = np.einsum("nji,nj->ni", m[:, :3, :3], head - m[:, :3, 3])
    assert (pc[:, 2] < 0).all()
    u = doc["cx"] + doc["fl_x"] * pc[:, 0] / -pc[:, 2]
    v = doc["cy"] - doc["fl_y"] * pc[:, 1] / -pc[:, 2]
    np.testing.assert_allclose((u - doc["cx"]) / doc["cx"], local[:, 3], atol=1e-9)
    np.testing.assert_allclose((v - doc["cy"]) / doc["cy"], local[:, 4], atol=1e-9)


def test_cinecam_data_import_and_stats_through_the_cli(tmp_path, capsys):
    from cinecam.cli import main

    _bad_clips(tmp_path / "et")
    out = tmp_path / "o"
    assert main(["data", "import", "et", str(tmp_path / "et"), "--out", str(out), "--frames", "60", "--no-progress"]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["data", "stats", str(out)]) == 0
    text = capsys.readouterr().out
    assert "imported from: et" in text and "unlabelled  1" in text
    assert (
        main(["data", "import", "datadop", str(tmp_path / "et"), "--out", str(tmp_path / "x")]) == 2
    )
    err = capsys.readouterr().err.strip()
    assert "not a DataDoP folder" in err and "\n" not in err and not (tmp_path / "x").exists()
