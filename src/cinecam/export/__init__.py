r"""Trajectory readers and writers, chosen by file name.

``EXPORTERS`` maps a lower-case extension to ``writer(trajectory, path)``; ``NAME_EXPORTERS``
maps a lower-case name ending (``transforms.json``, ``.kitti.txt``) to a writer and is checked
first, longest ending first, so ``shot.transforms.json`` is nerfstudio's format while
``shot.json`` is cinecam's own. Each writer validates and writes atomically; each format lives in
its own module whose docstring writes down its axis and unit conversion:

=====================  ===========================================  ==========================
name                   format                                       module
=====================  ===========================================  ==========================
.json / .npz           cinecam's own (the source of truth)          cinecam.data.trajectory
.txt                   the paper authors' 5 columns                 paper_text
.csv                   one row per frame                            csv_format
.glb / .gltf           animated camera + character stand-in         gltf (needs pygltflib)
.usda / .usdc          UsdGeom.Camera + character, centimetres      usd (needs usd-core)
.chan                  Nuke / Houdini / Maya channels               chan
\*transforms.json      nerfstudio camera-to-world + intrinsics      nerfstudio
.kitti / \*.kitti.txt  KITTI / E.T. 3x4 poses + per-frame K file     kitti
.fbx                   camera + stand-in, one take, through Blender  fbx (needs Blender / bpy)
=====================  ===========================================  ==========================

``BATCH_EXPORTERS`` holds the formats that store many trajectories in one file. Writers that need
an optional package (the ``export`` extra) import it only when called.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from pathlib import Path

from cinecam.data.trajectory import Trajectory, load_trajectories, save_trajectories, with_params
from cinecam.errors import InputError
from cinecam.export.paper_text import read_paper_text, write_paper_text

Exporter = Callable[[Trajectory, Path], None]
BatchExporter = Callable[[Sequence[Trajectory], Path], None]


def _write_paper_text(traj: Trajectory, path: Path) -> None:
    traj.validate()
    write_paper_text(traj.local, path)


def _lazy(module: str, name: str, package: str | None = None) -> Exporter:
    """A writer that imports ``module`` on first use (optional dependencies stay optional)."""

    def write(traj: Trajectory, path: Path) -> None:
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if package is None or exc.name not in (package, package.split("-")[0], "pxr"):
                raise
            raise InputError(
                f"{path}: writing '{Path(path).suffix}' needs the Python package {package} "
                "(pip install 'cinecam[export]')"
            ) from None
        getattr(mod, name)(traj, path)

    write.__name__ = f"{module}.{name}"
    return write


_gltf = _lazy("cinecam.export.gltf", "write_gltf", "pygltflib")
_usd = _lazy("cinecam.export.usd", "write_usd", "usd-core")
_kitti = _lazy("cinecam.export.kitti", "write_kitti")


def _check_fbx(path) -> None:
    from cinecam.export.fbx import check_available

    check_available(path)


EXPORTERS: dict[str, Exporter] = {
    ".json": lambda traj, path: traj.save(path),
    ".npz": lambda traj, path: traj.save(path),
    ".txt": _write_paper_text,
    ".csv": _lazy("cinecam.export.csv_format", "write_csv"),
    ".glb": _gltf,
    ".gltf": _gltf,
    ".usda": _usd,
    ".usdc": _usd,
    ".chan": _lazy("cinecam.export.chan", "write_chan"),
    ".kitti": _kitti,
    ".fbx": _lazy("cinecam.export.fbx", "write_fbx"),
}
#: Checks run by :func:`exporter_for` before any work, for writers that need an outside program.
PREFLIGHT: dict[str, Callable[[Path], None]] = {".fbx": _check_fbx}
#: Name endings that select a writer before the plain extension does.
NAME_EXPORTERS: dict[str, Exporter] = {
    "transforms.json": _lazy("cinecam.export.nerfstudio", "write_transforms"),
    ".kitti.txt": _kitti,
}
BATCH_EXPORTERS: dict[str, BatchExporter] = {
    ".json": save_trajectories,
    ".npz": save_trajectories,
}
#: Input extensions :func:`read_trajectories` understands.
READABLE = (".txt", ".json", ".npz")


def format_key(path) -> str:
    """The registry key of ``path``: its longest matching name ending, else its extension."""
    name = Path(path).name.lower()
    for ending in sorted(NAME_EXPORTERS, key=len, reverse=True):
        if name.endswith(ending):
            return ending
    return Path(path).suffix.lower()


def exporter_for(path) -> Exporter:
    """The writer for ``path``'s name, or an :class:`InputError` listing the known ones.

    Formats that need an outside program (FBX: Blender) are checked here too, so a command
    fails in one line before it does any work when the program is missing.
    """
    key = format_key(path)
    writer = NAME_EXPORTERS.get(key) or EXPORTERS.get(key)
    if writer is None:
        known = ", ".join([*sorted(EXPORTERS), *(f"*{e}" for e in sorted(NAME_EXPORTERS))])
        raise InputError(f"{path}: unknown output format '{Path(path).suffix}' (known: {known})")
    if key in PREFLIGHT:
        PREFLIGHT[key](Path(path))
    return writer


def _kitti_companions(path) -> list[Path]:
    from cinecam.export.kitti import intrinsics_path

    return [intrinsics_path(path)]


#: Formats that write files beside the named one: key -> (path -> the other paths).
COMPANIONS: dict[str, Callable[[Path], list[Path]]] = {
    ".kitti": _kitti_companions,
    ".kitti.txt": _kitti_companions,
}


def output_files(path) -> list[Path]:
    """Every file writing ``path`` creates: ``path`` and its format's companions (KITTI's
    intrinsics). Commands check and lock all of them (:class:`cinecam.atomic.OutputSet`)."""
    key = format_key(path)
    return [Path(path), *(COMPANIONS[key](Path(path)) if key in COMPANIONS else [])]


def write_trajectory(traj: Trajectory, path) -> None:
    """Write one trajectory in the format named by ``path`` (see :func:`exporter_for`)."""
    exporter_for(path)(traj, Path(path))


def write_trajectories(trajectories: Sequence[Trajectory], path) -> None:
    """Write one or many trajectories; many need a batch format (.json, .npz)."""
    trajectories = list(trajectories)
    exporter_for(path)
    if len(trajectories) == 1:
        write_trajectory(trajectories[0], path)
        return
    key = format_key(path)
    if key not in BATCH_EXPORTERS:
        raise InputError(
            f"{path}: format '{key}' holds one trajectory, got {len(trajectories)} "
            f"(use {', '.join(sorted(BATCH_EXPORTERS))})"
        )
    BATCH_EXPORTERS[key](trajectories, Path(path))


def select_sample(trajectories: Sequence[Trajectory], sample: int, path) -> Trajectory:
    """Sample ``sample`` of a file's trajectories, numbered FROM 1 (as every cinecam tool counts).

    Raises:
        InputError: one line when ``sample`` is not in 1 .. len(trajectories).
    """
    n = len(trajectories)
    if isinstance(sample, bool) or not isinstance(sample, int) or not 1 <= sample <= n:
        span = "only sample 1" if n == 1 else f"samples 1 to {n}"
        raise InputError(f"--sample {sample}: {path} holds {span}")
    return trajectories[sample - 1]


def read_trajectories(path, **overrides) -> list[Trajectory]:
    """Read a .txt (paper format), .json or .npz file into validated trajectories.

    Args:
        path: the input file.
        **overrides: Trajectory fields (fps, fov_deg, aspect, character_height, track, ...) set
            on every trajectory read; ``None`` values are ignored. A .txt file has none of its
            own, so unset fields take the Trajectory defaults.
    """
    key = format_key(path)
    if key in NAME_EXPORTERS:
        raise InputError(f"{path}: '*{key}' is an export-only format (read .txt, .json or .npz)")
    suffix = Path(path).suffix.lower()
    if suffix == ".txt":
        trajs = [Trajectory(read_paper_text(path))]
    elif suffix in (".json", ".npz"):
        trajs = load_trajectories(path)
    else:
        raise InputError(
            f"{path}: unknown input format '{Path(path).suffix}' (known: {', '.join(READABLE)})"
        )
    out = [with_params(t, **overrides) for t in trajs]
    for b, t in enumerate(out):
        t.validate(f"{path}" + (f": trajectory {b}" if len(out) > 1 else ""))
    return out


__all__ = [
    "BATCH_EXPORTERS",
    "EXPORTERS",
    "COMPANIONS",
    "NAME_EXPORTERS",
    "PREFLIGHT",
    "READABLE",
    "exporter_for",
    "format_key",
    "output_files",
    "read_paper_text",
    "read_trajectories",
    "select_sample",
    "write_paper_text",
    "write_trajectories",
    "write_trajectory",
]
