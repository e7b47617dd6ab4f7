"""The synthetic generator: every caption is geometrically true of its data; determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cinecam.data.synthetic import properties as props
from cinecam.data.synthetic.captions import read_sentence
from cinecam.data.synthetic.generator import (
    CHUNK_SIZE,
    LABEL_FRAMES,
    _generate_range,
    generate_sequences,
)
from cinecam.errors import InputError
from cinecam.geometry.conventions import cartesian_to_spherical

N_TRUTH = 10_000
ATOL = 2e-5  # float32 storage


@pytest.fixture(scope="module")
def truth_set():
    return generate_sequences(N_TRUTH, seed=1234)


def _spherical(local):
    d, phi, theta = cartesian_to_spherical(local[..., :3].astype(np.float64))
    return d, phi, theta


def _frame_mask(at: list, length: np.ndarray, frames: int) -> np.ndarray:
    """(N, F) bool: the frames each sequence's label describes ("all", "first", "end")."""
    n = np.arange(frames)[None, :]
    at = np.array(at, dtype=object)
    return (
        (at == "all")[:, None]
        | ((at == "first")[:, None] & (n == 0))
        | ((at == "end")[:, None] & (n >= (length - 1)[:, None]))
    )


def _motion_mask(length, frames):
    return np.arange(frames)[None, :] < length[:, None]


def test_every_label_word_is_inside_its_range_at_the_frames_it_describes(truth_set):
    ds = truth_set
    d, phi, theta = _spherical(ds.local)
    px, py = ds.local[..., 3].astype(np.float64), ds.local[..., 4].astype(np.float64)
    checks = {
        "angle": (props.classify_angle, phi),
        "scale_start": (props.classify_scale, d),
        "scale_end": (props.classify_scale, d),
        "view_start": (props.classify_view, theta),
        "view_end": (props.classify_view, theta),
        "screen_x": (props.classify_screen_x, px),
        "screen_y": (props.classify_screen_y, py),
    }
    for label, (classify, values) in checks.items():
        at = [m["at"][label] for m in ds.meta]
        expected = np.array([m[label] for m in ds.meta], dtype=object)
        stated = expected != None  # noqa: E711 (object array comparison)
        assert (stated == np.array([a is not None for a in at])).all(), label
        mask = _frame_mask(at, ds.length, ds.frames) & stated[:, None]
        got = classify(values[mask])
        want = np.broadcast_to(expected[:, None], mask.shape)[mask]
        wrong = np.flatnonzero(got != want)
        assert wrong.size == 0, f"{label}: {wrong.size} frames outside the stated range"
    # the first frame always states the start labels
    assert all(m["at"]["angle"] in ("all", "first") for m in ds.meta)
    # velocity: motion length inside the stated range; static shots are all motion, no velocity
    for m, length in zip(ds.meta, ds.length):
        if m["movement"] == "static":
            assert m["velocity"] is None and length == ds.frames
        else:
            assert props.classify_velocity(length) == m["velocity"]
            assert m["seconds"] == pytest.approx(length / 30.0, abs=1e-3)


def test_every_sentence_states_its_labels(truth_set):
    cache: dict = {}
    order = ["movement", "direction", "angle", "scale", "view", "screen_x", "screen_y"]
    order += ["velocity", "duration"]
    for m in truth_set.meta:
        prop_order = [order.index(p) for p in m["sentence_properties"]]
        assert prop_order == sorted(prop_order) and len(set(prop_order)) == len(prop_order)
        assert len(m["sentences"]) == len(m["sentence_properties"])
        scale = m["scale_start"]
        if m["movement"] in ("push_in", "pull_out"):
            scale = f"{m['scale_start']}->{m['scale_end']}"
        view = m["view_start"]
        if m["movement"] == "orbit":
            view = f"{m['view_start']}->{m['view_end']}"
        expected = {
            "direction": {m["direction"]},
            "angle": {m["angle"]},
            "scale": {scale},
            "view": {view},
            "screen_x": {m["screen_x"]},
            "screen_y": {m["screen_y"]},
            "velocity": {m["velocity"]},
            "duration": {str(math.floor(m["seconds"] + 0.5))},
            "movement": {m["movement"], f"{m['movement']}:{m['direction']}"},
        }
        for prop, sentence in zip(m["sentence_properties"], m["sentences"]):
            key = (prop, sentence)
            if key not in cache:
                cache[key] = read_sentence(prop, sentence)
            read = cache[key]
            assert len(read) == 1, (prop, sentence, read)
            assert read <= expected[prop], (prop, sentence, read, m)
        has = set(m["sentence_properties"])
        assert (m["velocity"] is not None) == ("velocity" in has)
        assert (m["direction"] is not None) == ("direction" in has)


def _assert_constant(values, atol=ATOL):
    """All frames equal the first (the padding included)."""
    diff = np.abs(values - values[:, :1])
    assert float(diff.max(initial=0.0)) <= atol


def test_each_movement_makes_its_defining_change(truth_set):
    ds = truth_set
    local = ds.local.astype(np.float64)
    d, phi, theta = _spherical(ds.local)
    names = np.array([m["movement"] for m in ds.meta], dtype=object)
    idx_end = ds.length - 1
    rows = np.arange(len(ds.meta))
    # padding: every frame after the motion holds the last motion frame
    pad = ~_motion_mask(ds.length, ds.frames)
    last = local[rows, idx_end]  # (N, 5)
    assert np.abs(local - last[:, None, :])[pad].max() <= 1e-7
    for name in props.MOVEMENTS:
        sel = names == name
        assert sel.sum() > 300, name
        x, y, z = local[sel, :, 0], local[sel, :, 1], local[sel, :, 2]
        sx, sy = local[sel, :, 3], local[sel, :, 4]
        dd, pp, tt = d[sel], phi[sel], theta[sel]
        motion = _motion_mask(ds.length[sel], ds.frames)
        first_end = np.stack([rows[sel], idx_end[sel]], 1)
        if name == "static":
            _assert_constant(local[sel].reshape(sel.sum(), ds.frames, 5))
            continue
        if name != "boom_up" and name != "boom_down":
            _assert_constant(sy)
        _assert_constant(sx)
        d_end = d[first_end[:, 0], first_end[:, 1]]
        if name in ("push_in", "pull_out"):
            step = np.diff(dd, axis=1)[motion[:, 1:]]
            assert (step < 0).all() if name == "push_in" else (step > 0).all()
            unit = local[sel, :, :3] / dd[..., None]
            _assert_constant(unit[..., 0])
            _assert_constant(unit[..., 1])
            _assert_constant(unit[..., 2])
            order = list(props.SCALES)
            start = np.array([order.index(m["scale_start"]) for m in np.array(ds.meta)[sel]])
            end = np.array([order.index(m["scale_end"]) for m in np.array(ds.meta)[sel]])
            assert (end < start).all() if name == "push_in" else (end > start).all()
        elif name == "pan":
            _assert_constant(x)
            _assert_constant(y)
            travel = z[np.arange(sel.sum()), idx_end[sel]] - z[:, 0]
            assert (np.abs(travel) > 0.05 * dd[:, 0]).all()
            # z linear in the frame index over the motion: constant steps
            steps = np.diff(z, axis=1)
            dz = travel / (ds.length[sel] - 1)
            assert np.abs(steps - dz[:, None])[motion[:, 1:]].max() <= 1e-5
            assert dd.min() >= 0.1 - 1e-6 and dd.max() <= 4.0 + 1e-6
            turn = np.where(x[:, 0] * travel < 0, "right", "left")
            assert (turn == np.array([m["direction"] for m in np.array(ds.meta)[sel]])).all()
        elif name in ("boom_up", "boom_down"):
            _assert_constant(x)
            _assert_constant(z)
            dy, dpy = y - y[:, :1], sy - sy[:, :1]
            assert np.abs(dy - dd[:, :1] * dpy).max() <= 1e-5  # dy / dpy = d0
            steps = np.diff(y, axis=1)[motion[:, 1:]]
            assert (steps > 0).all() if name == "boom_up" else (steps < 0).all()
            assert np.abs(sy).max() <= 0.95 + 1e-6
            assert pp.min() >= 0.15 * math.pi - 1e-6 and pp.max() <= 0.85 * math.pi + 1e-6
            assert dd.min() >= 0.1 - 1e-6
        elif name == "orbit":
            _assert_constant(dd)
            _assert_constant(pp)
            step = np.mod(np.diff(tt, axis=1) + math.pi, 2 * math.pi) - math.pi
            clockwise = np.array([m["direction"] == "clockwise" for m in np.array(ds.meta)[sel]])
            moving = motion[:, 1:]
            assert (step[clockwise][moving[clockwise]] > 0).all()
            assert (step[~clockwise][moving[~clockwise]] < 0).all()
            # constant angular velocity over the motion
            mean = np.where(moving, step, 0).sum(1) / moving.sum(1)
            assert np.abs(step - mean[:, None])[moving].max() <= 1e-4
            assert d_end == pytest.approx(dd[:, 0], abs=1e-5)


def test_determinism_and_prefix_stability():
    a = generate_sequences(300, seed=7)
    b = generate_sequences(300, seed=7)
    c = generate_sequences(40, seed=7)
    np.testing.assert_array_equal(a.local, b.local)
    assert a.meta == b.meta
    np.testing.assert_array_equal(a.local[:40], c.local)
    assert a.meta[:40] == c.meta
    # a range starting inside a chunk equals the same slice of the full set
    local, lens, track, length, meta = _generate_range(CHUNK_SIZE - 5, CHUNK_SIZE + 20, 7, 300)
    assert (lens[..., 0] == 45.0).all() and (lens[..., 1] == 0.0).all() and not track.any()
    np.testing.assert_array_equal(local, a.local[CHUNK_SIZE - 5 : CHUNK_SIZE + 20])
    assert meta == a.meta[CHUNK_SIZE - 5 : CHUNK_SIZE + 20]
    other = generate_sequences(40, seed=8)
    assert not np.array_equal(other.local, c.local)


def test_sixty_frame_variant_is_the_same_motion_resampled():
    full = generate_sequences(600, seed=3)
    small = generate_sequences(600, seed=3, frames=60)
    assert small.local.shape == (600, 60, 5) and small.fps == pytest.approx(6.0)
    for m_full, m_small in zip(full.meta, small.meta):
        assert m_full == m_small
    moving = np.array([m["movement"] != "static" for m in full.meta])
    np.testing.assert_array_equal(
        small.length[moving], np.rint(full.length[moving] * 60 / 300).astype(np.int32)
    )
    assert (small.length[~moving] == 60).all()
    rows = np.arange(600)
    # first and last motion frames coincide, so the start and end labels stay true
    np.testing.assert_allclose(small.local[:, 0], full.local[:, 0], atol=1e-6)
    np.testing.assert_allclose(
        small.local[rows, small.length - 1], full.local[rows, full.length - 1], atol=1e-5
    )
    for i in range(600):
        assert props.classify_velocity(small.length[i], frames=60) == full.meta[i]["velocity"] or (
            not moving[i]
        )
    # every 60-frame motion frame lies on the 300-frame trajectory: linear interpolation of the
    # full motion at the matching progress (orbits interpolate the azimuth, so compare radii)
    for i in np.flatnonzero(moving)[:100]:
        s_small = np.minimum(np.arange(60) / (small.length[i] - 1), 1.0)
        s_full = np.minimum(np.arange(300) / (full.length[i] - 1), 1.0)
        for col in (3, 4):
            interp = np.interp(s_small, s_full, full.local[i, :, col])
            np.testing.assert_allclose(small.local[i, :, col], interp, atol=1e-5)
        d_full = np.linalg.norm(full.local[i, :, :3], axis=1)
        d_small = np.linalg.norm(small.local[i, :, :3], axis=1)
        if full.meta[i]["movement"] != "pan" and not full.meta[i]["movement"].startswith("boom"):
            np.testing.assert_allclose(d_small, np.interp(s_small, s_full, d_full), atol=1e-5)


def test_sentence_budget_matches_the_paper_scale():
    ds = generate_sequences(2000, seed=0)
    per_seq = np.mean([len(m["sentences"]) for m in ds.meta])
    assert per_seq * 25_000 > 200_000  # paper: 206,570 sentences for 25,000 sequences
    counts = np.bincount([m["movement_class"] for m in ds.meta], minlength=6)
    assert counts.min() > 250  # the six evaluation classes are balanced


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"n": 0, "seed": 0}, "sequences"),
        ({"n": 5, "seed": -1}, "seed"),
        ({"n": 5, "seed": 0, "frames": 1}, "frames"),
        ({"n": 5, "seed": 0, "frames": 301}, "frames"),
    ],
)
def test_bad_settings_raise_input_error(kwargs, message):
    with pytest.raises(InputError, match=message):
        generate_sequences(**kwargs)


def test_label_frames_cover_every_movement():
    assert set(LABEL_FRAMES) == set(props.MOVEMENTS)
    for at in LABEL_FRAMES.values():
        assert at["scale_start"] in ("all", "first") and at["view_start"] in ("all", "first")
