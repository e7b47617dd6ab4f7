"""SamplingConfig: one set of sampling settings for the API, the CLI and the model card; seeds."""

import json
import shutil

import numpy as np
import pytest
import torch

from cinecam.cli import main as cli_main
from cinecam.errors import InputError
from cinecam.pipeline import CameraPipeline, SamplingConfig

PROMPT = "The camera pushes in. Low angle."


@pytest.fixture(scope="module")
def pipe(tiny_run, embedding_cache):
    return CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)


# ----- seeds ----------------------------------------------------------------------------------


def test_seed_seeds(pipe):
    five = pipe(PROMPT, steps=3, seed=5)[0]
    zero = pipe(PROMPT, steps=3, seed=0)[0]
    assert not np.allclose(five.local, zero.local)
    assert five.seed == 5 and zero.seed == 0
    by_generator = pipe(PROMPT, steps=3, generator=torch.Generator().manual_seed(5))[0]
    np.testing.assert_array_equal(five.local, by_generator.local)
    assert by_generator.seed is None  # a generator's seed is not known
    default = pipe(PROMPT, steps=3)[0]  # neither: seed 0, recorded
    np.testing.assert_array_equal(default.local, zero.local)
    assert default.seed == 0


def test_seed_and_generator_together_are_refused(pipe):
    with pytest.raises(InputError, match="not both"):
        pipe(PROMPT, steps=2, seed=1, generator=torch.Generator().manual_seed(1))
    for bad in (-1, 2**63, 1.5, True, "3"):
        with pytest.raises(InputError, match="seed must be an integer"):
            pipe(PROMPT, steps=2, seed=bad)


# ----- defaults from the model card -----------------------------------------------------------


def test_api_guidance_default_is_the_model_cards(pipe, model_card):
    assert pipe.sampling == SamplingConfig()  # a run folder's card records no sampling defaults
    with model_card(pipe, sampling={"guidance": 3.5}):
        assert pipe.sampling.guidance == 3.5
        card = pipe(PROMPT, steps=3, seed=2)[0]
    explicit = pipe(PROMPT, steps=3, seed=2, guidance=3.5)[0]
    plain = pipe(PROMPT, steps=3, seed=2)[0]
    np.testing.assert_array_equal(card.local, explicit.local)
    assert card.extra["guidance"] == 3.5 and plain.extra["guidance"] == 2.0
    assert not np.allclose(card.local, plain.local)
    with model_card(pipe, default_guidance=3.5):  # an older card's key is still read
        np.testing.assert_array_equal(pipe(PROMPT, steps=3, seed=2)[0].local, card.local)
    with model_card(pipe, sampling={"guidance": 3.5, "steps": 7}, default_guidance=1.0):
        assert pipe.sampling == SamplingConfig(guidance=1.0, steps=7)  # each entry over its field


def test_card_beside_the_weights_is_read(tiny_run, tmp_path, embedding_cache):
    weights = tmp_path / "mine.safetensors"
    shutil.copy(tiny_run / "checkpoint.safetensors", weights)
    assert CameraPipeline.from_pretrained(weights).sampling == SamplingConfig()
    card = {"name": "mine", "sampling": {"guidance": 1.5, "guidance_interval": [0.1, 0.9]}}
    (tmp_path / "mine.json").write_text(json.dumps(card))
    pipe = CameraPipeline.from_pretrained(weights, cache=embedding_cache)
    assert pipe.sampling == SamplingConfig(guidance=1.5, guidance_interval=(0.1, 0.9))
    assert pipe.info["name"] == "mine"
    assert pipe(PROMPT, steps=2)[0].extra["guidance_interval"] == [0.1, 0.9]
    (tmp_path / "mine.json").write_text(json.dumps({"sampling": {"guidence": 1.5}}))
    with pytest.raises(
        InputError, match="model mine.safetensors: sampling: .*'guidence'.*'guidance'"
    ):
        CameraPipeline.from_pretrained(weights)
    (tmp_path / "mine.json").write_text('{"sampling": ')
    with pytest.raises(InputError, match="mine.json: model card is not valid JSON"):
        CameraPipeline.from_pretrained(weights)


def test_shipped_cards_sampling_objects():
    from cinecam.pipeline import ASSETS, SHIPPED_MODELS

    for name in SHIPPED_MODELS:
        path = ASSETS / f"{name}.json"
        if not path.is_file():
            pytest.skip("shipped models not installed")
        card = json.loads(path.read_text())
        sampling = SamplingConfig.from_card(card, name)
        assert sampling == SamplingConfig.from_dict(card["sampling"])
        assert sampling.guidance == 2.0 and sampling.steps == 20


# ----- the CLI gives the API's shot -----------------------------------------------------------


def test_cli_and_api_give_the_same_shot(pipe, tmp_path, monkeypatch, embedding_cache):
    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    config = tmp_path / "sampling.yaml"
    config.write_text("sampler: ddim\nkeyframe_projection: 3\nseam_filter: 0.5\n")
    start = "0,0.1,1.5,0.3,-0.2"
    argv = ["generate", PROMPT, "-o", str(tmp_path / "s.json"), "-o", str(tmp_path / "s.npz")]
    argv += ["--model", pipe.source, "--steps", "3", "--guidance", "2.5", "--seed", "7"]
    argv += ["--num-samples", "2", "--start-keyframe", start, "--sampling-config", str(config)]
    assert cli_main(argv) == 0
    from cinecam.data.trajectory import load_trajectories

    sampling = SamplingConfig.from_file(config, base=pipe.sampling)
    api = pipe(
        PROMPT,
        num_samples=2,
        steps=3,
        guidance=2.5,
        seed=7,
        start_keyframe=[float(v) for v in start.split(",")],
        sampling=sampling,
    )
    for suffix in ("json", "npz"):
        cli = load_trajectories(tmp_path / f"s.{suffix}")
        assert len(cli) == 2
        for a, c in zip(api, cli):
            np.testing.assert_allclose(c.local, a.local, rtol=0, atol=1e-6)
            assert c.seed == 7
            for key, value in a.extra.items():
                if key in SamplingConfig().to_dict():
                    assert c.extra[key] == value, key
    assert api[0].extra["sampler"] == "ddim" and api[0].extra["keyframe_projection"] == 3
    assert api[0].extra["seam_filter"] == 0.5 and api[0].extra["guidance"] == 2.5


# ----- the config's checks --------------------------------------------------------------------


@pytest.mark.parametrize(
    "fields, expect",
    [
        ({"steps": 0}, "steps must be an integer >= 1"),
        ({"steps": 2.0}, "steps must be an integer"),
        ({"sampler": "dimm"}, "did you mean 'ddim'"),
        ({"guidance": float("nan")}, "guidance must be a finite number"),
        ({"guidance": "2"}, "guidance must be a finite number"),
        ({"guidance_interval": [0.5]}, "guidance interval"),
        ({"guidance_start": [1.0, 1.0]}, "guidance start"),
        ({"keyframe_mode": "paint"}, "keyframe mode 'paint'"),
        ({"keyframe_projection": -2}, "keyframe projection"),
        ({"keyframe_projection": True}, "keyframe projection"),
        ({"seam_filter": float("inf")}, "seam filter"),
        ({"snap_keyframes": 1}, "snap_keyframes must be true or false"),
        ({"guidance_anchor": "none"}, "unknown sampling setting 'guidance_anchor'"),
        ({"step": 4}, "did you mean 'steps'"),
    ],
)
def test_bad_values_are_one_line_errors(fields, expect):
    with pytest.raises(InputError, match="^my.yaml: ") as err:
        SamplingConfig.from_dict(fields, "my.yaml")
    assert expect in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(InputError):
        SamplingConfig().replace(**fields)


def test_model_limits_are_checked_for_the_model(pipe):
    frames = pipe.frames
    resolved = pipe.resolve_sampling(SamplingConfig())
    assert resolved.keyframe_projection == frames // 5 and resolved.seam_filter > 0
    with pytest.raises(InputError, match=rf"in \[0, {frames - 1}\]"):
        pipe.resolve_sampling(SamplingConfig(keyframe_projection=frames))
    with pytest.raises(InputError, match="steps must be an integer in"):
        pipe.resolve_sampling(SamplingConfig(steps=10**6))
    with pytest.raises(InputError, match="sampling must be a SamplingConfig"):
        pipe(PROMPT, sampling={"steps": 2})


def test_bad_sampling_config_files_exit_2(pipe, tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("sampler: ddim\nguidance_intervall: [0, 1]\n")
    out = tmp_path / "x.json"
    argv = [
        "generate",
        PROMPT,
        "-o",
        str(out),
        "--model",
        pipe.source,
        "--sampling-config",
        str(bad),
    ]
    assert cli_main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did you mean 'guidance_interval'" in err[0], err
    assert not out.exists()
