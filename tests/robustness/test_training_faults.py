"""Training under faults: SIGKILL at random moments and mid-checkpoint, torn writes, a full disk,
a NaN loss. After each fault the last complete checkpoint must load and resume must continue."""

from __future__ import annotations

import errno
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from cinecam.cli import main as cli_main
from cinecam.errors import InputError
from cinecam.model.checkpoint import load_checkpoint
from cinecam.model.config import get_config
from cinecam.train.loop import CHECKPOINT_NAME, Trainer, prepare_data

DRIVER = Path(__file__).with_name("kill_driver.py")


@pytest.fixture(scope="module")
def tiny_data(robust_dataset, robust_cache):
    from cinecam.text.cache import EmbeddingCache

    return prepare_data(robust_dataset, get_config("tiny"), cache=EmbeddingCache(robust_cache))


def run_cli(argv, capsys) -> tuple[int, list[str]]:
    code = cli_main(argv)
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return code, err


def leftover_temps(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.glob(".*.tmp-*"))


def one_stage_recipe(path: Path, steps: int, **train) -> Path:
    """A recipe of one tiny stage (``only``) of ``steps`` steps on the robustness dataset
    (200 sequences, seed 0); ``train`` adds stage settings."""
    extra = "".join(f"    {k}: {v}\n" for k, v in train.items())
    path.write_text(
        "name: tiny-model\nconfig: tiny\ndata: {sequences: 200, seed: 0}\nstages:\n"
        f"  - name: only\n    steps: {steps}\n{extra}"
    )
    return path


@pytest.mark.slow  # starts `cinecam train` processes and kills them
@pytest.mark.parametrize("cycles", [8, 24])
def test_sigkill_and_resume_cycles(tmp_path, robust_dataset, train_env, cycles):
    """`cinecam train --resume` killed with SIGKILL `cycles` times, half of them mid-checkpoint."""
    run, report = tmp_path / "run", tmp_path / "report.json"
    cmd = [sys.executable, str(DRIVER), "--data", str(robust_dataset), "--out", str(run)]
    cmd += ["--cycles", str(cycles), "--seed", "7", "--report", str(report)]
    proc = subprocess.run(cmd, env=train_env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rep = json.loads(report.read_text())
    rows = rep["cycles"]
    assert len(rows) == cycles
    assert all(r["killed"] for r in rows), [r for r in rows if not r["killed"]]
    assert all(r["error"] is None for r in rows), [r["error"] for r in rows if r["error"]]
    # mid-checkpoint kills really landed inside a write (a temp file existed when SIGKILL hit)
    assert sum(r["temp_seen"] for r in rows) >= cycles // 2 - 1
    steps = [r["step"] or 0 for r in rows]
    assert steps == sorted(steps), steps  # monotone non-decreasing across kills
    assert steps[-1] > 0
    # a resume removes the temp files the previous kill left (a kill during start-up may land
    # before it does), so leftovers never pile up
    assert all(len(r["temps_after"]) <= 1 for r in rows), rows
    assert any(
        r["temps_before"] and not set(r["temps_before"]) & set(r["temps_after"]) for r in rows
    )
    assert rep["final_exit"] == 0
    assert rep["final_step"] == steps[-1] + 3
    assert rep["final_temps"] == []


def test_torn_temp_file_is_ignored_and_truncated_checkpoint_refused(
    tmp_path, robust_dataset, robust_cache, monkeypatch, capsys
):
    from cinecam.text.cache import EmbeddingCache
    from cinecam.train.build import build_model
    from cinecam.train.recipe import load_recipe

    monkeypatch.setenv("CINECAM_CACHE", str(robust_cache))
    out = tmp_path / "out"
    recipe_path = one_stage_recipe(tmp_path / "r.yaml", 1000)
    recipe, cache = load_recipe(recipe_path), EmbeddingCache(robust_cache)
    build_model(recipe, out, data=robust_dataset, max_steps=4, cache=cache)
    run = out / "only"
    ckpt = run / CHECKPOINT_NAME
    data = ckpt.read_bytes()
    # a torn write: the temp file of an interrupted checkpoint, cut in the middle
    torn = run / f".{CHECKPOINT_NAME}.tmp-abc123.safetensors"
    torn.write_bytes(data[: len(data) // 3])
    build_model(recipe, out, data=robust_dataset, resume=True, max_steps=2, cache=cache)
    assert load_checkpoint(ckpt).step == 6
    assert leftover_temps(run) == []
    # the checkpoint itself cut short (e.g. copied by hand): one clear line, exit 2
    base = ["train", "--recipe", str(recipe_path), "--data", str(robust_dataset)]
    base += ["--out", str(out), "--quiet", "--threads", "1", "--resume"]
    for cut in (0, 7, 100, len(data) // 2, len(data) - 1):
        ckpt.write_bytes(data[:cut])
        code, err = run_cli(base, capsys)
        assert code == 2 and len(err) == 1, (cut, err)
        assert str(ckpt) in err[0] and "Traceback" not in err[0]


def test_full_disk_stops_with_clear_message(
    tmp_path, robust_dataset, robust_cache, monkeypatch, capsys
):
    """A run folder on a 1.2 MB tmpfs: the first checkpoint (~0.9 MB) fits, the second cannot."""
    monkeypatch.setenv("CINECAM_CACHE", str(robust_cache))
    mnt = tmp_path / "small"
    mnt.mkdir()
    mounted = (
        shutil.which("mount") is not None
        and subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=1200k", "tmpfs", str(mnt)], capture_output=True
        ).returncode
        == 0
    )
    if not mounted:  # no privilege to mount: make the second checkpoint write fail with ENOSPC
        import cinecam.model.checkpoint as ckmod

        real = ckmod.save_file
        calls = {"n": 0}

        def save_file(tensors, filename, metadata=None):
            calls["n"] += 1
            if calls["n"] > 1:
                Path(filename).write_bytes(b"partial")
                raise OSError(errno.ENOSPC, "No space left on device")
            return real(tensors, filename, metadata=metadata)

        monkeypatch.setattr(ckmod, "save_file", save_file)
    try:
        out = mnt / "run"
        recipe = one_stage_recipe(tmp_path / "r.yaml", 30, checkpoint_every_s=0)
        argv = ["train", "--recipe", str(recipe), "--data", str(robust_dataset)]
        argv += ["--out", str(out), "--quiet", "--threads", "1"]
        code, err = run_cli(argv, capsys)
        assert code == 2 and len(err) == 1, err
        run = out / "only"
        assert "could not write" in err[0] and str(run) in err[0]
        ck = load_checkpoint(run / CHECKPOINT_NAME)  # the last good one is intact
        assert ck.step >= 1
        assert leftover_temps(run) == []
    finally:
        if mounted:
            subprocess.run(["umount", "-l", str(mnt)], check=False)  # lazy: mmaps may remain


def test_nan_loss_stops_and_keeps_last_checkpoint(tmp_path, tiny_data, monkeypatch):
    import cinecam.train.loop as loop

    real = loop.diffusion_loss
    calls = {"n": 0}

    def nan_after_five(*args, **kwargs):
        calls["n"] += 1
        loss = real(*args, **kwargs)
        return loss * float("nan") if calls["n"] > 5 else loss

    monkeypatch.setattr(loop, "diffusion_loss", nan_after_five)
    cfg = get_config("tiny").replace_train(checkpoint_every_s=0.0)
    run = tmp_path / "run"
    trainer = Trainer(cfg, tiny_data, run)
    with pytest.raises(FloatingPointError, match=r"loss is nan at step 5; last good checkpoint"):
        trainer.run()
    ck = load_checkpoint(run / CHECKPOINT_NAME)
    assert ck.step == 5
    assert all(torch.isfinite(v).all() for v in ck.model.values())
    assert leftover_temps(run) == []
    monkeypatch.setattr(loop, "diffusion_loss", real)
    Trainer(cfg, tiny_data, run, resume=True).run(max_steps=2)
    assert load_checkpoint(run / CHECKPOINT_NAME).step == 7


def test_nan_in_dataset_refused(tmp_path, robust_dataset):
    import numpy as np

    bad = tmp_path / "bad"
    shutil.copytree(robust_dataset, bad)
    shard = sorted(bad.glob("shard-*.npz"))[0]
    with np.load(shard, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    key = next(k for k, v in arrays.items() if v.dtype.kind == "f" and v.ndim == 3)
    arrays[key][3, 10, 2] = np.nan
    np.savez(shard, **arrays)
    with pytest.raises(InputError, match="NaN"):
        prepare_data(bad, get_config("tiny"))
