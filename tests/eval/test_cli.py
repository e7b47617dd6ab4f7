"""``cinecam evaluate`` and ``cinecam eval train-classifier`` from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from cinecam.cli import main
from cinecam.data.synthetic.generator import generate_sequences
from cinecam.data.trajectory import Trajectory
from cinecam.eval.classifier import ClassifierConfig, MovementClassifier, save_classifier


@pytest.fixture(scope="module")
def data():
    return generate_sequences(40, seed=31, frames=60)


@pytest.fixture(scope="module")
def tiny_classifier(tmp_path_factory):
    path = tmp_path_factory.mktemp("cls") / "tiny.safetensors"
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        model = MovementClassifier(ClassifierConfig(width=32, layers=1, heads=2, ff=64))
    save_classifier(model, path, {"test_accuracy": 0.5})
    return path


def _one_line_error(capsys, code, *needles):
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    for needle in needles:
        assert needle in err, err


def test_evaluate_a_plain_npz_with_labels(tmp_path, data, tiny_classifier, capsys):
    npz = tmp_path / "set.npz"
    np.savez(npz, local=data.local)
    labels = tmp_path / "labels.jsonl"
    labels.write_text("".join(json.dumps(m) + "\n" for m in data.meta))
    code = main(
        [
            "evaluate",
            "--trajectories",
            str(npz),
            "--labels",
            str(labels),
            "--out",
            str(tmp_path / "report.md"),
            "--out",
            str(tmp_path / "report.json"),
            "--classifier",
            str(tiny_classifier),
            "--reference-size",
            "40",
            "--replications",
            "2",
        ]
    )
    assert code == 0, capsys.readouterr().err
    md = (tmp_path / "report.md").read_text()
    assert "FID" in md and "R Prec" in md and "Attribute accuracy" in md
    doc = json.loads((tmp_path / "report.json").read_text())
    row = doc["results"][0]["rows"]["generated"]
    assert row["attributes"]["angle"]["mean"] == pytest.approx(100.0)
    assert {"fid", "r_precision", "diversity", "jerk"} <= set(row["metrics"])


def test_evaluate_a_folder_of_cinecam_files(tmp_path, data, tiny_classifier, capsys):
    folder = tmp_path / "trajs"
    folder.mkdir()
    for i in range(6):
        Trajectory(data.local[i], extra={"labels": data.meta[i]}).save(folder / f"t{i}.json")
    out = tmp_path / "r.json"
    code = main(
        [
            "evaluate",
            "--trajectories",
            str(folder),
            "--out",
            str(out),
            "--classifier",
            str(tiny_classifier),
            "--reference-size",
            "0",
        ]
    )
    assert code == 0, capsys.readouterr().err
    row = json.loads(out.read_text())["results"][0]["rows"]["generated"]
    assert "r_precision" in row["metrics"] and "fid" not in row["metrics"]


def test_mixed_lengths_are_rejected(tmp_path, data, tiny_classifier, capsys):
    folder = tmp_path / "mixed"
    folder.mkdir()
    Trajectory(data.local[0]).save(folder / "a.json")
    Trajectory(data.local[1, :30]).save(folder / "b.json")
    code = main(
        [
            "evaluate",
            "--trajectories",
            str(folder),
            "--out",
            str(tmp_path / "r.md"),
            "--classifier",
            str(tiny_classifier),
        ]
    )
    _one_line_error(capsys, code, "mixed lengths", "a.json has 60 frames", "b.json has 30")


def test_nan_frames_are_rejected(tmp_path, data, tiny_classifier, capsys):
    bad = data.local[:4].copy()
    bad[2, 9, 1] = np.nan
    npz = tmp_path / "nan.npz"
    np.savez(npz, local=bad)
    code = main(
        [
            "evaluate",
            "--trajectories",
            str(npz),
            "--out",
            str(tmp_path / "r.md"),
            "--classifier",
            str(tiny_classifier),
        ]
    )
    _one_line_error(capsys, code, "trajectory 2 frame 9", "not finite")


def test_unknown_protocol_is_rejected(tmp_path, capsys):
    code = main(
        [
            "evaluate",
            "--checkpoint",
            str(tmp_path),
            "--protocol",
            "script_to_camera,nope",
            "--out",
            str(tmp_path / "r.md"),
        ]
    )
    _one_line_error(capsys, code, "unknown protocol 'nope'")


def test_bad_label_file_and_report_suffix_are_rejected(tmp_path, data, tiny_classifier, capsys):
    npz = tmp_path / "set.npz"
    np.savez(npz, local=data.local[:3])
    labels = tmp_path / "labels.jsonl"
    labels.write_text('{"angle": "high"}\nnot json\n{}\n')
    code = main(
        [
            "evaluate",
            "--trajectories",
            str(npz),
            "--labels",
            str(labels),
            "--out",
            str(tmp_path / "r.md"),
            "--classifier",
            str(tiny_classifier),
        ]
    )
    _one_line_error(capsys, code, "labels.jsonl line 2: not valid JSON")
    code = main(["evaluate", "--trajectories", str(npz), "--out", str(tmp_path / "r.txt")])
    _one_line_error(capsys, code, ".md or .json")


def test_train_classifier_command(tmp_path, capsys):
    out = tmp_path / "cls.safetensors"
    code = main(
        [
            "eval",
            "train-classifier",
            "--synthetic",
            "30",
            "--epochs",
            "1",
            "--batch-size",
            "16",
            "--out",
            str(out),
        ]
    )
    assert code == 0, capsys.readouterr().err
    assert "epoch 1/1" in capsys.readouterr().out
    meta = json.loads(out.with_suffix(".json").read_text())
    assert 0.0 <= meta["info"]["test_accuracy"] <= 1.0
    assert meta["info"]["training_command"].startswith("cinecam ")
    code = main(["eval", "train-classifier", "--synthetic", "30", "--out", str(tmp_path / "x.pt")])
    _one_line_error(capsys, code, ".safetensors")


def test_a_model_report_records_its_sampling_settings(tmp_path, tiny_run, tiny_classifier):
    from cinecam.pipeline import DEFAULT_STEPS

    argv = ["evaluate", "--checkpoint", str(tiny_run), "--quick", "--reference-size", "16"]
    argv += ["--protocol", "script_to_camera", "--replications", "1"]
    argv += ["--classifier", str(tiny_classifier)]
    for steps, out in ((["--steps", "3"], "a"), ([], "b")):
        js, md = tmp_path / f"{out}.json", tmp_path / f"{out}.md"
        assert main([*argv, *steps, "--out", str(js), "--out", str(md)]) == 0
        sampling = json.loads(js.read_text())["results"][0]["sampling"]
        assert sampling["steps"] == (3 if steps else DEFAULT_STEPS)
        assert sampling["sampler"] == "dpmpp" and sampling["keyframe_mode"] == "condition"
        assert sampling["seam_filter"] > 0 and sampling["guidance"] > 0
        assert f"steps={sampling['steps']}" in md.read_text()
