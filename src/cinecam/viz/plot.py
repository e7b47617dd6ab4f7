"""Static plots of a shot: top and side views of the camera path, and the 5 local channels.

Matplotlib's object API with the Agg canvas only (no pyplot, no global state, never a window).

CONVENTIONS (see :mod:`cinecam.geometry.conventions`): world right-handed, +Y up, metres.
- The top view looks down from +Y: world X to the right, world Z downwards on the page.
- The side view is chosen along the move (:func:`side_view`): it looks horizontally, at right
  angles to the camera's main horizontal travel (the principal axis of its path seen from
  above), from the side where that travel goes left to right on the page, world Y up. When the
  camera travels less than :data:`MIN_TRAVEL_RATIO` character heights across the ground (a
  static shot, a pan, tilt, zoom or pedestal), the travel is the character's first-frame facing
  instead, so the side view shows the character's right-hand side (from -X for heading 0).
Frustums are drawn every ``every`` frames, each as wide as its frame's field of view and turned
by its roll (the tick marks the camera's top); the first frame is marked with a green triangle, the
last with a red square. Keyframes requested at generation time, when the trajectory records them
in ``extra["keyframes"]`` (``{"start": [x, y, z, px, py], "end": [...]}``, or a list of
``{"frame": i, "local": [...]}``), are drawn as hollow black circles where they were asked for.
The lens row plots the vertical field of view per frame (degrees, with the focal length on a
:data:`cinecam.geometry.conventions.SENSOR_HEIGHT_MM` = 24 mm vertical aperture on its right
axis, as the USD export writes it) and the roll (degrees); their titles read the first and last
frames' values.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cinecam.atomic import atomic_path, check_output_path
from cinecam.data.trajectory import Trajectory
from cinecam.errors import InputError
from cinecam.geometry.character import HEAD_HEIGHT_RATIO, check_local, world_from_local
from cinecam.geometry.conventions import (
    LOCAL_COLUMNS,
    SENSOR_HEIGHT_MM,
    focal_length_mm,
    fov_from_focal_length,
)
from cinecam.viz.render import frame_camera, frustum_lines

#: File types :func:`save_plot` writes.
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
CHANNEL_COLORS = ("tab:red", "tab:green", "tab:blue", "tab:purple", "tab:orange")
#: Least horizontal camera travel, in character heights, that orients the side view; below it
#: the character's facing does.
MIN_TRAVEL_RATIO = 0.05
_UP = np.array([0.0, 1.0, 0.0])


def side_view(traj: Trajectory) -> tuple[np.ndarray, np.ndarray, str]:
    """The side view's page axes for ``traj`` (see the module's CONVENTIONS).

    Returns:
        (across (3,), viewer (3,), name): ``across`` is the unit world direction drawn to the
        right on the page (horizontal: the camera's main travel, first to last frame, or the
        character's first-frame facing for a camera that barely travels); world +Y is up on
        the page; ``viewer`` is the unit horizontal direction from the scene towards the one
        looking (``across x up``); ``name`` describes it, e.g. ``"from -X"``.
    """
    pos = traj.world().position  # (N, 3)
    ground = pos[:, [0, 2]] - pos[:, [0, 2]].mean(0)  # (N, 2) x, z
    across = None
    if len(pos) > 1:
        _, sv, vt = np.linalg.svd(ground, full_matrices=False)
        if sv[0] > 0:
            axis = vt[0]  # (2,) principal direction of the path on the ground
            spread = np.ptp(ground @ axis)
            if spread >= MIN_TRAVEL_RATIO * traj.character_height:
                travel = ground[-1] - ground[0]
                if abs(travel @ axis) < 1e-9 * max(spread, 1.0):  # a closed loop: its first leg
                    travel = ground[int(np.argmax(np.abs(ground @ axis)))] - ground[0]
                axis = axis if travel @ axis >= 0 else -axis
                across = np.array([axis[0], 0.0, axis[1]])
    reason = "along the camera's travel"
    if across is None:
        psi = float(traj.character().heading[0])
        across = np.array([np.sin(psi), 0.0, np.cos(psi)])  # the character's facing
        reason = "the character's right side"
    viewer = np.cross(across, _UP)
    return across, viewer, f"from {_direction_name(viewer)}, {reason}"


def _direction_name(v: np.ndarray) -> str:
    """A horizontal unit vector as ``-X``, ``+Z`` or ``(x -0.71, z +0.71)``."""
    for k, axis in ((0, "X"), (2, "Z")):
        if abs(abs(v[k]) - 1.0) < 1e-6:
            return ("+" if v[k] > 0 else "-") + axis
    return f"(x {v[0]:+.2f}, z {v[2]:+.2f})"


def requested_keyframes(traj: Trajectory) -> list[tuple[int, np.ndarray]]:
    """Keyframes recorded in ``traj.extra["keyframes"]`` as (frame index, (5,) local) pairs.

    Accepts ``{"start": [...], "end": [...]}`` (frame 0 and the last frame) or a list of
    ``{"frame": i, "local": [...]}``; anything else raises :class:`InputError`.
    """
    spec = traj.extra.get("keyframes") if isinstance(traj.extra, dict) else None
    if spec is None:
        return []
    last = traj.n_frames - 1
    out = []
    if isinstance(spec, dict):
        items = [(0 if k == "start" else last, v) for k, v in spec.items() if v is not None]
        unknown = [k for k in spec if k not in ("start", "end")]
        if unknown:
            raise InputError(f"extra.keyframes: unknown key {unknown[0]!r} (use start, end)")
    elif isinstance(spec, list):
        items = []
        for j, item in enumerate(spec):
            if not isinstance(item, dict) or "frame" not in item or "local" not in item:
                raise InputError(f"extra.keyframes[{j}]: expected {{'frame': i, 'local': [...]}}")
            items.append((item["frame"], item["local"]))
    else:
        raise InputError("extra.keyframes must be an object {start, end} or a list")
    for frame, local in items:
        if not isinstance(frame, int) or not 0 <= frame <= last:
            raise InputError(f"extra.keyframes: frame {frame!r} is outside [0, {last}]")
        arr = check_local(np.asarray(local, np.float64).reshape(1, -1), lambda i: "keyframe")
        out.append((frame, arr[0]))
    return out


def _keyframe_world(traj: Trajectory, frame: int, local: np.ndarray) -> np.ndarray:
    """World position (3,) of a requested local keyframe around the character at ``frame``."""
    track = traj.character()
    from cinecam.geometry.character import CharacterTrack

    pose = CharacterTrack(track.head[frame : frame + 1], track.heading[frame : frame + 1])
    poses = world_from_local(local[None], pose, traj.character_height, traj.fov_deg, traj.aspect)
    return poses.position[0]


def _default_every(n: int) -> int:
    return max(1, n // 12)


def plot_trajectory(traj: Trajectory, every: int | None = None, title: str | None = None):
    """A matplotlib ``Figure`` (Agg canvas) with the top view, side view and channel plots.

    Args:
        traj: the shot.
        every: draw a camera frustum every ``every`` frames (default: about 12 frustums).
        title: figure title; default the prompt (or "cinecam trajectory").

    Returns:
        ``matplotlib.figure.Figure``; save it with :func:`save_plot` or ``fig.savefig``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    traj.validate()
    n = traj.n_frames
    every = _default_every(n) if every is None else int(every)
    if every < 1:
        raise InputError(f"--every must be at least 1, got {every}")
    poses = traj.world()
    track = traj.character()
    pos, head = poses.position, track.head  # (N, 3) each
    span = np.ptp(np.concatenate([pos, head]), axis=0).max()
    depth = 0.12 * max(float(span), 0.5)
    keyframes = requested_keyframes(traj)

    fig = Figure(figsize=(12, 8.5), dpi=100)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(3, 2, height_ratios=(1.25, 0.85, 0.55))
    top, side = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    chan = fig.add_subplot(grid[1, :])
    fov_ax, roll_ax = fig.add_subplot(grid[2, 0]), fig.add_subplot(grid[2, 1])
    fig.suptitle(_short(title or traj.prompt or "cinecam trajectory", 110))

    across, _, side_name = side_view(traj)
    # page axes per view: (2, 3) rows = world directions drawn right and up (top: down) the page
    views = ((top, np.array([[1.0, 0, 0], [0, 0, 1.0]]), "top view (from +Y)", "X (m)", "Z (m)"),
             (side, np.stack([across, _UP]), f"side view ({side_name})",
              "across the view (m)", "Y (m)"))  # fmt: skip
    h = traj.character_height
    for ax, page, name, xl, yl in views:
        on = lambda p, m=page: np.asarray(p) @ m.T  # noqa: E731  (..., 3) world -> (..., 2) page
        ax.set_title(name, fontsize=10)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        for i in range(0, n, every):
            for line in frustum_lines(frame_camera(poses, i), depth):
                ax.plot(*on(line).T, color="0.45", lw=0.7)
        pp, hp = on(pos), on(head)  # (N, 2) each
        points = ax.scatter(pp[:, 0], pp[:, 1], c=np.arange(n), cmap="viridis", s=6, zorder=3)
        ax.plot(pp[:, 0], pp[:, 1], color="0.2", lw=0.8, zorder=2, gid="camera path")
        # the character: head path, body, and facing arrow
        if not track.is_static or np.ptp(head, axis=0).max() > 0:
            ax.plot(hp[:, 0], hp[:, 1], "--", color="tab:brown", lw=1.0, label="head path")
        i0 = 0
        if ax is top:
            fwd = np.array([np.sin(track.heading[i0]), 0.0, np.cos(track.heading[i0])])
            ax.add_patch(_circle(hp[i0], 0.12 * h, "tab:brown"))
            tip = on(head[i0] + 0.35 * h * fwd)
            ax.annotate("", tip, hp[i0],
                        arrowprops=dict(arrowstyle="->", color="tab:brown", lw=1.5))  # fmt: skip
        else:
            feet = hp[i0, 1] - HEAD_HEIGHT_RATIO * h
            ax.plot([hp[i0, 0]] * 2, [feet, hp[i0, 1]], color="tab:brown", lw=4)
            ax.add_patch(_circle(hp[i0], 0.065 * h, "tab:brown"))
            ax.axhline(0.0, color="0.6", lw=0.8)
        ax.plot(*pp[0], "^", color="tab:green", ms=10, label="first frame", zorder=4)
        ax.plot(*pp[-1], "s", color="tab:red", ms=9, label="last frame", zorder=4)
        for k, (frame, local) in enumerate(keyframes):
            w = on(_keyframe_world(traj, frame, local))
            ax.plot(*w, "o", mfc="none", mec="black", ms=13, mew=1.5, zorder=5,
                    label="requested keyframe" if k == 0 else None)  # fmt: skip
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    top.invert_yaxis()
    top.legend(loc="best", fontsize=8)
    fig.colorbar(points, ax=side, label="frame", shrink=0.8)

    t = np.arange(n)
    for c, name in enumerate(LOCAL_COLUMNS):
        style = "-" if c < 3 else "--"
        chan.plot(t, traj.local[:, c], style, color=CHANNEL_COLORS[c], label=name)
    for frame, local in keyframes:
        chan.scatter([frame] * 5, local, c=CHANNEL_COLORS, marker="o", s=50, edgecolors="black")
        chan.axvline(frame, color="black", lw=0.6, alpha=0.5)
    if traj.motion_length is not None and traj.motion_length < n:
        chan.axvline(traj.motion_length, color="0.5", ls=":", label="motion ends")
    chan.set_xlabel(f"frame ({traj.fps:g} fps)")
    chan.set_ylabel("x, y, z (character heights); px, py")
    chan.set_title("local channels (x right, y up, z forward of the character; screen px, py)")
    chan.legend(loc="upper right", ncol=6, fontsize=8)
    chan.grid(True, alpha=0.3)
    _plot_lens(traj, fov_ax, roll_ax)
    fig.tight_layout()
    return fig


def _plot_lens(traj: Trajectory, fov_ax, roll_ax) -> None:
    """The lens row: fov per frame (focal length on the right axis) and roll per frame."""
    t = np.arange(traj.n_frames)
    fovs, rolls = traj.fovs, traj.rolls  # (N,) degrees
    mm = focal_length_mm(fovs[[0, -1]], SENSOR_HEIGHT_MM)
    fov_ax.plot(t, fovs, color="tab:cyan", lw=1.5, gid="fov")
    fov_ax.set_title(
        f"field of view {fovs[0]:.1f}° ({mm[0]:.1f} mm) -> {fovs[-1]:.1f}° ({mm[1]:.1f} mm)",
        fontsize=10,
    )
    fov_ax.set_ylabel("vertical fov (°)")
    lo, hi = float(fovs.min()), float(fovs.max())
    pad = max(1.0, 0.1 * (hi - lo))
    fov_ax.set_ylim(max(1.0, lo - pad), min(179.0, hi + pad))
    mm_axis = fov_ax.secondary_yaxis(
        "right",
        functions=(
            lambda f: focal_length_mm(np.clip(f, 1e-3, 179.9), SENSOR_HEIGHT_MM),
            lambda m: fov_from_focal_length(np.clip(m, 1e-3, None), SENSOR_HEIGHT_MM),
        ),
    )
    mm_axis.set_ylabel(f"mm ({SENSOR_HEIGHT_MM:g} mm sensor)", fontsize=8)
    roll_ax.plot(t, rolls, color="tab:olive", lw=1.5, gid="roll")
    roll_ax.axhline(0.0, color="0.6", lw=0.8)
    roll_ax.set_title(f"roll {rolls[0]:+.1f}° -> {rolls[-1]:+.1f}°", fontsize=10)
    roll_ax.set_ylabel("roll (°)")
    span = max(5.0, float(np.abs(rolls).max()) * 1.15)
    roll_ax.set_ylim(-span, span)
    for ax in (fov_ax, roll_ax):
        ax.set_xlabel(f"frame ({traj.fps:g} fps)")
        ax.grid(True, alpha=0.3)


def save_plot(
    traj: Trajectory, path, every: int | None = None, dpi: int = 100, title: str | None = None
) -> Path:
    """Plot ``traj`` (see :func:`plot_trajectory`) and write it atomically to ``path``.

    Args:
        path: .png, .pdf or .svg file.
        every: frames between drawn frustums.
        dpi: pixels per inch for PNG (the figure is 12 x 8.5 inches).

    Returns:
        the written path.
    """
    path = check_output_path(path)
    fmt = path.suffix.lower()
    if fmt not in PLOT_SUFFIXES:
        raise InputError(
            f"{path}: unknown plot type '{path.suffix}' (use {', '.join(PLOT_SUFFIXES)})"
        )
    fig = plot_trajectory(traj, every=every, title=title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt[1:], dpi=dpi)
    return path


def _circle(centre, radius, color):
    from matplotlib.patches import Circle

    return Circle(tuple(centre), radius, fill=False, color=color, lw=1.5)


def _short(text: str, n: int) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= n else text[: n - 3] + "..."
