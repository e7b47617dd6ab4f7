"""The movement classifier: shape, scale invariance, resampling, checkpoints, and the shipped
checkpoint's accuracy on freshly generated real data."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from cinecam.data.synthetic.generator import generate_sequences
from cinecam.errors import InputError
from cinecam.eval.classifier import (
    DEFAULT_CLASSIFIER_PATH,
    ClassifierConfig,
    MovementClassifier,
    features,
    labels_from_meta,
    load_classifier,
    predict,
    resample_frames,
    save_classifier,
    split_indices,
    train_classifier,
)

TINY = ClassifierConfig(width=32, layers=1, heads=2, ff=64, dropout=0.0)


def _tiny_model(seed: int = 0) -> MovementClassifier:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return MovementClassifier(TINY).eval()


def test_shipped_classifier_reaches_98_percent_on_fresh_real_data():
    model = load_classifier()
    assert model.info["test_accuracy"] >= 0.98
    assert "training_command" in model.info
    # a seed no training run used: unseen sequences
    data = generate_sequences(600, seed=987_654, frames=60)
    acc = float(np.mean(predict(model, data.local) == labels_from_meta(data.meta)))
    assert acc >= 0.98


def test_shipped_checkpoint_is_small_and_carries_its_config():
    assert DEFAULT_CLASSIFIER_PATH.stat().st_size < 10 * 2**20
    meta = json.loads(DEFAULT_CLASSIFIER_PATH.with_suffix(".json").read_text())
    assert meta["config"]["layers"] == 6 and meta["config"]["width"] == 256
    assert meta["classes"] == ["static", "push_in", "pull_out", "pan", "boom", "orbit"]


def test_features_and_predictions_have_the_documented_shapes():
    model = _tiny_model()
    data = generate_sequences(10, seed=1, frames=60)
    f = features(model, data.local)
    assert f.shape == (10, 32) and f.dtype == np.float64
    p = predict(model, data.local)
    assert p.shape == (10,) and p.min() >= 0 and p.max() < 6


def test_input_is_scale_free():
    model = _tiny_model()
    data = generate_sequences(8, seed=2, frames=60)
    bigger = data.local.copy()
    bigger[..., :3] *= 3.0  # the same motions, three times farther away
    np.testing.assert_allclose(features(model, bigger), features(model, data.local), atol=1e-4)


def test_300_frame_input_is_resampled_to_60():
    model = _tiny_model()
    long = generate_sequences(6, seed=3, frames=300)
    short = resample_frames(long.local, 60)
    assert short.shape == (6, 60, 5)
    np.testing.assert_allclose(short[:, 0], long.local[:, 0])
    np.testing.assert_allclose(short[:, -1], long.local[:, -1])
    np.testing.assert_allclose(features(model, long.local), features(model, short), atol=1e-5)


def test_split_is_seeded_nine_to_one():
    train, test = split_indices(1000, seed=4)
    assert len(test) == 100 and len(train) == 900
    assert not set(train) & set(test)
    again = split_indices(1000, seed=4)
    np.testing.assert_array_equal(again[1], test)


def test_training_learns_and_checkpoints_round_trip(tmp_path):
    data = generate_sequences(400, seed=5, frames=60)
    log = []
    path = tmp_path / "cls.safetensors"
    model, acc = train_classifier(
        data, TINY, seed=0, epochs=3, batch_size=64, lr=3e-3, progress=log.append, checkpoint=path
    )
    assert [e["epoch"] for e in log] == [1, 2, 3]
    assert acc > 0.3  # well above the 1/6 of chance, after a few seconds of training
    assert log[-1]["train_loss"] < log[0]["train_loss"]
    loaded = load_classifier(path)
    assert loaded.config == TINY and loaded.info["epoch"] == 3
    # float16 storage: features agree to half precision
    np.testing.assert_allclose(
        features(loaded, data.local[:20]), features(model, data.local[:20]), atol=0.05, rtol=0.02
    )
    # same seed, same model
    small = generate_sequences(60, seed=6, frames=60)
    model2, _ = train_classifier(small, TINY, seed=0, epochs=1, batch_size=16, lr=3e-3)
    model3, _ = train_classifier(small, TINY, seed=0, epochs=1, batch_size=16, lr=3e-3)
    np.testing.assert_allclose(features(model2, data.local[:5]), features(model3, data.local[:5]))


def test_bad_input_is_rejected(tmp_path):
    model = _tiny_model()
    with pytest.raises(InputError, match=r"\(N, F, 5\)"):
        predict(model, np.zeros((3, 60, 4)))
    bad = np.ones((2, 60, 5))
    bad[1, 4, 0] = np.nan
    with pytest.raises(InputError, match="trajectory 1"):
        features(model, bad)
    with pytest.raises(InputError, match="movement class"):
        labels_from_meta([{"movement_class": "zoom"}])
    with pytest.raises(InputError, match="not found"):
        load_classifier(tmp_path / "missing.safetensors")
    with pytest.raises(InputError, match=".safetensors"):
        save_classifier(model, tmp_path / "x.pt")


def test_predict_from_features_matches_predict():
    from cinecam.eval.classifier import predict_from_features

    model = _tiny_model(1)
    local = generate_sequences(40, seed=3, frames=60).local
    f = features(model, local)
    np.testing.assert_array_equal(predict_from_features(model, f), predict(model, local))
    with pytest.raises(InputError, match="features must have shape"):
        predict_from_features(model, f[:, :5])


FILM_TINY = ClassifierConfig(
    in_dim=11, n_classes=22, width=32, layers=1, heads=2, ff=64, dropout=0.0
)


def test_film_classifier_reads_the_lens_and_track_scale_free():
    from cinecam.eval.classifier import FILM_CLASSES, film_input, scale_free_features

    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        model = MovementClassifier(FILM_TINY).eval()
    assert model.classes == FILM_CLASSES and len(FILM_CLASSES) == 22
    data = generate_sequences(12, seed=6, frames=60, grammar="film")
    f = features(model, data.local, lens=data.lens, track=data.track)
    assert f.shape == (12, 32)
    # scale-free: the camera and the walk three times bigger give the same features
    big_local, big_track = data.local.copy(), data.track.copy()
    big_local[..., :3] *= 3.0
    big_track[..., :3] *= 3.0
    np.testing.assert_allclose(
        features(model, big_local, lens=data.lens, track=big_track), f, atol=1e-4
    )
    # the lens and the track reach the network
    zoomed = data.lens.copy()
    zoomed[:, :, 0] *= np.linspace(1.0, 0.5, 60)[None]
    assert not np.allclose(features(model, data.local, lens=zoomed, track=data.track), f)
    walked = data.track.copy()
    walked[:, :, 2] += np.linspace(0.0, 1.0, 60)[None]
    assert not np.allclose(features(model, data.local, lens=data.lens, track=walked), f)
    x = torch.from_numpy(film_input(data.local, data.lens, data.track))
    assert scale_free_features(x).shape == (12, 60, 19)
    # the paper classifier's input is unchanged: 11 features of the 5 numbers
    assert scale_free_features(x[..., :5]).shape == (12, 60, 11)


def test_film_classifier_trains_saves_and_loads(tmp_path):
    data = generate_sequences(64, seed=7, frames=60, grammar="film")
    model, acc = train_classifier(data, FILM_TINY, seed=0, epochs=1, batch_size=16)
    assert 0.0 <= acc <= 1.0
    path = tmp_path / "film.safetensors"
    save_classifier(model, path, {"test_accuracy": acc})
    back = load_classifier(path)
    assert back.config.in_dim == 11 and back.classes == model.classes
    np.testing.assert_array_equal(
        predict(back, data.local, lens=data.lens, track=data.track).shape, (64,)
    )
    with pytest.raises(InputError, match="in_dim"):
        MovementClassifier(ClassifierConfig(in_dim=7))


def test_shipped_film_classifier_on_fresh_film_data():
    from cinecam.eval.classifier import FILM_CLASSES, FILM_CLASSIFIER_PATH

    model = load_classifier(FILM_CLASSIFIER_PATH)
    assert model.classes == FILM_CLASSES and model.config.in_dim == 11
    assert model.info["grammar"] == "film" and "training_command" in model.info
    assert model.info["test_accuracy"] >= 0.94
    assert FILM_CLASSIFIER_PATH.stat().st_size < 10 * 2**20
    data = generate_sequences(600, seed=987_654, frames=60, grammar="film")
    pred = predict(model, data.local, lens=data.lens, track=data.track)
    acc = float(np.mean(pred == labels_from_meta(data.meta, model.classes)))
    assert acc >= 0.93  # 94.8% when it was trained
