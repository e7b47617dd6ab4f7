import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch

from cinecam.errors import InputError
from cinecam.model.config import get_config
from cinecam.train.loop import Trainer, prepare_data


def losses(run):
    return [json.loads(line) for line in (run / "loss.jsonl").read_text().splitlines()]


def test_loss_falls(tiny_run):
    rows = losses(tiny_run)
    assert rows[-1]["step"] == 60
    assert rows[-1]["loss"] < 0.8 * rows[0]["loss"]


def test_resume_continues_the_same_curve(tmp_path, tiny_dataset, embedding_cache):
    cfg = get_config("tiny").replace_train(steps=20, log_every=1)
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    full = tmp_path / "full"
    Trainer(cfg, data, full).run()
    part = tmp_path / "part"
    Trainer(cfg, data, part).run(max_steps=8)
    with pytest.raises(InputError, match="--resume"):
        Trainer(cfg, data, part)
    Trainer(cfg, data, part, resume=True).run()
    a = [r["loss"] for r in losses(full)]
    b = [r["loss"] for r in losses(part)]
    assert len(a) == len(b) == 20
    np.testing.assert_allclose(a, b, rtol=1e-5)


def test_sigkill_then_resume(tmp_path, tiny_dataset):
    """A real `cinecam train` process killed with SIGKILL resumes from its last checkpoint."""
    run = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "cinecam.cli",
        "train",
        "--config",
        "tiny",
        "--data",
        str(tiny_dataset),
        "--out",
        str(run),
        "--steps",
        "400",
        "--checkpoint-every",
        "0.5",
        "--quiet",
        "--threads",
        "1",
    ]
    env = dict(os.environ, CINECAM_CACHE=str(tmp_path / "cache"))
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ckpt = run / "checkpoint.safetensors"
    deadline = time.time() + 120
    while time.time() < deadline and not (ckpt.exists() and len(losses_or_empty(run)) >= 3):
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    from cinecam.model.checkpoint import load_checkpoint

    step_killed = load_checkpoint(ckpt).step
    assert 0 < step_killed < 400
    resumed = subprocess.run(
        cmd + ["--resume", "--max-steps", "20"], env=env, capture_output=True, text=True
    )
    assert resumed.returncode == 0, resumed.stderr
    assert load_checkpoint(ckpt).step == step_killed + 20


def losses_or_empty(run):
    try:
        return losses(run)
    except (FileNotFoundError, json.JSONDecodeError):
        return []


def test_sample_dump_and_checkpoint_contents(tiny_run):
    from cinecam.model.checkpoint import load_checkpoint

    ck = load_checkpoint(tiny_run / "checkpoint.safetensors")
    assert ck.step == 60 and ck.ema is not None and ck.optimizer is not None
    assert ck.text_encoder_id.startswith("minilm")
    assert ck.info["train_seconds"] > 0


def test_torchrun_two_processes(tmp_path, tiny_dataset):
    run = tmp_path / "ddp"
    cmd = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        "--nproc_per_node",
        "2",
        "--standalone",
        "-m",
        "cinecam.cli",
        "train",
        "--config",
        "tiny",
        "--data",
        str(tiny_dataset),
        "--out",
        str(run),
        "--steps",
        "6",
        "--quiet",
        "--threads",
        "1",
    ]
    env = dict(os.environ, CINECAM_CACHE=str(tmp_path / "cache"))
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    # on failure show the workers' own first lines too: the tail is only torchrun's summary
    assert res.returncode == 0, res.stderr[:3000] + "\n...\n" + res.stderr[-1500:]
    from cinecam.model.checkpoint import load_checkpoint

    ck = load_checkpoint(run / "checkpoint.safetensors")
    assert ck.step == 6 and ck.info["world_size"] == 2
    assert torch.isfinite(next(iter(ck.model.values()))).all()


def test_init_from_fine_tunes_from_another_runs_weights(
    tmp_path, tiny_run, tiny_dataset, embedding_cache
):
    """``init_from`` starts a new run (step 0, new optimiser) from a checkpoint's EMA weights."""
    import dataclasses

    from cinecam.model.checkpoint import load_checkpoint

    cfg = get_config("tiny").replace_train(steps=3, log_every=1)
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    src = tiny_run / "checkpoint.safetensors"
    tr = Trainer(cfg, data, tmp_path / "ft", init_from=src)
    assert tr.step == 0
    ema = load_checkpoint(src).ema
    for k, v in tr.model.state_dict().items():
        assert torch.equal(v, ema[k].to(v.dtype)), k
    tr.run()
    ck = load_checkpoint(tmp_path / "ft" / "checkpoint.safetensors")
    assert ck.step == 3 and ck.info["init_from"]["path"] == str(src)
    # the first fine-tuning losses start where the source run ended, not from scratch
    first = losses(tmp_path / "ft")[0]["loss"]
    assert first < losses(tiny_run)[0]["loss"]
    # a checkpoint of another shape is refused in one line
    wide = dataclasses.replace(cfg, denoiser=dataclasses.replace(cfg.denoiser, width=48))
    with pytest.raises(InputError, match="another model shape"):
        Trainer(wide, data, tmp_path / "ft2", init_from=src)


def test_ship_model_card_follows_every_fine_tuning_stage(
    tmp_path, tiny_run, tiny_dataset, embedding_cache
):
    """scripts/ship_model.py walks a run's ``init_from`` chain: stage 1 -> 2 -> 3 in the card."""
    import dataclasses
    import importlib.util
    from pathlib import Path

    from cinecam.data.dataset import load_dataset
    from cinecam.pipeline import CameraPipeline

    spec = importlib.util.spec_from_file_location(
        "ship_model", Path(__file__).resolve().parents[2] / "scripts" / "ship_model.py"
    )
    ship = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ship)
    cfg = get_config("tiny").replace_train(steps=2)
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    Trainer(cfg, data, tmp_path / "s2", init_from=tiny_run / "checkpoint.safetensors").run()
    cfg3 = dataclasses.replace(
        cfg.replace_train(steps=3, smooth_strides=(1, 4), lr=5e-4), text_clauses="transitions"
    )
    s2 = tmp_path / "s2" / "checkpoint.safetensors"
    Trainer(cfg3, data, tmp_path / "s3", init_from=s2).run()
    ship.main([str(tmp_path / "s3"), "tiny-shipped", "--out-dir", str(tmp_path / "assets")])
    card = json.loads((tmp_path / "assets" / "tiny-shipped.json").read_text())
    assert [st["steps"] for st in card["stages"]] == [60, 2, 3] and card["steps"] == 65
    assert card["stages"][0]["run"] == str(tiny_run / "checkpoint.safetensors")
    assert card["stages"][2]["smooth_strides"] == [1, 4] and card["stages"][2]["lr"] == 5e-4
    assert [st["text_clauses"] for st in card["stages"]] == ["sentences"] * 2 + ["transitions"]
    assert card["train_seconds"] == pytest.approx(
        sum(st["train_seconds"] for st in card["stages"]), abs=0.05
    )
    pipe = CameraPipeline.from_pretrained(tmp_path / "assets" / "tiny-shipped.safetensors")
    assert pipe.info["steps"] == 65 and pipe.frames == 60
    # a stage fine-tuned from the shipped file itself (STAGE=more300): the shipped card's stages,
    # then the new one, with its oversampling rules; --machine names CPUs that differed between
    # stages
    shipped = tmp_path / "assets" / "tiny-shipped.safetensors"
    movement = load_dataset(tiny_dataset).meta[0]["movement"]
    cfg4 = cfg3.replace_train(
        steps=4,
        oversample=(("movement", movement, 2.0),),
        path_weight=2.0,
        path_only=("movement", movement),
    )
    data4 = prepare_data(tiny_dataset, cfg4, cache=embedding_cache)
    Trainer(cfg4, data4, tmp_path / "s4", init_from=shipped).run()
    ship.main(
        [str(tmp_path / "s4"), "tiny-shipped", "--out-dir", str(tmp_path / "assets")]
        + ["--machine", "CPU A (stages 1-3), CPU B (stage 4)"]
    )
    card4 = json.loads((tmp_path / "assets" / "tiny-shipped.json").read_text())
    assert [st["steps"] for st in card4["stages"]] == [60, 2, 3, 4] and card4["steps"] == 69
    assert card4["stages"][:3] == card["stages"]
    assert card4["stages"][3]["run"] == str(tmp_path / "s4" / "checkpoint.safetensors")
    assert card4["stages"][3]["oversample"] == [["movement", movement, 2.0]]
    assert all("oversample" not in st for st in card4["stages"][:3])
    assert card4["stages"][3]["path_weight"] == 2.0
    assert all("path_weight" not in st for st in card4["stages"][:3])
    assert card4["stages"][3]["path_only"] == f"movement={movement}"
    assert card4["machine"] == "CPU A (stages 1-3), CPU B (stage 4)"


def test_ship_model_defaults_change_the_card_not_the_weights(tmp_path, tiny_run):
    """``ship_model.py --defaults`` rewrites a shipped model's guidance interval in both cards;
    the pipeline then samples with it, and the weights are unchanged."""
    import importlib.util
    from pathlib import Path

    from safetensors.torch import load_file

    from cinecam.pipeline import CameraPipeline

    spec = importlib.util.spec_from_file_location(
        "ship_model", Path(__file__).resolve().parents[2] / "scripts" / "ship_model.py"
    )
    ship = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ship)
    assets = tmp_path / "assets"
    ship.main([str(tiny_run), "tiny", "--out-dir", str(assets), "--guidance", "1.5"])
    weights = assets / "tiny.safetensors"
    before = load_file(weights)
    assert CameraPipeline.from_pretrained(weights).default_guidance_interval == (0.0, 1.0)
    argv = ["tiny", "--defaults", "--guidance-interval", "0.1,0.9", "--out-dir", str(assets)]
    ship.main([*argv, "--why", "a benchmark"])
    card = json.loads((assets / "tiny.json").read_text())
    assert card["default_guidance_interval"] == [0.1, 0.9] and card["default_guidance"] == 1.5
    assert card["defaults_chosen_by"] == "a benchmark"
    pipe = CameraPipeline.from_pretrained(weights)
    assert pipe.default_guidance_interval == (0.1, 0.9) and pipe.default_guidance == 1.5
    assert pipe.default_guidance_start == (0.0, 1.0)
    ship.main(["tiny", "--defaults", "--guidance-start", "0.05,1", "--out-dir", str(assets)])
    card = json.loads((assets / "tiny.json").read_text())
    assert card["default_guidance_start"] == [0.05, 1.0]
    assert card["default_guidance_interval"] == [0.1, 0.9]  # the other defaults are kept
    assert CameraPipeline.from_pretrained(weights).default_guidance_start == (0.05, 1.0)
    after = load_file(weights)
    assert before.keys() == after.keys()
    assert all(torch.equal(before[k], after[k]) for k in before)
    with pytest.raises(SystemExit, match="no shipped model"):
        ship.main(["missing", "--defaults", "--guidance-interval", "0,1", "--out-dir", str(assets)])


def test_ship_model_average_ships_the_mean_of_two_stages_with_their_shared_chain_once(
    tmp_path, tiny_run, tiny_dataset, embedding_cache, capsys
):
    """``ship_model.py NAME --average A B:W``: the weights are the weighted mean of the members'
    (generation) weights, the card lists the stages of both once (the shared first stage is
    counted once in steps and time) and then the average; the pipeline samples with it. A member
    of another network, a single member or a weight of 0 is refused in one line, exit 2, and
    nothing is written."""
    import dataclasses
    import importlib.util
    from pathlib import Path

    from safetensors.torch import load_file

    from cinecam.model.checkpoint import average_checkpoints, load_checkpoint
    from cinecam.pipeline import CameraPipeline

    spec = importlib.util.spec_from_file_location(
        "ship_model", Path(__file__).resolve().parents[2] / "scripts" / "ship_model.py"
    )
    ship = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ship)
    cfg = get_config("tiny").replace_train(steps=2, lr=5e-3)
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    assets = tmp_path / "assets"
    for name, seed in (("a", 1), ("b", 2)):
        run = tmp_path / f"run-{name}"
        Trainer(
            cfg.replace_train(seed=seed), data, run, init_from=tiny_run / "checkpoint.safetensors"
        ).run()
        ship.main([str(run), f"tiny-{name}", "--out-dir", str(assets)])
    a, b = assets / "tiny-a.safetensors", assets / "tiny-b.safetensors"
    ship.main(["tiny-soup", "--average", str(a), f"{b}:3", "--out-dir", str(assets)])
    wa, wb = load_checkpoint(a).model, load_checkpoint(b).model
    soup = load_file(assets / "tiny-soup.safetensors")
    assert any(not torch.equal(wa[k], wb[k]) for k in wa)  # the two stages differ
    for k in wa:
        expected = (0.25 * wa[k].double() + 0.75 * wb[k].double()).to(wa[k].dtype)
        torch.testing.assert_close(soup[f"model.{k}"], expected)
    card = json.loads((assets / "tiny-soup.json").read_text())
    assert [st["steps"] for st in card["stages"]] == [60, 2, 2, 0] and card["steps"] == 64
    assert card["stages"][1]["run"] == str(tmp_path / "run-b" / "checkpoint.safetensors")
    assert card["stages"][2]["run"] == str(tmp_path / "run-a" / "checkpoint.safetensors")
    members = card["stages"][-1]["average"]
    assert [(m["model"], m["weight"], m["steps"]) for m in members] == [
        (str(a), 0.25, 62),
        (str(b), 0.75, 62),
    ]
    assert card["train_seconds"] == pytest.approx(
        sum(st["train_seconds"] for st in card["stages"]), abs=0.05
    )
    assert card["training_command"].endswith(f"--average {a} {b}:3")
    pipe = CameraPipeline.from_pretrained(assets / "tiny-soup.safetensors")
    assert pipe.info["steps"] == 64 and pipe.info["stages"] == card["stages"]
    assert pipe("The camera pushes in.", steps=2)[0].n_frames == pipe.output_frames()
    # refused, one line each, exit 2, no file
    wide_cfg = dataclasses.replace(cfg, denoiser=dataclasses.replace(cfg.denoiser, width=48))
    wide = tmp_path / "run-wide"
    Trainer(wide_cfg.replace_train(steps=1), data, wide).run()
    capsys.readouterr()
    for members in (
        [str(a), str(wide / "checkpoint.safetensors")],
        [str(a)],
        [str(a), f"{b}:0"],
        [str(a), str(tmp_path / "missing.safetensors")],
    ):
        with pytest.raises(SystemExit) as exc:
            ship.main(["tiny-bad", "--average", *members, "--out-dir", str(assets)])
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("ship_model.py: error: "), err
    assert not list(assets.glob("tiny-bad*"))
    with pytest.raises(InputError, match="denoiser config differs"):
        average_checkpoints([a, wide / "checkpoint.safetensors"])
    # text statistics of the same data embedded on another CPU (float32 rounding) are one
    # model's; statistics of other data are refused
    from cinecam.model.checkpoint import save_checkpoint

    for shift, accepted in ((4e-8, True), (1e-3, False)):
        other = load_checkpoint(b)
        other.text_mean = other.text_mean + shift
        moved = save_checkpoint(other, tmp_path / f"moved-{shift}.safetensors")
        if accepted:
            mean = average_checkpoints([a, moved]).model
            for k in wa:
                half = ((wa[k].double() + wb[k].double()) / 2).to(wa[k].dtype)
                torch.testing.assert_close(mean[k], half)
        else:
            with pytest.raises(InputError, match="text statistics differ"):
                average_checkpoints([a, moved])
    # the same network with another text front end (the change cut) reads its tokens otherwise
    cut = dataclasses.replace(cfg.replace_train(steps=1), text_clauses="transitions")
    data_cut = prepare_data(tiny_dataset, cut, cache=embedding_cache)
    Trainer(
        cut, data_cut, tmp_path / "run-cut", init_from=tiny_run / "checkpoint.safetensors"
    ).run()
    with pytest.raises(InputError, match="text_clauses config differs"):
        average_checkpoints([a, tmp_path / "run-cut" / "checkpoint.safetensors"])


def test_end_weight_trains_with_the_hold_channel_and_is_refused_without_it(
    tmp_path, tiny_dataset, embedding_cache, monkeypatch, capsys
):
    """``--end-weight`` reaches the run's config and trains a hold-channel model; without the
    hold channel (which it reads each shot's held end from) it is one line, exit 2, no run."""
    from cinecam.cli import main as cli_main
    from cinecam.model.checkpoint import read_metadata
    from cinecam.model.config import RunConfig

    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    argv = ["train", "--config", "tiny", "--data", str(tiny_dataset), "--steps", "3", "--quiet"]
    bad = tmp_path / "no-hold"
    assert cli_main([*argv, "--out", str(bad), "--end-weight", "8"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--end-weight needs the hold channel" in err[0]
    assert not (bad / "checkpoint.safetensors").exists()
    run = tmp_path / "run"
    assert cli_main([*argv, "--out", str(run), "--end-weight", "8", "--hold-channel"]) == 0
    cfg = RunConfig.from_dict(read_metadata(run / "checkpoint.safetensors")["config"])
    assert cfg.train.end_weight == 8.0 and cfg.denoiser.hold_channel
    assert all(np.isfinite(r["loss"]) for r in losses(run))
    assert get_config("tiny").train.end_weight == 0.0


def test_train_command_records_the_high_noise_share_start_weight_perturbation_and_path_weight(
    tmp_path, tiny_dataset, embedding_cache, monkeypatch
):
    """``--high-noise-share`` / ``--high-noise-from`` / ``--start-weight`` /
    ``--input-perturbation`` / ``--path-weight`` reach the run's config
    (so a resume draws the same timesteps and weighs the same frames) and the run trains;
    without them the config keeps uniform timesteps and frames."""
    from cinecam.cli import main as cli_main
    from cinecam.model.checkpoint import read_metadata
    from cinecam.model.config import RunConfig

    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    run = tmp_path / "run"
    argv = ["train", "--config", "tiny", "--data", str(tiny_dataset), "--out", str(run)]
    flags = ["--steps", "4", "--quiet", "--high-noise-share", "0.5", "--high-noise-from", "0.95"]
    flags += ["--start-weight", "8", "--input-perturbation", "0.1", "--path-weight", "5"]
    assert cli_main([*argv, *flags]) == 0
    cfg = RunConfig.from_dict(read_metadata(run / "checkpoint.safetensors")["config"])
    assert (cfg.train.high_noise_share, cfg.train.high_noise_from) == (0.5, 0.95)
    assert cfg.train.start_weight == 8.0 and cfg.train.input_perturbation == 0.1
    assert cfg.train.path_weight == 5.0
    assert all(np.isfinite(r["loss"]) for r in losses(run))
    assert get_config("tiny").train.high_noise_share == 0.0
    assert get_config("tiny").train.start_weight == 0.0
    assert get_config("tiny").train.input_perturbation == 0.0
    assert get_config("tiny").train.path_weight == 0.0
