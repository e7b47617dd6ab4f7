"""Shots for the exporter tests: the example push-in and a random shot around a moving character."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cinecam.data.trajectory import Trajectory
from cinecam.export import read_trajectories
from cinecam.geometry.character import CharacterTrack
from cinecam.geometry.conventions import spherical_to_cartesian

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def random_shot(seed: int = 0, n: int = 24, lens: bool = False) -> Trajectory:
    """Random valid local frames (SPEC ranges) around a walking, turning character; with
    ``lens``, the field of view zooms 20 -> 70 degrees and the roll varies (-20 to 30 degrees)."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.8, 4.0, n)
    phi = rng.uniform(0.3 * np.pi, 0.7 * np.pi, n)
    theta = rng.uniform(0.0, 2.0 * np.pi, n)
    screen = rng.uniform(-0.6, 0.6, (n, 2))
    local = np.concatenate([spherical_to_cartesian(d, phi, theta), screen], -1)  # (n, 5)
    t = np.arange(n) / 24.0
    head = np.stack([1.0 + 0.8 * t, 1.5 + 0.02 * np.sin(t), -2.0 + 0.3 * t], -1)  # (n, 3)
    track = CharacterTrack(head, 0.4 + 0.5 * t)
    per_frame = None
    if lens:
        fov = np.linspace(20.0, 70.0, n)
        roll = 5.0 + 25.0 * np.sin(np.linspace(0.0, 3.0, n)) - 0.5 * np.arange(n) / n
        per_frame = np.stack([fov, roll], -1)  # (n, 2)
    return Trajectory(local, fps=24.0, fov_deg=38.0, aspect=2.39, character_height=1.7,
                      track=track, lens=per_frame)  # fmt: skip


@pytest.fixture(params=["push_in", "random", "lens"])
def shot(request) -> Trajectory:
    """The example push-in, a random shot, and a random shot with a zoom and a varying roll."""
    if request.param == "push_in":
        return read_trajectories(EXAMPLES / "push_in.txt")[0]
    return random_shot(lens=request.param == "lens")


@pytest.fixture
def make_shot():
    """:func:`random_shot` as a fixture, for test modules that need other seeds or lengths."""
    return random_shot
