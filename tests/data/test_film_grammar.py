"""The film grammar and dataset format v2: limits, moves, captions, tracks, v1 compatibility and
the CLI's --grammar."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from cinecam.cli import main
from cinecam.data.dataset import load_dataset
from cinecam.data.synthetic import film
from cinecam.data.synthetic.captions import _template_regex
from cinecam.data.synthetic.film_templates import (
    AMOUNT_WORDS,
    FACE_TO_FEET_PHRASES,
    FEET_TO_FACE_PHRASES,
    FILM_MOVEMENT_PHRASES,
    ORBIT_DIRECTION_WORDS,
)
from cinecam.data.synthetic.generator import generate_sequences, write_dataset


@pytest.fixture(scope="module")
def film_set():
    return generate_sequences(1200, seed=5, frames=60, grammar="film")


def test_shapes_limits_and_classes(film_set):
    d = film_set
    n, f = len(d.meta), d.frames
    assert d.local.shape == (n, f, 5) and d.lens.shape == (n, f, 2) and d.track.shape == (n, f, 4)
    assert d.local.dtype == d.lens.dtype == d.track.dtype == np.float32 and d.grammar == "film"
    fov, roll = d.lens[..., 0], d.lens[..., 1]
    assert fov.min() > 5 and fov.max() < 120 and roll.min() > -90 and roll.max() < 90
    assert np.abs(d.local[..., 3:5]).max() <= film.SCREEN_LIMIT
    assert np.isfinite(d.local).all() and np.linalg.norm(d.local[..., :3], axis=-1).min() > 0.05
    for m in d.meta:
        assert m["movement"] in film.FILM_MOVEMENTS
        assert m["movement"].startswith(film.FILM_MOVEMENT_CLASSES[m["movement_class"]])
        assert m["movement_class"] == film.film_movement_class(m["movement"])
        assert m["sentences"] and all(isinstance(s, str) for s in m["sentences"])


def test_worms_eye_stays_above_the_floor_and_top_shot_looks_down(film_set):
    d = film_set
    mv = np.array([m["movement"] for m in d.meta])
    worm = d.local[mv == "worms_eye"]
    assert worm[..., 1].min() >= film.FLOOR_Y + 0.04  # the head is 0.9 h above the floor
    top = d.local[mv == "top_shot"]
    phi = np.arccos(top[..., 1] / np.linalg.norm(top[..., :3], axis=-1))
    assert phi.max() < 0.07 * np.pi


def test_walking_character_track_and_current_head_local(film_set):
    d = film_set
    for i, m in enumerate(d.meta):
        walking = m["movement"] in ("follow", "lead", "walk_past") or m["movement"].startswith(
            "track_alongside"
        )
        assert (m["character"] == "walking") == walking
        if not walking:
            assert not d.track[i].any()
            continue
        # walks straight ahead at ~0.78 h/s during the motion, then stands
        n = int(np.flatnonzero(np.diff(d.track[i, :, 2]) > 0)[-1]) + 2
        speed = (d.track[i, n - 1, 2] - d.track[i, 0, 2]) / ((n - 1) / d.fps)
        assert 0.8 * film.WALK_SPEED_H < speed < 1.2 * film.WALK_SPEED_H
        assert np.allclose(d.track[i, :, [0, 1, 3]], 0)
        if m["movement"] == "walk_past":  # the world-fixed camera: local z falls by the walk
            dz = d.local[i, :, 2] - d.local[i, 0, 2] + d.track[i, :, 2]
            assert np.abs(dz).max() < 0.05
        elif not m["handheld"]:  # following: the camera keeps its place relative to the head
            assert np.ptp(d.local[i, :, :3], axis=0).max() < 1e-6


def _movement_regexes(move):
    templates = list(FILM_MOVEMENT_PHRASES[move])
    if move == "tilt_up":
        templates += FEET_TO_FACE_PHRASES
    if move == "tilt_down":
        templates += FACE_TO_FEET_PHRASES
    slots = {
        "dir": {w: w for ws in ORBIT_DIRECTION_WORDS.values() for w in ws},
        "amt": {w: w for ws in AMOUNT_WORDS.values() for w in ws},
    }
    return [_template_regex(t, slots) for t in templates]


def test_captions_name_the_move_with_its_direction_and_amount(film_set):
    # every template belongs to exactly one move
    seen = {}
    for move, templates in FILM_MOVEMENT_PHRASES.items():
        for t in templates:
            assert t not in seen, (t, move, seen.get(t))
            seen[t] = move
    regexes = {m: _movement_regexes(m) for m in FILM_MOVEMENT_PHRASES}
    for m in film_set.meta:
        first = m["sentences"][0]
        assert m["sentence_properties"][0] == "movement"
        hits = {mv for mv, rs in regexes.items() if any(r.match(first) for r in rs)}
        assert hits == {m["movement"]}, (first, m["movement"], hits)
        if m["movement"] in ("orbit", "orbit_boom_up"):
            words = ORBIT_DIRECTION_WORDS[m["direction"]]
            assert any(re.search(rf"\b{w}\b", first, re.I) for w in words), first
        if m["movement"] == "orbit":
            assert any(w.lower() in first.lower() for w in AMOUNT_WORDS[m["amount"]]), first
        assert ("handheld" in m["sentence_properties"]) == m["handheld"]
    feet = [m for m in film_set.meta if m["feet_to_face"]]
    assert feet and all(m["movement"] in ("tilt_up", "tilt_down") for m in feet)


def test_feet_to_face_tilt_starts_with_the_head_outside_the_frame(film_set):
    for i, m in enumerate(film_set.meta):
        if m["feet_to_face"] and m["movement"] == "tilt_up":
            assert film_set.local[i, 0, 4] < -1.0 <= film_set.local[i, -1, 4]


def test_film_determinism_and_prefix_stability():
    a = generate_sequences(300, seed=2, frames=30, grammar="film")
    b = generate_sequences(40, seed=2, frames=30, grammar="film")
    np.testing.assert_array_equal(a.local[:40], b.local)
    np.testing.assert_array_equal(a.lens[:40], b.lens)
    np.testing.assert_array_equal(a.track[:40], b.track)
    assert a.meta[:40] == b.meta
    other = generate_sequences(40, seed=3, frames=30, grammar="film")
    assert not np.array_equal(other.local, b.local)


def test_paper_grammar_is_the_default_of_the_library_and_unchanged_by_film():
    a = generate_sequences(30, seed=4, frames=60)
    b = generate_sequences(30, seed=4, frames=60, grammar="paper")
    np.testing.assert_array_equal(a.local, b.local)
    assert a.meta == b.meta and a.grammar == "paper"
    assert (a.lens[..., 0] == 45).all() and not a.lens[..., 1].any() and not a.track.any()
    assert {m["movement"] for m in a.meta} <= set(
        ("static", "push_in", "pull_out", "pan", "boom_up", "boom_down", "orbit")
    )


def test_format_v2_round_trip_and_v1_sets_still_load(tmp_path):
    out = tmp_path / "v2"
    info = write_dataset(out, 70, seed=1, frames=20, shard_size=30, grammar="film")
    assert info["format_version"] == 2 and info["grammar"] == "film"
    ds = load_dataset(out)
    ref = generate_sequences(70, seed=1, frames=20, grammar="film")
    np.testing.assert_array_equal(ds.lens, ref.lens)
    np.testing.assert_array_equal(ds.track, ref.track)
    np.testing.assert_array_equal(ds.local, ref.local)
    assert ds.grammar == "film" and ds.meta == json.loads(json.dumps(ref.meta))
    # a version-1 set (no lens / track arrays, no grammar) loads with the defaults
    v1 = tmp_path / "v1"
    write_dataset(v1, 12, seed=0, frames=10, grammar="paper")
    for shard in v1.glob("shard-*.npz"):
        with np.load(shard) as z:
            local, length = z["local"], z["length"]
        np.savez(shard, local=local, length=length)
    meta = json.loads((v1 / "dataset.json").read_text())
    meta["format_version"] = 1
    del meta["grammar"]
    (v1 / "dataset.json").write_text(json.dumps(meta))
    old = load_dataset(v1)
    assert (
        old.grammar == "paper" and old.lens.shape == (12, 10, 2) and old.track.shape == (12, 10, 4)
    )
    assert (old.lens[..., 0] == 45).all() and not old.lens[..., 1].any() and not old.track.any()


def test_v2_shards_are_validated(tmp_path):
    from cinecam.errors import InputError

    out = tmp_path / "bad"
    write_dataset(out, 5, seed=0, frames=10, grammar="film")
    shard = out / "shard-00000.npz"
    with np.load(shard) as z:
        arrays = dict(z)
    arrays["lens"][0, 0, 0] = 150.0
    np.savez(shard, **arrays)
    with pytest.raises(InputError, match="fov outside"):
        load_dataset(out)
    del arrays["track"]
    np.savez(shard, **arrays)
    with pytest.raises(InputError, match="track"):
        load_dataset(out)


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_grammar_default_film_paper_and_bad(tmp_path, capsys):
    out = tmp_path / "f"
    code, stdout, err = _run(
        capsys,
        "data",
        "generate",
        "--sequences",
        "300",
        "--frames",
        "20",
        "--out",
        str(out),
        "--no-progress",
    )
    assert code == 0, err
    assert "grammar film" in stdout
    assert json.loads((out / "dataset.json").read_text())["grammar"] == "film"
    code, stdout, _ = _run(capsys, "data", "stats", str(out))
    assert code == 0 and "grammar: film" in stdout
    moves = load_dataset(out).meta
    for move in {m["movement"] for m in moves}:
        count = sum(m["movement"] == move for m in moves)
        assert re.search(rf"^  {move}\s+{count}$", stdout, re.M), move
    paper = tmp_path / "p"
    code, _, err = _run(
        capsys,
        "data",
        "generate",
        "--sequences",
        "5",
        "--frames",
        "20",
        "--out",
        str(paper),
        "--grammar",
        "paper",
        "--no-progress",
    )
    assert code == 0 and load_dataset(paper).grammar == "paper"
    bad = tmp_path / "b"
    code, stdout, err = _run(
        capsys, "data", "generate", "--sequences", "5", "--out", str(bad), "--grammar", "movie"
    )
    assert code == 2 and "unknown grammar 'movie'" in err and len(err.strip().splitlines()) == 1
    assert not bad.exists()


def test_film_captions_keep_the_zero_shot_phrasings_held_out(film_set):
    import importlib.util
    from pathlib import Path

    from cinecam.data.synthetic import film_templates

    path = Path(__file__).with_name("test_synthetic_captions.py")
    spec = importlib.util.spec_from_file_location("_captions_tests", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    tables = [getattr(film_templates, n) for n in dir(film_templates) if n.isupper()]
    joined = "\n".join(module._training_strings(tables)).lower()
    joined += "\n" + "\n".join(s.lower() for m in film_set.meta for s in m["sentences"])
    for key in module.HELD_OUT_KEYS:
        assert key not in joined, key


def test_every_film_frame_is_exact_for_the_world_poses():
    """The lead's world poses of (local, lens, track) put the head back at (px, py): every
    framing is reachable by an upright camera, and film_geometry agrees with world_from_local."""
    from cinecam.data.synthetic import film_geometry as fg
    from cinecam.geometry.character import CharacterTrack, world_from_local

    d = generate_sequences(900, seed=2, frames=30, grammar="film")
    h = 1.8
    for i in range(len(d.meta)):
        track = d.track[i].astype(np.float64)
        character = CharacterTrack(head=h * fg.head_in_shot(track), heading=track[:, 3])
        lens = d.lens[i].astype(np.float64)
        poses = world_from_local(
            d.local[i], character, character_height=h, fov_deg=lens[:, 0], roll_deg=lens[:, 1]
        )
        np.testing.assert_allclose(
            poses.position, h * fg.camera_in_shot(d.local[i], track), atol=1e-9
        )
        err = np.abs(poses.screen() - d.local[i, :, 3:5]).max()
        assert err < 1e-4, (i, d.meta[i]["movement"], err)
