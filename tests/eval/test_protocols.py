"""The protocols end to end with a tiny real generator (a look-up of the real data) and a
tiny trained classifier, at quick sizes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cinecam.data.synthetic.generator import generate_sequences
from cinecam.errors import InputError
from cinecam.eval.classifier import ClassifierConfig, train_classifier
from cinecam.eval.prompts import FILMMAKER_PROMPTS
from cinecam.eval.protocols import (
    PROTOCOLS,
    ProtocolSizes,
    description_groups,
    onto_keyframes,
    run_protocol,
    score_set,
)
from cinecam.eval.report import to_json, to_markdown

SIZES = ProtocolSizes(
    n_fid=48,
    n_mm_prompts=2,
    n_mm_samples=6,
    div_pairs=50,
    mm_pairs=5,
    n_pairs_same_kf=8,
    n_detail_shots=2,
    n_detail_samples=6,
)


class RealLookup:
    """A generator made of real data: each prompt returns the real sequence it describes.

    A prompt that holds only the first k of a shot's K sentences returns that shot with
    probability k / K and otherwise a random real sequence (vaguer prompts, more varied
    cameras). A filmmaker prompt (:data:`FILMMAKER_PROMPTS`, cut into clauses) returns a real
    sequence with the labels its words name (as many of them as some sequence has, the
    movement at least). Keyframes are met by blending in the offsets linearly over the
    sequence, and ``noise`` (relative to the distance) stands in for a model's imperfections.
    ``patch`` is the patch length the seams protocol reads.
    """

    patch = 10

    def __init__(self, real, noise: float = 0.0):
        self.real = real
        self.noise = noise
        self.calls: list[tuple[int, float | None]] = []
        self.by_first = {}
        for i, m in enumerate(real.meta):
            self.by_first.setdefault(m["sentences"][0], []).append(i)
        from cinecam.text.reader import read_prompt

        # the prompts protocol hands each prompt over as the reader's caption sentences
        self.hand = {tuple(read_prompt(t).clauses): labels for t, labels in FILMMAKER_PROMPTS}

    def _named(self, labels: dict, rng) -> int:
        items = [("movement", labels["movement"])] + [
            (k, v) for k, v in labels.items() if k != "movement"
        ]
        for keep in range(len(items), 0, -1):
            hits = [
                i
                for i, m in enumerate(self.real.meta)
                if all(m.get(k) == v for k, v in items[:keep])
            ]
            if hits:
                return int(rng.choice(hits))
        raise AssertionError(f"no real sequence moves as {labels}")

    def _find(self, prompt: list[str], rng) -> int:
        if tuple(prompt) in self.hand:
            return self._named(self.hand[tuple(prompt)], rng)
        for i in self.by_first.get(prompt[0], []):
            full = self.real.meta[i]["sentences"]
            if full[: len(prompt)] == prompt:
                if rng.random() < len(prompt) / len(full):
                    return i
                return int(rng.integers(len(self.real.meta)))
        raise AssertionError(f"prompt not in the real data: {prompt}")

    def __call__(self, prompts, start_kf, end_kf, seed, guidance):
        self.calls.append((len(prompts), guidance))
        rng = np.random.default_rng(seed)
        x = np.stack([self.real.local[self._find(p, rng)] for p in prompts]).astype(np.float64)
        s = np.linspace(0.0, 1.0, x.shape[1])[None, :, None]  # (1, F, 1)
        if start_kf is not None:
            x = x + (1.0 - s) * (start_kf - x[:, 0])[:, None]
        if end_kf is not None:
            x = x + s * (end_kf - x[:, -1])[:, None]
        if self.noise:
            d = np.linalg.norm(x[..., :3], axis=-1, keepdims=True)
            x[..., :3] += rng.normal(0.0, self.noise, x[..., :3].shape) * d
        return x


@pytest.fixture(scope="module")
def real():
    return generate_sequences(400, seed=21, frames=60)


@pytest.fixture(scope="module")
def classifier():
    train = generate_sequences(400, seed=22, frames=60)
    cfg = ClassifierConfig(width=32, layers=1, heads=2, ff=64)
    model, _ = train_classifier(train, cfg, seed=0, epochs=2, batch_size=64, lr=3e-3)
    return model


def _mean(result, row, metric):
    return result["rows"][row]["metrics"][metric]["mean"]


def test_script_to_camera_end_to_end(real, classifier):
    gen = RealLookup(real)
    res = run_protocol(
        "script_to_camera",
        gen,
        real,
        classifier,
        np.random.default_rng(0),
        replications=2,
        sizes=SIZES,
    )
    assert set(res["rows"]) == {"generated", "real"}
    g = res["rows"]["generated"]
    for metric in ("fid", "r_precision", "diversity", "multimodality", "jerk"):
        assert len(g["metrics"][metric]["values"]) == 2
        assert np.isfinite(g["metrics"][metric]["mean"])
    # the look-up generator returns real sequences: every requested property is met
    for prop, a in g["attributes"].items():
        assert a["mean"] == pytest.approx(100.0), prop
    for a in res["rows"]["real"]["attributes"].values():
        assert a["mean"] == pytest.approx(100.0)
    # a full description always returns its own shot: no multimodality
    assert _mean(res, "generated", "multimodality") == pytest.approx(0.0)
    # the real data's MM: distinct sequences of one description differ
    assert len(description_groups(real.meta)) > 0
    assert _mean(res, "real", "multimodality") > 0.0
    assert gen.calls and all(guidance is None for _, guidance in gen.calls)
    json.loads(to_json(res))
    md = to_markdown(res)
    assert "Script-to-camera" in md and "paper: CCDM: Diffusion+CLIP (1-to-N)" in md


def test_a_worse_generator_scores_worse(real, classifier):
    good = run_protocol(
        "script_to_camera",
        RealLookup(real),
        real,
        classifier,
        np.random.default_rng(1),
        replications=1,
        sizes=SIZES,
    )

    def static(prompts, start_kf, end_kf, seed, guidance):
        # every shot a copy of the first frame of real sequence 0: no motion, no variety
        return np.repeat(real.local[:1, :1].astype(np.float64), len(prompts), 0).repeat(60, 1)

    bad = run_protocol(
        "script_to_camera",
        static,
        real,
        classifier,
        np.random.default_rng(1),
        replications=1,
        sizes=SIZES,
    )
    assert _mean(bad, "generated", "fid") > _mean(good, "generated", "fid") + 1.0
    assert _mean(bad, "generated", "diversity") == pytest.approx(0.0, abs=1e-6)
    assert _mean(bad, "generated", "r_precision") < 50.0
    assert bad["rows"]["generated"]["attributes"]["view_start"]["mean"] < 50.0


def test_keyframe_protocols(real, classifier):
    rng = np.random.default_rng(2)
    near = run_protocol(
        "near_style_keyframes", RealLookup(real), real, classifier, rng, replications=2, sizes=SIZES
    )
    far = run_protocol(
        "far_to_style_keyframes",
        RealLookup(real),
        real,
        classifier,
        rng,
        replications=2,
        sizes=SIZES,
    )
    same = run_protocol(
        "same_keyframes_other_text",
        RealLookup(real),
        real,
        classifier,
        rng,
        replications=2,
        sizes=SIZES,
    )
    # near-style keyframes are the sequence's own ends: met exactly at frame 0 and F - 1, the
    # neighbours differ by one step of motion
    assert _mean(near, "generated", "kf_dist") < 0.05
    # the real row's KF dist is that floor: the real sequences against their own ends, which
    # is what a generator returning real sequences scores too
    floor = _mean(near, "real", "kf_dist")
    assert 0 < floor == pytest.approx(_mean(near, "generated", "kf_dist"), rel=0.5)
    # bending a sequence to another sequence's ends still meets them at the ends
    assert _mean(far, "generated", "kf_dist") < 0.1
    assert set(same["rows"]["generated"]["metrics"]) == {"kf_dist", "r_precision"}
    # the reference rows: the prompt's own real sequence moved onto the keyframes, which is
    # nearly what the look-up generator returns (it blends linearly over the whole sequence)
    for res in (far, same):
        assert set(res["rows"]) == {"generated", "real_on_keyframes"}
        ref = res["rows"]["real_on_keyframes"]["metrics"]
        assert ref["kf_dist"]["mean"] < 0.1
        assert ref["r_precision"]["mean"] == pytest.approx(
            _mean(res, "generated", "r_precision"), abs=25.0
        )
    assert "moved onto the keyframes" in to_markdown(same)


def test_description_groups_ignore_wording_and_unsaid_labels():
    base = {
        "movement": "orbit",
        "direction": "left",
        "angle": "low",
        "scale_start": "long",
        "scale_end": "close_up",
        "seconds": 8.6,
        "sentence_properties": ["movement", "angle", "scale", "duration"],
    }
    metas = [
        dict(base, sentences=["The camera circles him."]),
        dict(base, sentences=["An orbit."], direction="right"),  # direction not described
        dict(base, seconds=9.4),  # "about nine seconds" as well
        dict(base, scale_end="medium"),  # another description
        dict(base, seconds=7.2),
        {"movement": "static"},  # no described properties: left out
    ]
    groups = description_groups(metas)
    assert [g.tolist() for g in groups] == [[0, 1, 2]]
    assert len(description_groups(metas, min_size=1)) == 3


def test_onto_keyframes_meets_the_ends_and_keeps_the_middle():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(3, 60, 5)) * 0.1 + [0.0, 0.0, 2.0, 0.0, 0.0]
    start, end = x[:, 0] + 0.2, x[:, -1] - 0.3
    out = onto_keyframes(x, start, end)
    np.testing.assert_allclose(out[:, 0, :3], start[:, :3])
    np.testing.assert_allclose(out[:, -1, :3], end[:, :3])
    np.testing.assert_allclose(out[:, 12:48], x[:, 12:48])  # F // 5 = 12 frames each end
    only_start = onto_keyframes(x, start, None)
    np.testing.assert_allclose(only_start[:, -1], x[:, -1])


def test_guidance_sweep_passes_each_scale(real, classifier):
    gen = RealLookup(real)
    res = run_protocol(
        "guidance_sweep",
        gen,
        real,
        classifier,
        np.random.default_rng(3),
        replications=1,
        sizes=SIZES,
    )
    assert list(res["rows"]) == ["w=0.5", "w=1", "w=1.5"]
    assert sorted({g for _, g in gen.calls}) == [0.5, 1.0, 1.5]
    assert "paper: CCDM w=1" in to_markdown(res)


def test_prompt_detail_vaguer_prompts_vary_more(real, classifier):
    res = run_protocol(
        "prompt_detail",
        RealLookup(real),
        real,
        classifier,
        np.random.default_rng(4),
        replications=2,
        sizes=SIZES,
    )
    rows = list(res["rows"])
    assert rows[0] == "1 sentence" and len(rows) >= 3
    first, last = _mean(res, rows[0], "diversity"), _mean(res, rows[-1], "diversity")
    assert first > last


def test_every_protocol_is_runnable_quick(real, classifier):
    # quick=True sizes, one replication each (the sizes CLI users get with --quick); the
    # moves protocol reads a film-grammar set
    film = generate_sequences(120, seed=23, frames=60, grammar="film")
    for name in PROTOCOLS:
        data = film if name == "moves" else real
        res = run_protocol(
            name,
            RealLookup(data, noise=0.002),
            data,
            classifier,
            np.random.default_rng(5),
            quick=True,
            replications=1,
        )
        assert res["quick"] and res["protocol"] == name and res["rows"]


def test_unknown_protocol_and_bad_generators_are_rejected(real, classifier):
    rng = np.random.default_rng(0)
    with pytest.raises(InputError, match="unknown protocol 'nope'"):
        run_protocol("nope", RealLookup(real), real, classifier, rng)

    def wrong_shape(prompts, *a):
        return np.zeros((len(prompts), 30, 5))

    with pytest.raises(InputError, match="shape"):
        run_protocol("script_to_camera", wrong_shape, real, classifier, rng, sizes=SIZES)

    def nan(prompts, *a):
        x = np.repeat(real.local[:1].astype(np.float64), len(prompts), 0)
        x[0, 3, 1] = np.nan
        return x

    with pytest.raises(InputError, match="NaN"):
        run_protocol("script_to_camera", nan, real, classifier, rng, sizes=SIZES)


def test_score_set_on_an_external_set(real, classifier):
    res = score_set(
        real.local[:80],
        real.meta[:80],
        classifier,
        np.random.default_rng(0),
        real=real,
        fps=real.fps,
        replications=2,
        name="ext",
    )
    m = res["rows"]["generated"]["metrics"]
    assert {"fid", "r_precision", "diversity", "jerk"} <= set(m)
    for a in res["rows"]["generated"]["attributes"].values():
        assert a["mean"] == pytest.approx(100.0)
    nolabels = score_set(real.local[:20], None, classifier, np.random.default_rng(0))
    assert set(nolabels["rows"]["generated"]["metrics"]) == {"diversity", "jerk"}


class Spiky(RealLookup):
    """:class:`RealLookup` whose keyframed shots jump onto their end keyframe in the last two
    frames, and whose shots step a little at every patch boundary when ``seams`` is set."""

    def __init__(self, real, seams: bool = False):
        super().__init__(real)
        self.seams = seams

    def __call__(self, prompts, start_kf, end_kf, seed, guidance):
        x = super().__call__(prompts, start_kf, end_kf, seed, guidance)
        if end_kf is not None:
            x[:, -2:, :3] += 0.2 * x[:, -1:, :3]
        if self.seams:
            for k in range(self.patch, x.shape[1], self.patch):
                x[:, k:, :3] *= 1.02
        return x


def test_keyframe_jerk_finds_a_jump_onto_the_keyframes(real, classifier):
    rows = {}
    for name, gen in (("good", RealLookup(real)), ("spiky", Spiky(real))):
        res = run_protocol(
            "keyframe_jerk",
            gen,
            real,
            classifier,
            np.random.default_rng(6),
            replications=1,
            sizes=SIZES,
        )
        rows[name] = res["rows"]
    assert set(rows["good"]) == {
        "no keyframes",
        "near-style",
        "far-to-style",
        "real",
        "real, moved onto the far-to-style keyframes",
    }

    def mean(name, row, metric):
        return rows[name][row]["metrics"][metric]["mean"]

    # the look-up without keyframes is the real data
    assert mean("good", "no keyframes", "jerk") == pytest.approx(
        mean("good", "real", "jerk"), rel=0.5
    )
    for row in ("near-style", "far-to-style"):
        assert mean("spiky", row, "jerk_ends") > 10 * mean("good", row, "jerk_ends")
        assert mean("spiky", row, "jerk_middle") == pytest.approx(mean("good", row, "jerk_middle"))
    assert mean("spiky", "no keyframes", "jerk") == pytest.approx(
        mean("good", "no keyframes", "jerk")
    )
    md = to_markdown(res)
    assert "Jerk, first / last F/20" in md and "Real data, moved onto the far-to-style" in md


def test_seams_protocol_tells_stepped_patches_from_smooth_ones(real, classifier):
    def ratio(gen, row="generated"):
        res = run_protocol(
            "seams", gen, real, classifier, np.random.default_rng(7), replications=1, sizes=SIZES
        )
        return res["rows"][row]["metrics"]["seam_ratio"]["mean"]

    assert 0.5 < ratio(RealLookup(real)) < 2.0
    assert 0.5 < ratio(RealLookup(real), "real") < 2.0
    assert ratio(Spiky(real, seams=True)) > 3.0

    def no_patch(prompts, start_kf, end_kf, seed, guidance):
        return np.repeat(real.local[:1].astype(np.float64), len(prompts), 0)

    with pytest.raises(InputError, match="patch length"):
        run_protocol("seams", no_patch, real, classifier, np.random.default_rng(0), sizes=SIZES)


def test_velocity_protocol_reads_timing_and_settling(real, classifier):
    res = run_protocol(
        "velocity",
        RealLookup(real),
        real,
        classifier,
        np.random.default_rng(8),
        replications=1,
        sizes=SIZES,
    )
    rows = res["rows"]
    assert {"fast", "normal", "slow", "real, fast"} <= set(rows)
    for word in ("fast", "normal", "slow"):
        for row in (word, f"real, {word}"):
            assert rows[row]["metrics"]["velocity_pct"]["mean"] == pytest.approx(100.0)
            assert rows[row]["metrics"]["settled_pct"]["mean"] == pytest.approx(100.0)

    def endless(prompts, start_kf, end_kf, seed, guidance):
        # every shot a steady push-in to its last frame: it never stops, whatever the word
        x = np.zeros((len(prompts), real.local.shape[1], 5))
        x[..., 2] = np.linspace(4.0, 1.0, real.local.shape[1])[None]
        return x

    bad = run_protocol(
        "velocity",
        endless,
        real,
        classifier,
        np.random.default_rng(8),
        replications=1,
        sizes=SIZES,
    )["rows"]
    assert bad["fast"]["metrics"]["velocity_pct"]["mean"] == pytest.approx(0.0)
    assert bad["fast"]["metrics"]["arrival_ratio"]["mean"] > 1.5
    assert "Velocity %" in to_markdown(res)


def test_prompts_protocol_scores_each_prompt_by_its_words(real, classifier):
    res = run_protocol(
        "prompts",
        RealLookup(real),
        real,
        classifier,
        np.random.default_rng(9),
        replications=1,
        sizes=SIZES,
    )
    rows = res["rows"]
    assert set(rows) == {t for t, _ in FILMMAKER_PROMPTS} | {"all prompts"}
    pan_left = rows["The camera pans to the left."]
    assert pan_left["attributes"]["direction"]["mean"] == pytest.approx(100.0)

    def still(prompts, start_kf, end_kf, seed, guidance):
        # every prompt answered with one static real shot
        i = next(i for i, m in enumerate(real.meta) if m["movement"] == "static")
        return np.repeat(real.local[i : i + 1].astype(np.float64), len(prompts), 0)

    bad = run_protocol(
        "prompts", still, real, classifier, np.random.default_rng(9), replications=1, sizes=SIZES
    )["rows"]
    assert bad["The camera pans to the left."]["attributes"]["direction"]["mean"] == 0.0
    assert bad["The camera pans to the left."]["metrics"]["named_pct"]["mean"] == 0.0
    good_all = rows["all prompts"]["metrics"]["named_pct"]["mean"]
    assert good_all > bad["all prompts"]["metrics"]["named_pct"]["mean"] + 30.0
    md = to_markdown(res)
    assert '"The camera pans to the left."' in md and "Every named word %" in md
