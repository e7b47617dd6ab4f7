"""Local 5-DoF frames <-> world camera poses around static and walking characters."""

import numpy as np
import pytest

from cinecam.errors import InputError
from cinecam.geometry.camera import camera_from_world_points, project
from cinecam.geometry.character import (
    CharacterTrack,
    check_local,
    local_from_world,
    world_from_local,
)
from cinecam.geometry.conventions import spherical_to_cartesian
from cinecam.geometry.rotations import matrix_to_yaw_pitch, quaternion_to_matrix

UP = np.array([0.0, 1.0, 0.0])


def _frames(d, phi, theta, px=0.0, py=0.0):
    xyz = np.atleast_2d(spherical_to_cartesian(d, phi, theta))
    screen = np.broadcast_to(np.array([px, py], float), (len(xyz), 2))
    return np.concatenate([xyz, screen], axis=1)


def _random_local(rng, n, screen_range):
    d = rng.uniform(0.1, 4.0, n)
    phi = rng.uniform(0.25 * np.pi, 0.75 * np.pi, n)
    theta = rng.uniform(0.0, 2 * np.pi, n)
    lo, hi = screen_range
    screen = rng.uniform(lo, hi, (n, 2)) * rng.choice([-1.0, 1.0], (n, 2))
    return np.concatenate([spherical_to_cartesian(d, phi, theta), screen], axis=1)


def _world_axes(heading):
    """Independent derivation: forward from the heading, right = forward x up (right-handed)."""
    forward = np.stack([np.sin(heading), np.zeros_like(heading), np.cos(heading)], -1)
    right = np.cross(forward, UP)
    return right, forward


@pytest.mark.parametrize("screen_range", [(0.0, 0.7), (0.95, 1.0)], ids=["spec", "near-edge"])
def test_round_trip_100k_frames(screen_range):
    rng = np.random.default_rng(0)
    n, h = 100_000, 1.8
    local = _random_local(rng, n, screen_range)
    track = CharacterTrack(rng.uniform(-20, 20, (n, 3)), rng.uniform(-10, 10, n))
    poses = world_from_local(local, track, character_height=h)
    # Projection through the stored quaternions puts the head at (px, py).
    R = quaternion_to_matrix(poses.quaternion)
    screen = project(track.head, poses.position, R, poses.fov_deg, poses.aspect)
    assert np.abs(screen - local[:, 3:]).max() < 1e-6
    assert np.all(camera_from_world_points(track.head, poses.position, R)[:, 2] < 0)  # in front
    # The position is head + h * (x right + y up + z forward), from independently derived axes.
    right, forward = _world_axes(track.heading)
    expected = track.head + h * (
        local[:, :1] * right + local[:, 1:2] * UP + local[:, 2:3] * forward
    )
    assert np.abs(poses.position - expected).max() < 1e-12
    # No roll: the camera's right vector is horizontal.
    assert np.abs(R[:, 1, 0]).max() < 1e-12
    # And back to the local frames.
    assert np.abs(local_from_world(poses, track, h) - local).max() < 1e-9


def test_theta_half_pi_is_the_characters_right_hand_side():
    heading = np.deg2rad(130.0)
    head = np.array([3.0, 1.5, -2.0])
    track = CharacterTrack.static(head, heading)
    poses = world_from_local(_frames(1.0, np.pi / 2, np.pi / 2), track)
    right, forward = _world_axes(np.array(heading))
    right_hand, left_hand = head + 0.3 * right - [0, 0.7, 0], head - 0.3 * right - [0, 0.7, 0]
    cam = poses.position[0]
    assert np.linalg.norm(cam - right_hand) < np.linalg.norm(cam - left_hand)
    assert np.allclose(cam - head, 1.8 * right)
    # Anchor of the world convention: a character facing +Z has its right hand at -X.
    at_zero = world_from_local(_frames(1.0, np.pi / 2, np.pi / 2), CharacterTrack.static(head, 0.0))
    assert at_zero.position[0, 0] < head[0]


def test_front_view_faces_the_character():
    track = CharacterTrack.static((1.0, 1.6, 1.0), 0.4)
    poses = world_from_local(_frames(2.0, np.pi / 2, 0.0), track)
    _, forward = _world_axes(np.array(0.4))
    assert np.dot(poses.position[0] - track.head[0], forward) > 0
    cam_forward = -poses.rotation[0][:, 2]
    assert np.dot(cam_forward, forward) < -0.99  # looking back at the face


def test_high_angle_looks_down_and_low_angle_up():
    poses = world_from_local(_frames(1.0, np.array([0.3 * np.pi, 0.7 * np.pi]), 0.5))
    _, pitch = matrix_to_yaw_pitch(poses.rotation)
    assert pitch[0] < 0 and pitch[1] > 0


def test_top_of_screen_and_centre():
    poses = world_from_local(_frames(1.0, np.pi / 2, 1.0, px=0.0, py=-0.5))
    pc = camera_from_world_points(poses.head, poses.position, poses.rotation)
    assert pc[0, 1] > 0  # the head is above the optical axis: top half
    centre = world_from_local(_frames(1.0, 0.4 * np.pi, 1.0))
    forward = -centre.rotation[0][:, 2]
    v = centre.head[0] - centre.position[0]
    assert np.allclose(forward, v / np.linalg.norm(v), atol=1e-14)


def test_static_character_off_origin():
    rng = np.random.default_rng(1)
    local = _random_local(rng, 500, (0.0, 0.7))
    track = CharacterTrack.static((-4.0, 0.8, 7.5), np.deg2rad(-75.0))
    poses = world_from_local(local, track, character_height=1.2)
    assert np.allclose(poses.head, [[-4.0, 0.8, 7.5]])
    assert np.abs(poses.screen() - local[:, 3:]).max() < 1e-9
    d = np.linalg.norm(poses.position - poses.head, axis=1)
    assert np.allclose(d, 1.2 * np.linalg.norm(local[:, :3], axis=1))


def test_walking_character_keeps_the_framing():
    n = 120
    t = np.arange(n) / 30.0
    head = np.stack([2.0 * np.sin(t), 1.62 + 0.03 * np.sin(8 * t), 3.0 * t], -1)  # (n, 3)
    heading = 0.5 * np.sin(t)  # turning while walking
    track = CharacterTrack(head, heading)
    local = _frames(1.5, 0.45 * np.pi, np.linspace(0, np.pi, n), px=-0.33, py=-0.2)
    poses = world_from_local(local, track)
    R = quaternion_to_matrix(poses.quaternion)
    assert np.abs(project(head, poses.position, R) - local[:, 3:]).max() < 1e-9
    assert np.allclose(poses.head, head)
    # The camera follows the character: its offset turns with the heading.
    right, forward = _world_axes(heading)
    offset = poses.position - head
    assert np.allclose(np.sum(offset * right, 1) / 1.8, local[:, 0])
    assert np.allclose(np.sum(offset * forward, 1) / 1.8, local[:, 2])


def test_straight_above_is_defined():
    local = np.array([[0.0, 1.0, 0.0, 0.0, 0.0], [0.0, -0.5, 0.0, 0.0, -0.3]])
    poses = world_from_local(local, CharacterTrack.static((0, 1.6, 0), 0.9))
    assert np.all(np.isfinite(poses.quaternion))
    yaw, pitch = matrix_to_yaw_pitch(poses.rotation)
    assert np.allclose(yaw, 0.9)  # the character's heading, the front-view limit
    assert np.allclose(pitch[0], -np.pi / 2)
    assert np.abs(poses.screen() - local[:, 3:]).max() < 1e-9


def test_track_lengths():
    one = CharacterTrack.static()
    assert np.allclose(one.head, [[0.0, 1.62, 0.0]]) and one.frames(5).head.shape == (5, 3)
    assert np.allclose(CharacterTrack.static(character_height=2.0).head, [[0, 1.8, 0]])
    moving = CharacterTrack(np.zeros((4, 3)), np.zeros(4))
    assert moving.frames(3).n_poses == 3
    with pytest.raises(InputError, match="4 poses but the trajectory has 6 frames"):
        world_from_local(np.tile([0, 0, 1.0, 0, 0], (6, 1)), moving)
    with pytest.raises(InputError, match="heading must have shape"):
        CharacterTrack(np.zeros((4, 3)), np.zeros(3))
    with pytest.raises(InputError, match="non-finite"):
        CharacterTrack(np.full((1, 3), np.nan), np.zeros(1))


@pytest.mark.parametrize(
    "local,match",
    [
        (np.zeros((3, 4)), r"shape \(N, 5\)"),
        (np.zeros((0, 5)), "no frames"),
        ([[0, 0, 1, 0, 0], [0, 0, 1, 4.7, 0]], r"frame 1: px 4.7 is outside \[-4, 4\]"),
        ([[0, 0, 1, 0, -4.2]], r"frame 0: py -4.2 is outside \[-4, 4\]"),
        ([[0, 0, 1, 0, 0], [0, np.nan, 1, 0, 0]], "frame 1: y is not finite"),
        ([[0, 0, np.inf, 0, 0]], "frame 0: z is not finite"),
        ([[0, 0, 1, 0, 0], [0, 0, 0, 0, 0]], "frame 1: camera distance 0"),
        ([["a", 0, 1, 0, 0]], "not numeric"),
    ],
)
def test_bad_local_frames(local, match):
    with pytest.raises(InputError, match=match):
        check_local(local)
    with pytest.raises(InputError, match=match):
        world_from_local(local)


def test_bad_parameters():
    local = _frames(1.0, np.pi / 2, 0.0)
    with pytest.raises(InputError, match="character height"):
        world_from_local(local, character_height=0.0)
    with pytest.raises(InputError, match="fov"):
        world_from_local(local, fov_deg=-5)
