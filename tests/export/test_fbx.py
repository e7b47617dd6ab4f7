"""FBX through Blender: where cinecam finds Blender, and ``cinecam generate -o shot.fbx``.

The FBX's content (one take, exact keys, lens, stand-in, the head's projection per frame) is
checked by re-importing it in Blender in test_blender.py.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from cinecam.cli import main
from cinecam.errors import InputError
from cinecam.export import exporter_for
from cinecam.export.fbx import blender_command

ROOT = Path(__file__).resolve().parents[2]


def _exe(path: Path) -> Path:
    path.write_text("#!/bin/sh\nexit 0\n")
    path.chmod(0o755)
    return path


def test_blender_search_order(tmp_path, monkeypatch):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    on_path = _exe(bin_dir / "blender")
    explicit, python = _exe(tmp_path / "my-blender"), _exe(tmp_path / "python")
    monkeypatch.setenv("PATH", str(bin_dir))
    monkeypatch.delenv("CINECAM_BLENDER", raising=False)
    monkeypatch.delenv("CINECAM_BPY_PYTHON", raising=False)
    assert blender_command() == [str(on_path), "-b", "--factory-startup", "-P"]
    monkeypatch.setenv("CINECAM_BPY_PYTHON", str(python))
    assert blender_command() == [str(python)]
    monkeypatch.setenv("CINECAM_BLENDER", str(explicit))
    assert blender_command() == [str(explicit), "-b", "--factory-startup", "-P"]
    monkeypatch.setenv("CINECAM_BLENDER", str(tmp_path / "missing"))
    assert blender_command() is None  # a wrong setting is reported, not replaced
    with pytest.raises(InputError, match="needs Blender 4.2"):
        exporter_for(tmp_path / "shot.fbx")
    monkeypatch.delenv("CINECAM_BLENDER")
    monkeypatch.delenv("CINECAM_BPY_PYTHON")
    monkeypatch.setenv("PATH", str(tmp_path / "nowhere"))
    assert blender_command() is None


def _bpy_python() -> str | None:
    for candidate in (os.environ.get("CINECAM_BPY_PYTHON"), ROOT / ".venv-bpy" / "bin" / "python"):
        if candidate and Path(candidate).is_file():
            return str(candidate)
    return None


@pytest.mark.slow  # loads the model and starts Blender
def test_generate_writes_fbx(tmp_path, monkeypatch, capsys):
    python = _bpy_python()
    if python is None:
        pytest.skip("no Python with bpy: build .venv-bpy or set CINECAM_BPY_PYTHON")
    monkeypatch.setenv("CINECAM_BPY_PYTHON", python)
    monkeypatch.delenv("CINECAM_BLENDER", raising=False)
    out = tmp_path / "shot.fbx"
    assert main(["generate", "The camera pushes in. Medium shot.", "-o", str(out),
                 "--seconds", "2", "--seed", "0"]) == 0  # fmt: skip
    assert out.read_bytes()[:18] == b"Kaydara FBX Binary"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shot.fbx"]


@pytest.mark.slow  # starts the CLI in a process
def test_generate_fbx_without_blender_writes_nothing(tmp_path):
    import subprocess

    env = {k: v for k, v in os.environ.items() if not k.startswith("CINECAM_B")}
    env["PATH"] = str(Path(sys.executable).parent)
    proc = subprocess.run(
        [sys.executable, "-m", "cinecam.cli", "generate", "A close-up.", "-o", "shot.fbx"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "needs Blender" in proc.stderr and "CINECAM_BPY_PYTHON" in proc.stderr
    assert list(tmp_path.iterdir()) == []
