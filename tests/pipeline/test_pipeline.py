"""End-to-end generation with a tiny trained model: API, keyframes, blending, sequences, CLI."""

import json
import subprocess
import sys

import numpy as np
import pytest
import torch

from cinecam.errors import InputError
from cinecam.pipeline import (
    CameraPipeline,
    SamplingConfig,
    blend,
    blend_tokens,
    fit_length,
    motion_length,
    trim_padding,
)


@pytest.fixture(scope="module")
def pipe(tiny_run, embedding_cache):
    return CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)


def test_generate_shapes_and_determinism(pipe):
    g = lambda: torch.Generator().manual_seed(3)  # noqa: E731
    a = pipe("The camera pushes in. Low angle.", num_samples=2, steps=3, generator=g())
    b = pipe("The camera pushes in. Low angle.", num_samples=2, steps=3, generator=g())
    assert len(a) == 2 and a[0].local.shape == (300, 5)  # 60 model frames at 6 fps -> 30 fps
    np.testing.assert_array_equal(a[0].local, b[0].local)
    assert not np.allclose(a[0].local, a[1].local)
    assert np.isfinite(a[0].local).all() and (np.abs(a[0].local[:, 3:]) <= 1).all()
    a[0].validate()
    assert a[0].world().position.shape == (300, 3)


@pytest.mark.parametrize("sampler", ["ddim", "dpmpp", "ddpm"])
def test_samplers_and_guidance(pipe, sampler):
    steps = 5
    out = pipe(
        "The camera orbits around the character.",
        steps=steps,
        guidance=1.0,
        sampling=pipe.sampling.replace(sampler=sampler),
    )
    assert np.isfinite(out[0].local).all()


def test_guidance_interval_default_comes_from_the_model_card(pipe, model_card):
    prompt = "The camera pushes in. Low angle."
    kw = dict(steps=4, guidance=2.5)
    g = lambda: torch.Generator().manual_seed(5)  # noqa: E731
    assert pipe.sampling.guidance_interval == (0.0, 1.0)  # a run folder records none: plain CFG
    plain = pipe(prompt, generator=g(), **kw)[0]
    assert plain.extra["guidance_interval"] == [0.0, 1.0]
    full = pipe.sampling.replace(guidance_interval=(0, 1))
    np.testing.assert_array_equal(
        plain.local, pipe(prompt, generator=g(), sampling=full, **kw)[0].local
    )
    narrow = pipe.sampling.replace(guidance_interval=(0.1, 0.9))
    narrow = pipe(prompt, generator=g(), sampling=narrow, **kw)[0]
    assert narrow.extra["guidance_interval"] == [0.1, 0.9]
    assert not np.allclose(narrow.local, plain.local)  # the first step is no longer guided
    with model_card(pipe, default_guidance_interval=[0.1, 0.9]):  # an older card's key
        card = pipe(prompt, generator=g(), **kw)[0]
    np.testing.assert_array_equal(card.local, narrow.local)
    with model_card(pipe, sampling={"guidance_interval": [0.1, 0.9]}):  # today's card
        card = pipe(prompt, generator=g(), **kw)[0]
    np.testing.assert_array_equal(card.local, narrow.local)
    with model_card(pipe, default_guidance_interval=[0.9, 0.1]):
        with pytest.raises(InputError, match="guidance interval"):
            pipe(prompt, **kw)
    with pytest.raises(InputError, match="guidance interval"):
        pipe.sampling.replace(guidance_interval=(0.5, 2.0))


def test_guidance_start_default_comes_from_the_model_card(pipe, model_card):
    prompt = "The camera pushes in. Low angle."
    kw = dict(steps=4, guidance=2.5)
    g = lambda: torch.Generator().manual_seed(5)  # noqa: E731
    assert pipe.sampling.guidance_start == (0.0, 1.0)  # a run folder records none: no ramp
    plain = pipe(prompt, generator=g(), **kw)[0]
    assert plain.extra["guidance_start"] == [0.0, 1.0]
    off = pipe.sampling.replace(guidance_start=(0, 1))
    np.testing.assert_array_equal(
        plain.local, pipe(prompt, generator=g(), sampling=off, **kw)[0].local
    )
    ramped = pipe.sampling.replace(guidance_start=(0.25, 1.0))
    ramped = pipe(prompt, generator=g(), sampling=ramped, **kw)[0]
    assert ramped.extra["guidance_start"] == [0.25, 1.0]
    assert not np.allclose(ramped.local[0], plain.local[0])  # the first frames guided less
    with model_card(pipe, default_guidance_start=[0.25, 1.0]):
        card = pipe(prompt, generator=g(), **kw)[0]
    np.testing.assert_array_equal(card.local, ramped.local)
    with model_card(pipe, default_guidance_start=[1.5, 1.0]):
        with pytest.raises(InputError, match="guidance start"):
            pipe(prompt, **kw)
    with pytest.raises(InputError, match="guidance start"):
        pipe.sampling.replace(guidance_start=(0.1, -1.0))


def test_inpaint_keyframes_are_exact(pipe):
    start = np.array([0.0, 0.1, 1.5, 0.3, -0.2])
    end = np.array([0.5, 0.2, 0.6, -0.4, 0.1])
    out = pipe(
        "The camera pushes in.",
        start_keyframe=start,
        end_keyframe=end,
        steps=4,
        sampling=pipe.sampling.replace(keyframe_mode="inpaint"),
    )[0]
    np.testing.assert_allclose(out.local[0], start, atol=1e-6)
    np.testing.assert_allclose(out.local[-1], end, atol=1e-6)


def test_bad_inputs(pipe):
    with pytest.raises(InputError, match="empty"):
        pipe("   ")
    with pytest.raises(InputError, match="screen x"):
        pipe("The camera orbits.", start_keyframe=[0, 0, 1, 4.7, 0])
    with pytest.raises(InputError, match="finite"):
        pipe("The camera orbits.", end_keyframe=[0, float("nan"), 1, 0, 0])
    with pytest.raises(InputError, match="frames"):
        pipe("The camera orbits.", frames=0)
    with pytest.raises(InputError, match="frames"):
        pipe("The camera orbits.", frames=10_000)
    assert pipe.output_frames(30.0) == 300 and pipe.output_frames(24.0) == 240
    with pytest.raises(InputError, match="sampler 'euler' is unknown"):
        pipe("The camera orbits.", sampling=pipe.sampling.replace(sampler="euler"))
    with pytest.raises(InputError, match="model"):
        CameraPipeline.from_pretrained("/no/such/model")


def test_motion_length_and_fit_length():
    local = np.zeros((2, 50, 5))
    local[..., 2] = 1.0
    local[0, :20, 2] = np.linspace(2.0, 1.0, 20)  # moves for 20 frames, then holds
    assert list(motion_length(local)) == [20, 0]  # the shared detector of cinecam.eval
    cut, n, extra = fit_length(local[0], 20, 30)
    assert cut.shape == (30, 5) and n == 20 and not extra
    short, n, extra = fit_length(local[0], 20, 10)
    assert short.shape == (10, 5) and extra["retimed"]["from_frames"] == 20
    np.testing.assert_allclose(short[-1], local[0, 19])


def test_trim_padding_cuts_after_the_motion(pipe, tmp_path, monkeypatch, embedding_cache, capsys):
    local = np.zeros((3, 50, 5))
    local[..., 2] = 1.0
    local[0, :20, 2] = np.linspace(2.0, 1.0, 20)  # moves for 20 frames, then holds
    local[2, :, 2] = np.linspace(2.0, 1.0, 50)  # moves to the end
    lengths = motion_length(local)
    cut, extra = trim_padding(local[0], int(lengths[0]), {"a": 1})
    assert cut.shape == (20, 5) and extra == {
        "a": 1,
        "trimmed": {"from_frames": 50, "to_frames": 20},
    }
    np.testing.assert_array_equal(cut, local[0, :20])
    for i in (1, 2):  # static, or moving to the last frame: whole
        whole, extra = trim_padding(local[i], int(lengths[i]))
        assert whole.shape == (50, 5) and "trimmed" not in extra
    # through the pipeline: each sample ends where its reported motion ends
    g = lambda: torch.Generator().manual_seed(4)  # noqa: E731
    full = pipe("The camera pushes in fast.", num_samples=4, steps=3, generator=g())
    trimmed = pipe("The camera pushes in fast.", num_samples=4, steps=3, generator=g(), trim=True)
    for a, b in zip(full, trimmed):
        assert b.motion_length == a.motion_length
        n = a.motion_length if 2 <= a.motion_length < a.n_frames else a.n_frames
        assert b.n_frames == n and ("trimmed" in b.extra) == (n < a.n_frames)
        np.testing.assert_array_equal(b.local, a.local[:n])
        b.validate()
    # and at the command line: the file holds the trimmed frames the summary line reports
    from cinecam.cli import main as cli_main
    from cinecam.data.trajectory import load_trajectories

    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    out = tmp_path / "t.json"
    argv = ["generate", "The camera pushes in fast.", "-o", str(out), "--trim", "--steps", "3"]
    # the same batch of 4 as above: a batch of 1 may differ in the last bits and flip a
    # borderline hold frame of this tiny model
    assert cli_main([*argv, "--model", pipe.source, "--seed", "4", "--num-samples", "4"]) == 0
    shot = load_trajectories(out)[0]
    printed = capsys.readouterr().out
    assert f"sample 1: {shot.n_frames} frames" in printed  # samples are numbered from 1
    assert shot.n_frames == trimmed[0].n_frames
    # the file and the summary say how the front end read the prompt: the model's clauses
    assert shot.extra["clauses"] == pipe.prompt_clauses("The camera pushes in fast.")
    assert f"read as: {' | '.join(shot.extra['clauses'])}\n" in printed


def test_blend_endpoints_match_prompts(pipe):
    a, b = "The camera orbits around the character.", "The camera pans."
    ea = pipe.embedder.embed([a])
    eb = pipe.embedder.embed([b])
    assert torch.allclose(blend_tokens(ea, eb, 0.0), ea) and torch.allclose(
        blend_tokens(ea, eb, 1.0), eb
    )
    kf = np.array([0.0, 0.0, 1.2, 0.0, 0.0])
    inpaint = pipe.sampling.replace(keyframe_mode="inpaint")
    res = blend(pipe, a, b, [0.0, 0.5, 1.0], seed=1, steps=3, start_keyframe=kf, sampling=inpaint)
    assert [w for w, _ in res] == [0.0, 0.5, 1.0]
    plain = pipe(a, steps=3, start_keyframe=kf, sampling=inpaint, seed=1)[0]
    np.testing.assert_allclose(res[0][1].local, plain.local, atol=1e-5)
    for _, t in res:
        np.testing.assert_allclose(t.local[0], kf, atol=1e-6)


def test_sequence_chains_without_jump_cuts(pipe, tmp_path):
    from cinecam.sequence import generate_sequence, load_shot_list

    shots = tmp_path / "shots.yaml"
    shots.write_text(
        "fps: 30\nshots:\n  - prompt: The camera orbits around the character.\n    duration: 1.5\n"
        "  - prompt: The camera pushes in.\n    frames: 40\n"
    )
    sl = load_shot_list(shots, pipe.output_frames)
    traj = generate_sequence(pipe, sl, torch.Generator().manual_seed(0), SamplingConfig(steps=3))
    assert traj.n_frames == 45 + 40 - 1
    (s0, e0), (s1, e1) = traj.extra["segments"]
    assert e0 == s1
    step = np.abs(np.diff(traj.local, axis=0)).max(1)
    # no jump at the cut: crossing it moves no more than the next segment's own frame steps
    assert step[e0 - 1] <= step[e0 : e1 - 1].max() + 1e-9

    assert traj.lens is None  # no lens pinned: the default lens

    # a lens pinned on a segment's keyframe carries on through the chain without a jump
    shots.write_text(
        "fps: 30\nshots:\n  - prompt: The camera orbits around the character.\n    duration: 1.5\n"
        "    start_keyframe: [0.0, 0.1, 1.0, 0.0, 0.0, 30.0, 8.0]\n"
        "  - prompt: The camera pushes in.\n    frames: 40\n"
    )
    sl = load_shot_list(shots, pipe.output_frames)
    traj = generate_sequence(pipe, sl, torch.Generator().manual_seed(0), SamplingConfig(steps=3))
    assert np.all(traj.lens == [30.0, 8.0]) and traj.lens_animated

    bad = tmp_path / "bad.yaml"
    bad.write_text("shots:\n  - prompt: The camera orbits.\n")
    with pytest.raises(InputError, match="duration"):
        load_shot_list(bad, pipe.output_frames)
    bad.write_text("shots:\n  - prompt: The camera orbits.\n    durration: 2\n")
    with pytest.raises(InputError, match="did you mean 'duration'"):
        load_shot_list(bad, pipe.output_frames)


def run_cli(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "cinecam.cli", *args], capture_output=True, text=True, env=env
    )


@pytest.mark.slow  # starts cinecam processes
def test_cli_generate_and_errors(tiny_run, tmp_path, monkeypatch):
    import os

    env = dict(os.environ, HF_HUB_OFFLINE="1")
    out = tmp_path / "shot.json"
    r = run_cli(
        "generate",
        "The camera pushes in. Low angle.",
        "-o",
        str(out),
        "-o",
        str(tmp_path / "s.npz"),
        "--model",
        str(tiny_run),
        "--steps",
        "3",
        "--num-samples",
        "1",
        env=env,
    )
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert data["format"] == "cinecam.trajectory" and len(data["frames"]) == 300
    eulr, interval = tmp_path / "eulr.yaml", tmp_path / "interval.json"
    eulr.write_text("sampler: eulr\n")
    interval.write_text('{"guidance_interval": [0.9, 0.1]}')
    cases = [
        (["generate", "", "-o", str(tmp_path / "a.json")], "empty"),
        (["generate", "x", "-o", str(tmp_path / "b.json"), "--frames", "0"], "frames"),
        (
            ["generate", "x", "-o", str(tmp_path / "c.json"), "--sampling-config", str(eulr)],
            "sampler 'eulr' is unknown",
        ),
        (
            ["generate", "x", "-o", str(tmp_path / "d.json"), "--start-keyframe", "0,0,1,nan,0"],
            "finite",
        ),
        (
            [
                "generate",
                "x",
                "-o",
                str(tmp_path / "e.json"),
                "--keyframes",
                str(tmp_path / "none.json"),
            ],
            "not found",
        ),
        (["generate", "x", "-o", str(out)], "exists"),
        (["generate", "x", "-o", str(tmp_path / "f.xyz")], "unknown output format"),
        (
            ["generate", "x", "-o", str(tmp_path / "a2.json"), "--sampling-config", str(interval)],
            "guidance interval",
        ),
        (
            ["generate", "x", "-o", str(tmp_path / "a3.json"), "--guidance-interval", "0,1"],
            "unrecognized arguments: --guidance-interval",
        ),
    ]
    for args, msg in cases:
        r = run_cli(*args, "--model", str(tiny_run), "--steps", "2", env=env)
        assert r.returncode == 2, (args, r.stderr)
        assert msg in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not any(
        p.name.startswith(("a.", "a2.", "a3.", "b.", "c.", "d.", "e.", "f."))
        for p in tmp_path.iterdir()
    )
    frames = run_cli(
        "generate",
        "x",
        "-o",
        str(tmp_path / "g.json"),
        "--frames",
        "500",
        "--model",
        str(tiny_run),
        env=env,
    )
    assert frames.returncode == 2 and "more than the model supports" in frames.stderr


@pytest.mark.slow  # starts cinecam processes
def test_cli_keyframes_file_blend_and_sequence(tiny_run, tmp_path):
    import os

    env = dict(os.environ, HF_HUB_OFFLINE="1")
    kf = tmp_path / "kf.yaml"
    kf.write_text(
        "start: [0.0, 0.1, 1.4, 0.2, -0.1]\nend: {x: 0.3, y: 0.1, z: 0.5, px: 0.0, py: 0.0}\n"
    )
    out = tmp_path / "k.npz"
    inpaint = tmp_path / "inpaint.yaml"
    inpaint.write_text("keyframe_mode: inpaint\n")
    r = run_cli(
        "generate",
        "The camera pushes in.",
        "-o",
        str(out),
        "--keyframes",
        str(kf),
        "--num-samples",
        "3",
        "--sampling-config",
        str(inpaint),
        "--model",
        str(tiny_run),
        "--steps",
        "3",
        env=env,
    )
    assert r.returncode == 0, r.stderr
    from cinecam.data.trajectory import load_trajectories

    trajs = load_trajectories(out)
    assert len(trajs) == 3
    np.testing.assert_allclose(trajs[0].local[0], [0.0, 0.1, 1.4, 0.2, -0.1], atol=1e-6)
    kf.write_text("strat: [0, 0, 1, 0, 0]\n")
    r = run_cli(
        "generate",
        "x",
        "-o",
        str(tmp_path / "z.json"),
        "--keyframes",
        str(kf),
        "--model",
        str(tiny_run),
        env=env,
    )
    assert r.returncode == 2 and "did you mean 'start'" in r.stderr

    r = run_cli(
        "blend",
        "The camera orbits.",
        "The camera pans.",
        "--weights",
        "0,0.5,1",
        "-o",
        str(tmp_path / "b.json"),
        "--model",
        str(tiny_run),
        "--steps",
        "3",
        env=env,
    )
    assert r.returncode == 0, r.stderr
    blends = load_trajectories(tmp_path / "b.json")  # .json holds a batch: one shot per weight
    assert [t.extra["blend"]["weight"] for t in blends] == [0.0, 0.5, 1.0]
    r = run_cli(
        "blend",
        "The camera orbits.",
        "The camera pans.",
        "--weights",
        "0,1",
        "-o",
        str(tmp_path / "b.csv"),
        "--model",
        str(tiny_run),
        "--steps",
        "3",
        env=env,
    )
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.glob("b-w*.csv")) == ["b-w0.00.csv", "b-w1.00.csv"]
    r = run_cli(
        "blend",
        "a",
        "b",
        "--weights",
        "0,1.5",
        "-o",
        str(tmp_path / "c.json"),
        "--model",
        str(tiny_run),
        env=env,
    )
    assert r.returncode == 2 and "outside [0, 1]" in r.stderr

    shots = tmp_path / "shots.yaml"
    shots.write_text(
        "shots:\n  - prompt: The camera orbits.\n    duration: 1\n  - prompt: The camera pushes in.\n    duration: 1\n"
    )
    r = run_cli(
        "sequence",
        str(shots),
        "-o",
        str(tmp_path / "scene.json"),
        "--model",
        str(tiny_run),
        "--steps",
        "3",
        env=env,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "scene.json").read_text())["n_frames"] == 59
    shots.write_text("shots:\n  - prompt: The camera orbits.\n")
    r = run_cli(
        "sequence",
        str(shots),
        "-o",
        str(tmp_path / "scene2.json"),
        "--model",
        str(tiny_run),
        env=env,
    )
    assert r.returncode == 2 and "duration" in r.stderr and not (tmp_path / "scene2.json").exists()


def test_snap_to_keyframes_is_exact_and_local():
    from cinecam.pipeline import snap_to_keyframes

    rng = np.random.default_rng(0)
    local = rng.normal(size=(3, 60, 5)) * 0.1 + [0, 0, 1, 0, 0]
    kfs = local[:, [0, -1]] + 0.05
    mask = np.array([[True, True], [True, False], [False, False]])
    out = snap_to_keyframes(local, kfs, mask)
    np.testing.assert_allclose(out[0, 0], kfs[0, 0])
    np.testing.assert_allclose(out[0, -1], kfs[0, 1])
    np.testing.assert_allclose(out[1, 0], kfs[1, 0])
    np.testing.assert_allclose(out[1, -1], local[1, -1])  # end not requested: untouched
    np.testing.assert_allclose(out[2], local[2])
    np.testing.assert_allclose(out[:, 10:50], local[:, 10:50])  # only the ends move


def test_condition_keyframes_snap_exactly(pipe):
    start = np.array([0.0, 0.1, 1.5, 0.3, -0.2])
    out = pipe(
        "The camera pushes in.",
        start_keyframe=start,
        steps=3,
        generator=torch.Generator().manual_seed(0),
    )[0]
    np.testing.assert_allclose(out.local[0], start, atol=1e-9)


def test_retime_keeps_ends_and_circles():
    from cinecam.pipeline import retime

    theta = np.linspace(0, np.pi, 60)
    local = np.stack(
        [np.sin(theta), np.zeros(60), np.cos(theta), np.zeros(60), np.zeros(60)], axis=1
    ) * [2, 1, 2, 1, 1]
    out = retime(local, 300)
    assert out.shape == (300, 5)
    np.testing.assert_allclose(out[[0, -1]], local[[0, -1]])
    np.testing.assert_allclose(
        np.linalg.norm(out[:, :3], axis=1), 2.0, atol=1e-9
    )  # stays on the circle


def test_long_prompts_keep_every_clause(pipe):
    """A prompt longer than the config's max_sentences keeps its clauses (no per-slot weights)."""
    clauses = [f"The camera moves, clause {i}." for i in range(10)]
    cond = pipe.conditioning([clauses, clauses[:2]])
    assert pipe.config.denoiser.max_sentences < 10 <= pipe.clause_slots
    assert cond.text_mask.sum(1).tolist() == [10, 2]
    out = pipe(clauses, num_samples=1, steps=2)
    assert np.all(np.isfinite(out[0].local))


def test_keyframe_projection_lands_and_is_checked(pipe):
    start = np.array([0.0, 0.1, 1.5, 0.3, -0.2])
    end = np.array([0.4, 0.2, 2.5, -0.3, 0.1])
    cond = pipe.conditioning(
        [["The camera pushes in."]] * 2, np.stack([start] * 2), np.stack([end] * 2)
    )
    g = torch.Generator().manual_seed(0)
    raw = SamplingConfig(steps=4, snap_keyframes=False)
    plain = pipe.sample_local(
        cond, raw.replace(keyframe_projection=0), torch.Generator().manual_seed(0)
    )
    raw = pipe.sample_local(cond, raw.replace(keyframe_projection=6), g)
    # the network's own output, with the estimate projected at every step, meets the keyframes
    # far more closely than without (the last step's x0 is the projected one)
    d_proj = np.abs(raw.local[:, 0] - start).max() + np.abs(raw.local[:, -1] - end).max()
    d_plain = np.abs(plain.local[:, 0] - start).max() + np.abs(plain.local[:, -1] - end).max()
    assert d_proj < 1e-3 < d_plain
    default = pipe.sample_local(cond, SamplingConfig(steps=4), torch.Generator().manual_seed(0))
    assert np.abs(default.local[:, 0] - start).max() < 1e-6  # on by default, then snapped
    for bad in (-1, pipe.frames, 2.5, True):
        with pytest.raises(InputError, match="keyframe projection"):
            pipe.sample_local(cond, SamplingConfig(steps=2, keyframe_projection=bad))


def test_keyframe_projection_from_the_api_and_the_cli(pipe, tiny_run, tmp_path):
    import os

    start = [0.0, 0.1, 1.5, 0.3, -0.2]
    no_projection = pipe.sampling.replace(keyframe_projection=0)
    off = pipe("The camera pushes in.", start_keyframe=start, steps=2, sampling=no_projection)
    assert off[0].extra["keyframe_projection"] == 0
    on = pipe("The camera pushes in.", start_keyframe=start, steps=2)
    assert on[0].extra["keyframe_projection"] == max(1, pipe.frames // 5)
    out = tmp_path / "p.json"
    config = tmp_path / "projection.yaml"
    config.write_text("keyframe_projection: 3\n")
    r = run_cli(
        "generate",
        "The camera pushes in.",
        "-o",
        str(out),
        "--model",
        str(tiny_run),
        "--steps",
        "2",
        "--start-keyframe",
        "0,0.1,1.5,0.3,-0.2",
        "--sampling-config",
        str(config),
        env=dict(os.environ, HF_HUB_OFFLINE="1"),
    )
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert data["extra"]["keyframe_projection"] == 3


def test_seam_filter_default_is_recorded_and_can_be_turned_off(pipe):
    from cinecam.model.seams import default_seam_filter

    start = [0.0, 0.1, 1.5, 0.3, -0.2]
    on = pipe("The camera pushes in.", start_keyframe=start, steps=2, seed=0)
    no_filter = pipe.sampling.replace(seam_filter=0)
    off = pipe("The camera pushes in.", start_keyframe=start, steps=2, seed=0, sampling=no_filter)
    want = default_seam_filter(pipe.config.denoiser.patch)
    assert want > 0
    assert on[0].extra["seam_filter"] == want and off[0].extra["seam_filter"] == 0.0
    assert np.abs(on[0].local[0] - np.array(start)).max() < 1e-6  # keyframes stay exact
    assert not np.allclose(on[0].local, off[0].local)
    jerk = lambda t: np.abs(np.diff(t.local[:, :3], n=3, axis=0)).mean()  # noqa: E731
    assert jerk(on[0]) < jerk(off[0])
    for bad in (-1, float("nan"), pipe.frames + 1):
        with pytest.raises(InputError, match="seam filter"):
            pipe("The camera pushes in.", steps=2, sampling=pipe.sampling.replace(seam_filter=bad))


def test_default_steps_are_the_packages_and_recorded(pipe):
    from cinecam.pipeline import DEFAULT_STEPS

    g = lambda: torch.Generator().manual_seed(4)  # noqa: E731
    default = pipe("The camera pushes in.", generator=g())
    explicit = pipe("The camera pushes in.", generator=g(), steps=DEFAULT_STEPS)
    fewer = pipe("The camera pushes in.", generator=g(), steps=2)
    assert default[0].extra["steps"] == DEFAULT_STEPS == explicit[0].extra["steps"]
    assert np.array_equal(default[0].local, explicit[0].local)
    assert not np.allclose(default[0].local, fewer[0].local)


# ----- keyframes with the lens: 7 numbers, and named framings ---------------------------------


def test_lens_pins_are_held_or_eased_and_warned(pipe):
    from cinecam.pipeline.inputs import PromptWarning

    start = [0.0, 0.1, 1.2, 0.0, 0.0, 30.0, 0.0]
    end = [0.0, 0.1, 0.4, 0.3, 0.0, 60.0, 12.0]
    kw = dict(steps=3, seed=1, fps=6.0)
    with pytest.warns(PromptWarning, match="does not generate the lens"):
        out = pipe("The camera pushes in.", start_keyframe=start, end_keyframe=end, **kw)[0]
    lens, m = out.lens, out.motion_length
    assert lens[0].tolist() == [30.0, 0.0] and np.allclose(lens[m - 1 :], [60.0, 12.0])
    assert np.all(np.diff(lens[:m, 0]) >= 0) and out.lens_animated
    np.testing.assert_allclose(out.local[0], start[:5], atol=1e-6)  # the pose keyframe holds
    # the head still lands at (px, py) with the frame's own field of view and roll
    assert np.abs(out.world().screen() - out.local[:, 3:5]).max() < 1e-9
    held = pipe("The camera pushes in.", start_keyframe=start, **kw)[0]
    assert np.all(held.lens == [30.0, 0.0])
    plain = pipe("The camera pushes in.", **kw)[0]
    assert plain.lens is None and np.all(plain.fovs == 45.0)


@pytest.mark.parametrize(
    "kf, match",
    [
        (
            [0, 0, 1, 0, 0, 45.0],
            r"expected 5 numbers x,y,z,px,py or 7 with fov_deg,roll_deg, got 6",
        ),
        ([0, 0, 1, 0, 0, 150.0, 0.0], r"start keyframe: fov 150 degrees is outside \(5, 120\)"),
        ([0, 0, 1, 0, 0, 45.0, 95.0], r"start keyframe: roll 95 degrees is outside \(-90, 90\)"),
    ],
)
def test_bad_lens_keyframes(pipe, kf, match):
    with pytest.raises(InputError, match=match) as err:
        pipe("The camera orbits.", start_keyframe=kf)
    assert "\n" not in str(err.value)


def test_framing_keyframe_words():
    from cinecam.data.synthetic.properties import SCALES, SCREEN_X
    from cinecam.geometry.conventions import cartesian_to_spherical
    from cinecam.pipeline import framing_keyframe

    kf = framing_keyframe("close-up, low, front, left")
    d, phi, theta = cartesian_to_spherical(kf[:3])
    assert kf.shape == (5,) and SCALES["close_up"][0] < d < SCALES["close_up"][1]
    assert phi > 0.6 * np.pi and abs(theta) < 1e-9 and SCREEN_X["left"][0] < kf[3] < 0
    assert np.array_equal(framing_keyframe(["cu", "low", "front", "left"]), kf)
    lensed = framing_keyframe("medium,eye_level,right,center,middle,fov=30,roll=-10")
    assert lensed.shape == (7,) and lensed[5:].tolist() == [30.0, -10.0]
    assert framing_keyframe("wide,high,fov=20")[5:].tolist() == [20.0, 0.0]
    for bad, match in (
        ("close_up,sideways", "unknown shot angle 'sideways'"),
        ("huge", "unknown shot scale 'huge'"),
        ("medium,fov=abc", "fov must be degrees"),
        ("medium,fov=200", "fov 200 degrees is outside"),
        ("medium,zoom=2", "unknown or repeated item"),
        ("", "expected 1 to 5 words"),
    ):
        with pytest.raises(InputError, match=match):
            framing_keyframe(bad, "--start-framing")
