"""Resource limits of every reader: small hostile files cost neither much memory nor much time,
and never crash a reader (issue 47).

Each case is a small crafted file; the property is the readers' rule (a result, or an
:class:`InputError` of one short line naming the file). The memory cases also check, with
``tracemalloc`` (numpy reports its buffers to it), that the refusal comes before the big
allocation the file asks for.
"""

from __future__ import annotations

import io
import json
import time
import tracemalloc
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from cinecam.data.dataset import load_dataset
from cinecam.errors import InputError
from cinecam.eval.settings import load_settings
from cinecam.export import read_trajectories
from cinecam.export.paper_text import read_paper_text
from cinecam.geometry.tracks import load_track
from cinecam.pipeline.sampling import SamplingConfig
from cinecam.sequence import load_shot_list
from cinecam.structured_files import read_json_or_yaml
from cinecam.train.recipe import load_recipe

MB = 2**20


def refused(fn: Callable, *args, match: str = "", max_chars: int = 300) -> str:
    """``fn(*args)`` raises a one-line InputError (at most ``max_chars``) matching ``match``."""
    with pytest.raises(InputError) as info:
        fn(*args)
    msg = str(info.value)
    assert "\n" not in msg and len(msg) <= max_chars, msg[:500]
    assert match in msg, msg
    return msg


def peak_bytes(fn: Callable, *args) -> tuple[int, BaseException | None]:
    """Peak traced memory of ``fn(*args)`` and the exception it raised (None if none)."""
    tracemalloc.start()
    try:
        fn(*args)
        err = None
    except BaseException as exc:  # noqa: BLE001 - the caller asserts on it
        err = exc
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak, err


# ----- YAML alias expansion -----------------------------------------------------------------


def alias_bomb(levels: int, key: str = "fps") -> str:
    """A ``key:`` holding nested aliases: 9 ** levels values in a file of a few hundred bytes."""
    items = ["&a0 [x, x, x, x, x, x, x, x, x]"]
    items += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels + 1)]
    return f"{key}: [{', '.join(items)}]\nshots: [{{prompt: x, frames: 10}}]\n"


@pytest.mark.parametrize("levels", [7, 9])
def test_yaml_alias_bomb_in_a_shot_list_is_refused_quickly(tmp_path, levels):
    path = tmp_path / "bomb.yaml"
    path.write_text(alias_bomb(levels))
    assert path.stat().st_size < 600
    start = time.perf_counter()
    peak, err = peak_bytes(load_shot_list, path, 300)
    assert isinstance(err, InputError), repr(err)[:300]
    msg = str(err)
    assert "bomb.yaml" in msg and "aliases" in msg and len(msg) < 300, msg[:300]
    assert time.perf_counter() - start < 5 and peak < 20 * MB, peak


@pytest.mark.parametrize(
    "reader, key",
    [
        (lambda p: load_recipe(p), "name"),
        (lambda p: SamplingConfig.from_file(p), "steps"),
        (lambda p: load_settings(p), "sampling"),
        (lambda p: read_json_or_yaml(p, "keyframes file"), "start"),
    ],
)
def test_yaml_alias_bomb_in_every_yaml_reader(tmp_path, reader, key):
    path = tmp_path / "bomb.yaml"
    path.write_text(alias_bomb(8, key))
    refused(reader, path, match="aliases")


def test_recursive_alias_and_moderate_aliases(tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text("fps: &a [*a]\nshots: [{prompt: x, frames: 10}]\n")
    refused(load_shot_list, path, 300, match="refers to itself")
    ok = tmp_path / "ok.yaml"  # aliases are still allowed where they stay small
    ok.write_text("a: &p {prompt: The camera orbits., frames: 20}\n")
    assert read_json_or_yaml(ok, "x") == {"a": {"prompt": "The camera orbits.", "frames": 20}}


def test_a_huge_value_is_quoted_as_a_short_excerpt(tmp_path):
    path = tmp_path / "long.yaml"
    path.write_text("fps: [" + ", ".join(["123456789"] * 20_000) + "]\nshots: []\n")
    msg = refused(load_shot_list, path, 300, match="fps", max_chars=1100)
    assert len(msg) <= 1100


# ----- nesting depth, long integers, non-UTF-8 bytes ----------------------------------------


def deep_json(n: int = 100_000) -> str:
    return "[" * n + "]" * n


TRACK_JSON = '{{"fps": {fps}, "frames": [{{"head": [0, 1.6, 0], "heading_deg": 0}}]}}'
DEEP_BVH = (
    "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n"
    + "JOINT j\n{\nOFFSET 0 0 0\n" * 5000
    + "}\n" * 5001
    + "MOTION\nFrames: 1\nFrame Time: 0.1\n\n"
)


@pytest.mark.parametrize(
    "name, text, reader",
    [
        ("t.json", deep_json(), read_trajectories),
        ("track.json", deep_json(), load_track),
        ("shots.yaml", deep_json(), lambda p: load_shot_list(p, 300)),
        ("shots.json", deep_json(), lambda p: load_shot_list(p, 300)),
        ("recipe.yaml", "name: " + deep_json(), load_recipe),
        ("settings.yaml", deep_json(), load_settings),
        ("sampling.yaml", "steps:\n" + "".join(" " * i + "a:\n" for i in range(1, 3000)), None),
        ("track.bvh", DEEP_BVH, load_track),
    ],
)
def test_deep_nesting_is_refused(tmp_path, name, text, reader):
    path = tmp_path / name
    path.write_text(text)
    refused(reader or SamplingConfig.from_file, path, match=name)


@pytest.fixture
def dataset(tmp_path) -> Path:
    """A valid 2-sequence dataset folder to damage."""
    from cinecam.data.synthetic.generator import write_dataset

    write_dataset(tmp_path / "d", 2, seed=0, frames=10)
    assert len(load_dataset(tmp_path / "d")) == 2
    return tmp_path / "d"


def test_deep_nesting_in_a_dataset(dataset):
    meta = (dataset / "meta.jsonl").read_text().splitlines()
    (dataset / "meta.jsonl").write_text(meta[0] + "\n" + deep_json(5000) + "\n")
    refused(load_dataset, dataset, match="meta.jsonl: line 2: nested")
    (dataset / "dataset.json").write_text(deep_json())
    refused(load_dataset, dataset, match="dataset.json: nested")


BIG = "9" * 5001


@pytest.mark.parametrize(
    "name, text, reader",
    [
        ("track.json", TRACK_JSON.format(fps=BIG), load_track),
        ("t.json", '{"format": "cinecam.trajectory", "version": ' + BIG + "}", read_trajectories),
        ("shots.yaml", f"fps: {BIG}\nshots: [{{prompt: x, frames: 10}}]\n", None),
        ("shots.json", f'{{"fps": {BIG}, "shots": []}}', None),
        ("recipe.yaml", f"name: x\nconfig: {BIG}\n", load_recipe),
        ("settings.yaml", f"sampling: {{steps: {BIG}}}\n", load_settings),
        ("track.bvh", "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS " + BIG + "\n}\n"
         "MOTION\nFrames: 1\nFrame Time: 0.1\n\n", load_track),
    ],
)  # fmt: skip
def test_5001_digit_integers_are_refused(tmp_path, name, text, reader):
    path = tmp_path / name
    path.write_text(text)
    refused(reader or (lambda p: load_shot_list(p, 300)), path, match=name)


def test_5001_digit_integer_in_a_dataset_index(tmp_path):
    (tmp_path / "dataset.json").write_text('{"complete": true, "frames": ' + BIG + "}")
    refused(load_dataset, tmp_path, match="digits")


@pytest.mark.parametrize("count", ["²", "٣", "7", "99999999999"])
def test_bvh_channel_count_that_is_no_small_ascii_number(tmp_path, count):
    path = tmp_path / "t.bvh"
    path.write_text(
        f"HIERARCHY\nROOT Head\n{{\n OFFSET 0 0 0\n CHANNELS {count} Xposition Yposition\n}}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0\n"
    )
    refused(load_track, path, match="line 5: CHANNELS count")


TEXT_FILES = {
    "t.json": (read_trajectories, '{"format": "cinecam.trajectory",\n"version": 1\xff}'),
    "t.txt": (read_paper_text, "0 0 1 0 0\n0 0 1 0 \xff\n"),
    "track.csv": (load_track, "head_x,head_y,head_z,heading_deg\n0,1,\xff,0\n"),
    "track.bvh": (load_track, "HIERARCHY\n\xff\n"),
    "shots.yaml": (lambda p: load_shot_list(p, 300), "fps: 30\nshots: \xff\n"),
    "recipe.yaml": (load_recipe, "name: x\n\xff\n"),
    "settings.yaml": (load_settings, "sampling: {}\n\xff: 1\n"),
}


@pytest.mark.parametrize("name", list(TEXT_FILES))
def test_byte_0xff_names_the_file_and_line(tmp_path, name):
    reader, text = TEXT_FILES[name]
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8").replace("\xff".encode(), b"\xff"))
    refused(reader, path, match=f"{name} line 2: not a text file (byte 0xff")


def test_byte_0xff_in_dataset_meta(dataset):
    meta = (dataset / "meta.jsonl").read_bytes().splitlines()
    (dataset / "meta.jsonl").write_bytes(meta[0] + b"\n" + meta[1][:-2] + b'\xff"}\n')
    refused(load_dataset, dataset, match="meta.jsonl: line 2: not a text file (byte 0xff")


# ----- dataset index fields -----------------------------------------------------------------


@pytest.mark.parametrize(
    "fields, match",
    [
        ({"fps": "abc"}, "fps"),
        ({"count": "3"}, "count"),
        ({"shards": [{"file": "../../etc/passwd", "count": 1}]}, "bad shard entry"),
        ({"shards": [{"file": "/etc/passwd", "count": 1}]}, "bad shard entry"),
        ({"shards": [{"file": 5, "count": 1}]}, "bad shard entry"),
        ({"shards": [{"file": "shard-00000.npz", "count": "x"}]}, "bad shard entry"),
        ({"shards": [{"file": "shard-00000.npz", "count": 1e300}]}, "bad shard entry"),
    ],
)
def test_dataset_index_with_bad_fields(tmp_path, fields, match):
    info = {"complete": True, "format": "cinecam-synthetic", "format_version": 1, "frames": 10}
    info |= {"count": 1, "fps": 30, "shards": [{"file": "shard-00000.npz", "count": 1}]}
    (tmp_path / "dataset.json").write_text(json.dumps(info | fields))
    refused(load_dataset, tmp_path, match=match)


# ----- sizes declared before they are read: BVH, NPZ ----------------------------------------


def sibling_bvh(joints: int, frames: int) -> str:
    lines = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0", "CHANNELS 1 Yrotation"]
    lines += [f"JOINT j{i}\n{{\nOFFSET 0 1 0\n}}" for i in range(joints)]
    lines += ["JOINT Head", "{", "OFFSET 0 150 0", "}", "}"]
    lines += ["MOTION", f"Frames: {frames}", "Frame Time: 0.01"] + ["0"] * frames
    return "\n".join(lines) + "\n"


def test_bvh_with_3000_sibling_joints_and_100000_frames(tmp_path):
    """The 20 GiB case: refused for its joint count, before any per-joint array exists."""
    path = tmp_path / "wide.bvh"
    path.write_text(sibling_bvh(3000, 100_000))
    assert path.stat().st_size < 2 * MB
    peak, err = peak_bytes(load_track, path)
    assert isinstance(err, InputError) and "joints" in str(err), repr(err)[:300]
    assert peak < 50 * MB, peak


def test_bvh_with_many_joints_reads_only_the_head_chain(tmp_path):
    """Under the joint limit a wide rig is read in memory proportional to frames, not joints."""
    path = tmp_path / "wide.bvh"
    path.write_text(sibling_bvh(1500, 20_000))
    peak, err = peak_bytes(load_track, path)
    assert err is None, repr(err)
    assert peak < 100 * MB, peak  # all joints: 1500 x 20000 x 96 bytes = 2.9 GB
    track = load_track(path)
    assert track.head.shape == (20_000, 3) and np.allclose(track.head[:, 1], 1.5)


def npy_header(shape, descr="<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": descr, "fortran_order": False, "shape": shape}
    )
    return buf.getvalue()


@pytest.fixture(scope="module")
def npz_bomb(tmp_path_factory) -> Path:
    """A 3 MB NPZ whose 'local' member inflates to 600 MB of zeros (a trajectory file)."""
    path = tmp_path_factory.mktemp("bomb") / "bomb.npz"
    rows = 600 * MB // 40
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        with z.open("local.npy", "w", force_zip64=True) as f:
            f.write(npy_header((rows, 5)))
            zero = bytes(16 * MB)
            for _ in range(rows * 40 // len(zero) + 1):
                f.write(zero)
    return path


def test_npz_bomb_is_refused_before_it_is_inflated(npz_bomb):
    assert npz_bomb.stat().st_size < 4 * MB
    start = time.perf_counter()
    peak, err = peak_bytes(read_trajectories, npz_bomb)
    assert isinstance(err, InputError) and "bomb.npz" in str(err), repr(err)[:300]
    assert peak < 20 * MB and time.perf_counter() - start < 1.0, peak


def test_npz_header_declaring_a_huge_array_is_refused_unread(tmp_path):
    """A tiny member whose .npy header claims (10**9, 5) float64: no 40 GB buffer is made."""
    path = tmp_path / "claims.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("local.npy", npy_header((10**9, 5)) + bytes(64))
    peak, err = peak_bytes(read_trajectories, path)
    assert isinstance(err, InputError) and "claims.npz" in str(err), repr(err)[:300]
    assert peak < 20 * MB, peak


def test_dataset_shard_of_the_wrong_shape_is_refused_unread(tmp_path):
    info = {"complete": True, "format": "cinecam-synthetic", "format_version": 1, "frames": 10}
    info |= {"count": 1, "fps": 30, "shards": [{"file": "shard-00000.npz", "count": 1}]}
    (tmp_path / "dataset.json").write_text(json.dumps(info))
    with zipfile.ZipFile(tmp_path / "shard-00000.npz", "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("local.npy", "w", force_zip64=True) as f:
            f.write(npy_header((100_000, 10, 5), "<f4") + bytes(100_000 * 10 * 5 * 4))
        z.writestr("length.npy", npy_header((1,), "<i4") + bytes(4))
    (tmp_path / "meta.jsonl").write_text(
        '{"movement": "x", "movement_class": 0, "sentences": ["a"]}\n'
    )
    peak, err = peak_bytes(load_dataset, tmp_path)
    assert isinstance(err, InputError) and "local must be float32 (1, 10, 5)" in str(err), err
    assert peak < 5 * MB, peak  # the 20 MB member is not read


def test_files_over_the_size_limit_are_refused_before_reading(tmp_path, monkeypatch):
    import cinecam.structured_files as sf

    path = tmp_path / "big.yaml"
    path.write_text("fps: 30\n" + "# padding\n" * 1000)
    monkeypatch.setattr(sf, "MAX_CONFIG_BYTES", 1000)
    refused(load_shot_list, path, 300, match="more than the 1000 bytes")


def test_evaluate_sets_and_labels_go_through_the_limits(tmp_path):
    """`cinecam evaluate --trajectories` on a plain NPZ whose header claims 200 GB, and
    `--labels` files with byte 0xFF, deep nesting or a 5,001-digit integer."""
    from cinecam.eval.sets import read_labels, read_trajectory_set

    claims = tmp_path / "claims.npz"
    with zipfile.ZipFile(claims, "w") as z:
        z.writestr("local.npy", npy_header((10**9, 5, 5)) + bytes(64))
    peak, err = peak_bytes(read_trajectory_set, claims)
    assert isinstance(err, InputError) and claims.name in str(err), repr(err)[:300]
    assert peak < 20 * MB, peak
    for name, body, says in (
        ("ff.jsonl", b'{"movement": "pan"}\n{"movement": "\xff"}\n', "0xff"),
        ("deep.jsonl", b"[" * 100_000 + b"]" * 100_000 + b"\n", "nested more than"),
        ("long.jsonl", b'{"n": ' + b"7" * 5001 + b"}\n", "digits"),
    ):
        labels = tmp_path / name
        labels.write_bytes(body)
        with pytest.raises(InputError, match=says) as info:
            read_labels(labels, 2)
        assert "\n" not in str(info.value) and len(str(info.value)) < 300
