"""The interactive studio: a viser app to write a prompt, pin keyframes, generate and watch.

Each browser tab (viser client) gets its own session: its own controls and scene. A session has
a prompt box, number of samples (capped at :data:`MAX_SAMPLES`), seed, steps and guidance; a
start and an end keyframe, each set by shot words (shot scale, angle, view, screen x / y: the
centre of each range of :mod:`cinecam.data.synthetic.properties`, by
:func:`cinecam.pipeline.inputs.framing_keyframe`), by typed numbers
``x, y, z, px, py``, or by dragging a camera gizmo; a Generate button; playback (play, scrub,
look through the camera); a sample picker (all samples' paths are drawn, the picked one bright);
and a download of the picked sample in any export format.

The page shows how the prompt was read: the clauses the model conditions on, those it drops, and
the pipeline's :class:`cinecam.pipeline.inputs.PromptWarning` messages (:class:`PromptReading`).
A "Camera view" image renders the picked sample's frame through its camera at the shot's aspect
(:func:`camera_view_image`: the stand-in character, a cross where the head is asked to be, the
horizon tilted by the roll, and the rule-of-thirds guides), with the frame's lens read below it
(fov in degrees, focal length on a 24 mm vertical aperture, roll); the scene's frustum is as
wide as the frame's fov, and looking through the camera uses it. A tab starts legible: the browser's camera frames the character, and
once the model is loaded an example shot of :attr:`StudioConfig.example_prompt` (one sample,
seed 0, generated once for all tabs) shows its path and camera until the first Generate.

Generation runs on one worker thread shared by all sessions (one model, one job at a time), so
the viser event loop and the other tabs keep working while a request samples. Bad input (an
empty prompt, a keyframe outside the frame, ...) shows a message in the page (a notification
and the status line) and the server keeps serving.

CONVENTIONS (see :mod:`cinecam.geometry.conventions`)
-----------------------------------------------------
The scene is cinecam's world: right-handed, +Y up, metres, the character standing at the origin
facing +Z. cinecam cameras use glTF axes (+X right, +Y up, looking down -Z); viser cameras and
frustums use OpenCV axes (+X right, +Y down, looking down +Z), so
``R_opencv = R_gltf @ diag(1, -1, -1)`` (:func:`opencv_from_gltf`). viser quaternions are
``wxyz``; cinecam's are ``xyzw``. A camera gizmo's frame is an OpenCV camera frame: its
position is the keyframe's camera, and the head's projection through it gives (px, py).
"""

from __future__ import annotations

import contextlib
import math
import numbers
import tempfile
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cinecam.data.synthetic.properties import ANGLES, SCALES, SCREEN_X, SCREEN_Y, VIEWS
from cinecam.data.trajectory import Trajectory
from cinecam.errors import InputError
from cinecam.geometry.camera import project_with_depth
from cinecam.geometry.character import (
    HEAD_HEIGHT_RATIO,
    CharacterTrack,
    WorldPoses,
    local_from_world,
)
from cinecam.geometry.conventions import (
    DEFAULT_ASPECT,
    DEFAULT_CHARACTER_HEIGHT_M,
    DEFAULT_FOV_DEG,
)
from cinecam.geometry.rotations import matrix_to_quaternion, quaternion_to_matrix
from cinecam.structured_files import excerpt
from cinecam.text.reader import read_prompt
from cinecam.viz.render import (
    CharacterModel,
    CharacterPose,
    draw_thirds,
    frame_camera,
    framing_view,
    lens_text,
    render_view,
)

#: Most samples one request may ask for.
MAX_SAMPLES = 16
MAX_STEPS = 200
#: Largest seed the page offers (and the server accepts).
MAX_SEED = 2**31 - 1
#: Most characters of a keyframe's "x, y, z, px, py" box.
MAX_NUMBERS_CHARS = 200
#: Largest |coordinate| of a camera gizmo, metres.
MAX_GIZMO_M = 1000.0
#: Ways to set a keyframe.
KEYFRAME_MODES = ("none", "shot words", "numbers", "gizmo")
#: Export formats offered for download (registry keys of :mod:`cinecam.export`).
DOWNLOAD_FORMATS = (
    ".json",
    ".npz",
    ".txt",
    ".csv",
    ".glb",
    ".usda",
    ".chan",
    "transforms.json",
    ".kitti.txt",
)
DEFAULT_PROMPT = "The camera pushes in. The character is at the right of the screen."
#: Width in pixels of the page's camera-view image; its height follows the shot's aspect.
CAMERA_VIEW_WIDTH = 384
#: Width in CSS pixels of viser's control panel over the right of the 3D view (with margins).
PANEL_PX = 340.0
#: 8-bit RGB colours of the samples' paths, cycled.
SAMPLE_COLORS = (
    (230, 120, 20),
    (40, 120, 220),
    (40, 170, 80),
    (200, 40, 160),
    (150, 90, 40),
    (20, 170, 190),
    (120, 60, 210),
    (200, 50, 50),
)
_FLIP = np.diag([1.0, -1.0, -1.0])


# ----- client values (pure functions) ---------------------------------------------------------
# Every value in the page comes from the client and can be anything msgpack carries (a crafted
# client need not respect the page's dropdowns, ranges or types): each is checked here before
# use, with a one-line InputError.


def _excerpt(value) -> str:
    return excerpt(value, 40)  # cheap for a value of any size


def client_number(value, name: str, lo: float, hi: float, whole: bool = False):
    """``value`` as an int (``whole``) or float in [lo, hi]; InputError for anything else
    (text, booleans, NaN, infinities, out of range)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if ok and not isinstance(value, numbers.Integral):
        value = float(value)
        ok = math.isfinite(value) and (value.is_integer() or not whole)
    if ok:
        ok = lo <= value <= hi
    if not ok:
        kind = "a whole number" if whole else "a number"
        lo_s, hi_s = (f"{int(v)}" if float(v).is_integer() else f"{v:g}" for v in (lo, hi))
        raise InputError(f"{name} must be {kind} in [{lo_s}, {hi_s}], got {_excerpt(value)}")
    return int(value) if whole else float(value)


def client_choice(value, options, name: str) -> str:
    """``value`` if it is one of ``options`` (strings), else InputError."""
    if not (isinstance(value, str) and value in tuple(options)):
        raise InputError(f"{name} {_excerpt(value)} is not one of {', '.join(options)}")
    return value


def client_text(value, name: str, max_chars: int) -> str:
    """``value`` if it is text of at most ``max_chars`` characters, else InputError."""
    if not isinstance(value, str):
        raise InputError(f"{name} must be text, got {_excerpt(value)}")
    if len(value) > max_chars:
        raise InputError(f"{name} is {len(value)} characters; the limit is {max_chars}")
    return value


def client_vector(value, size: int, name: str, bound: float) -> np.ndarray:
    """``value`` as a finite float64 (size,) vector with every |entry| <= bound."""
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected {size} numbers, got {_excerpt(value)}") from None
    if arr.shape != (size,) or not np.all(np.isfinite(arr)) or np.abs(arr).max() > bound:
        raise InputError(f"{name}: expected {size} finite numbers within ±{bound:g}, got "
                         f"{_excerpt(value)}")  # fmt: skip
    return arr


# ----- conversions (pure functions) ----------------------------------------------------------


def opencv_from_gltf(R_world_from_gltf_camera) -> np.ndarray:
    """(..., 3, 3) glTF-axes camera rotations -> OpenCV-axes ones (viser): ``R @ diag(1,-1,-1)``."""
    return np.asarray(R_world_from_gltf_camera, np.float64) @ _FLIP


def gltf_from_opencv(R_world_from_opencv_camera) -> np.ndarray:
    """Inverse of :func:`opencv_from_gltf` (the flip is its own inverse)."""
    return np.asarray(R_world_from_opencv_camera, np.float64) @ _FLIP


def wxyz_from_xyzw(q) -> np.ndarray:
    """(..., 4) quaternions [x, y, z, w] -> [w, x, y, z]."""
    q = np.asarray(q, np.float64)
    return np.concatenate([q[..., 3:], q[..., :3]], -1)


def xyzw_from_wxyz(q) -> np.ndarray:
    """(..., 4) quaternions [w, x, y, z] -> [x, y, z, w]."""
    q = np.asarray(q, np.float64)
    return np.concatenate([q[..., 1:], q[..., :1]], -1)


def viser_camera_wxyz(quaternion_xyzw) -> np.ndarray:
    """cinecam camera quaternion (xyzw, glTF axes) -> viser ``wxyz`` (OpenCV axes), (..., 4)."""
    R = opencv_from_gltf(quaternion_to_matrix(quaternion_xyzw))
    return wxyz_from_xyzw(matrix_to_quaternion(R))


def parse_keyframe_numbers(text: str, name: str) -> np.ndarray:
    """``"x, y, z, px, py"`` -> (5,) float64, validated by :func:`cinecam.pipeline.check_keyframe`."""
    from cinecam.pipeline import check_keyframe

    text = client_text(text, name, MAX_NUMBERS_CHARS)
    parts = [p for p in text.replace(",", " ").split() if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{name}: expected 5 numbers x, y, z, px, py, got {text!r}") from None
    return check_keyframe(values, name)


def keyframe_from_camera(
    position,
    wxyz_opencv,
    track: CharacterTrack,
    character_height: float,
    fov_deg: float = DEFAULT_FOV_DEG,
    aspect: float = DEFAULT_ASPECT,
    name: str = "keyframe",
) -> np.ndarray:
    """The local keyframe (5,) of a camera gizmo: its position, and where it sees the head.

    Args:
        position: (3,) world metres.
        wxyz_opencv: (4,) viser quaternion of the gizmo (OpenCV camera axes).
        track: the character (one pose is used).
        character_height: metres per local unit.

    Raises:
        InputError: the head is behind the camera or outside the frame (|px| or |py| > 1).
    """
    from cinecam.pipeline import check_keyframe

    pos = client_vector(position, 3, f"{name} gizmo position", MAX_GIZMO_M).reshape(1, 3)
    wxyz = client_vector(wxyz_opencv, 4, f"{name} gizmo rotation", 1e6)
    if not np.linalg.norm(wxyz) > 1e-6:
        raise InputError(f"{name} gizmo rotation: the quaternion is zero")
    R = gltf_from_opencv(quaternion_to_matrix(xyzw_from_wxyz(wxyz / np.linalg.norm(wxyz))))
    head = track.head[:1]
    _, depth = project_with_depth(head, pos, R[None], fov_deg, aspect)
    if depth[0] <= 0:
        raise InputError(f"{name}: the character is behind the camera gizmo (outside the frame)")
    poses = WorldPoses(pos, matrix_to_quaternion(R[None]), head, fov_deg, aspect)
    one = CharacterTrack(head, track.heading[:1])
    local = local_from_world(poses, one, character_height)[0]
    return check_keyframe(local, name)


# ----- how the prompt was read, and the camera view (pure functions) ---------------------------

_MARKDOWN_SPECIAL = set("\\`*_{}[]()#+-.!|<>~&")


def markdown_text(text: str) -> str:
    """``text`` as literal Markdown: every character Markdown or HTML could read as markup
    (links, images, emphasis, tags) backslash-escaped, whitespace runs joined by one space."""
    text = " ".join(str(text).split())
    return "".join("\\" + ch if ch in _MARKDOWN_SPECIAL else ch for ch in text)


@dataclass(frozen=True)
class PromptReading:
    """How the model read a prompt.

    Attributes:
        clauses: the condition clauses the model reads (``extra["clauses"]`` of its output).
        dropped: clauses beyond its clause slots, which it does not read.
        warnings: the :class:`cinecam.pipeline.inputs.PromptWarning` messages of the request.
        reader: the prompt reader's summary lines (:meth:`cinecam.text.reader.Reading.summary`:
            the reading, then what it ignored or the model cannot make).
    """

    clauses: tuple[str, ...] = ()
    dropped: tuple[str, ...] = ()
    warnings: tuple[str, ...] = field(default_factory=tuple)
    reader: tuple[str, ...] = ()

    @classmethod
    def of(cls, traj: Trajectory, warning_messages=(), reading=None) -> PromptReading:
        """The reading a generated trajectory records, with the request's warnings and the
        prompt reader's :class:`~cinecam.text.reader.Reading`, if any."""
        extra = traj.extra if isinstance(traj.extra, dict) else {}
        return cls(
            tuple(map(str, extra.get("clauses", ()))),
            tuple(map(str, extra.get("dropped_clauses", ()))),
            tuple(map(str, warning_messages)),
            tuple(reading.summary()) if reading is not None else (),
        )

    def markdown(self, heading: str = "How the prompt was read") -> str:
        """The reading as Markdown for the page (user text escaped by :func:`markdown_text`)."""
        lines = [f"**{heading}**"] + [markdown_text(line) for line in self.reader]
        lines.append(f"The model conditions on {len(self.clauses)} clause(s)")
        lines += [f"{k}\\. {markdown_text(c)}" for k, c in enumerate(self.clauses, 1)]
        if self.dropped:
            lines.append(f"*Not read* ({len(self.dropped)}): " + " ".join(
                markdown_text(c) for c in self.dropped))  # fmt: skip
        if self.warnings:
            lines += ["**Warnings:**"] + [f"- {markdown_text(w)}" for w in self.warnings]
        else:
            lines.append("No warnings.")
        return "\n\n".join(lines)


@contextlib.contextmanager
def recorded_prompt_warnings() -> Iterator[list[str]]:
    """Record the :class:`cinecam.pipeline.inputs.PromptWarning` messages given inside the
    block into the yielded list (filled when the block ends); other warnings are passed on.

    ``warnings.catch_warnings`` is process-wide: the studio uses this only on its one
    generation worker, so two blocks never overlap.
    """
    from cinecam.pipeline.inputs import PromptWarning

    messages: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield messages
    for w in caught:
        if issubclass(w.category, PromptWarning):
            messages.append(str(w.message))
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def camera_view_image(
    traj: Trajectory, poses: WorldPoses, i: int, width: int = CAMERA_VIEW_WIDTH
) -> np.ndarray:
    """The view through frame ``i``'s camera at the shot's aspect, framed for the page.

    The stand-in character at its frame-``i`` pose seen with the frame's fov and roll, a white
    cross where the trajectory asks for the head (its px, py), the horizon as a thin yellow line
    (tilted by the roll) and the rule-of-thirds guides (:func:`cinecam.viz.render.draw_thirds`).

    Returns:
        (H, W, 3) uint8 with W = ``width`` and H = round(W / aspect) (at least 8).
    """
    height = max(8, int(round(width / float(traj.aspect))))
    track = traj.character()
    pose = CharacterPose(track.head[i], float(track.heading[i]), traj.character_height)
    cam = frame_camera(poses, i)  # the frame's own fov; roll in its rotation
    img = render_view(cam, (width, height), pose, target=tuple(traj.local[i, 3:5]), horizon=True)
    return draw_thirds(img)


# ----- the app --------------------------------------------------------------------------------


@dataclass(frozen=True)
class StudioConfig:
    """How the studio serves.

    Attributes:
        host: interface to bind; the default serves this machine only.
        port: TCP port (0 = any free port; viser tries the next ones when taken).
        max_samples: cap on samples per request.
        character_height: metres.
        token: the access token of the page and websocket; None: a random one when ``host`` is
            beyond loopback (see :mod:`cinecam.viz.studio_access`), none on loopback.
        sampling: the sampling settings of every request (a
            :class:`cinecam.pipeline.SamplingConfig`; steps and guidance as the page sets them);
            None: the model card's.
        example_prompt: the prompt of the example shot a new tab shows until its first
            Generate (one sample, seed 0, generated once when the model is loaded); None: none.
    """

    host: str = "127.0.0.1"
    port: int = 8080
    max_samples: int = MAX_SAMPLES
    character_height: float = DEFAULT_CHARACTER_HEIGHT_M
    sampling: object | None = None
    token: str | None = None
    example_prompt: str | None = DEFAULT_PROMPT


class Studio:
    """The viser server, the shared model and one :class:`StudioSession` per browser tab.

    Args:
        pipeline: a loaded :class:`cinecam.pipeline.CameraPipeline`, or a zero-argument callable
            that loads one (called once, on the worker thread, so the page is up at once).
        config: where and how to serve.
    """

    def __init__(self, pipeline, config: StudioConfig = StudioConfig()):
        from cinecam.viz.studio_access import (
            AccessGuard,
            needs_token,
            new_token,
            start_guarded_viser,
        )

        self.config = config
        #: the access token the URL carries (None on loopback)
        self.token = config.token or (new_token() if needs_token(config.host) else None)
        self.guard = AccessGuard(config.host, self.token)
        # serve first: a viser without the hook point refuses here, before the model loads
        self.server = start_guarded_viser(
            config.host, config.port, self.guard, label="cinecam studio", verbose=False
        )
        # +Y up for every tab, sent with the scene a new tab receives first: a tab's own
        # set_up_direction arrives with its camera placement, which the page then reads in the
        # old (+Z up) axes
        self.server.scene.set_up_direction("+y")
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="cinecam-gen")
        from cinecam.pipeline import CameraPipeline

        loader: Callable = (lambda: pipeline) if isinstance(pipeline, CameraPipeline) else pipeline
        self._pipeline: Future = self._executor.submit(loader)
        #: the example shot and its reading (after the model loads, on the worker), or None
        self.example: Future | None = None
        if config.example_prompt:
            self.example = self._executor.submit(self._make_example, config.example_prompt)
        self.sessions: dict[int, StudioSession] = {}
        self._lock = threading.Lock()
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)

    @property
    def port(self) -> int:
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        """The page's address (with ``?token=...`` when one is required)."""
        host = self.config.host
        host = "127.0.0.1" if host in ("0.0.0.0", "", "::") else host
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.port}/" + (f"?token={self.token}" if self.token else "")

    def pipeline(self):
        """The loaded pipeline (blocks until it is loaded; re-raises a loading error)."""
        return self._pipeline.result()

    def sampling(self):
        """The sampling settings requests start from: :attr:`StudioConfig.sampling`, else the
        loaded model's card's (blocks until the model is loaded)."""
        return self.config.sampling or self.pipeline().sampling

    def _make_example(self, prompt: str) -> tuple[Trajectory, PromptReading]:
        with recorded_prompt_warnings() as messages:
            (traj,) = self.pipeline()(
                prompt, num_samples=1, seed=0, sampling=self.sampling(),
                character_height=self.config.character_height,
            )  # fmt: skip
        return traj, PromptReading.of(traj, messages)

    def submit(self, fn: Callable, *args) -> Future:
        """Run ``fn(*args)`` on the generation worker."""
        return self._executor.submit(fn, *args)

    def _connect(self, client) -> None:
        session = StudioSession(self, client)
        with self._lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def stop(self) -> None:
        """Stop serving and the worker."""
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
        for s in sessions:
            s.close()
        self.server.stop()
        self._executor.shutdown(wait=False, cancel_futures=True)


class _KeyframeControls:
    """The GUI of one keyframe (start or end): a mode and its inputs, plus a camera gizmo."""

    def __init__(self, session: StudioSession, which: str, defaults: tuple[str, ...], numbers: str):
        gui = session.client.gui
        self.session, self.which = session, which
        with gui.add_folder(f"{which.capitalize()} keyframe", expand_by_default=False):
            self.mode = gui.add_dropdown("Set by", KEYFRAME_MODES, initial_value="none")
            self.scale = gui.add_dropdown("Shot scale", tuple(SCALES), initial_value=defaults[0])
            self.angle = gui.add_dropdown("Shot angle", tuple(ANGLES), initial_value=defaults[1])
            self.view = gui.add_dropdown("View", tuple(VIEWS), initial_value=defaults[2])
            self.sx = gui.add_dropdown("Screen x", tuple(SCREEN_X), initial_value=defaults[3])
            self.sy = gui.add_dropdown("Screen y", tuple(SCREEN_Y), initial_value=defaults[4])
            self.numbers = gui.add_text("x, y, z, px, py", numbers)
        color = (40, 170, 80) if which == "start" else (210, 40, 40)
        self.gizmo = session.client.scene.add_transform_controls(
            f"/gizmo/{which}", scale=0.4, visible=False
        )
        session.client.scene.add_camera_frustum(
            f"/gizmo/{which}/frustum", math.radians(DEFAULT_FOV_DEG), DEFAULT_ASPECT,
            scale=0.2, color=color,
        )  # fmt: skip
        self._place_gizmo()
        self.mode.on_update(session.safe(self._mode_changed))
        for handle in (self.scale, self.angle, self.view, self.sx, self.sy):
            handle.on_update(session.safe(self._place_gizmo))

    def _words(self) -> np.ndarray:
        """The keyframe (5,) of the dropdowns' shot words
        (:func:`cinecam.pipeline.inputs.framing_keyframe`); each value is checked to be one of
        its dropdown's options first (a crafted client may send anything)."""
        from cinecam.pipeline.inputs import framing_keyframe

        words = [
            client_choice(handle.value, table, what)
            for handle, table, what in (
                (self.scale, SCALES, "shot scale"),
                (self.angle, ANGLES, "shot angle"),
                (self.view, VIEWS, "view"),
                (self.sx, SCREEN_X, "screen x"),
                (self.sy, SCREEN_Y, "screen y"),
            )
        ]
        return framing_keyframe(words, f"{self.which} keyframe")

    def _place_gizmo(self) -> None:
        """Put the gizmo at the shot words' camera (a starting point for dragging)."""
        traj = Trajectory(self._words()[None], character_height=self.session.height)
        poses = traj.world()
        self.gizmo.position = poses.position[0]
        self.gizmo.wxyz = viser_camera_wxyz(poses.quaternion[0])

    def _mode(self) -> str:
        return client_choice(self.mode.value, KEYFRAME_MODES, f"{self.which} keyframe mode")

    def _mode_changed(self) -> None:
        self.gizmo.visible = self.mode.value == "gizmo"
        self._mode()

    def value(self) -> np.ndarray | None:
        """The keyframe (5,) or None; raises :class:`InputError` naming this keyframe."""
        name = f"{self.which} keyframe"
        mode = self._mode()
        if mode == "none":
            return None
        if mode == "shot words":
            return self._words()
        if mode == "numbers":
            return parse_keyframe_numbers(self.numbers.value, name)
        return keyframe_from_camera(
            self.gizmo.position,
            self.gizmo.wxyz,
            CharacterTrack.static(character_height=self.session.height),
            self.session.height,
            name=name,
        )


class StudioSession:
    """One browser tab: its controls, scene and playback thread."""

    def __init__(self, studio: Studio, client):
        self.studio, self.client = studio, client
        self.height = studio.config.character_height
        #: the samples of this tab's last Generate (empty before it)
        self.trajectories: list[Trajectory] = []
        #: the shots drawn and played: ``trajectories``, or the example before the first one
        self.shown: list[Trajectory] = []
        self.generation = 0
        self._poses: list = []
        self._lines: dict = {}
        self._closed = threading.Event()
        self._frame_lock = threading.Lock()
        self._build_scene()
        self._build_gui()
        self._player = threading.Thread(target=self._play_loop, daemon=True, name="cinecam-play")
        self._player.start()
        if studio.example is not None:
            studio.example.add_done_callback(self._example_ready)

    # -- layout ------------------------------------------------------------------------------
    def _build_scene(self) -> None:
        scene = self.client.scene
        scene.add_grid("/ground", width=20.0, height=20.0, plane="xz", cell_size=0.5)
        h = self.height
        track = CharacterTrack.static(character_height=h)
        head = track.head[0]
        m = CharacterModel()
        torso_mid = head[1] + h * sum(m.torso_y) / 2
        legs_mid = (head[1] + h * m.torso_y[1]) / 2
        scene.add_box("/character/torso", (60, 96, 160),
                      (h * m.torso[0], h * (m.torso_y[0] - m.torso_y[1]), h * m.torso[1]),
                      position=(0.0, torso_mid, 0.0))  # fmt: skip
        scene.add_box("/character/legs", (70, 70, 84),
                      (h * m.legs[0], head[1] + h * m.torso_y[1], h * m.legs[1]),
                      position=(0.0, legs_mid, 0.0))  # fmt: skip
        scene.add_icosphere("/character/head", h * m.head_radius, (236, 188, 150), position=head)
        nose = head + h * np.array([0.0, -0.15 * m.head_radius, 0.95 * m.head_radius])
        scene.add_icosphere("/character/nose", h * m.nose_radius, (200, 70, 60), position=nose)
        # legible before any shot: the character, head to feet, fills the middle of the view
        feet = head - np.array([0.0, HEAD_HEIGHT_RATIO * h, 0.0])
        fov, aspect, covered = self._browser_lens()
        position, look_at = framing_view(np.stack([head, feet]), fov, aspect, covered=covered)
        self.client.camera.position = position
        self.client.camera.look_at = look_at

    def _browser_lens(self) -> tuple[float, float, float]:
        """(vertical fov radians, aspect, covered) of the tab's 3D view as its browser last
        reported them (viser's defaults, 75 degrees at 16:9 and 1280 pixels wide, before the
        first report); ``covered``: the fraction of its width under the control panel."""
        cam = self.client.camera
        try:
            fov, aspect, width = float(cam.fov), float(cam.aspect), float(cam.image_width)
        except (AssertionError, ZeroDivisionError, TypeError, ValueError):  # no report yet
            fov, aspect, width = 0.0, 0.0, 0.0
        ok = 0.05 < fov < 3.0 and 0.05 < aspect < 20.0 and 64 <= width <= 1e5  # crafted?
        fov, aspect, width = (fov, aspect, width) if ok else (math.radians(75.0), 16 / 9, 1280.0)
        return fov, aspect, min(0.6, PANEL_PX / width)

    def _build_gui(self) -> None:
        from cinecam.pipeline import SamplingConfig

        gui, cap = self.client.gui, self.studio.config.max_samples
        ready = self.studio._pipeline.done() and self.studio._pipeline.exception() is None
        initial = self.studio.sampling() if ready else self.studio.config.sampling
        initial = initial or SamplingConfig()
        gui.add_markdown("**cinecam studio**: describe the shot, pin keyframes, generate.")
        self.prompt = gui.add_text("Prompt", DEFAULT_PROMPT, multiline=True)
        self.samples = gui.add_number("Samples", 3, min=1, max=cap, step=1)
        self.seed = gui.add_number("Seed", 0, min=0, max=2**31 - 1, step=1)
        self.steps = gui.add_number("Steps", initial.steps, min=1, max=MAX_STEPS, step=1)
        self.guidance = gui.add_number("Guidance", initial.guidance, min=0.0, max=10.0, step=0.1)
        self.start = _KeyframeControls(self, "start", ("long", "eye_level", "front", "right", "middle"), "0, 0, 1.6, 0.5, 0")  # fmt: skip
        self.end = _KeyframeControls(self, "end", ("medium_close_up", "eye_level", "right_front", "right", "middle"), "0.3, 0, 0.4, 0.5, 0")  # fmt: skip
        self.generate = gui.add_button("Generate", color="green")
        self.status = gui.add_markdown(
            "Loading the model..." if not self.studio._pipeline.done() else "Ready."
        )
        #: how the prompt of the shown shot was read (:class:`PromptReading`)
        self.reading = gui.add_markdown("")
        with gui.add_folder("Playback"):
            self.frame = gui.add_slider("Frame", 0, 1, 1, 0, disabled=True)
            self.play = gui.add_checkbox("Play", False)
            self.look = gui.add_checkbox("Look through camera", False)
            self.pick = gui.add_dropdown("Sample", ("1",), initial_value="1")
            blank = draw_thirds(np.full((int(round(CAMERA_VIEW_WIDTH / DEFAULT_ASPECT)),
                                         CAMERA_VIEW_WIDTH, 3), 40, np.uint8))  # fmt: skip
            #: the picked sample's frame through its camera, at the shot's aspect, thirds drawn
            self.view_image = gui.add_image(blank, label="Camera view", format="jpeg")
            #: the frame's lens: fov, focal length on a 24 mm aperture, roll (render.lens_text)
            self.lens = gui.add_markdown("")
        with gui.add_folder("Download", expand_by_default=False):
            self.format = gui.add_dropdown("Format", DOWNLOAD_FORMATS, initial_value=".json")
            self.download = gui.add_button("Download sample")
        self.generate.on_click(self.safe(self._on_generate))
        self.frame.on_update(self.safe(self._show_frame))
        self.look.on_update(self.safe(self._look_changed))
        self.pick.on_update(self.safe(self._pick_changed))
        self.download.on_click(self.safe(self._on_download))
        if not self.studio._pipeline.done():
            self.studio._pipeline.add_done_callback(lambda f: self._loaded(f))

    def _loaded(self, future: Future) -> None:
        if self._closed.is_set():
            return
        exc = future.exception()
        if exc is not None:
            self.message(f"the model could not be loaded: {exc}", error=True)
            return
        if self.studio.config.sampling is None:  # the page showed the package defaults
            sampling = future.result().sampling
            self.steps.value, self.guidance.value = sampling.steps, sampling.guidance
        if not self.trajectories:
            self.status.content = "Ready."

    # -- messages ----------------------------------------------------------------------------
    def safe(self, fn: Callable[[], None]) -> Callable[[object], None]:
        """A viser callback running ``fn()``: a bad client value (InputError) or a failure
        becomes a message in the page, never a traceback in the server's log."""

        def callback(_event) -> None:
            try:
                fn()
            except InputError as exc:
                self.message(str(exc), error=True)
            except Exception as exc:  # keep serving; show the failure in the page
                self.message(f"internal error: {type(exc).__name__}: {exc}", error=True)

        return callback

    def message(self, text: str, error: bool = False) -> None:
        """Show ``text`` in the status line, and as a notification when it is an error."""
        text = " ".join(str(text).split())
        self.status.content = f"**Error:** {text}" if error else text
        if error:
            self.client.add_notification(
                "Cannot generate", text, color="red", with_close_button=True, auto_close_seconds=8.0
            )

    # -- generation --------------------------------------------------------------------------
    def _request(self) -> dict:
        """The request the page's controls describe, every value checked (InputError)."""
        from cinecam.pipeline import MAX_PROMPT_CHARS

        prompt = client_text(self.prompt.value, "prompt", MAX_PROMPT_CHARS).strip()
        if not prompt:
            raise InputError("prompt is empty: describe the shot, e.g. 'The camera pushes in.'")
        cap = self.studio.config.max_samples
        return dict(
            prompt=prompt,
            num_samples=client_number(self.samples.value, "samples", 1, cap, whole=True),
            steps=client_number(self.steps.value, "steps", 1, MAX_STEPS, whole=True),
            seed=client_number(self.seed.value, "seed", 0, MAX_SEED, whole=True),
            guidance=client_number(self.guidance.value, "guidance", 0.0, 10.0),
            start_keyframe=self.start.value(),
            end_keyframe=self.end.value(),
        )

    def _on_generate(self) -> None:
        try:
            request = self._request()
        except InputError as exc:
            self.message(str(exc), error=True)
            return
        self.generate.disabled = True
        self.message(f"Generating {request['num_samples']} sample(s)...")
        self.studio.submit(self._run, request)

    def _run(self, request: dict) -> None:
        text, error = "", False
        try:
            pipe = self.studio.pipeline()
            reading = read_prompt(request["prompt"], grammar=pipe.grammar)
            with recorded_prompt_warnings() as prompt_warnings:
                trajs = pipe(
                    **request, sampling=self.studio.sampling(), character_height=self.height,
                    lens=reading.held_lens(),
                )  # fmt: skip
            keyframes = {
                k: (None if v is None else np.asarray(v).tolist())
                for k, v in (("start", request["start_keyframe"]), ("end", request["end_keyframe"]))
            }
            for t in trajs:
                t.extra["keyframes"] = {k: v for k, v in keyframes.items() if v is not None}
                t.extra["reading"] = reading.to_dict()
            if self._closed.is_set():
                return
            self._set_trajectories(trajs)
            self.reading.content = PromptReading.of(trajs[0], prompt_warnings, reading).markdown()
            text = (
                f"Generated {len(trajs)} sample(s) of {trajs[0].n_frames} frames "
                f"(generation {self.generation})."
            )
        except InputError as exc:
            text, error = str(exc), True
        except Exception as exc:  # keep serving; show the failure in the page
            text, error = f"internal error: {type(exc).__name__}: {exc}", True
        finally:
            if not self._closed.is_set():
                # the button comes back before the status line says the request is over, so a
                # page (or a test) that sees "Generated" or an error can click again at once
                self.generate.disabled = False
                if text:
                    self.message(text, error=error)

    def _example_ready(self, future: Future) -> None:
        """Show the studio's example shot, unless this tab has generated one already."""
        if self._closed.is_set() or future.cancelled() or future.exception() is not None:
            return
        traj, reading = future.result()
        try:
            if self._set_trajectories([traj], example=True):
                self.reading.content = reading.markdown(
                    f"Example shot, {markdown_text(traj.prompt)} (Generate to make yours). "
                    "How its prompt was read"
                )
        except Exception:  # a tab that went away meanwhile; the example is only a courtesy
            if not self._closed.is_set():
                raise

    def _set_trajectories(self, trajs: list[Trajectory], example: bool = False) -> bool:
        """Show ``trajs`` (this tab's samples, or the ``example``: drawn and played, but not
        this tab's samples). Returns False when the example came after a Generate."""
        with self._frame_lock:
            if example and self.trajectories:
                return False
            if not example:
                self.trajectories = trajs
                self.generation += 1
            self.shown = trajs
            self._poses = [t.world() for t in trajs]
        n = trajs[0].n_frames
        with self.client.atomic():
            self.pick.options = tuple(str(i + 1) for i in range(len(trajs)))
            self.pick.value = "1"
            self.frame.max = n - 1
            self.frame.value = 0
            self.frame.disabled = False
            self._draw_samples()
            if not self._flag(self.look):
                self._frame_view()
        return True

    def _picked(self) -> int:
        """The picked sample's index; InputError when the pick is not a listed sample."""
        options = tuple(str(i + 1) for i in range(max(len(self.shown), 1)))
        return int(client_choice(self.pick.value, options, "sample")) - 1

    def selected(self) -> int:
        """The picked sample's index (the first when the pick is not a listed sample)."""
        try:
            return self._picked()
        except InputError:
            return 0

    def _pick_changed(self) -> None:
        self._picked()
        self._draw_samples()

    def _flag(self, checkbox) -> bool:
        return checkbox.value is True

    def _frame_index(self, n_frames: int) -> int:
        return int(client_number(self.frame.value, "frame", 0, n_frames - 1))

    def _draw_samples(self) -> None:
        if not self.shown:
            return
        scene, pick = self.client.scene, self.selected()
        visible = not self._flag(self.look)
        for b, poses in enumerate(self._poses):
            color = SAMPLE_COLORS[b % len(SAMPLE_COLORS)]
            pts = poses.position.astype(np.float32)  # (N, 3)
            segments = np.stack([pts[:-1], pts[1:]], axis=1)  # (N - 1, 2, 3)
            if b != pick:
                color = tuple(int(0.45 * c + 0.55 * 200) for c in color)  # faded
            self._lines[b] = scene.add_line_segments(
                f"/samples/{b}",
                segments,
                color,
                thickness=0.03 if b == pick else 0.012,
                visible=visible,
            )
        for b in [b for b in self._lines if b >= len(self._poses)]:
            self._lines.pop(b).remove()
        self._show_frame()

    def _frame_view(self) -> None:
        """Point the browser's camera at the character (head to feet) and every sample's path
        (:func:`framing_view` with the browser's field of view and aspect)."""
        feet = [p.head - np.array([0.0, HEAD_HEIGHT_RATIO * self.height, 0.0]) for p in self._poses]
        pts = np.concatenate(
            [p.position for p in self._poses] + [p.head for p in self._poses] + feet
        )
        fov, aspect, covered = self._browser_lens()
        position, look_at = framing_view(pts, fov, aspect, covered=covered)
        with self.client.atomic():
            self.client.camera.position = position
            self.client.camera.look_at = look_at

    def _show_frame(self) -> None:
        if not self.shown:
            return
        b = self.selected()
        traj, poses = self.shown[b], self._poses[b]
        i = self._frame_index(traj.n_frames)
        fov = float(traj.fovs[i])  # this frame's lens
        self.view_image.image = camera_view_image(traj, poses, i)
        self.lens.content = f"Frame {i + 1}: {lens_text(fov, float(traj.rolls[i]))}"
        wxyz = viser_camera_wxyz(poses.quaternion[i])  # roll included
        look = self._flag(self.look)
        self.client.scene.add_camera_frustum(
            "/camera", math.radians(fov), traj.aspect, scale=0.25,
            color=(230, 30, 40), wxyz=wxyz, position=poses.position[i], visible=not look,
        )  # fmt: skip
        if look:
            with self.client.atomic():
                self.client.camera.fov = math.radians(fov)
                self.client.camera.position = poses.position[i]
                self.client.camera.wxyz = wxyz

    def _look_changed(self) -> None:
        look = self._flag(self.look)
        for line in self._lines.values():
            line.visible = not look
        for kf in (self.start, self.end):
            kf.gizmo.visible = kf.mode.value == "gizmo" and not look
        if not look and self.shown:
            self._frame_view()
        self._show_frame()

    def _play_loop(self) -> None:
        last = time.monotonic()
        while not self._closed.wait(1.0 / 30.0):
            if not (self._flag(self.play) and self.shown):
                last = time.monotonic()
                continue
            traj = self.shown[self.selected()]
            now = time.monotonic()
            step = int((now - last) * traj.fps)
            if step >= 1:
                last += step / traj.fps
                try:
                    self.frame.value = (self._frame_index(traj.n_frames) + step) % traj.n_frames
                    self._show_frame()
                except InputError as exc:  # a crafted frame value: start over, say why
                    self.frame.value = 0
                    self.message(str(exc), error=True)

    # -- download ----------------------------------------------------------------------------
    def _on_download(self) -> None:
        from cinecam.export import write_trajectory

        if not self.trajectories:
            self.message("nothing to download yet: generate a shot first", error=True)
            return
        b = self._picked()
        # a name made only of known parts: the format picks the file's suffix in a temporary
        # folder, so a crafted value (``../..``) must never reach the path
        fmt = client_choice(self.format.value, DOWNLOAD_FORMATS, "download format")
        name = f"cinecam_sample{b + 1}{fmt if fmt.startswith('.') else '.' + fmt}"
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / name
            write_trajectory(self.trajectories[b], path)
            data = path.read_bytes()
        self.client.send_file_download(name, data, save_immediately=True)
        self.message(f"Sent {name} ({len(data)} bytes).")

    def close(self) -> None:
        self._closed.set()
