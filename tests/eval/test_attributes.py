"""Geometric attribute accuracy and motion-length detection on real synthetic data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cinecam.data.synthetic.generator import generate_sequences
from cinecam.errors import InputError
from cinecam.eval.attributes import (
    ATTRIBUTES,
    MIN_ORBIT_TURN,
    attribute_accuracy,
    motion_length,
    scale_overshoot,
    turn_direction,
)


@pytest.fixture(scope="module")
def real60():
    return generate_sequences(600, seed=11, frames=60)


@pytest.mark.parametrize("frames", [60, 300])
def test_attribute_accuracy_is_100_percent_on_real_data(frames):
    data = generate_sequences(300, seed=3, frames=frames)
    acc = attribute_accuracy(data.local, data.meta)
    assert set(acc) == set(ATTRIBUTES)
    for prop, a in acc.items():
        assert a["count"] > 0, prop
        assert a["accuracy"] == 1.0, (prop, a)


def test_motion_length_recovers_the_generator_lengths(real60):
    got = motion_length(real60.local)
    moving = np.array([m["movement"] != "static" for m in real60.meta])
    assert np.all(got[~moving] == 0)
    # exact except within a couple of frames of a motion that runs to the last frame
    assert np.mean(got[moving] == real60.length[moving]) > 0.95
    assert np.abs(got[moving] - real60.length[moving]).max() <= 2


def test_motion_length_of_a_hand_made_move_with_noisy_padding():
    f = 60
    local = np.zeros((1, f, 5))
    local[0, :, 2] = 1.0
    local[0, :20, 2] = np.linspace(2.0, 1.0, 20)  # motion over frames 0..19, then rest
    noise = np.random.default_rng(0).normal(0, 0.001, local.shape)
    assert motion_length(local)[0] == 20
    assert motion_length(local + noise)[0] == 20


def _wrong(meta: list[dict]) -> list[dict]:
    """Request the neighbouring value of every property (a deliberately wrong label set)."""
    from cinecam.data.synthetic import properties as P

    tables = {
        "angle": list(P.ANGLES),
        "scale_start": list(P.SCALES),
        "scale_end": list(P.SCALES),
        "view_start": list(P.VIEWS),
        "view_end": list(P.VIEWS),
        "screen_x": list(P.SCREEN_X),
        "screen_y": list(P.SCREEN_Y),
        "velocity": list(P.VELOCITIES),
    }
    other_way = {"clockwise": "counter_clockwise", "counter_clockwise": "clockwise"}
    other_way.update(left="right", right="left")
    out = []
    for m in meta:
        w = dict(m)
        if m.get("direction") is not None:
            w["direction"] = other_way[m["direction"]]
        for key, names in tables.items():
            if m.get(key) is not None:
                w[key] = names[(names.index(m[key]) + 1) % len(names)]
        out.append(w)
    return out


def test_attribute_accuracy_catches_a_wrong_set(real60):
    acc = attribute_accuracy(real60.local, _wrong(real60.meta))
    for prop, a in acc.items():
        assert a["accuracy"] == 0.0, (prop, a)


def test_attribute_accuracy_catches_wrong_geometry(real60):
    # Rotate every camera by a quarter turn about the vertical axis: the views are now wrong,
    # the angle, scale and screen stay right.
    x = real60.local.astype(np.float64).copy()
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    xs, zs = x[..., 0].copy(), x[..., 2].copy()
    x[..., 0], x[..., 2] = c * xs + s * zs, -s * xs + c * zs
    acc = attribute_accuracy(x, real60.meta)
    assert acc["view_start"]["accuracy"] == 0.0
    assert acc["angle"]["accuracy"] == 1.0
    assert acc["scale_start"]["accuracy"] == 1.0
    orbits = [i for i, m in enumerate(real60.meta) if m["movement"] == "orbit"]
    turned = attribute_accuracy(x[orbits], [real60.meta[i] for i in orbits])
    assert turned["direction"]["accuracy"] == 1.0  # a rotation keeps an orbit's sense
    # A mirror image (x -> -x) turns every orbit and every pan the other way.
    m = real60.local.astype(np.float64).copy()
    m[..., 0] *= -1.0
    assert attribute_accuracy(m, real60.meta)["direction"]["accuracy"] == 0.0
    # Halve every distance: the scales move down one or more steps for most sequences.
    y = real60.local.astype(np.float64).copy()
    y[..., :3] *= 0.5
    assert attribute_accuracy(y, real60.meta)["scale_start"]["accuracy"] < 0.3


def test_unrequested_properties_are_not_counted(real60):
    labels = [None] * 5 + [{"angle": real60.meta[i]["angle"]} for i in range(5, 10)]
    acc = attribute_accuracy(real60.local[:10], labels)
    assert acc["angle"]["count"] == 5 and acc["angle"]["accuracy"] == 1.0
    assert acc["velocity"]["count"] == 0 and math.isnan(acc["velocity"]["accuracy"])


def test_bad_input_is_rejected(real60):
    with pytest.raises(InputError, match="label rows"):
        attribute_accuracy(real60.local[:3], real60.meta[:2])
    bad = real60.local[:2].astype(np.float64).copy()
    bad[1, 7, 3] = np.nan
    with pytest.raises(InputError, match="trajectory 1"):
        attribute_accuracy(bad, real60.meta[:2])
    with pytest.raises(InputError, match="shape"):
        motion_length(np.zeros((3, 5)))


def test_scale_overshoot_is_zero_on_real_data_and_measures_a_scaled_camera(real60):
    over = scale_overshoot(real60.local, real60.meta)
    assert over.shape == (len(real60.meta),) and np.all(over == 0.0)
    end = scale_overshoot(real60.local, real60.meta, "scale_end")
    asked = np.array([m.get("scale_end") is not None for m in real60.meta])
    assert np.all(np.isnan(end[~asked])) and np.all(end[asked] == 0.0)
    # Move every camera 1.5x as far: the overshoot is d / high - 1 <= 0.5, and it is positive
    # for every camera that now leaves its range (a scale_start miss).
    y = real60.local.astype(np.float64).copy()
    y[..., :3] *= 1.5
    over = scale_overshoot(y, real60.meta)
    assert np.all((over >= 0.0) & (over <= 0.5 + 1e-9))
    acc = attribute_accuracy(y, real60.meta)["scale_start"]
    assert int(np.sum(over > 1e-6)) == acc["count"] - acc["correct"]
    with pytest.raises(InputError, match="scale_start"):
        scale_overshoot(y, real60.meta, "view_start")
    with pytest.raises(InputError, match="label rows"):
        scale_overshoot(y[:3], real60.meta[:2])


def test_turn_direction_of_hand_made_moves():
    from cinecam.geometry.conventions import spherical_to_cartesian

    f = 30
    theta = np.linspace(0.2, 1.4, f)  # azimuth increasing: clockwise seen from above
    orbit = np.zeros((1, f, 5))
    orbit[0, :, :3] = spherical_to_cartesian(np.full(f, 2.0), np.full(f, math.pi / 2), theta)
    pan = np.zeros((1, f, 5))
    pan[0, :, 0] = 1.0  # start at local x = 1, travel +z: the view turns left (x * Z > 0)
    pan[0, :, 2] = np.linspace(0.0, 0.8, f)
    still = np.repeat(orbit[:, :1], f, axis=1)
    x = np.concatenate([orbit, orbit[:, ::-1], pan, pan[:, ::-1], still, still, orbit])
    got = turn_direction(x, ["orbit", "orbit", "pan", "pan", "orbit", "pan", "push_in"])
    assert list(got) == ["clockwise", "counter_clockwise", "left", "right", None, None, None]
    # a turn just under the minimum names no direction
    small = orbit.copy()
    small[0, :, :3] = spherical_to_cartesian(
        np.full(f, 2.0), np.full(f, math.pi / 2), np.linspace(0.0, 0.9 * MIN_ORBIT_TURN, f)
    )
    assert turn_direction(small, ["orbit"])[0] is None
    with pytest.raises(InputError, match="2 movements for 1 trajectories"):
        turn_direction(orbit, ["orbit", "pan"])


def test_shot_scale_reads_the_lens_of_film_shots():
    from cinecam.eval.attributes import effective_distance

    film = generate_sequences(400, seed=4, frames=60, grammar="film")
    clean = [i for i, m in enumerate(film.meta) if not m["handheld"]]  # labels: clean geometry
    local, lens = film.local[clean], film.lens[clean]
    meta = [film.meta[i] for i in clean]
    with_lens = attribute_accuracy(local, meta, lens=lens)
    for prop in ("scale_start", "scale_end"):
        assert with_lens[prop]["count"] > 0 and with_lens[prop]["accuracy"] == 1.0, prop
    # without the lens a zoom's end scale (and any long or wide lens) is read wrongly
    zooms = [j for j, m in enumerate(meta) if m["movement"] in ("zoom_in", "zoom_out")]
    blind = attribute_accuracy(local[zooms], [meta[j] for j in zooms])
    assert blind["scale_end"]["count"] > 0 and blind["scale_end"]["accuracy"] < 0.5
    # at 45 degrees the effective distance is the distance itself, bit for bit
    paper = generate_sequences(50, seed=5, frames=60)
    d = np.linalg.norm(paper.local[..., :3].astype(np.float64), axis=-1)
    assert np.array_equal(effective_distance(paper.local, paper.lens), d)
    assert attribute_accuracy(paper.local, paper.meta, lens=paper.lens) == attribute_accuracy(
        paper.local, paper.meta
    )
