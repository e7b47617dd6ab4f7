"""The offline HTML viewer: self-contained, safe to embed any prompt, plays from file://."""

from __future__ import annotations

import io
import json
import re
import time

import numpy as np
import pytest
from PIL import Image

from cinecam.cli import main
from cinecam.errors import InputError
from cinecam.viz.html_viewer import viewer_html, write_viewer


def embedded(text: str) -> dict:
    m = re.search(r'<script type="application/json" id="cinecam-data">(.*?)</script>', text, re.S)
    return json.loads(m.group(1))


def test_html_embeds_the_data_and_nothing_external(shot):
    shot.prompt = "A </script><script>alert(1)</script> shot <!-- x"
    text = viewer_html([shot, shot])
    assert text.count("</script>") == 2  # the data element and the viewer's script only
    assert not re.search(r"(src|href)\s*=", text)
    assert "http://" not in text and "https://" not in text
    data = embedded(text)
    assert len(data["shots"]) == 2 and data["shots"][0]["prompt"] == shot.prompt
    poses = shot.world()
    np.testing.assert_allclose(data["shots"][0]["position"], poses.position, atol=1e-6)
    np.testing.assert_allclose(data["shots"][0]["quaternion"], poses.quaternion, atol=1e-6)
    with pytest.raises(InputError):
        viewer_html([])


def test_view_cli(tmp_path, shot):
    src = tmp_path / "shot.json"
    shot.save(src)
    assert main(["view", str(src), "--html", str(tmp_path / "shot.html")]) == 0
    assert embedded((tmp_path / "shot.html").read_text())["shots"][0]["local"][0][3] == 0.4
    assert main(["view", str(src), "--html", str(tmp_path / "shot.txt")]) == 2


def test_viewer_plays_offline_from_file(tmp_path, shot, browser_context):
    path = write_viewer(shot, tmp_path / "shot.html")
    ctx = browser_context()
    blocked, requests, errors = [], [], []

    def route(r):
        if r.request.url.startswith("file://"):
            r.continue_()
        else:
            blocked.append(r.request.url)
            r.abort()

    ctx.route("**/*", route)
    ctx.on("request", lambda req: requests.append(req.url))
    try:
        page = ctx.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(path.resolve().as_uri())
        counter = page.locator("#frame")
        assert counter.text_content().startswith("frame 1 / 30")
        page.click("#play")
        seen = set()
        deadline = time.monotonic() + 10.0
        while not counter.text_content().startswith("frame 30 /"):  # the page's CSP forbids eval
            seen.add(counter.text_content().split()[1])
            assert time.monotonic() < deadline, f"playback stalled after frames {sorted(seen)}"
            page.wait_for_timeout(50)
        assert len(seen) >= 3  # it played through intermediate frames
        assert page.text_content("#play") == "Play"  # stopped at the end
        page.locator("#scrub").fill("10")
        assert counter.text_content().startswith("frame 11 / 30")
        before = page.screenshot()
        page.check("#through")
        after = page.screenshot()
        assert before != after  # the look-through view differs from the overview
        img = np.asarray(Image.open(io.BytesIO(after)).convert("RGB"))
        assert img.std() > 10
    finally:
        ctx.close()
    assert errors == []
    assert blocked == []
    assert requests and all(u.startswith("file://") for u in requests)


def zoom_roll_shot(n: int = 30):
    """A static camera that zooms in from 40 to 15 degrees while rolling to +20 degrees."""
    from cinecam.data.trajectory import Trajectory

    local = np.tile([0.2, 0.0, 1.5, 0.0, 0.0], (n, 1))
    lens = np.stack([np.linspace(40.0, 15.0, n), np.linspace(0.0, 20.0, n)], -1)
    return Trajectory(local, lens=lens, prompt="The camera zooms in and rolls.")


def test_html_embeds_the_lens_per_frame():
    traj = zoom_roll_shot()
    data = embedded(viewer_html([traj]))
    assert data["sensor_height_mm"] == 24.0
    np.testing.assert_allclose(data["shots"][0]["fov_deg"], traj.fovs, atol=1e-6)
    np.testing.assert_allclose(data["shots"][0]["roll_deg"], traj.rolls, atol=1e-6)
    np.testing.assert_allclose(data["shots"][0]["quaternion"], traj.world().quaternion, atol=1e-6)


def test_viewer_reads_the_lens_and_tilts_the_horizon(tmp_path, browser_context):
    from cinecam.viz.render import lens_text

    traj = zoom_roll_shot()
    path = write_viewer(traj, tmp_path / "zoom.html")
    ctx = browser_context()
    try:
        page = ctx.new_page()
        page.goto(path.resolve().as_uri())
        lens = page.locator("#lens")
        assert lens.text_content() == lens_text(40.0, 0.0)
        page.locator("#scrub").fill("29")
        assert lens.text_content() == lens_text(15.0, 20.0)
        page.check("#through")
        img = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)
        ys, xs = np.nonzero(np.all(np.abs(img - np.array([250, 220, 60])) <= 40, axis=-1))
        assert xs.size > 100, "no horizon drawn"
        slope = np.polyfit(xs, ys, 1)[0]  # pixel rows grow downwards
        assert abs(np.degrees(np.arctan(slope)) - 20.0) < 1.5  # falls to the right by the roll
    finally:
        ctx.close()
