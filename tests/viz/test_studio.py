"""The studio: axis conversions, keyframes from words / numbers / gizmo, and a real browser."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from PIL import Image

pytest.importorskip("viser")

from cinecam.data.trajectory import Trajectory  # noqa: E402
from cinecam.errors import InputError  # noqa: E402
from cinecam.geometry.character import CharacterTrack  # noqa: E402
from cinecam.geometry.rotations import quaternion_to_matrix, yaw_pitch_to_quaternion  # noqa: E402
from cinecam.pipeline.inputs import framing_keyframe  # noqa: E402
from cinecam.viz.render import HEAD_COLOR, framing_view  # noqa: E402
from cinecam.viz.studio import (  # noqa: E402
    DEFAULT_PROMPT,
    PromptReading,
    Studio,
    StudioConfig,
    camera_view_image,
    gltf_from_opencv,
    keyframe_from_camera,
    markdown_text,
    opencv_from_gltf,
    parse_keyframe_numbers,
    recorded_prompt_warnings,
    viser_camera_wxyz,
    xyzw_from_wxyz,
)


def test_opencv_frustum_axes_match_gltf_camera():
    q = yaw_pitch_to_quaternion(np.array([0.3, -2.0]), np.array([0.2, -0.5]))  # (2, 4) xyzw
    R_gl = quaternion_to_matrix(q)
    R_cv = opencv_from_gltf(R_gl)
    # the same viewing direction, up and right: glTF looks down -Z with +Y up, OpenCV looks
    # down +Z with +Y down
    np.testing.assert_allclose(R_cv[..., :, 2], -R_gl[..., :, 2], atol=1e-12)
    np.testing.assert_allclose(-R_cv[..., :, 1], R_gl[..., :, 1], atol=1e-12)
    np.testing.assert_allclose(R_cv[..., :, 0], R_gl[..., :, 0], atol=1e-12)
    np.testing.assert_allclose(gltf_from_opencv(R_cv), R_gl, atol=1e-12)
    assert np.allclose(np.linalg.det(R_cv), 1.0)
    # viser's wxyz quaternion is that OpenCV rotation
    wxyz = viser_camera_wxyz(q)
    np.testing.assert_allclose(quaternion_to_matrix(xyzw_from_wxyz(wxyz)), R_cv, atol=1e-12)


def test_keyframe_numbers_and_gizmo():
    assert parse_keyframe_numbers("0, 0.1, 1.5, 0.2, -0.3", "start keyframe").tolist() == [
        0, 0.1, 1.5, 0.2, -0.3
    ]  # fmt: skip
    with pytest.raises(InputError, match="start keyframe: screen x 4.4 is outside"):
        parse_keyframe_numbers("0 0 1.5 4.4 0", "start keyframe")
    with pytest.raises(InputError, match="expected 5 numbers"):
        parse_keyframe_numbers("0 0 a", "end keyframe")
    # a gizmo placed at a keyframe's camera gives that keyframe back
    kf = framing_keyframe(["medium", "high", "left_front", "right", "bottom"])
    traj = Trajectory(kf[None])
    poses = traj.world()
    track = CharacterTrack.static()
    back = keyframe_from_camera(
        poses.position[0], viser_camera_wxyz(poses.quaternion[0]), track, 1.8
    )
    np.testing.assert_allclose(back, kf, atol=1e-9)
    # turned around, the gizmo does not see the character
    R_cv = opencv_from_gltf(poses.rotation[0]) @ np.diag([-1.0, 1.0, -1.0])  # yaw by pi
    from cinecam.geometry.rotations import matrix_to_quaternion
    from cinecam.viz.studio import wxyz_from_xyzw

    away = wxyz_from_xyzw(matrix_to_quaternion(R_cv))
    with pytest.raises(InputError, match="behind the camera"):
        keyframe_from_camera(poses.position[0], away, track, 1.8)


def test_prompt_reading_lists_the_clauses_and_the_pipelines_warnings(tiny_run, embedding_cache):
    from cinecam.pipeline import CameraPipeline

    pipe = CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)
    slots = pipe.clause_slots
    # clauses as a list are the model's own (a typed string goes through the prompt reader)
    prompt = [f"Bananas number {k} [click](javascript:x)." for k in range(slots + 2)]
    with recorded_prompt_warnings() as messages:
        (traj,) = pipe(prompt, num_samples=1, seed=0, steps=2)
    reading = PromptReading.of(traj, messages)
    assert len(reading.clauses) == slots and len(reading.dropped) == 2
    assert reading.clauses[0].startswith("Bananas number 0")
    assert any("the model reads the first" in w for w in reading.warnings)
    assert any("no word of the English camera language" in w for w in reading.warnings)
    text = reading.markdown()
    assert f"conditions on {slots} clause(s)" in text and "*Not read* (2)" in text
    assert "Warnings:" in text and "camera language" in text
    assert "](" not in text and "\\[click\\]\\(javascript" in text  # user text is never markup
    # a prompt in the camera language reads without a warning
    with recorded_prompt_warnings() as messages:
        (traj,) = pipe(DEFAULT_PROMPT, num_samples=1, seed=0, steps=2)
    reading = PromptReading.of(traj, messages)
    assert reading.warnings == () and "No warnings." in reading.markdown()
    assert reading.clauses == (
        "The camera pushes in on the character.",
        "The character is on the right of the frame.",
    )
    assert markdown_text("a <b>*x*</b>") == "a \\<b\\>\\*x\\*\\</b\\>"
    # the prompt reader's lines come first: the reading and what the model cannot make
    from cinecam.text.reader import read_prompt

    r = read_prompt("zoom in on her, banana spaceship")
    text = PromptReading.of(traj, (), r).markdown()
    assert "reading: zoom in" in text and "ignored: 'banana spaceship'" in text
    assert "not supported by this model: zoom in" in text


def test_camera_view_is_at_the_shots_aspect_with_thirds(make_orbit):
    traj = make_orbit(n=4, px=1 / 3, py=-1 / 3)  # the head on a thirds crossing
    traj.aspect = 2.39
    img = camera_view_image(traj, traj.world(), 2, width=478)
    assert img.shape == (200, 478, 3)
    # the guides: bright lines at a third and two thirds of each side
    for col in (159, 318):
        assert img[:, col].mean() > img[:, col + 3].mean() + 20
    for row in (66, 133):
        assert img[row].mean() > img[row + 3].mean() + 20
    mask = np.all(np.abs(img.astype(int) - np.array(HEAD_COLOR)) <= 30, axis=-1)
    vs, us = np.nonzero(mask)
    assert us.size > 10
    assert abs(np.median(us) - 2 / 3 * 478) <= 3 and abs(np.median(vs) - 1 / 3 * 200) <= 3


def test_camera_view_shows_the_frames_lens():
    from cinecam.viz.render import HORIZON_COLOR

    n = 2
    local = np.tile([0.2, 0.0, 1.5, 0.0, 0.0], (n, 1))
    traj = Trajectory(local, lens=np.array([[45.0, 0.0], [20.0, 15.0]]))
    poses = traj.world()
    heads = []
    for i, roll in enumerate((0.0, 15.0)):
        img = camera_view_image(traj, poses, i).astype(int)
        ys, xs = np.nonzero(np.all(np.abs(img - np.array(HORIZON_COLOR)) <= 12, axis=-1))
        assert xs.size > 0.8 * img.shape[1]
        assert abs(np.degrees(np.arctan(np.polyfit(xs, ys, 1)[0])) - roll) < 1.0
        heads.append(np.all(np.abs(img - np.array(HEAD_COLOR)) <= 30, axis=-1).sum())
    assert heads[1] > 3 * heads[0]  # zoomed in from 45 to 20 degrees: the head is larger


def test_framing_view_sees_every_point():
    from cinecam.geometry.camera import project_with_depth, solve_orientation
    from cinecam.geometry.rotations import yaw_pitch_to_matrix

    rng = np.random.default_rng(0)
    pts = rng.normal(size=(50, 3)) * [3.0, 0.5, 1.0] + [1.0, 1.0, -2.0]
    for fov, aspect in ((0.8, 1.33), (1.3, 0.5), (0.4, 3.0)):
        pos, target = framing_view(pts, fov, aspect)
        yaw, pitch = solve_orientation(pos[None], target[None], np.zeros((1, 2)),
                                       math.degrees(fov), aspect)  # fmt: skip
        R = np.repeat(yaw_pitch_to_matrix(yaw, pitch), len(pts), 0)
        screen, depth = project_with_depth(pts, np.repeat(pos[None], len(pts), 0), R,
                                           math.degrees(fov), aspect)  # fmt: skip
        assert np.all(depth > 0) and np.abs(screen).max() < 1.0


# ----- in a real browser ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def studio(tiny_run, embedding_cache):
    from cinecam.pipeline import CameraPipeline

    pipe = CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)
    app = Studio(pipe, StudioConfig(port=0, max_samples=4))
    yield app
    app.stop()


def field(page, label: str):
    """The input of the GUI row labelled ``label`` (viser's labels are not tied to inputs)."""
    row = page.locator("div.mantine-Flex-root", has=page.locator("label", has_text=label)).first
    return row.locator("input, textarea.mantine-Textarea-input").first


def screenshot(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)


def open_studio(browser_context, studio):
    ctx = browser_context(accept_downloads=True)
    page = ctx.new_page()
    page.goto(studio.url)
    page.get_by_role("button", name="Generate").wait_for(timeout=20000)
    page.get_by_text("Ready.").wait_for(timeout=20000)
    return ctx, page


def test_studio_generates_and_shows_the_shot(studio, browser_context):
    ctx, page = open_studio(browser_context, studio)
    try:
        page.wait_for_timeout(500)
        before = screenshot(page)
        page.locator("textarea.mantine-Textarea-input").fill("The camera pulls out.")
        field(page, "Samples").fill("2")
        page.get_by_role("button", name="Generate").click()
        page.get_by_text("Generated 2 sample(s)").wait_for(timeout=60000)
        page.wait_for_timeout(1000)  # let the scene update reach the canvas
        after = screenshot(page)
        assert after.std() > 10  # not blank
        assert np.abs(after - before).mean() > 1.0  # the new paths and frustum are in the scene
        session = studio.sessions[max(studio.sessions)]
        assert [t.prompt for t in session.trajectories] == ["The camera pulls out."] * 2
        # download the picked sample
        page.get_by_text("Download", exact=True).click()
        with page.expect_download(timeout=20000) as dl:
            page.get_by_role("button", name="Download sample").click()
        assert dl.value.suggested_filename == "cinecam_sample1.json"
        Trajectory.load(dl.value.path().rename(dl.value.path().with_suffix(".json")))
    finally:
        ctx.close()


def _near(img: np.ndarray, color, tol: int = 40) -> int:
    return int(np.all(np.abs(img - np.array(color)) <= tol, axis=-1).sum())


def test_studio_starts_legible_and_shows_how_the_prompt_was_read(studio, browser_context):
    from cinecam.viz.studio import SAMPLE_COLORS

    ctx, page = open_studio(browser_context, studio)
    try:
        # before any Generate: the example shot's path and camera around the character
        page.get_by_text("Example shot").wait_for(timeout=60000)
        page.get_by_text("conditions on 2 clause(s)").first.wait_for(timeout=10000)
        session = studio.sessions[max(studio.sessions)]
        assert session.trajectories == [] and len(session.shown) == 1
        page.wait_for_timeout(3000)  # the scene fades in
        img = screenshot(page)
        scene = img[160:, :860]  # the 3D view below viser's notice, left of the controls
        assert _near(scene, SAMPLE_COLORS[0]) > 20, "the example's path is not visible"
        assert _near(scene, (230, 30, 40)) > 100, "the camera frustum is not visible"
        assert _near(scene, (60, 96, 160), 60) > 2000, "the character is not visible"
        assert _near(scene, (236, 188, 150)) > 300, "the character's head is not visible"
        page.get_by_text("Frame 1: fov").first.wait_for(timeout=10000)  # the frame's lens
        # the camera view at the shot's aspect
        shown = session.view_image.image
        assert abs(shown.shape[1] / shown.shape[0] - session.shown[0].aspect) < 0.02
        # a prompt the model does not read as camera language: the page says so
        page.locator("textarea.mantine-Textarea-input").fill("Bananas in pyjamas.")
        field(page, "Samples").fill("1")
        page.wait_for_timeout(300)
        page.get_by_role("button", name="Generate").click()
        page.get_by_text("Generated 1 sample(s)").wait_for(timeout=60000)
        page.get_by_text("How the prompt was read").first.wait_for(timeout=10000)
        page.get_by_text("no word of the English camera language").first.wait_for(timeout=10000)
        assert session.shown is session.trajectories
    finally:
        ctx.close()


def test_studio_bad_input_shows_a_message_and_keeps_serving(studio, browser_context):
    ctx, page = open_studio(browser_context, studio)
    try:
        prompt = page.locator("textarea.mantine-Textarea-input")
        generate = page.get_by_role("button", name="Generate")
        prompt.fill("   ")
        generate.click()
        page.get_by_text("prompt is empty").first.wait_for(timeout=10000)
        # a start keyframe that puts the head outside the frame
        prompt.fill("The camera pushes in.")
        page.get_by_text("Start keyframe").click()
        field(page, "Set by").click()
        page.get_by_role("option", name="numbers").click()
        numbers = field(page, "x, y, z, px, py")
        numbers.fill("0, 0, 1.5, 4.4, 0")
        page.wait_for_timeout(300)
        generate.click()
        page.get_by_text("start keyframe: screen x 4.4 is outside [-4, 4]").first.wait_for(
            timeout=10000
        )
        numbers.fill("0, 0, 1.5, 0.4, 0")
        # more samples than the cap: the request is refused or held to the cap
        field(page, "Samples").fill("9")
        page.wait_for_timeout(300)
        generate.click()
        page.get_by_text("Generated").or_(page.get_by_text("samples must be")).first.wait_for(
            timeout=60000
        )
        session = studio.sessions[max(studio.sessions)]
        assert len(session.trajectories) <= 4
        # the server still serves: a fixed request goes through
        field(page, "Samples").fill("1")
        page.wait_for_timeout(300)
        generate.click()
        page.get_by_text("Generated 1 sample(s)").wait_for(timeout=60000)
        np.testing.assert_allclose(session.trajectories[0].extra["keyframes"]["start"],
                                   [0, 0, 1.5, 0.4, 0])  # fmt: skip
    finally:
        ctx.close()


def test_studio_cli_refuses_bad_options(capsys):
    from cinecam.cli import main

    assert main(["studio", "--model", "/nonexistent/model", "--port", "0"]) == 2
    assert main(["studio", "--port", "70000"]) == 2
    err = capsys.readouterr().err
    assert "no such shipped model" in err and "--port must be in [0, 65535]" in err
