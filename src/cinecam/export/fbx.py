"""``.fbx`` through Blender: the cinecam add-on builds the scene, Blender's FBX exporter writes it.

cinecam has no FBX writer of its own; it runs ``integrations/blender/import_cinecam.py`` under
Blender (or a Python with the ``bpy`` module), which imports the shot with the add-on and
exports ONE take (the scene's; not Blender's default of one take per action), every frame keyed
exactly (``bake_anim_simplify_factor=0``), time = frame / fps from 0, the camera's lens animated
(focal length, vertical sensor fit, SENSOR_HEIGHT_MM of the add-on) and the character stand-in
mesh. Axes: -Z forward / +Y up, metres, as Unreal / Unity / Maya import them. Blender's own FBX
importer shifts keys by its ``anim_offset`` (1 frame by default); import with 0 to get frame n
at n / fps.

Where Blender is found, first match wins:

1. ``CINECAM_BLENDER``: a Blender executable (run as ``blender -b --factory-startup -P ...``);
2. ``CINECAM_BPY_PYTHON``: a Python interpreter with ``bpy`` (``pip install bpy``, Python 3.11);
3. ``blender`` on PATH.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from cinecam.atomic import atomic_path
from cinecam.data.trajectory import Trajectory
from cinecam.errors import InputError

#: The headless script (a source checkout's integrations/blender; cinecam is installed with -e).
SCRIPT = Path(__file__).resolve().parents[3] / "integrations" / "blender" / "import_cinecam.py"
#: Longest time Blender may take to write one FBX, seconds.
TIMEOUT_S = 600.0
HOW_TO_GET_IT = (
    "writing '.fbx' needs Blender 4.2+: put `blender` on PATH, set CINECAM_BLENDER to its "
    "executable, or set CINECAM_BPY_PYTHON to a Python 3.11 with `pip install bpy`"
)


def blender_command() -> list[str] | None:
    """The command prefix that runs a Python script under Blender (script and ``--`` follow),
    or None when no Blender is found (see the module docstring for the search order)."""
    exe = os.environ.get("CINECAM_BLENDER")
    if exe:
        return [exe, "-b", "--factory-startup", "-P"] if _runnable(exe) else None
    python = os.environ.get("CINECAM_BPY_PYTHON")
    if python:
        return [python] if _runnable(python) else None
    found = shutil.which("blender")
    return [found, "-b", "--factory-startup", "-P"] if found else None


def _runnable(path: str) -> bool:
    return os.path.isfile(path) and os.access(path, os.X_OK)


def check_available(path) -> None:
    """Raise the one-line :class:`InputError` saying how to get Blender when it is missing."""
    if blender_command() is None:
        raise InputError(f"{path}: {HOW_TO_GET_IT}")
    if not SCRIPT.is_file():
        raise InputError(
            f"{path}: writing '.fbx' needs cinecam's source checkout ({SCRIPT} is missing; "
            "install cinecam with pip install -e)"
        )


def write_fbx(traj: Trajectory, path: Path) -> None:
    """Write one trajectory as FBX through Blender, atomically, after validation.

    Raises:
        InputError: Blender is not found (one line on how to get it), or it failed (its last
            error line); nothing is written either way.
    """
    traj.validate()
    check_available(path)
    prefix = blender_command()
    with tempfile.TemporaryDirectory(prefix="cinecam-fbx-") as folder:
        shot = Path(folder) / "shot.json"
        traj.save(shot)
        with atomic_path(path) as tmp:
            cmd = [*prefix, str(SCRIPT), "--", str(shot), "--fbx", str(tmp)]
            try:
                proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S)
            except subprocess.TimeoutExpired:
                raise InputError(f"{path}: Blender ran past {TIMEOUT_S:.0f} s") from None
            except OSError as exc:
                raise InputError(f"{path}: cannot run {prefix[0]} ({exc.strerror})") from None
            if proc.returncode != 0 or tmp.stat().st_size == 0:
                lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
                last = lines[-1] if lines else f"exit status {proc.returncode}"
                raise InputError(f"{path}: Blender could not write the FBX: {last}")
