"""Argument errors come before torch is imported (issue 46: they came after an 8 s start-up).

Each case runs ``cinecam.cli.main`` in a fresh interpreter and checks, after the refusal, that
neither torch nor the pipeline was imported. Slow tier: it starts processes.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = """
import sys
from cinecam.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
heavy = sorted(m for m in ("torch", "cinecam.pipeline", "numpy") if m in sys.modules)
print("imported:", ",".join(heavy))
sys.exit(code)
"""

GEN = ["generate", "The camera pans.", "-o", "out.json"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "argv, light",
    [
        (["generate", "--bogus", "x", "-o", "out.json"], ("torch", "numpy")),
        (["--help"], ("torch", "numpy")),
        (["evaluate", "--help"], ()),  # its epilog lists the protocols (they import torch)
        ([*GEN, "--num-samples", "0"], ("torch", "numpy")),
        ([*GEN, "--steps", "0"], ("torch", "numpy")),
        ([*GEN, "--seconds", "nan"], ("torch", "numpy")),
        ([*GEN, "--seed", "-1"], ("torch", "numpy")),
        ([*GEN, "--smooth", "-2"], ("torch", "numpy")),
        (["generate", " ", "-o", "out.json"], ("torch", "numpy")),
        ([*GEN, "--character-track", "walk.fbx"], ("torch",)),
        ([*GEN, "--start-keyframe", "1,2,x,0,0"], ("torch",)),
        ([*GEN, "--start-keyframe", "0,0,1,0,0", "--start-framing", "close_up,low,front,left"],
         ("torch", "numpy")),
        (["blend", "a", "b", "-o", "b.json", "--weights", "2"], ("torch",)),
        (["sequence", "shots.yaml", "-o", "s.json", "--fps", "0"], ("torch",)),
        (["evaluate", "--model", "m", "--out", "r.md", "--replications", "0"], ("torch",)),
        (["train", "--recipe", "r.yaml", "--out", "o", "--threads", "0"], ("torch",)),
    ],
)  # fmt: skip
def test_argument_errors_do_not_import_torch(tmp_path, argv, light):
    r = subprocess.run(
        [sys.executable, "-c", PROBE, *argv], cwd=tmp_path, capture_output=True, text=True
    )
    assert r.returncode in (0, 2), r.stderr
    imported = r.stdout.strip().splitlines()[-1].removeprefix("imported:").split(",")
    assert not set(light) & set(imported), (argv, imported, r.stderr)
    assert list(tmp_path.iterdir()) == []
