import json

import numpy as np
import pytest
import torch
from safetensors.torch import save_file

from cinecam.data.representation import Normaliser
from cinecam.errors import InputError
from cinecam.model import CameraDenoiser
from cinecam.model.checkpoint import (
    Checkpoint,
    export_for_inference,
    load_checkpoint,
    load_weights_into,
    save_checkpoint,
)
from cinecam.model.config import get_config


def make_ckpt():
    cfg = get_config("tiny")
    m = CameraDenoiser(cfg.denoiser)
    opt = torch.optim.AdamW(m.parameters(), lr=1e-3)
    m(torch.randn(2, 60, 6), torch.tensor([1, 2]), _cond(cfg)).pow(2).mean().backward()
    opt.step()
    local = np.random.default_rng(0).normal(size=(4, 60, 5)) + [2, 0, 2, 0, 0]
    return (
        Checkpoint(
            config=cfg,
            normaliser=Normaliser.fit(local),
            text_encoder_id="minilm:x",
            text_mean=torch.zeros(384),
            text_std=torch.ones(384),
            model=m.state_dict(),
            ema=m.state_dict(),
            optimizer=opt.state_dict(),
            rng_state=torch.Generator().get_state(),
            step=7,
            info={"train_seconds": 1.5},
        ),
        m,
        opt,
    )


def _cond(cfg):
    from cinecam.model import Conditioning

    return Conditioning(
        torch.randn(2, 8, 384),
        torch.ones(2, 8, dtype=torch.bool),
        torch.zeros(2, 2, 6),
        torch.zeros(2, 2, dtype=torch.bool),
        torch.zeros(2, dtype=torch.bool),
    )


def test_round_trip(tmp_path):
    ck, m, opt = make_ckpt()
    path = save_checkpoint(ck, tmp_path / "c.safetensors")
    back = load_checkpoint(path)
    assert back.step == 7 and back.config == ck.config and back.normaliser == ck.normaliser
    for k, v in m.state_dict().items():
        assert torch.equal(back.model[k], v)
    opt2 = torch.optim.AdamW(CameraDenoiser(ck.config.denoiser).parameters(), lr=1e-3)
    opt2.load_state_dict(back.optimizer)
    s1, s2 = opt.state_dict()["state"], opt2.state_dict()["state"]
    assert all(torch.equal(s1[0][k], s2[0][k]) for k in ("exp_avg", "exp_avg_sq"))
    assert torch.equal(back.rng_state, ck.rng_state)
    export_for_inference(path, tmp_path / "m.safetensors")
    small = load_checkpoint(tmp_path / "m.safetensors")
    assert small.optimizer is None and small.ema is None


def test_truncated_and_foreign_files(tmp_path):
    ck, _, _ = make_ckpt()
    path = save_checkpoint(ck, tmp_path / "c.safetensors")
    data = path.read_bytes()
    (tmp_path / "t.safetensors").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="t.safetensors"):
        load_checkpoint(tmp_path / "t.safetensors")
    save_file({"w": torch.zeros(2)}, str(tmp_path / "f.safetensors"))
    with pytest.raises(InputError, match="foreign"):
        load_checkpoint(tmp_path / "f.safetensors")
    (tmp_path / "p.safetensors").write_bytes(b"\x80\x04pickle")
    with pytest.raises(InputError, match="p.safetensors"):
        load_checkpoint(tmp_path / "p.safetensors")
    with pytest.raises(InputError, match="not found"):
        load_checkpoint(tmp_path / "missing.safetensors")


def test_mismatched_tensors_refused(tmp_path):
    ck, _, _ = make_ckpt()
    ck.model = {k: v for k, v in list(ck.model.items())[1:]}
    path = save_checkpoint(ck, tmp_path / "c.safetensors")
    back = load_checkpoint(path)
    with pytest.raises(InputError, match="do not match"):
        load_weights_into(CameraDenoiser(back.config.denoiser), back.model, path)


def test_metadata_is_plain_json(tmp_path):
    ck, _, _ = make_ckpt()
    path = save_checkpoint(ck, tmp_path / "c.safetensors")
    n = int.from_bytes(path.read_bytes()[:8], "little")
    header = json.loads(path.read_bytes()[8 : 8 + n])
    meta = json.loads(header["__metadata__"]["cinecam"])
    assert meta["format"] == "cinecam.checkpoint" and meta["step"] == 7
