"""Geometric move checks on the film grammar's own samples: each at 100%, and each rejecting the
other moves (a zoom is not a push in, a truck is not a pan, a dolly zoom keeps the head's size)."""

from __future__ import annotations

import numpy as np
import pytest

from cinecam.data.synthetic.film import FILM_MOVEMENTS, ORBIT_AMOUNTS
from cinecam.data.synthetic.generator import generate_sequences
from cinecam.errors import InputError
from cinecam.eval.moves import check_move, detect_moves, is_handheld, shot_state, split_movement


@pytest.fixture(scope="module", params=[60, 300], ids=["60f", "300f"])
def film(request):
    frames = request.param
    return generate_sequences(1800 if frames == 60 else 400, seed=11, frames=frames, grammar="film")


def _args(data, i):
    return data.local[i], data.lens[i], data.track[i]


def test_every_move_passes_its_own_check_and_only_its_own(film):
    seen = set()
    for i, m in enumerate(film.meta):
        move = m["movement"]
        seen.add(move)
        assert check_move(
            *_args(film, i), move, direction=m["direction"], amount=m["amount"], fps=film.fps
        ), (i, move)
        own = f"orbit:{m['amount']}" if move == "orbit" else move
        assert detect_moves(*_args(film, i), fps=film.fps) == [own], (i, move)
        assert is_handheld(*_args(film, i), fps=film.fps) == m["handheld"], (i, move)
    if film.frames == 60:
        assert seen == set(FILM_MOVEMENTS)  # every move was generated and checked


def _first(data, move, **want):
    for i, m in enumerate(data.meta):
        if m["movement"] == move and all(m[k] == v for k, v in want.items()):
            return i
    raise AssertionError(f"no {move} {want} in the set")


@pytest.mark.parametrize(
    "sample, other",
    [
        ("zoom_in", "push_in"),
        ("push_in", "zoom_in"),
        ("zoom_out", "pull_out"),
        ("truck_left", "pan"),
        ("truck_right", "pan"),
        ("pan_left", "truck"),
        ("pan_right", "orbit"),
        ("tilt_up", "pedestal"),
        ("pedestal_up", "tilt"),
        ("dolly_zoom_in", "push_in"),
        ("dolly_zoom_out", "pull_out"),
        ("dolly_zoom_in", "zoom_out"),
        ("dutch", "static"),
        ("roll_left", "dutch"),
        ("truck_push_in_left", "truck"),
        ("truck_push_in_right", "push_in"),
        ("orbit_boom_up", "orbit"),
        ("pull_out_tilt_down", "pull_out"),
        ("pull_out_tilt_down", "tilt"),
        ("follow", "static"),
        ("walk_past", "pan"),
        ("top_shot", "static"),
        ("worms_eye", "static"),
        ("static", "zoom_in"),
    ],
)
def test_checks_reject_other_moves(film, sample, other):
    i = _first(film, sample, handheld=False)
    assert not check_move(*_args(film, i), other, fps=film.fps)


def test_directions_and_amounts_are_checked(film):
    i = _first(film, "pan_left")
    assert check_move(*_args(film, i), "pan", direction="left")
    assert not check_move(*_args(film, i), "pan_right")
    i = _first(film, "truck_right")
    assert not check_move(*_args(film, i), "truck", direction="left")
    for amount in ORBIT_AMOUNTS:
        i = _first(film, "orbit", amount=amount)
        m = film.meta[i]
        assert check_move(*_args(film, i), "orbit", m["direction"], amount)
        assert not check_move(
            *_args(film, i), "orbit", amount="half" if amount != "half" else "full"
        )
        wrong = "clockwise" if m["direction"] == "counter_clockwise" else "counter_clockwise"
        assert not check_move(*_args(film, i), "orbit", direction=wrong)


def test_dolly_zoom_keeps_the_head_size_and_a_zoom_does_not(film):
    i = _first(film, "dolly_zoom_out", handheld=False)
    st = shot_state(*_args(film, i))
    size = st.dist * np.tan(np.radians(st.fov) / 2)
    assert np.abs(size / size[0] - 1).max() < 1e-3 and st.dist[-1] / st.dist[0] > 1.25
    # the same camera path with the lens held is a plain pull out, not a dolly zoom
    lens = film.lens[i].copy()
    lens[:, 0] = lens[0, 0]
    assert not check_move(film.local[i], lens, film.track[i], "dolly_zoom")
    assert check_move(film.local[i], lens, film.track[i], "pull_out")


def test_a_moving_character_is_read_from_the_track(film):
    i = _first(film, "follow", handheld=False)
    assert check_move(*_args(film, i), "follow")
    # without the track the same local frames are a locally static camera: a static shot
    assert not check_move(film.local[i], film.lens[i], None, "follow")
    assert check_move(film.local[i], film.lens[i], None, "static")


def test_bad_input_is_one_line():
    with pytest.raises(InputError, match="not a film movement"):
        split_movement("whip_pan")
    with pytest.raises(InputError, match=r"local must have shape \(F, 5\)"):
        check_move(np.zeros((4, 4)), movement="static")
    with pytest.raises(InputError, match="lens must be"):
        check_move(np.ones((4, 5)), np.ones((3, 2)), movement="static")
