"""Checkpoints from strangers: loading never runs code, and a bad one is refused in one line.

Each crafted file is offered to the library loader, the pipeline and ``cinecam generate``;
the property is a one-line :class:`InputError` (exit 2 from the CLI) and, for the pickles, that
the marker file their unpickling would create never appears.
"""

from __future__ import annotations

import json
import os
import pickle
import struct
import zipfile
from pathlib import Path

import pytest
import torch

from cinecam.cli import main as cli_main
from cinecam.errors import InputError
from cinecam.model.checkpoint import load_checkpoint, read_metadata
from cinecam.pipeline import CameraPipeline


class _Exploit:
    """Unpickling this object calls ``os.system`` to create a marker file."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def pickles(folder: Path, marker: Path) -> list[Path]:
    """Code-executing files under checkpoint names: raw pickle, torch.save zip, both renamed."""
    raw = pickle.dumps({"model": _Exploit(marker)})
    files = []
    for name in ("evil.safetensors", "evil.pt", "evil.ckpt", "evil.bin"):
        (folder / name).write_bytes(raw)
        files.append(folder / name)
    torch_zip = folder / "torch.pt"
    torch.save({"state_dict": _Exploit(marker)}, torch_zip)
    renamed = folder / "torch-renamed.safetensors"
    renamed.write_bytes(torch_zip.read_bytes())
    files += [torch_zip, renamed]
    run = folder / "run"
    run.mkdir()
    (run / "checkpoint.safetensors").write_bytes(raw)  # a run folder holding a pickle
    files.append(run)
    assert zipfile.is_zipfile(torch_zip)
    return files


def one_line(exc: BaseException) -> str:
    msg = str(exc)
    assert msg.strip() and "\n" not in msg
    return msg


def test_pickles_never_execute(tmp_path, capsys):
    marker = tmp_path / "PWNED"
    files = pickles(tmp_path, marker)
    for path in files:
        target = path / "checkpoint.safetensors" if path.is_dir() else path
        for loader in (read_metadata, load_checkpoint):
            with pytest.raises(InputError) as info:
                loader(target)
            assert str(target) in one_line(info.value)
        with pytest.raises(InputError) as info:
            CameraPipeline.from_pretrained(path)
        one_line(info.value)
        code = cli_main(
            ["generate", "Orbit.", "-o", str(tmp_path / "o.json"), "--model", str(path)]
        )
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        assert code == 2 and len(err) == 1, err
        assert not marker.exists(), f"loading {path} executed code"
    assert not (tmp_path / "o.json").exists()
    # sanity: the exploit is live, so the test above could fail
    pickle.loads(pickle.dumps(_Exploit(marker)))
    assert marker.exists()


def rewrite_metadata(src: Path, dst: Path, edit) -> Path:
    """Copy a checkpoint, applying ``edit(meta)`` to its cinecam JSON metadata."""
    data = src.read_bytes()
    n = struct.unpack("<Q", data[:8])[0]
    header = json.loads(data[8 : 8 + n])
    meta = json.loads(header["__metadata__"]["cinecam"])
    edit(meta)
    header["__metadata__"]["cinecam"] = json.dumps(meta)
    blob = json.dumps(header).encode()
    blob += b" " * (-len(blob) % 8)
    dst.write_bytes(struct.pack("<Q", len(blob)) + blob + data[8 + n :])
    return dst


@pytest.mark.parametrize(
    "edit,expect",
    [
        (lambda m: m.update(text_encoder_id="clip:nonexistent"), "nonexistent"),
        (lambda m: m.update(text_encoder_id="nosuch:encoder"), "nosuch"),
        (lambda m: m["config"]["denoiser"].update(width=64), "do not match"),
        (lambda m: m["config"]["denoiser"].update(layers=5), "do not match"),
        (lambda m: m["config"]["denoiser"].update(frames=-1), ""),
        (lambda m: m["config"]["denoiser"].update(bogus=1), "malformed"),
        (lambda m: m["config"].pop("denoiser"), "malformed"),
        (lambda m: m.update(format="other.tool"), "not a cinecam checkpoint"),
        (lambda m: m.update(version=99), "newer"),
        (lambda m: m.update(normaliser={"mean": "x"}), ""),
        (lambda m: m.pop("text_encoder_id"), ""),
        (lambda m: m.update(step=-5), "step must be an integer >= 0, got -5"),
        (lambda m: m.update(step=1.5), "step must be an integer >= 0, got 1.5"),
        (lambda m: m.update(step="7"), "step must be an integer >= 0"),
        (lambda m: m.update(step=True), "step must be an integer >= 0"),
    ],
)
def test_edited_metadata_refused(tmp_path, tiny_run, capsys, edit, expect):
    monkey = os.environ.get("HF_HUB_OFFLINE")
    os.environ["HF_HUB_OFFLINE"] = "1"  # a missing CLIP must not reach for the network
    try:
        path = rewrite_metadata(
            tiny_run / "checkpoint.safetensors", tmp_path / "m.safetensors", edit
        )
        with pytest.raises(InputError) as info:
            CameraPipeline.from_pretrained(path)
        assert expect in one_line(info.value)
        code = cli_main(
            ["generate", "Orbit.", "-o", str(tmp_path / "o.json"), "--model", str(path)]
        )
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        assert code == 2 and len(err) == 1 and expect in err[0], err
        assert not (tmp_path / "o.json").exists()
    finally:
        if monkey is None:
            os.environ.pop("HF_HUB_OFFLINE", None)


def rewrite_tensors(src: Path, dst: Path, edit) -> Path:
    """Copy a checkpoint, applying ``edit(tensors)`` to its tensors (metadata kept)."""
    from safetensors import safe_open
    from safetensors.torch import load_file, save_file

    with safe_open(str(src), framework="pt") as f:
        meta = f.metadata()
    tensors = load_file(str(src))
    edit(tensors)
    save_file(tensors, str(dst), metadata=meta)
    return dst


def _poison(name: str, value: float):
    def edit(tensors):
        key = next(k for k in tensors if k.startswith(name))
        tensors[key] = tensors[key].clone()
        tensors[key].view(-1)[0] = value

    return edit


@pytest.mark.parametrize(
    "edit,expect",
    [
        (_poison("ema.", float("nan")), "ema."),
        (_poison("model.", float("inf")), "model."),
        (_poison("text.std", float("nan")), "text.std"),
        (_poison("text.std", -1.0), "text.std"),
        (lambda t: t.update({"text.mean": t["text.mean"][:100]}), "text width"),
    ],
)
def test_nonfinite_or_inconsistent_tensors_refused(tmp_path, tiny_run, capsys, edit, expect):
    path = rewrite_tensors(tiny_run / "checkpoint.safetensors", tmp_path / "m.safetensors", edit)
    for loader in (load_checkpoint, CameraPipeline.from_pretrained):
        with pytest.raises(InputError) as info:
            loader(path)
        msg = one_line(info.value)
        assert str(path) in msg and expect in msg, msg
    code = cli_main(["generate", "Orbit.", "-o", str(tmp_path / "o.json"), "--model", str(path)])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(err) == 1 and expect in err[0], err
    assert not (tmp_path / "o.json").exists()


def test_resume_refuses_a_checkpoint_with_nan_bytes(
    tmp_path, tiny_run, tiny_dataset, embedding_cache
):
    import shutil

    from cinecam.model.config import get_config
    from cinecam.train.loop import Trainer, prepare_data

    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    ckpt = run / "checkpoint.safetensors"
    rewrite_tensors(ckpt, tmp_path / "nan.safetensors", _poison("optim.", float("nan")))
    (tmp_path / "nan.safetensors").replace(ckpt)
    before = ckpt.read_bytes()
    data = prepare_data(tiny_dataset, get_config("tiny"), cache=embedding_cache)
    with pytest.raises(InputError, match="optim.*NaN or infinite") as info:
        Trainer(get_config("tiny"), data, run, resume=True)
    assert str(ckpt) in one_line(info.value)
    assert ckpt.read_bytes() == before


def test_trainer_never_overwrites_a_checkpoint_with_nonfinite_weights(
    tmp_path, tiny_dataset, embedding_cache, monkeypatch
):
    from cinecam.model.config import get_config
    from cinecam.train import loop

    cfg = get_config("tiny").replace_train(checkpoint_every_s=0.0)
    data = loop.prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    run = tmp_path / "run"
    loop.Trainer(cfg, data, run).run(max_steps=2)
    ckpt = run / loop.CHECKPOINT_NAME
    good = ckpt.read_bytes()
    real = loop.EMA.update

    def nan_ema(self, model):  # the loss stays finite (it uses the training weights)
        real(self, model)
        with torch.no_grad():
            next(iter(self.model.parameters())).fill_(float("nan"))

    monkeypatch.setattr(loop.EMA, "update", nan_ema)
    trainer = loop.Trainer(cfg, data, run, resume=True)
    with pytest.raises(FloatingPointError) as info:
        trainer.run(max_steps=2)
    msg = one_line(info.value)
    assert "ema." in msg and "not finite" in msg and "last good checkpoint kept" in msg, msg
    assert ckpt.read_bytes() == good
    assert load_checkpoint(ckpt).step == 2


@pytest.mark.parametrize(
    "extra",
    [["--steps", "100"], ["--config", "tiny.yaml"]],
)
def test_train_resume_takes_no_steps_or_config_flags(tmp_path, capsys, extra):
    """Removed by the reorganisation: a recipe holds every training setting."""
    recipe = Path(__file__).parents[2] / "recipes" / "cinecam-60.yaml"
    with pytest.raises(SystemExit) as info:
        cli_main(
            ["train", "--recipe", str(recipe), "--out", str(tmp_path / "r"), "--resume", *extra]
        )
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert info.value.code == 2 and len(err) == 1 and "unrecognized arguments" in err[0], err
    assert not (tmp_path / "r").exists()


def test_train_resume_refuses_another_recipe(tmp_path, capsys):
    recipe = Path(__file__).parents[2] / "recipes" / "cinecam-60.yaml"
    run = tmp_path / "r"
    run.mkdir()
    (run / "recipe.yaml").write_bytes(recipe.read_bytes() + b"\n# edited\n")
    code = cli_main(["train", "--recipe", str(recipe), "--out", str(run), "--resume"])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(err) == 1 and "another recipe" in err[0], err
    assert sorted(p.name for p in run.iterdir()) == ["recipe.yaml"]
