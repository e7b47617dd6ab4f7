"""Plots: size, not blank, keyframes read from extra, atomic write, CLI."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from cinecam.cli import main
from cinecam.errors import InputError
from cinecam.viz.plot import plot_trajectory, requested_keyframes, save_plot


def test_plot_png_size_and_content(tmp_path, shot):
    shot.extra["keyframes"] = {"start": shot.local[0].tolist(), "end": [0.9, 0.1, 0.2, 0.4, -0.2]}
    out = save_plot(shot, tmp_path / "shot.png", every=5)
    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape == (850, 1200, 3)
    assert img.std() > 20
    assert [p.name for p in tmp_path.iterdir()] == ["shot.png"]  # no temp file left


def test_plot_draws_frustums_every_n_frames(shot):
    def n_lines(every):
        fig = plot_trajectory(shot, every=every)
        return len(fig.axes[0].lines)

    # each frustum is 6 polylines; 30 frames every 5 -> 6 frustums, every 10 -> 3
    assert n_lines(5) - n_lines(10) == 6 * 3


def test_requested_keyframes_forms(shot):
    shot.extra["keyframes"] = [{"frame": 3, "local": [0, 0, 1.0, 0.1, 0.2]}]
    ((frame, kf),) = requested_keyframes(shot)
    assert frame == 3 and kf.tolist() == [0, 0, 1.0, 0.1, 0.2]
    shot.extra["keyframes"] = {"start": [0, 0, 1.0, 4.5, 0.0]}
    with pytest.raises(InputError, match="px 4.5 is outside"):
        requested_keyframes(shot)
    shot.extra["keyframes"] = {"middle": [0, 0, 1, 0, 0]}
    with pytest.raises(InputError, match="unknown key 'middle'"):
        requested_keyframes(shot)


def test_plot_cli(tmp_path, shot, capsys):
    src = tmp_path / "shot.json"
    shot.save(src)
    assert main(["plot", str(src), "-o", str(tmp_path / "a.png"), "--every", "4"]) == 0
    assert Image.open(tmp_path / "a.png").size == (1200, 850)
    assert main(["plot", str(src), "-o", str(tmp_path / "b.png"), "--every", "0"]) == 2
    assert main(["plot", str(src), "-o", str(tmp_path / "b.bmp")]) == 2
    assert main(["plot", str(src), "-o", str(tmp_path / "b.png"), "--sample", "3"]) == 2
    err = capsys.readouterr().err
    assert (
        "--every must be at least 1" in err and "unknown plot type" in err and "--sample 3" in err
    )
    assert not (tmp_path / "b.png").exists()


def _camera_path(ax) -> np.ndarray:
    (line,) = [ln for ln in ax.lines if ln.get_gid() == "camera path"]
    return np.asarray(line.get_xydata())  # (N, 2) page coordinates


def test_side_view_is_chosen_along_the_move():
    from cinecam.data.trajectory import Trajectory
    from cinecam.viz.plot import side_view

    n = 20
    # a truck across the front of the character: the camera travels along world X
    x = np.linspace(1.0, -1.0, n)  # local x (the character's right is world -X)
    local = np.stack([x, np.zeros(n), np.full(n, 1.5), np.zeros(n), np.zeros(n)], -1)
    truck = Trajectory(local, prompt="The camera trucks left.")
    across, viewer, name = side_view(truck)
    np.testing.assert_allclose(across, [1.0, 0.0, 0.0], atol=1e-9)  # travel: world +X
    np.testing.assert_allclose(viewer, [0.0, 0.0, 1.0], atol=1e-9)  # seen from the front
    assert name.startswith("from +Z")
    fig = plot_trajectory(truck)
    side = _camera_path(fig.axes[1])
    travel = np.ptp(truck.world().position[:, 0])
    assert abs(np.ptp(side[:, 0]) - travel) < 1e-6 and travel > 3.0  # the move is seen whole
    assert side[-1, 0] > side[0, 0]  # and reads left to right
    assert "from +Z" in fig.axes[1].get_title()
    # a camera that does not travel (a pan): the character's right side, as before
    pan = Trajectory(np.tile([0.3, 0.0, 1.5, 0.0, 0.0], (n, 1)))
    pan.local[:, 3] = np.linspace(-0.5, 0.5, n)
    across, viewer, name = side_view(pan)
    np.testing.assert_allclose(viewer, [-1.0, 0.0, 0.0], atol=1e-9)
    assert name == "from -X, the character's right side"


def test_plot_reads_the_lens_per_frame():
    from cinecam.data.trajectory import Trajectory
    from cinecam.viz.render import frame_camera, frustum_lines

    n = 40
    local = np.tile([0.2, 0.0, 1.5, 0.0, 0.0], (n, 1))
    lens = np.stack([np.linspace(40.0, 15.0, n), np.linspace(0.0, 20.0, n)], -1)
    traj = Trajectory(local, lens=lens)
    fig = plot_trajectory(traj)
    by_gid = {ln.get_gid(): ln for ax in fig.axes for ln in ax.lines if ln.get_gid()}
    np.testing.assert_allclose(by_gid["fov"].get_ydata(), lens[:, 0])
    np.testing.assert_allclose(by_gid["roll"].get_ydata(), lens[:, 1])
    titles = [ax.get_title() for ax in fig.axes]
    assert "field of view 40.0° (33.0 mm) -> 15.0° (91.1 mm)" in titles
    assert "roll +0.0° -> +20.0°" in titles
    # the frustums narrow with the fov: far-rectangle width ~ tan(fov / 2)
    poses = traj.world()
    width = [np.linalg.norm(np.diff(frustum_lines(frame_camera(poses, i), 1.0)[4][:2], axis=0))
             for i in (0, n - 1)]  # fmt: skip
    np.testing.assert_allclose(
        width[1] / width[0], np.tan(np.radians(7.5)) / np.tan(np.radians(20))
    )
