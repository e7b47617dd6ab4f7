"""Property-based fuzzing of every file reader: generated bad files never crash a reader.

Each reader gets (a) valid files mutated by truncation, deletion and insertion of nasty tokens
(NaN, inf, 1e309, quotes, brackets, NUL, non-UTF-8 bytes, thousands of nesting levels,
5,001-digit integers, YAML aliases), (b) random bytes under its extension,
and (c) files that are something else under its extension (a PNG named .json, JSON named .npz,
text named .safetensors). The property: the reader returns a valid result or raises
:class:`InputError` whose message is one non-empty line; any other exception fails the test.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cinecam.data.dataset import load_dataset
from cinecam.data.trajectory import Trajectory
from cinecam.errors import InputError
from cinecam.export import read_trajectories
from cinecam.export.paper_text import read_paper_text
from cinecam.geometry.tracks import load_track
from cinecam.model.checkpoint import load_checkpoint, read_metadata
from cinecam.sequence import load_shot_list, parse_shot_list

FUZZ = settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

NASTY = [
    "NaN", "nan", "Infinity", "-inf", "1e309", "-1e309", "1e-320", "null", "true", "[]", "{}",
    '"', "'", ",", ":", "\n", "-", "0", "-0", "99999999999999999999", "\x00", "é", "#", "\t",
    "{", "}", "[", "]", "- ", "frames", "local", "shots", "!!python/object:os.system",
    "[" * 3000, '{"a": ' * 3000, "- " * 500, "9" * 5001, "-" + "1" * 4400, "&a [*a]", "*a",
    "\udcff", "\udc80\udcfe", "CHANNELS \u00b2", "\u0663",
]  # fmt: skip
# (lone surrogates are written with "surrogateescape": they become the bytes 0x80-0xFF)
PNG = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x01\x00\x00\x00\x01\x08\x02\x00\x00\x00"


def one_line_error(fn: Callable, *args, **kwargs):
    """Call ``fn``; an InputError must be one non-empty line (returned), others propagate."""
    try:
        return fn(*args, **kwargs)
    except InputError as exc:
        msg = str(exc)
        assert msg.strip() and "\n" not in msg, repr(msg)
        return exc


edits = st.lists(
    st.tuples(
        st.sampled_from(["truncate", "delete", "insert", "replace"]),
        st.floats(0.0, 1.0),
        st.one_of(st.sampled_from(NASTY), st.text(max_size=6)),
    ),
    min_size=1,
    max_size=4,
)


def mutate(text: str, ops) -> str:
    for kind, where, token in ops:
        i = int(where * len(text))
        if kind == "truncate":
            text = text[:i]
        elif kind == "delete":
            text = text[:i] + text[i + 1 + len(token) :]
        elif kind == "insert":
            text = text[:i] + token + text[i:]
        else:
            text = text[:i] + token + text[i + len(token) :]
    return text


def valid_trajectory() -> Trajectory:
    t = np.linspace(0, 1, 6)[:, None]
    local = np.hstack([0.1 * t, 0.1 + 0 * t, 1.0 + t, 0.2 * t - 0.1, 0 * t])  # (6, 5)
    return Trajectory(local, prompt="The camera pushes in.", seed=3, motion_length=6)


@pytest.fixture(scope="module")
def samples(tmp_path_factory) -> dict[str, bytes]:
    """One valid file per reader, as bytes."""
    d = tmp_path_factory.mktemp("valid")
    traj = valid_trajectory()
    traj.save(d / "one.json")
    traj.save(d / "one.npz")
    (d / "one.txt").write_text("\n".join(" ".join(map(str, r)) for r in traj.local))
    shots = {
        "fps": 30,
        "transition": "keyframe",
        "shots": [
            {"prompt": "The camera orbits.", "duration": 1.5, "start_keyframe": [0, 0, 1, 0, 0]},
            {"prompt": "The camera pushes in.", "frames": 40},
        ],
    }
    (d / "shots.yaml").write_text(yaml.safe_dump(shots))
    track = {
        "fps": 30,
        "frames": [{"head": [0, 1.6, 0.1 * i], "heading_deg": 5 * i} for i in range(8)],
    }
    (d / "track.json").write_text(json.dumps(track))
    rows = ["time_s,head_x,head_y,head_z,heading_deg"]
    rows += [f"{i / 30},{0.1 * i},1.6,0,{3 * i}" for i in range(8)]
    (d / "track.csv").write_text("\n".join(rows) + "\n")
    (d / "track.bvh").write_text(BVH)
    return {p.name: p.read_bytes() for p in d.iterdir()}


BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Head
  {
    OFFSET 0 60 10
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
0 100 0 0 0 0 0 0 0
100 100 0 0 0 90 0 0 0
200 100 0 0 0 90 0 0 0
"""

READERS: dict[str, Callable[[Path], object]] = {
    "one.json": read_trajectories,
    "one.npz": read_trajectories,
    "one.txt": read_paper_text,
    "shots.yaml": lambda p: load_shot_list(p, max_frames=300),
    "track.json": load_track,
    "track.csv": load_track,
    "track.bvh": load_track,
}


def run_reader(name: str, data: bytes):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / name
        path.write_bytes(data)
        return one_line_error(READERS[name], path)


def test_valid_samples_read(samples):
    for name in READERS:
        assert not isinstance(run_reader(name, samples[name]), InputError), name


@pytest.mark.parametrize("name", [n for n in READERS if not n.endswith(".npz")])
@FUZZ
@given(ops=edits)
def test_mutated_text_files(samples, name, ops):
    run_reader(name, mutate(samples[name].decode(), ops).encode("utf-8", "surrogateescape"))


@pytest.mark.parametrize("name", list(READERS))
@FUZZ
@given(cut=st.floats(0.0, 1.0), flips=st.lists(st.tuples(st.floats(0, 1), st.integers(0, 255))))
def test_truncated_and_corrupted_bytes(samples, name, cut, flips):
    data = bytearray(samples[name][: int(cut * len(samples[name]))])
    for where, value in flips:
        if data:
            data[min(int(where * len(data)), len(data) - 1)] = value
    run_reader(name, bytes(data))


@pytest.mark.parametrize("name", list(READERS))
@settings(max_examples=50, deadline=None)
@given(data=st.binary(max_size=300))
def test_random_bytes(name, data):
    run_reader(name, data)


@pytest.mark.parametrize("name", list(READERS))
def test_files_that_are_something_else(samples, name):
    """A PNG, a zip, JSON and plain text under every reader's extension."""
    buf = Path(tempfile.mkdtemp()) / "x.zip"
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("local.npy", b"not numpy")
    others = [PNG, buf.read_bytes(), samples["one.json"], b"hello world\n", b"", b"\xff\xfe\x00"]
    shutil.rmtree(buf.parent)
    for data in others:
        run_reader(name, data)


# ----- structured documents: valid syntax, wrong content ------------------------------------

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**20), 10**20)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=8), inner, max_size=5)
    ),
    max_leaves=20,
)


@FUZZ
@given(
    frame=st.dictionaries(
        st.sampled_from(["local", "head", "heading", "position", "quaternion", "junk"]),
        json_values | st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6),
    ).map(lambda f: {"local": [0.0, 0.0, 1.0, 0.0, 0.0], **f}),
    top=st.dictionaries(
        st.sampled_from(
            [
                "fps",
                "fov_deg",
                "aspect",
                "character_height",
                "n_frames",
                "version",
                "provenance",
                "extra",
            ]
        ),
        json_values,
    ),
)
def test_trajectory_json_with_wrong_fields(frame, top):
    doc = {"format": "cinecam.trajectory", "version": 1, **top, "frames": [frame, frame]}
    text = json.dumps(doc)  # NaN / Infinity spelled as JSON extensions, as Python writes them
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "t.json"
        path.write_text(text)
        one_line_error(read_trajectories, path)


shot_values = json_values | st.floats(-1e308, 1e308) | st.just(float("inf"))


@FUZZ
@given(
    top=st.dictionaries(
        st.sampled_from(
            ["fps", "character_height", "transition", "seed", "steps", "guidance", "fsp"]
        ),
        shot_values,
    ),
    shot=st.dictionaries(
        st.sampled_from(
            ["prompt", "duration", "frames", "start_keyframe", "end_keyframe", "promt", "durations"]
        ),
        shot_values | st.lists(shot_values, min_size=5, max_size=5),
    ),
)
def test_shot_list_with_wrong_fields(top, shot):
    # a valid list with some fields replaced, so most examples get past the first check
    shots = [
        {"prompt": "The camera orbits.", "frames": 30, **shot},
        {"prompt": "Static.", "frames": 9},
    ]
    result = one_line_error(parse_shot_list, {"fps": 24, **top, "shots": shots}, "shots.yaml", 300)
    if not isinstance(result, InputError):
        spec = result.shots[0]
        assert 2 <= spec.frames <= 300
        assert result.seed is None or isinstance(result.seed, int)
        assert result.steps is None or (isinstance(result.steps, int) and result.steps > 0)


def test_unknown_keys_get_a_hint():
    with pytest.raises(InputError, match=r"did you mean 'prompt'"):
        parse_shot_list({"shots": [{"promt": "x", "frames": 10}]}, "s.yaml", 300)
    with pytest.raises(InputError, match=r"did you mean 'fps'"):
        parse_shot_list({"fsp": 30, "shots": [{"prompt": "x", "frames": 10}]}, "s.yaml", 300)


# ----- checkpoints and datasets -------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(data=st.binary(max_size=400), header=st.integers(0, 2**64 - 1))
def test_checkpoint_reader_on_garbage(data, header):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "m.safetensors"
        # half the time a plausible safetensors length prefix, then garbage
        path.write_bytes((header % 500).to_bytes(8, "little") + data if header % 2 else data)
        for reader in (read_metadata, load_checkpoint):
            assert isinstance(one_line_error(reader, path), InputError)


@settings(max_examples=40, deadline=None)
@given(info=json_values, meta_line=st.text(max_size=40))
def test_dataset_folder_with_bad_index(info, meta_line):
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        (folder / "dataset.json").write_text(json.dumps(info))
        (folder / "meta.jsonl").write_text(meta_line)
        assert isinstance(one_line_error(load_dataset, folder), InputError)
