"""The ``moves`` protocol: each caption's film move checked geometrically on the output."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cinecam.data.synthetic.film import FILM_MOVEMENT_CLASSES
from cinecam.data.synthetic.generator import generate_sequences
from cinecam.errors import InputError
from cinecam.eval.classifier import ClassifierConfig, MovementClassifier
from cinecam.eval.metrics import pass_rate_interval
from cinecam.eval.protocols import ProtocolSizes, move_passes, run_protocol
from cinecam.eval.report import to_json, to_markdown
from cinecam.pipeline.generate_fn import GeneratedCameras

SIZES = ProtocolSizes(n_moves=160)
#: Classes whose camera (or lens) moves relative to the character, or, for walk_past, in
#: the world while the character walks: a camera that holds its first local frame fails them.
MOVING = tuple(
    c
    for c in FILM_MOVEMENT_CLASSES
    if c not in ("static", "dutch", "top_shot", "worms_eye", "follow", "lead", "track_alongside")
)


@pytest.fixture(scope="module")
def film():
    return generate_sequences(300, seed=41, frames=60, grammar="film")


@pytest.fixture(scope="module")
def classifier():  # the moves protocol never runs it
    return MovementClassifier(ClassifierConfig(width=32, layers=1, heads=2, ff=64)).eval()


class References:
    """A generator that returns, for each caption, the reference shot it describes (with its
    lens; ``lens=False`` drops the lens: the output of a model that does not make one)."""

    def __init__(self, real, lens: bool = True):
        self.real, self.lens = real, lens
        self.index = {tuple(m["sentences"]): i for i, m in enumerate(real.meta)}

    def __call__(self, prompts, start_kf, end_kf, seed, guidance):
        idx = [self.index[tuple(p)] for p in prompts]
        local = self.real.local[idx].astype(np.float64)
        return GeneratedCameras(local, self.real.lens[idx] if self.lens else None)


def static_shots(real):
    """A generator of static shots: the reference's first local frame held (an array)."""
    index = {tuple(m["sentences"]): i for i, m in enumerate(real.meta)}

    def generate(prompts, start_kf, end_kf, seed, guidance):
        first = real.local[[index[tuple(p)] for p in prompts], :1].astype(np.float64)
        return np.repeat(first, real.local.shape[1], axis=1)

    return generate


def _rate(res, row, move):
    return res["rows"][row]["attributes"][move]["mean"]


def test_the_references_themselves_pass_every_move(film, classifier):
    res = run_protocol(
        "moves",
        References(film),
        film,
        classifier,
        np.random.default_rng(0),
        sizes=SIZES,
        replications=2,
    )
    assert res["protocol"] == "moves" and set(res["rows"]) == {"generated", "real"}
    for row in ("generated", "real"):
        attrs = res["rows"][row]["attributes"]
        assert set(attrs) == {*FILM_MOVEMENT_CLASSES, "all moves"}  # 160 x 2 draws: all 22
        assert all(a["mean"] == 100.0 for a in attrs.values()), attrs
        assert attrs["all moves"]["count"] == 2 * SIZES.n_moves
        assert attrs["all moves"]["interval"] == "wilson" and attrs["all moves"]["low"] > 98.0
        assert res["rows"][row]["metrics"]["moves_pct"]["mean"] == 100.0
    assert list(res["rows"]["real"]["attributes"])[:-1] == list(FILM_MOVEMENT_CLASSES)
    md = to_markdown(res)
    assert "Pass % per move" in md and "| orbit | 100.00 [" in md
    json.loads(to_json(res))


def test_static_shots_fail_every_moving_move(film, classifier):
    res = run_protocol(
        "moves",
        static_shots(film),
        film,
        classifier,
        np.random.default_rng(1),
        sizes=SIZES,
        replications=1,
    )
    gen = res["rows"]["generated"]["attributes"]
    for move in MOVING:
        assert gen[move]["mean"] == 0.0 and gen[move]["count"] > 0, move
        assert gen[move]["low"] == 0.0 and gen[move]["high"] > 0.0
    assert _rate(res, "real", "all moves") == 100.0
    assert 0.0 < _rate(res, "generated", "all moves") < 100.0  # the still moves pass


def test_a_generator_without_the_lens_fails_the_lens_moves(film, classifier):
    res = run_protocol(
        "moves",
        References(film, lens=False),
        film,
        classifier,
        np.random.default_rng(2),
        sizes=SIZES,
        replications=1,
    )
    gen = res["rows"]["generated"]["attributes"]
    for move in ("zoom_in", "zoom_out", "dolly_zoom", "dutch", "roll"):
        assert gen[move]["mean"] == 0.0, move
    assert gen["orbit"]["mean"] == 100.0 and gen["push_in"]["mean"] == 100.0


def test_move_passes_reads_direction_and_amount(film):
    i = next(j for j, m in enumerate(film.meta) if m["movement"].startswith("orbit"))
    m = dict(film.meta[i])
    args = (film.local[i : i + 1], film.lens[i : i + 1], film.track[i : i + 1])
    assert move_passes(*args, [m]).tolist() == [True]
    other = "clockwise" if m["direction"] == "counter_clockwise" else "counter_clockwise"
    assert move_passes(*args, [{**m, "direction": other}]).tolist() == [False]
    amount = "full" if m["amount"] != "full" else "quarter"
    assert move_passes(*args, [{**m, "amount": amount}]).tolist() == [False]


def test_a_paper_grammar_set_is_refused(classifier):
    paper = generate_sequences(20, seed=3, frames=60)
    with pytest.raises(InputError, match="film-grammar reference set"):
        run_protocol(
            "moves",
            static_shots(paper),
            paper,
            classifier,
            np.random.default_rng(0),
            sizes=SIZES,
        )


def test_bad_lens_from_a_generator_is_refused(film, classifier):
    def bad(prompts, *a):
        return GeneratedCameras(np.zeros((len(prompts), 60, 5)) + 1.0, np.zeros((2, 3)))

    with pytest.raises(InputError, match="lens of shape"):
        run_protocol("moves", bad, film, classifier, np.random.default_rng(0), sizes=SIZES)


def test_wilson_interval():
    full = pass_rate_interval(20, 20)
    assert full.mean == 100.0 and full.high == 100.0 and 80.0 < full.low < 90.0
    none = pass_rate_interval(0, 20)
    assert none.low == 0.0 and 10.0 < none.high < 20.0
    half = pass_rate_interval(50, 100)
    assert abs(half.low - 40.4) < 0.1 and abs(half.high - 59.6) < 0.1  # the textbook values
    with pytest.raises(InputError):
        pass_rate_interval(3, 2)


def test_the_film_classifier_scores_a_film_set(film):
    from cinecam.eval.classifier import FILM_CLASSIFIER_PATH, load_classifier
    from cinecam.eval.protocols import QUICK_SIZES

    film_classifier = load_classifier(FILM_CLASSIFIER_PATH)
    res = run_protocol(
        "script_to_camera",
        References(film),
        film,
        film_classifier,
        np.random.default_rng(3),
        sizes=QUICK_SIZES,
        replications=1,
    )
    rows = res["rows"]
    # the references themselves, with their lens and tracks: classified as the real shots are
    assert rows["generated"]["metrics"]["r_precision"]["mean"] >= 85.0
    assert rows["real"]["metrics"]["r_precision"]["mean"] >= 85.0
    assert rows["generated"]["attributes"]["scale_start"]["count"] > 0
