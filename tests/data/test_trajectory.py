"""The Trajectory type and its JSON / NPZ files."""

import json

import numpy as np
import pytest

from cinecam.data.trajectory import Trajectory, load_trajectories, save_trajectories
from cinecam.errors import InputError
from cinecam.geometry.character import CharacterTrack, world_from_local
from cinecam.geometry.conventions import CONVENTION_SUMMARY, spherical_to_cartesian
from cinecam.geometry.rotations import quaternion_to_matrix


def _local(n, rng, d0=2.0, d1=0.3):
    d = np.linspace(d0, d1, n)
    xyz = spherical_to_cartesian(d, rng.uniform(0.3, 0.7) * np.pi, rng.uniform(0, 2 * np.pi))
    screen = np.tile(rng.uniform(-0.7, 0.7, 2), (n, 1))
    return np.concatenate([xyz, screen], axis=1)


def _walking(n):
    t = np.arange(n) / 30.0
    return CharacterTrack(np.stack([t, 1.6 + 0 * t, -2 * t], -1), 0.3 * t)


@pytest.fixture
def traj():
    rng = np.random.default_rng(0)
    return Trajectory(
        _local(45, rng),
        fps=24.0,
        fov_deg=40.0,
        aspect=2.0,
        character_height=1.7,
        track=_walking(45),
        prompt="The camera pushes in to the character.",
        seed=7,
        model="test",
        motion_length=40,
        extra={"note": "x"},
    )


def _same(a: Trajectory, b: Trajectory):
    assert np.array_equal(a.local, b.local)  # exact: floats are written in full precision
    for name in ("fps", "fov_deg", "aspect", "character_height", "prompt", "seed", "model"):
        assert getattr(a, name) == getattr(b, name)
    assert a.motion_length == b.motion_length and a.extra == b.extra
    assert np.array_equal(a.character().head, b.character().head)
    assert np.array_equal(a.world().position, b.world().position)


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_round_trip(traj, tmp_path, suffix):
    path = tmp_path / f"t{suffix}"
    traj.save(path)
    _same(traj, Trajectory.load(path))
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temp files left


def test_json_contents(traj, tmp_path):
    path = tmp_path / "t.json"
    traj.save(path)
    doc = json.loads(path.read_text())
    assert doc["format"] == "cinecam.trajectory" and doc["version"] == 2
    assert doc["conventions"] == CONVENTION_SUMMARY and doc["fov_deg"] == 40.0
    assert doc["provenance"] == {
        "prompt": traj.prompt,
        "seed": 7,
        "model": "test",
        "motion_length": 40,
    }
    f = doc["frames"][10]
    poses = traj.world()
    assert f["position"] == poses.position[10].tolist()
    assert f["head"] == traj.track.head[10].tolist()
    # The stored quaternion really points the glTF camera (-Z) so that the head is at (px, py).
    R = quaternion_to_matrix(np.array([f["quaternion"]]))[0]
    pc = R.T @ (np.array(f["head"]) - np.array(f["position"]))
    th = 2.0 * np.tan(np.radians(20.0))
    tv = np.tan(np.radians(20.0))
    assert pc[2] < 0
    assert np.allclose([pc[0] / -pc[2] / th, -pc[1] / -pc[2] / tv], f["local"][3:], atol=1e-9)


def test_minimal_json_and_static_track_compaction(tmp_path):
    path = tmp_path / "m.json"
    path.write_text(
        json.dumps(
            {"format": "cinecam.trajectory", "version": 1, "frames": [{"local": [0, 0, 1, 0, 0]}]}
        )
    )
    t = Trajectory.load(path)
    assert t.fps == 30.0 and t.track is None and t.n_frames == 1
    t2 = Trajectory(np.tile([0.0, 0.1, 1.0, 0.2, 0.1], (5, 1)))
    t2.save(path)
    loaded = Trajectory.load(path)
    assert loaded.track.is_static and np.allclose(loaded.track.head, [[0, 1.62, 0]])


def test_world_matches_geometry(traj):
    poses = traj.world()
    ref = world_from_local(traj.local, traj.track, 1.7, 40.0, 2.0)
    assert np.array_equal(poses.quaternion, ref.quaternion)
    assert np.abs(poses.screen() - traj.local[:, 3:]).max() < 1e-9


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_batch_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(3)
    trajs = [Trajectory(_local(n, rng), seed=i) for i, n in enumerate((10, 30, 1))]
    trajs[1].track = _walking(30)
    path = tmp_path / f"b{suffix}"
    save_trajectories(trajs, path)
    loaded = load_trajectories(path)
    assert len(loaded) == 3
    for a, b in zip(trajs, loaded):
        _same(a, b)
    with pytest.raises(InputError, match="holds 3 trajectories"):
        Trajectory.load(path)


def test_npz_loads_without_pickle(traj, tmp_path):
    path = tmp_path / "t.npz"
    traj.save(path)
    with np.load(path, allow_pickle=False) as z:
        assert z["local"].shape == (45, 5) and list(z["offsets"]) == [0, 45]
        assert json.loads(str(z["meta"]))["format"] == "cinecam.trajectories"


@pytest.mark.parametrize(
    "local,match",
    [
        ([[0, 0, 1, 0, 0]] * 12 + [[0, 0, 1, 4.7, 0]], r"frame 12: px 4.7 is outside \[-4, 4\]"),
        ([[0, 0, 1, 0, 0], [np.nan, 0, 1, 0, 0]], "frame 1: x is not finite"),
        ([[0, 0, 0, 0, 0]], "frame 0: camera distance 0"),
        (np.zeros((2, 3)), "shape"),
    ],
)
def test_validate_and_no_partial_output(local, match, tmp_path):
    t = Trajectory(np.array(local, float))
    with pytest.raises(InputError, match=match):
        t.validate()
    for suffix in (".json", ".npz"):
        with pytest.raises(InputError, match=match):
            t.save(tmp_path / f"bad{suffix}")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "field,value,match",
    [
        ("fps", 0.0, "fps must be a positive number"),
        ("fov_deg", 200.0, "fov 200.0 degrees"),
        ("seed", 1.5, "seed must be an integer"),
        ("motion_length", 99, r"motion_length must be an integer in \[0, 3\]"),
        (
            "track",
            CharacterTrack(np.zeros((2, 3)), np.zeros(2)),
            "2 poses but the trajectory has 3",
        ),
    ],
)
def test_validate_fields(field, value, match):
    t = Trajectory(np.tile([0.0, 0.0, 1.0, 0.0, 0.0], (3, 1)), **{field: value})
    with pytest.raises(InputError, match=match):
        t.validate()


def _doc(tmp_path, traj):
    path = tmp_path / "t.json"
    traj.save(path)
    return path, json.loads(path.read_text())


@pytest.mark.parametrize(
    "edit,match",
    [
        (lambda d: d.update(format="other"), "field 'format' is 'other'"),
        (lambda d: d.update(version=3), "version 3 is newer"),
        (lambda d: d.update(fps="fast"), "field 'fps' must be a number"),
        (lambda d: d["frames"][3].update(local=[1, 2, 3]), "frame 3: 'local' must be a list of 5"),
        (lambda d: d["frames"][2]["local"].__setitem__(4, 4.5), r"frame 2: py 4.5 is outside"),
        (lambda d: d["frames"][4]["position"].__setitem__(0, 9.0), "frame 4: 'position' disagrees"),
        (lambda d: d["frames"][4]["quaternion"].reverse(), "frame 4: 'quaternion' disagrees"),
        (lambda d: d.update(frames=[]), "'frames' must be a non-empty list"),
        (lambda d: d["frames"][1].update(heading="north"), "frame 1: 'heading' must be a number"),
        (lambda d: d["frames"][1].pop("head"), "frame 1: 'head' must be a list of 3"),
        (lambda d: d.update(n_frames=3), "'n_frames' is 3 but there are 45 frames"),
    ],
)
def test_load_errors_name_file_and_field(traj, tmp_path, edit, match):
    path, doc = _doc(tmp_path, traj)
    edit(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=match) as info:
        Trajectory.load(path)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


def test_load_errors_files(tmp_path):
    (tmp_path / "a.json").write_text("{not json")
    with pytest.raises(InputError, match="a.json: not valid JSON"):
        Trajectory.load(tmp_path / "a.json")
    (tmp_path / "n.json").write_text(
        '{"format": "cinecam.trajectory", "version": 1, "frames": [{"local": [NaN, 0, 1, 0, 0]}]}'
    )
    with pytest.raises(InputError, match="frame 0: x is not finite"):
        Trajectory.load(tmp_path / "n.json")
    (tmp_path / "b.npz").write_bytes(b"garbage")
    with pytest.raises(InputError, match="b.npz: not a readable NPZ"):
        Trajectory.load(tmp_path / "b.npz")
    np.savez(tmp_path / "c.npz", local=np.zeros((1, 5)))
    with pytest.raises(InputError, match="not a cinecam NPZ file"):
        Trajectory.load(tmp_path / "c.npz")
    with pytest.raises(InputError, match="no such file"):
        Trajectory.load(tmp_path / "missing.json")
    with pytest.raises(InputError, match="unknown trajectory file type"):
        Trajectory.load(tmp_path / "x.csv")


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_extra_must_be_json(tmp_path, suffix):
    t = Trajectory(np.tile([0.0, 0.0, 1.0, 0.0, 0.0], (2, 1)), extra={"a": object()})
    with pytest.raises(InputError, match="not JSON-serialisable"):
        save_trajectories([t, t], tmp_path / f"x{suffix}")
    assert list(tmp_path.iterdir()) == []


# ----- the lens: a field of view and a roll per frame (format version 2) ----------------------


def _lensed(traj: Trajectory) -> Trajectory:
    n = traj.n_frames
    lens = np.stack([np.linspace(20.0, 70.0, n), 25.0 * np.sin(np.linspace(0, 3, n))], -1)
    return Trajectory(traj.local, fps=traj.fps, aspect=traj.aspect, track=traj.track, lens=lens,
                      character_height=traj.character_height)  # fmt: skip


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_lens_round_trip_and_world(traj, tmp_path, suffix):
    t = _lensed(traj)
    assert t.fov_deg == 20.0 and t.lens_animated and not traj.lens_animated
    path = tmp_path / f"t{suffix}"
    t.save(path)
    back = Trajectory.load(path)
    assert np.array_equal(back.lens, t.lens)
    poses = back.world()
    assert np.allclose(poses.fov_deg, t.fovs) and np.allclose(poses.roll_deg, t.rolls)
    # the head lands where the local frame says, in each frame's own field of view and roll
    assert np.abs(poses.screen() - t.local[:, 3:5]).max() < 1e-9
    from cinecam.geometry.character import lens_from_world

    assert np.abs(lens_from_world(poses) - t.lens).max() < 1e-9


def test_version_1_file_still_reads(tmp_path):
    path = tmp_path / "v1.json"
    path.write_text(
        json.dumps(
            {"format": "cinecam.trajectory", "version": 1, "fov_deg": 30.0,
             "frames": [{"local": [0, 0, 1, 0, 0]}, {"local": [0, 0, 1.2, 0.1, 0]}]}
        )
    )  # fmt: skip
    t = Trajectory.load(path)
    assert t.lens is None and t.fovs.tolist() == [30.0, 30.0] and t.rolls.tolist() == [0.0, 0.0]


@pytest.mark.parametrize(
    "lens, match",
    [
        ([[45.0, 0.0]] * 44 + [[120.0, 0.0]], r"frame 44: fov 120 degrees is outside \(5, 120\)"),
        ([[4.0, 0.0]] * 45, r"frame 0: fov 4 degrees is outside \(5, 120\)"),
        ([[45.0, 0.0]] * 3 + [[45.0, -90.0]] * 42, r"frame 3: roll -90 degrees is outside"),
        ([[45.0, 0.0]] * 44, r"lens has 44 frames but the shot has 45"),
        ([[45.0, np.nan]] * 45, r"frame 0: roll_deg is not finite"),
    ],
)
def test_bad_lens_is_one_line_and_writes_nothing(traj, tmp_path, lens, match):
    t = Trajectory(traj.local, lens=np.array(lens))
    path = tmp_path / "t.json"
    with pytest.raises(InputError, match=match) as err:
        t.save(path)
    assert "\n" not in str(err.value) and not path.exists()


def test_file_with_bad_per_frame_fov_is_refused(tmp_path):
    path = tmp_path / "t.json"
    frames = [
        {"local": [0, 0, 1, 0, 0], "fov_deg": 45.0},
        {"local": [0, 0, 1, 0, 0], "fov_deg": 150},
    ]
    path.write_text(json.dumps({"format": "cinecam.trajectory", "version": 2, "frames": frames}))
    with pytest.raises(InputError, match=r"t.json: frame 1: fov 150 degrees is outside"):
        Trajectory.load(path)
