"""Preview videos: frame count, size, not blank, and the camera view frames the head as asked."""

from __future__ import annotations

import io
import sys

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from cinecam.cli import main
from cinecam.errors import InputError
from cinecam.viz.preview import PreviewLayout, parse_size, preview_frames, write_preview
from cinecam.viz.render import HEAD_COLOR

SIZE = (480, 160)


def head_centre(panel: np.ndarray, tol: int) -> tuple[float, float]:
    mask = np.all(np.abs(panel.astype(int) - np.array(HEAD_COLOR)) <= tol, axis=-1)
    vs, us = np.nonzero(mask)
    assert us.size > 10, "no head in the camera view"
    return float(np.median(us)), float(np.median(vs))


def check_view(frame: np.ndarray, layout: PreviewLayout, px: float, py: float, tol: int, slack):
    x, y, w, h = layout.view
    u, v = head_centre(frame[y : y + h, x : x + w], tol)
    assert abs(u - (px + 1) / 2 * w) <= slack and abs(v - (py + 1) / 2 * h) <= slack


def test_preview_frames_layout_and_framing(make_orbit):
    traj = make_orbit(n=6, px=0.4, py=-0.2)
    layout = PreviewLayout.make(SIZE, traj.aspect)
    frames = list(preview_frames(traj, SIZE))
    assert len(frames) == 6
    for f in frames:
        assert f.shape == (SIZE[1], SIZE[0], 3)
        ox, oy, ow, oh = layout.overview
        assert f[oy : oy + oh, ox : ox + ow].std() > 5  # the overview is not blank
        check_view(f, layout, 0.4, -0.2, tol=0, slack=2.0)
    # the frame counter in the banner changes from frame to frame
    assert np.any(frames[0][: layout.banner] != frames[-1][: layout.banner])


def test_mp4_has_every_frame(tmp_path, make_orbit):
    traj = make_orbit(n=20, px=-0.4, py=0.3)
    out = write_preview(traj, tmp_path / "shot.mp4", size=SIZE)
    n, _ = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert n == 20
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert tuple(meta["size"]) == SIZE
    frames = [np.frombuffer(b, np.uint8).reshape(SIZE[1], SIZE[0], 3) for b in reader]
    assert len(frames) == 20
    layout = PreviewLayout.make(SIZE, traj.aspect)
    for f in (frames[0], frames[-1]):
        assert f.std() > 10
        check_view(f, layout, -0.4, 0.3, tol=20, slack=4.0)  # lossy video: colour tolerance
    assert [p.name for p in tmp_path.iterdir()] == ["shot.mp4"]


def test_gif_frame_rate_skips_frames(tmp_path, make_orbit):
    traj = make_orbit(n=30)
    out = write_preview(traj, tmp_path / "shot.gif", size=(320, 120), fps=10)
    with Image.open(out) as im:
        assert im.size == (320, 120)
        assert im.n_frames == 10  # 1 s of 30 fps shown at 10 fps
        assert im.info["duration"] == 100
        im.seek(5)
        assert np.asarray(im.convert("RGB")).std() > 10


def test_sizes_and_cli_errors(tmp_path, shot, capsys):
    assert parse_size("640x200") == (640, 200)
    for bad in ("640", "641x200", "10x10", "axb"):
        with pytest.raises(InputError):
            parse_size(bad)
    src = tmp_path / "shot.json"
    shot.save(src)
    assert main(["preview", str(src), "-o", str(tmp_path / "a.avi")]) == 2
    assert main(["preview", str(src), "-o", str(tmp_path / "a.gif"), "--size", "63x64"]) == 2
    assert "unknown preview type" in capsys.readouterr().err
    assert (
        main(["preview", str(src), "-o", str(tmp_path / "a.gif"), "--size", "128x64", "--fps", "5"])
        == 0
    )
    with Image.open(tmp_path / "a.gif") as im:
        assert im.size == (128, 64) and im.n_frames == 5


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal (the progress bar shows only on one)."""

    def isatty(self) -> bool:
        return True


def test_preview_reports_progress_on_a_terminal_only(tmp_path, make_orbit, monkeypatch, capsys):
    monkeypatch.delenv("CINECAM_PROGRESS", raising=False)
    src = tmp_path / "shot.json"
    make_orbit(n=12).save(src)
    args = ["preview", str(src), "-o", str(tmp_path / "a.gif"), "--size", "128x64"]
    assert main(args) == 0
    assert capsys.readouterr().err == ""  # not a terminal (a pipe, a log, pytest): no bar
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    assert main(args) == 0
    bar = term.getvalue()
    assert "preview:" in bar and "/12" in bar and "frame" in bar


def test_preview_camera_view_tilts_the_horizon_by_the_roll(make_orbit):
    from cinecam.data.trajectory import Trajectory
    from cinecam.viz.render import HORIZON_COLOR, frame_camera, horizon_points, lens_text

    n = 3
    local = np.tile([0.2, 0.0, 1.5, 0.0, 0.0], (n, 1))
    lens = np.array([[45.0, 0.0], [30.0, 12.0], [60.0, -25.0]])
    traj = Trajectory(local, lens=lens, prompt="A dutch angle.")
    size = (960, 300)
    layout = PreviewLayout.make(size, traj.aspect)
    x, y, w, h = layout.view
    for i, f in enumerate(preview_frames(traj, size)):
        view = f[y : y + h, x : x + w].astype(int)
        ys, xs = np.nonzero(np.all(np.abs(view - np.array(HORIZON_COLOR)) <= 10, axis=-1))
        assert xs.size > 0.8 * w
        tilt = np.degrees(np.arctan(np.polyfit(xs, ys, 1)[0]))
        assert abs(tilt - lens[i, 1]) < 1.0, (i, tilt)  # falls to the right for roll > 0
        ends = horizon_points(frame_camera(traj.world(), i))
        assert ends is not None and abs(ends[0, 1] + ends[1, 1]) < 1e-9  # level camera, centred
        check_view(f, layout, 0.0, 0.0, tol=0, slack=2.0)  # the head still where it is asked
    assert lens_text(30.0, 12.0) == "fov 30.0° (44.8 mm on 24 mm) roll +12.0°"


@pytest.mark.slow
def test_preview_bar_in_a_real_terminal(tmp_path, make_orbit):
    """``cinecam preview`` in a pseudo-terminal of 100 x 30 characters draws its bar."""
    import fcntl
    import os
    import pty
    import struct
    import termios

    src = tmp_path / "shot.json"
    make_orbit(n=8).save(src)
    argv = [sys.executable, "-m", "cinecam.cli", "preview", str(src), "-o", str(tmp_path / "a.gif"),
            "--size", "128x64"]  # fmt: skip
    pid, fd = pty.fork()
    if pid == 0:  # the child: run the command with the pty as its terminal
        fcntl.ioctl(0, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 100, 0, 0))
        os.environ.pop("CINECAM_PROGRESS", None)
        os.execv(sys.executable, argv)
    out = b""
    while True:
        try:
            chunk = os.read(fd, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        out += chunk
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0, out
    text = out.decode("utf-8", "replace")
    assert "preview:" in text and "/8 [" in text and "frame" in text and "wrote" in text
