"""The closed-form screen-position solve and the projection, in world coordinates."""

import numpy as np
import pytest

from cinecam.errors import InputError
from cinecam.geometry.camera import (
    camera_from_world_points,
    framing_reachable,
    project,
    project_with_depth,
    solve_orientation,
)
from cinecam.geometry.rotations import matrix_roll, yaw_pitch_to_matrix


def _solve_and_project(cam, head, screen, fov=45.0, aspect=16 / 9, fallback=0.0):
    yaw, pitch = solve_orientation(cam, head, screen, fov, aspect, fallback_yaw=fallback)
    R = yaw_pitch_to_matrix(yaw, pitch)
    return yaw, pitch, R, project(head, cam, R, fov, aspect)


@pytest.mark.parametrize("fov,aspect", [(45.0, 16 / 9), (30.0, 1.0), (70.0, 2.39)])
def test_random_world_solve_projects_back(fov, aspect):
    rng = np.random.default_rng(0)
    n = 20000
    head = rng.uniform(-5, 5, (n, 3))
    direction = rng.normal(size=(n, 3))
    direction[:, 1] *= 0.6  # keep most views away from vertical
    cam = (
        head + rng.uniform(0.05, 8, (n, 1)) * direction / np.linalg.norm(direction, axis=1)[:, None]
    )
    screen = rng.uniform(-1, 1, (n, 2))
    ok = framing_reachable(cam, head, screen, fov, aspect)
    _, pitch, R, back = _solve_and_project(cam, head, screen, fov, aspect)
    _, depth = project_with_depth(head, cam, R, fov, aspect)
    assert ok.mean() > 0.8  # wide, very wide images cannot reach every corner near vertical
    assert np.abs(back - screen)[ok].max() < 1e-9
    assert np.all(depth[ok] > 0)
    # Unreachable framings still give an upright, roll-free camera with finite numbers.
    assert np.all(np.isfinite(back)) and np.all(np.abs(pitch) <= np.pi / 2)
    assert np.abs(matrix_roll(R)).max() < 1e-14


def test_centre_of_screen_is_optical_axis():
    cam = np.array([[1.0, 2.0, 3.0]])
    head = np.array([[-1.0, 1.5, 0.0]])
    _, _, R, back = _solve_and_project(cam, head, np.zeros((1, 2)))
    forward = -R[0, :, 2]
    v = (head - cam)[0] / np.linalg.norm(head - cam)
    assert np.allclose(forward, v, atol=1e-14)
    assert np.allclose(back, 0.0, atol=1e-14)


def test_top_of_screen_is_above_the_optical_axis():
    cam = np.array([[0.0, 1.6, 3.0]])
    head = np.array([[0.0, 1.6, 0.0]])
    _, pitch, R, back = _solve_and_project(cam, head, np.array([[0.0, -0.5]]))
    pc = camera_from_world_points(head, cam, R)
    assert pc[0, 1] > 0  # camera +Y is up: the head is in the top half
    assert pitch[0] < 0  # so the camera tilts down below the head
    assert np.allclose(back, [[0.0, -0.5]])


def test_right_of_screen_is_camera_right():
    cam = np.array([[0.0, 1.6, 3.0]])
    head = np.array([[0.0, 1.6, 0.0]])
    _, _, R, _ = _solve_and_project(cam, head, np.array([[0.5, 0.0]]))
    assert camera_from_world_points(head, cam, R)[0, 0] > 0


def test_looking_down_and_up():
    head = np.zeros((2, 3))
    cam = np.array([[0.0, 1.0, 2.0], [0.0, -1.0, 2.0]])  # above, below
    _, pitch, _, _ = _solve_and_project(cam, head, np.zeros((2, 2)))
    assert pitch[0] < 0 and pitch[1] > 0


def test_frame_edges_are_exact():
    corners = np.array(
        [[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [1.0, 0.0], [0.0, -1.0]]
    )
    n = len(corners)
    cam = np.tile([[0.5, 2.0, 2.0]], (n, 1))
    head = np.tile([[0.0, 1.0, 0.0]], (n, 1))
    assert framing_reachable(cam, head, corners).all()
    _, _, _, back = _solve_and_project(cam, head, corners)
    assert np.abs(back - corners).max() < 1e-12


def test_straight_above_uses_fallback_yaw():
    cam = np.array([[0.0, 3.0, 0.0], [0.0, -3.0, 0.0]])
    head = np.zeros((2, 3))
    yaw, pitch, R, back = _solve_and_project(cam, head, np.zeros((2, 2)), fallback=0.7)
    assert np.allclose(yaw, 0.7) and np.allclose(pitch, [-np.pi / 2, np.pi / 2])
    assert np.allclose(back, 0.0, atol=1e-12)
    # The head can still sit off-centre vertically when it is straight below.
    _, _, _, back = _solve_and_project(cam[:1], head[:1], np.array([[0.0, 0.4]]))
    assert np.allclose(back, [[0.0, 0.4]])


def test_unreachable_framing_is_finite_and_flagged():
    # Straight above with the head at the right edge: roll 0 cannot do it.
    cam = np.array([[0.0, 3.0, 0.0], [1e-7, 3.0, 0.0]])
    head = np.zeros((2, 3))
    screen = np.array([[1.0, 0.0], [0.9, 0.9]])
    assert not framing_reachable(cam, head, screen).any()
    yaw, pitch, R, back = _solve_and_project(cam, head, screen)
    for a in (yaw, pitch, R, back):
        assert np.all(np.isfinite(a))


def test_camera_at_the_target_is_an_error():
    with pytest.raises(InputError, match="frame 1: camera is"):
        solve_orientation(np.array([[0, 0, 1.0], [1, 1, 1.0]]), np.ones((2, 3)), np.zeros((2, 2)))


@pytest.mark.parametrize(
    "cam,head,screen,match",
    [
        (np.zeros((2, 2)), np.ones((2, 3)), np.zeros((2, 2)), "camera positions must have shape"),
        (np.zeros((2, 3)), np.ones((2, 3)), np.zeros((2, 3)), "screen must have shape"),
        (np.zeros((2, 3)), np.ones((3, 3)), np.zeros((2, 2)), "counts differ"),
        (np.full((1, 3), np.nan), np.ones((1, 3)), np.zeros((1, 2)), "non-finite"),
        (np.zeros((1, 3)), np.ones((1, 3)), np.array([[np.inf, 0]]), "non-finite"),
    ],
)
def test_bad_input(cam, head, screen, match):
    with pytest.raises(InputError, match=match):
        solve_orientation(cam, head, screen)


def test_bad_intrinsics():
    with pytest.raises(InputError, match="fov"):
        solve_orientation(np.zeros((1, 3)), np.ones((1, 3)), np.zeros((1, 2)), fov_deg=180.0)
    with pytest.raises(InputError, match="aspect"):
        solve_orientation(np.zeros((1, 3)), np.ones((1, 3)), np.zeros((1, 2)), aspect=-1.0)


def test_points_behind_the_camera_have_negative_depth():
    cam = np.zeros((1, 3))
    R = yaw_pitch_to_matrix(np.zeros(1), np.zeros(1))  # looks down -Z
    screen, depth = project_with_depth(np.array([[0.0, 0.0, 2.0]]), cam, R)
    assert depth[0] < 0 and np.all(np.isfinite(screen))
    screen, depth = project_with_depth(np.array([[1.0, 0.0, 0.0]]), cam, R)  # depth exactly 0
    assert depth[0] == 0 and np.all(np.isfinite(screen))


# ----- per-frame field of view and roll -------------------------------------------------------


def test_roll_sign_top_of_the_camera_goes_left():
    """roll > 0 turns the camera counter-clockwise seen from behind: its up vector leans to
    its left (world -X for a camera looking down -Z), and a world-horizontal line through the
    image centre falls to the right."""
    from cinecam.geometry.rotations import matrix_to_yaw_pitch_roll, yaw_pitch_roll_to_matrix

    R = yaw_pitch_roll_to_matrix(0.0, 0.0, np.radians(20.0))
    up = R[:, 1]
    assert up[0] < 0 and up[1] > 0
    cam = np.zeros((2, 3))
    points = np.array([[1.0, 0.0, -5.0], [-1.0, 0.0, -5.0]])  # right and left of the centre
    screen = project(points, cam, np.stack([R, R]))
    assert screen[0, 1] > 0 > screen[1, 1]  # the right end is lower in the image (py down)
    y, p, r = matrix_to_yaw_pitch_roll(R)
    assert abs(np.degrees(r) - 20.0) < 1e-12


def test_solve_with_roll_and_per_frame_fov_is_exact():
    from cinecam.geometry.rotations import yaw_pitch_roll_to_matrix

    rng = np.random.default_rng(3)
    n = 200
    cam = rng.normal(size=(n, 3)) * 3
    head = rng.normal(size=(n, 3)) * 0.2
    screen = rng.uniform(-0.6, 0.6, (n, 2))
    fov = rng.uniform(10, 100, n)
    roll = np.radians(rng.uniform(-60, 60, n))
    yaw, pitch = solve_orientation(cam, head, screen, fov, roll=roll)
    ok = framing_reachable(cam, head, screen, fov, roll=roll)
    seen = project(head, cam, yaw_pitch_roll_to_matrix(yaw, pitch, roll), fov)
    assert ok.mean() > 0.9
    assert np.abs(seen - screen)[ok].max() < 1e-9


def test_top_shot_and_worms_eye_are_exact():
    from cinecam.geometry.character import world_from_local

    local = np.array([[0.0, 1.5, 0.0, 0.0, 0.0], [0.0, -0.6, 0.0, 0.0, 0.0]])  # above, below
    poses = world_from_local(local, fov_deg=60.0)
    assert np.abs(poses.screen() - local[:, 3:5]).max() < 1e-12
    from cinecam.geometry.rotations import matrix_to_yaw_pitch

    _, pitch = matrix_to_yaw_pitch(poses.rotation)
    assert np.allclose(np.degrees(pitch), [-90.0, 90.0])


def test_bad_per_frame_fov_shape():
    from cinecam.geometry.camera import pixel_rays

    with pytest.raises(InputError, match="one number or 3"):
        pixel_rays(np.zeros((3, 2)), np.array([40.0, 50.0]))
