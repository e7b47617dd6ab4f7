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
