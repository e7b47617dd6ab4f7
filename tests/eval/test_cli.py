"""``cinecam evaluate`` from the command line: models, trajectory sets, the classifier, settings."""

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


def _settings(tmp_path, text: str, name: str = "settings.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _one_line_error(capsys, code, *needles):
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    for needle in needles:
        assert needle in err, err


def test_a_report_that_cannot_be_written_leaves_no_other(
    tmp_path, data, tiny_classifier, capsys, monkeypatch
):
    """Two --out reports are written all-or-nothing: a full disk at the second leaves neither."""
    import errno

    import cinecam.eval.report as report

    real = report.atomic_write_text

    def full_for_json(path, text, *args, **kwargs):
        if str(path).endswith(".json"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, text, *args, **kwargs)

    monkeypatch.setattr(report, "atomic_write_text", full_for_json)
    npz = tmp_path / "set.npz"
    np.savez(npz, local=data.local)
    out = tmp_path / "out"
    out.mkdir()
    argv = ["evaluate", "--trajectories", str(npz), "--out", str(out / "r.md"), "--out",
            str(out / "r.json"), "--classifier", str(tiny_classifier), "--settings",
            str(_settings(tmp_path, "reference_size: 40\n")), "--replications", "1"]  # fmt: skip
    _one_line_error(capsys, main(argv), "No space left on device")
    assert sorted(p.name for p in out.iterdir()) == []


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
            "--settings",
            str(_settings(tmp_path, "reference_size: 40\n")),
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
            "--settings",
            str(_settings(tmp_path, "reference_size: 0\n")),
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
    argv = ["evaluate", "script_to_camera,nope", "--model", str(tmp_path)]
    code = main([*argv, "--out", str(tmp_path / "r.md")])
    _one_line_error(capsys, code, "unknown protocol 'nope'")
    code = main(["evaluate", "seams", "--trajectories", str(tmp_path), "--out", "r.md"])
    _one_line_error(capsys, code, "protocols apply to --model only")


@pytest.mark.parametrize(
    "text, needle",
    [
        ("sizes: {n_fid: 0}\n", "sizes.n_fid must be a positive integer"),
        ("sizes: {n_fidd: 10}\n", "unknown size 'n_fidd'"),
        ("sampling: {stepz: 3}\n", "sampling: unknown sampling setting 'stepz' (did you mean"),
        ("sampling: {sampler: euler}\n", "sampling: sampler 'euler' is unknown"),
        ("sampling: {guidance_interval: [0.1]}\n", "sampling: guidance interval"),
        ("sampling: {seam_filter: -2}\n", "sampling: seam filter must be"),
        ("sampling: {steps: 0}\n", "sampling: steps must be an integer >= 1"),
        ("sampling: [steps]\n", "sampling: expected a mapping"),
        ("reference_size: 2\n", "reference_size must be 0 or >= 4"),
        ("classifier: {epochs: 0}\n", "classifier.epochs must be >= 1"),
        ("protocol: all\n", "unknown section 'protocol'"),
        ("sizes: [1, 2\n", "not valid JSON/YAML"),
    ],
)
def test_bad_settings_files_are_one_line_errors(tmp_path, capsys, text, needle):
    path = _settings(tmp_path, text)
    code = main(["evaluate", "--model", str(tmp_path), "--settings", str(path), "--out", "r.md"])
    _one_line_error(capsys, code, "settings.yaml", needle)


def test_settings_set_the_sizes_on_top_of_quick(tmp_path):
    from cinecam.eval.protocols import QUICK_SIZES, ProtocolSizes
    from cinecam.eval.settings import load_settings

    s = load_settings(_settings(tmp_path, "sizes: {n_fid: 7}\nsampling: {steps: 3}\n"))
    assert s.protocol_sizes(quick=True).n_fid == 7
    assert s.protocol_sizes(quick=True).n_checks == QUICK_SIZES.n_checks
    assert s.protocol_sizes().n_mm_samples == ProtocolSizes().n_mm_samples
    assert dict(s.sampling) == {"steps": 3}  # the fields it sets, over the model card's
    j = load_settings(_settings(tmp_path, '{"sizes": {"n_fid": 9}}', "s.json"))
    assert j.protocol_sizes().n_fid == 9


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


def test_train_classifier(tmp_path, capsys):
    out = tmp_path / "cls.safetensors"
    settings = _settings(tmp_path, "classifier: {synthetic: 30, epochs: 1, batch_size: 16}\n")
    argv = ["evaluate", "--train-classifier", "--settings", str(settings)]
    code = main([*argv, "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    assert "epoch 1/1" in capsys.readouterr().out
    meta = json.loads(out.with_suffix(".json").read_text())
    assert 0.0 <= meta["info"]["test_accuracy"] <= 1.0
    assert meta["info"]["n_sequences"] == 30 and meta["info"]["epochs"] == 1
    assert meta["info"]["training_command"].startswith("cinecam evaluate --train-classifier ")
    code = main([*argv, "--out", str(tmp_path / "x.pt")])
    _one_line_error(capsys, code, ".safetensors")
    code = main([*argv, "script_to_camera", "--out", str(tmp_path / "y.safetensors")])
    _one_line_error(capsys, code, "protocols apply to --model only")


def test_train_the_film_classifier(tmp_path, capsys):
    out = tmp_path / "film.safetensors"
    text = "classifier: {grammar: film, synthetic: 30, epochs: 1, batch_size: 16}\n"
    settings = _settings(tmp_path, text)
    argv = ["evaluate", "--train-classifier", "--settings", str(settings)]
    assert main([*argv, "--out", str(out)]) == 0, capsys.readouterr().err
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["config"]["in_dim"] == 11 and len(meta["classes"]) == 22
    assert meta["info"]["grammar"] == "film" and meta["classes"][3] == "truck"
    paper = tmp_path / "paper60"
    assert (
        main(
            [
                "data",
                "generate",
                "--sequences",
                "20",
                "--grammar",
                "paper",
                "--frames",
                "60",
                "--out",
                str(paper),
                "--no-progress",
            ]
        )
        == 0
    )
    capsys.readouterr()
    code = main([*argv, "--data", str(paper), "--out", str(tmp_path / "x.safetensors")])
    _one_line_error(capsys, code, "paper-grammar set; classifier.grammar is film")
    bad = _settings(tmp_path, "classifier: {grammar: western}\n", "bad.yaml")
    code = main(["evaluate", "--train-classifier", "--settings", str(bad), "--out", str(out)])
    _one_line_error(capsys, code, "classifier.grammar must be 'paper' or 'film'")


def test_the_moves_protocol_runs_on_a_model(tmp_path, tiny_run, capsys):
    film = tmp_path / "film60"
    assert (
        main(
            [
                "data",
                "generate",
                "--sequences",
                "60",
                "--grammar",
                "film",
                "--frames",
                "60",
                "--seed",
                "3",
                "--out",
                str(film),
                "--no-progress",
            ]
        )
        == 0
    )
    settings = _settings(tmp_path, "sizes: {n_moves: 12}\nsampling: {steps: 2}\n")
    out = tmp_path / "moves.json"
    argv = ["evaluate", "moves", "--model", str(tiny_run), "--data", str(film)]
    argv += ["--replications", "1", "--settings", str(settings), "--out", str(out)]
    assert main([*argv, "--out", str(tmp_path / "moves.md")]) == 0, capsys.readouterr().err
    (res,) = json.loads(out.read_text())["results"]
    assert res["protocol"] == "moves"
    assert res["rows"]["real"]["attributes"]["all moves"]["mean"] == 100.0
    gen = res["rows"]["generated"]["attributes"]["all moves"]
    assert gen["count"] == 12 and 0.0 <= gen["mean"] <= 100.0
    assert "Pass % per move" in (tmp_path / "moves.md").read_text()
    # a paper-grammar reference is refused in one line
    code = main(
        [
            "evaluate",
            "moves",
            "--model",
            str(tiny_run),
            "--quick",
            "--settings",
            str(_settings(tmp_path, "reference_size: 8\n", "r.yaml")),
            "--out",
            str(tmp_path / "r.md"),
        ]
    )
    _one_line_error(capsys, code, "film-grammar reference set")


def test_a_model_report_records_its_sampling_settings(tmp_path, tiny_run, tiny_classifier):
    from cinecam.pipeline import DEFAULT_STEPS

    argv = ["evaluate", "script_to_camera", "--model", str(tiny_run), "--quick"]
    argv += ["--replications", "1", "--classifier", str(tiny_classifier)]
    for text, out in (("sampling: {steps: 3}\n", "a"), ("", "b")):
        settings = _settings(tmp_path, "reference_size: 16\n" + text, f"{out}.yaml")
        js, md = tmp_path / f"{out}.json", tmp_path / f"{out}.md"
        assert main([*argv, "--settings", str(settings), "--out", str(js), "--out", str(md)]) == 0
        sampling = json.loads(js.read_text())["results"][0]["sampling"]
        assert sampling["steps"] == (3 if text else DEFAULT_STEPS)
        assert sampling["sampler"] == "dpmpp" and sampling["keyframe_mode"] == "condition"
        assert sampling["seam_filter"] > 0 and sampling["guidance"] > 0
        assert f"steps={sampling['steps']}" in md.read_text()


def test_the_generator_lays_the_overrides_over_the_model_card(tiny_run):
    from cinecam.eval.generator import pipeline_generate_fn
    from cinecam.pipeline import CameraPipeline, SamplingConfig

    pipe = CameraPipeline.from_pretrained(tiny_run)
    card = pipeline_generate_fn(str(tiny_run))
    assert card.sampling == pipe.resolve_sampling()  # the card's, windows set for the model
    assert card.sampling.keyframe_projection > 0 and card.sampling.seam_filter > 0
    assert card.name == "cinecam (condition)"
    raw = pipeline_generate_fn(str(tiny_run), {"snap_keyframes": False, "steps": 3})
    assert raw.sampling == card.sampling.replace(
        snap_keyframes=False, keyframe_projection=0, steps=3
    )
    assert raw.name == "cinecam (condition), raw keyframes"
    kept = pipeline_generate_fn(str(tiny_run), {"snap_keyframes": False, "keyframe_projection": 4})
    assert kept.sampling.keyframe_projection == 4
    assert kept.name == "cinecam (condition), raw keyframes, projected over 4 frames"
    off = pipeline_generate_fn(str(tiny_run), {"keyframe_mode": "inpaint", "seam_filter": 0})
    assert off.sampling.seam_filter == 0 and off.name == "cinecam (inpaint), no seam filter"
    assert isinstance(off.sampling, SamplingConfig)


def test_the_check_protocols_run_on_a_model(tmp_path, tiny_run, tiny_classifier):
    settings = _settings(
        tmp_path,
        "reference_size: 16\nsizes: {n_checks: 6, n_prompt_samples: 1}\nsampling: {steps: 2}\n",
    )
    out = tmp_path / "checks.json"
    argv = ["evaluate", "keyframe_jerk", "seams", "velocity", "prompts", "--model", str(tiny_run)]
    argv += ["--quick", "--replications", "1", "--classifier", str(tiny_classifier)]
    assert main([*argv, "--settings", str(settings), "--out", str(out)]) == 0
    results = json.loads(out.read_text())["results"]
    assert [r["protocol"] for r in results] == ["keyframe_jerk", "seams", "velocity", "prompts"]
    seams = results[1]["rows"]["generated"]["metrics"]
    assert seams["seam_jerk"]["mean"] > 0 and seams["inside_jerk"]["mean"] > 0


@pytest.mark.parametrize(
    "text, needle",
    [
        (
            "sampling: {steps: 5000}\n",
            "settings.yaml: sampling: steps must be an integer in [1, 1000]",
        ),
        ("sampling: {keyframe_projection: 60}\n", "settings.yaml: sampling: keyframe projection"),
        ("sampling: {keyframe_projection: -1}\n", "settings.yaml: sampling: keyframe projection"),
    ],
)
def test_a_model_run_refuses_bad_sampling_settings(tmp_path, tiny_run, capsys, text, needle):
    settings = _settings(tmp_path, "reference_size: 8\n" + text)
    argv = ["evaluate", "near_style_keyframes", "--model", str(tiny_run), "--quick"]
    argv += ["--replications", "1", "--settings", str(settings), "--out", str(tmp_path / "r.md")]
    _one_line_error(capsys, main(argv), needle)


def test_the_committed_settings_files_load():
    from pathlib import Path

    from cinecam.eval.settings import load_settings

    folder = Path(__file__).resolve().parents[2] / "benchmarks" / "eval_settings"
    files = sorted(folder.glob("*.yaml"))
    assert len(files) >= 4
    for path in files:
        assert path.name in (folder.parent.parent / "scripts" / "evaluate_shipped.sh").read_text()
        load_settings(path)
