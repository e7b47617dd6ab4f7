"""Property-based fuzzing of the geometry, text and pipeline APIs with generated bad values.

Property: a call returns a well-formed, finite result or raises :class:`InputError` with one
non-empty line; no other exception escapes (NaN, inf, wrong shapes, empty arrays, wrong types,
values out of range, empty or enormous prompts, frame counts beyond the model).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from cinecam.errors import InputError
from cinecam.geometry import (
    CharacterTrack,
    cartesian_to_spherical,
    check_local,
    local_from_world,
    pixel_rays,
    project,
    quaternion_to_matrix,
    solve_orientation,
    tan_half_fovs,
    world_from_local,
)
from cinecam.text import check_texts, split_clauses
from cinecam.text.clauses import condition_clauses

API = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

floats = st.one_of(
    st.floats(-3, 3),
    st.sampled_from([np.nan, np.inf, -np.inf, 0.0, 1e300, -1e-300, 1.0, -1.0]),
)
scalars = st.one_of(
    floats, st.integers(-5, 400), st.none(), st.text(max_size=3), st.booleans(), st.just([1.0])
)


def arrays(last: int | None = None):
    """Float arrays of random (often wrong) shapes; ``last`` biases the trailing axis."""
    shapes = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5)
    if last is not None:
        shapes = st.one_of(shapes, st.integers(0, 5).map(lambda n: (n, last)))
    return hnp.arrays(np.float64, shapes, elements=floats)


def clean(fn, *args, **kwargs):
    """Call ``fn``: the result, or None after a one-line InputError; others propagate."""
    try:
        return fn(*args, **kwargs)
    except InputError as exc:
        assert str(exc).strip() and "\n" not in str(exc)
        return None


def finite(*xs) -> bool:
    return all(np.all(np.isfinite(np.asarray(x, np.float64))) for x in xs)


@API
@given(local=arrays(5), head=arrays(3), heading=arrays(), h=scalars, fov=scalars, aspect=scalars)
def test_world_from_local(local, head, heading, h, fov, aspect):
    track = clean(CharacterTrack, head, heading)
    poses = clean(world_from_local, local, track, h, fov, aspect)
    if poses is not None:
        n = len(local)
        assert poses.position.shape == (n, 3) and poses.quaternion.shape == (n, 4)
        assert finite(poses.position, poses.quaternion)
        np.testing.assert_allclose(np.linalg.norm(poses.quaternion, axis=-1), 1.0, atol=1e-9)
        back = clean(local_from_world, poses, track, h)
        assert back is None or back.shape == (n, 5)


@API
@given(cam=arrays(3), head=arrays(3), screen=arrays(2), fov=scalars, aspect=scalars, yaw=floats)
def test_solve_orientation_and_project(cam, head, screen, fov, aspect, yaw):
    out = clean(solve_orientation, cam, head, screen, fov, aspect, yaw)
    if out is not None:
        y, p = out
        assert y.shape == p.shape == (len(cam),) and finite(y, p)
    clean(pixel_rays, screen, fov, aspect)
    rot = np.broadcast_to(np.eye(3), (len(cam), 3, 3)) if cam.ndim == 2 else cam
    clean(project, head, cam, rot, fov, aspect)


@API
@given(x=arrays(5), q=arrays(4), xyz=arrays(3), fov=scalars, aspect=scalars)
def test_small_helpers(x, q, xyz, fov, aspect):
    arr = clean(check_local, x)
    assert arr is None or (arr.ndim == 2 and arr.shape[1] == 5 and finite(arr))
    m = clean(quaternion_to_matrix, q)
    assert m is None or finite(m)
    clean(cartesian_to_spherical, xyz)
    clean(tan_half_fovs, fov, aspect)


@API
@given(
    texts=st.one_of(st.lists(st.one_of(st.text(max_size=50), st.none(), st.integers())), st.text())
)
def test_text_checks(texts):
    out = clean(check_texts, texts)
    assert out is None or all(isinstance(t, str) and t.strip() for t in out)
    if isinstance(texts, str):
        clauses = clean(split_clauses, texts)
        assert clauses is None or all(isinstance(c, str) and c.strip() for c in clauses)
        if clauses:  # the cut a "transitions" model applies never empties a clause
            parts = condition_clauses(clauses, "transitions")
            assert parts and all(isinstance(c, str) and c.strip() for c in parts)


_WORDS = st.sampled_from(
    "slow slowly fast quickly gently steady at a relaxed pace push pushes in pull out pan pans "
    "orbit dolly crane booms moves closer from to the left right long shot close-up ECU low "
    "angle eye level and then , . camera The A".split(" ")
)


@API
@given(words=st.lists(_WORDS, min_size=1, max_size=14))
def test_clause_rules_on_film_words(words):
    """Every rule of the front end on run-on film words: no error, no empty clause, and at most
    one velocity sentence, the last part of a velocity cut."""
    from cinecam.data.synthetic.captions import read_sentence
    from cinecam.text.clauses import split_transition, split_velocity

    prompt = " ".join(words)
    clauses = clean(split_clauses, prompt)
    for clause in clauses or []:
        parts = split_transition(clause)
        assert parts and all(p.strip() for p in parts)
        moved = split_velocity(clause)
        if len(moved) > 1:
            assert len(moved) == 2 and moved[1].startswith(("A ", "An ", "The camera moves "))
    if clauses:  # the whole-prompt rules keep one clause per clause; the direction rule may add
        parts = [p for c in clauses for p in split_transition(c)]
        framed = condition_clauses(clauses, "transitions")
        assert len(framed) in (len(parts), len(parts) + 1) and all(c.strip() for c in framed)
        if len(framed) > len(parts):  # the captions' direction sentence, last
            assert read_sentence("direction", framed[-1]), framed


@pytest.fixture(scope="module")
def pipe(tiny_run, embedding_cache):
    from cinecam.pipeline import CameraPipeline

    return CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)


keyframes = st.one_of(
    st.none(), arrays(5), st.lists(floats, min_size=5, max_size=5), st.text(max_size=4)
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    prompt=st.one_of(
        st.text(max_size=80),
        st.sampled_from(["", " ", ". . .", "The camera pushes in. " * 200, "\x00"]),
        st.lists(st.text(max_size=10), max_size=3),
        st.integers(),
    ),
    n=st.sampled_from([0, 1, 2, -1, 10**6, 1.5, "2", np.int64(2), True]),
    steps=st.sampled_from([1, 2, 0, -3, 10**6, 2.0, None]),
    guidance=st.sampled_from([0.0, 1.0, 2.0, float("nan"), float("inf"), -1.0, "2"]),
    frames=st.sampled_from([None, 2, 30, 60, 300, 301, 1, 0, -5, 10**9, 2.5]),
    start=keyframes,
    end=keyframes,
    sampler=st.sampled_from(["ddim", "dpmpp", "ddpm", "nope"]),
    fps=st.sampled_from([30.0, 0.0, -1.0, float("nan"), 1e9, 1e-300, "30"]),
    seed=st.sampled_from([0, 5, -1, 2**63, 1.5, True, None, np.int64(4)]),
)
def test_pipeline_call(pipe, prompt, n, steps, guidance, frames, start, end, sampler, fps, seed):
    kw = dict(num_samples=n, guidance=guidance, frames=frames, fps=fps, seed=seed)
    kw.update(start_keyframe=start, end_keyframe=end)
    if steps is not None:
        kw["steps"] = steps
    sampling = clean(pipe.sampling.replace, sampler=sampler)
    if sampling is None:
        return
    trajs = clean(pipe, prompt, sampling=sampling, **kw)
    if trajs is not None:
        assert len(trajs) == n
        for t in trajs:
            assert t.n_frames == (frames or pipe.output_frames(fps)) and finite(t.local)
            t.validate()


def _embeddings(width: int):
    """Text embeddings of right and wrong dtypes, widths, counts and containers."""
    return st.one_of(
        st.none(),
        st.sampled_from([np.float32, np.float64, np.float16, np.int64, np.bool_]).flatmap(
            lambda dt: st.tuples(st.integers(0, 14), st.sampled_from([width, 7, 0])).map(
                lambda shape: np.zeros(shape, dt)
            )
        ),
        st.sampled_from(["torch", "list"]).map(
            lambda kind: torch.zeros(2, width) if kind == "torch" else [[0.0] * width]
        ),
        st.just(torch.full((1, width), float("nan"))),
    )


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    n=st.sampled_from([1, 2, np.int64(2), np.int32(1), True, np.bool_(True), 2.0, "2"]),
    steps=st.sampled_from([1, np.int64(2), True, "2", 1.0]),
    guidance=st.sampled_from([2.0, "2", np.float32(1.5), True, None, [2.0]]),
    fps=st.sampled_from([30.0, "30", np.float64(12.0), 1e-300, 1e-3, 0.2, 0.19, True, 1000]),
    seed=st.sampled_from([None, 0, np.int64(3), np.uint64(2**63), "1"]),
    generator=st.sampled_from(["none", "torch", "numpy", "int", "text"]),
    track=st.sampled_from([None, "x.json", 42, b"walk.bvh", "static"]),
    data=st.data(),
)
def test_pipeline_call_types(pipe, n, steps, guidance, fps, seed, generator, track, data):
    """Wrong-typed arguments: a result or a one-line InputError, never a raw exception."""
    from cinecam.geometry import CharacterTrack

    gen = {
        "none": None,
        "torch": torch.Generator().manual_seed(1),
        "numpy": np.random.default_rng(0),
        "int": 3,
        "text": "seed",
    }[generator]
    if track == "static":
        track = CharacterTrack.static(character_height=1.8)
    emb = data.draw(_embeddings(pipe.config.denoiser.text_dim))
    kw = dict(num_samples=n, steps=steps, guidance=guidance, fps=fps, seed=seed)
    trajs = clean(
        pipe, "The camera pushes in.", generator=gen, track=track, text_embeddings=emb, **kw
    )
    if trajs is not None:
        assert len(trajs) == n and not isinstance(n, bool | np.bool_)
        for t in trajs:
            assert finite(t.local)
            t.validate()


@API
@given(
    key=st.sampled_from(
        [
            "steps",
            "sampler",
            "guidance",
            "guidance_interval",
            "guidance_start",
            "keyframe_mode",
            "keyframe_projection",
            "seam_filter",
            "snap_keyframes",
            "sampelr",
            "",
        ]
    ),  # fmt: skip
    value=st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-5, 10**6),
        floats,
        st.text(max_size=6),
        st.lists(st.one_of(floats, st.text(max_size=3)), max_size=3),
    ),  # fmt: skip
)
def test_sampling_config_values(key, value):
    from cinecam.pipeline import SamplingConfig

    cfg = clean(SamplingConfig.from_dict, {key: value}, "config.yaml")
    if cfg is not None:  # an accepted config is what its record reads back as
        assert SamplingConfig.from_dict(cfg.to_dict()) == cfg
