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


def tiny_recipe(path, steps: int, dataset, **train) -> str:
    """A one-stage recipe of the tiny config for ``steps`` steps on ``dataset``
    (the conftest's: 300 sequences, seed 0); ``train`` adds stage settings."""
    lines = [f"    {k}: {v}" for k, v in train.items()]
    path.write_text(
        "name: tiny-model\nconfig: tiny\ndata: {sequences: 300, seed: 0}\nstages:\n"
        f"  - name: only\n    steps: {steps}\n" + "\n".join(lines) + "\n"
    )
    return str(path)


@pytest.mark.slow
def test_sigkill_then_resume(tmp_path, tiny_dataset):
    """A real `cinecam train` process killed with SIGKILL resumes from its last checkpoint."""
    out = tmp_path / "run"
    recipe = tiny_recipe(tmp_path / "r.yaml", 400, tiny_dataset, checkpoint_every_s=0.5)
    cmd = [sys.executable, "-m", "cinecam.cli", "train", "--recipe", recipe]
    cmd += ["--data", str(tiny_dataset), "--out", str(out), "--quiet", "--threads", "1"]
    env = dict(os.environ, CINECAM_CACHE=str(tmp_path / "cache"))
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    run = out / "only"
    ckpt = run / "checkpoint.safetensors"
    deadline = time.time() + 120
    while time.time() < deadline and not (ckpt.exists() and len(losses_or_empty(run)) >= 3):
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    from cinecam.model.checkpoint import load_checkpoint

    step_killed = load_checkpoint(ckpt).step
    assert 0 < step_killed < 400
    resumed = subprocess.run(cmd + ["--resume"], env=env, capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert load_checkpoint(ckpt).step == 400
    assert (out / "tiny-model.safetensors").is_file() and (out / "tiny-model.json").is_file()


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


@pytest.mark.slow
def test_torchrun_two_processes(tmp_path, tiny_dataset):
    out = tmp_path / "ddp"
    recipe = tiny_recipe(tmp_path / "r.yaml", 6, tiny_dataset)
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2", "--standalone"]
    cmd += ["-m", "cinecam.cli", "train", "--recipe", recipe, "--data", str(tiny_dataset)]
    cmd += ["--out", str(out), "--quiet", "--threads", "1"]
    env = dict(os.environ, CINECAM_CACHE=str(tmp_path / "cache"))
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    # on failure show the workers' own first lines too: the tail is only torchrun's summary
    assert res.returncode == 0, res.stderr[:3000] + "\n...\n" + res.stderr[-1500:]
    from cinecam.model.checkpoint import load_checkpoint

    ck = load_checkpoint(out / "only" / "checkpoint.safetensors")
    assert ck.step == 6 and ck.info["world_size"] == 2
    assert torch.isfinite(next(iter(ck.model.values()))).all()
    assert load_checkpoint(out / "tiny-model.safetensors").step == 6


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


def test_average_checkpoints_refuses_members_of_another_network_data_or_text_front_end(
    tmp_path, tiny_run, tiny_dataset, embedding_cache
):
    """The weights of two stages from one run average; a member of another network, of other
    data's text statistics or of another text front end is refused in one line."""
    import dataclasses

    from cinecam.model.checkpoint import average_checkpoints, load_checkpoint, save_checkpoint

    cfg = get_config("tiny").replace_train(steps=2, lr=5e-3)
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    runs = []
    for seed in (1, 2):
        run = tmp_path / f"run-{seed}"
        Trainer(
            cfg.replace_train(seed=seed), data, run, init_from=tiny_run / "checkpoint.safetensors"
        ).run()
        runs.append(run / "checkpoint.safetensors")
    a, b = runs
    wa, wb = load_checkpoint(a).ema, load_checkpoint(b).ema
    assert any(not torch.equal(wa[k], wb[k]) for k in wa)  # the two stages differ
    soup = average_checkpoints([a, b], [1, 3]).model
    for k in wa:
        expected = (0.25 * wa[k].double() + 0.75 * wb[k].double()).to(wa[k].dtype)
        torch.testing.assert_close(soup[k], expected)
    wide_cfg = dataclasses.replace(cfg, denoiser=dataclasses.replace(cfg.denoiser, width=48))
    wide = tmp_path / "run-wide"
    Trainer(wide_cfg.replace_train(steps=1), data, wide).run()
    with pytest.raises(InputError, match="denoiser config differs"):
        average_checkpoints([a, wide / "checkpoint.safetensors"])
    with pytest.raises(InputError, match="at least two"):
        average_checkpoints([a])
    with pytest.raises(InputError, match="weight"):
        average_checkpoints([a, b], [1, 0])
    # text statistics of the same data embedded on another CPU (float32 rounding) are one
    # model's; statistics of other data are refused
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


def test_end_weight_needs_the_hold_channel_in_the_trainer(tmp_path, tiny_dataset, embedding_cache):
    cfg = get_config("tiny").replace_train(steps=2, end_weight=8.0)
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    with pytest.raises(InputError, match="end_weight needs the hold channel"):
        Trainer(cfg, data, tmp_path / "no-hold")
    assert get_config("tiny").train.end_weight == 0.0
