"""The Python API given values of the wrong type, and prompts the model reads less of than
they say.

Property: a wrong-typed argument is a one-line :class:`InputError` that names the argument, what
it must be and what was given, before any sampling; a prompt's clauses beyond the model's slots
and a prompt with no word of the captions' camera language are a :class:`PromptWarning` (one line
on the CLI's stderr) and generation goes on; what ``conditioned on:`` prints is what the model reads.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import torch

from cinecam.cli import main as cli_main
from cinecam.errors import InputError
from cinecam.pipeline import CameraPipeline
from cinecam.pipeline.inputs import PromptWarning

PROMPT = "The camera pushes in. Low angle."


@pytest.fixture(scope="module")
def pipe(tiny_run, embedding_cache):
    return CameraPipeline.from_pretrained(tiny_run, cache=embedding_cache)


def one_line(exc: BaseException) -> str:
    msg = str(exc)
    assert msg.strip() and "\n" not in msg and len(msg) < 300, msg
    return msg


def prompt_warnings(fn, *args, **kwargs):
    """(result, the PromptWarning messages ``fn`` raised)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn(*args, **kwargs)
    return out, [str(w.message) for w in caught if issubclass(w.category, PromptWarning)]


def bad_values(pipe):
    e = pipe.config.denoiser.text_dim
    return [
        ({"guidance": "2"}, ["guidance", "'2'"]),
        ({"fps": "30"}, ["fps", "number", "'30'"]),
        ({"fps": 1e-300}, ["fps", "1e-300"]),
        ({"fps": True}, ["fps", "True"]),
        ({"character_height": "1.8"}, ["character_height", "'1.8'"]),
        ({"frames": "30"}, ["frames", "'30'"]),
        ({"num_samples": True}, ["num_samples", "True"]),
        ({"generator": np.random.default_rng(0)}, ["generator", "torch.Generator", "numpy"]),
        ({"generator": 3}, ["generator", "torch.Generator", "seed=3"]),
        ({"text_embeddings": torch.zeros(2, e, dtype=torch.int64)}, ["text_embeddings", "int64"]),
        ({"text_embeddings": torch.zeros(2, 7)}, ["text_embeddings", f"(k, {e})", "(2, 7)"]),
        ({"text_embeddings": torch.zeros(40, e)}, ["text_embeddings", "k in [1, 12]"]),
        ({"text_embeddings": torch.full((1, e), float("nan"))}, ["text_embeddings", "NaN"]),
        ({"text_embeddings": [[0.0] * e]}, ["text_embeddings", "list"]),
        ({"track": 42}, ["track", "CharacterTrack", "read_character_track", "42"]),
        ({"track": "missing.json"}, ["missing.json"]),
    ]


def test_wrong_types_are_one_line_errors_naming_the_argument(pipe):
    for kwargs, expect in bad_values(pipe):
        with pytest.raises(InputError) as info:
            pipe(PROMPT, steps=1, **kwargs)
        msg = one_line(info.value)
        for part in expect:
            assert part in msg, (kwargs, msg)


def test_numpy_integers_accepted_bools_refused(pipe):
    ref = pipe(PROMPT, num_samples=2, steps=2, frames=30, seed=3)
    out = pipe(
        PROMPT, num_samples=np.int64(2), steps=np.int64(2), frames=np.int32(30), seed=np.uint8(3)
    )
    assert len(out) == 2 and out[0].n_frames == 30 and out[0].seed == 3
    assert type(out[0].seed) is int and type(out[0].extra["steps"]) is int  # JSON-recordable
    np.testing.assert_array_equal(out[1].local, ref[1].local)
    for kw in ({"num_samples": True}, {"seed": True}, {"frames": np.bool_(True)}):
        with pytest.raises(InputError):
            pipe(PROMPT, steps=1, **kw)


def test_text_embeddings_of_another_float_dtype_or_numpy(pipe):
    emb = pipe.embedder.embed(["The camera pushes in.", "Low angle."])
    ref = pipe(PROMPT, steps=2, text_embeddings=emb)
    for other in (emb.double(), emb.numpy(), emb.double().numpy()):
        out, caught = prompt_warnings(pipe, "reference images", steps=2, text_embeddings=other)
        np.testing.assert_array_equal(out[0].local, ref[0].local)
        assert caught == []  # the prompt is only recorded: nothing to warn about


def test_fps_bounded_by_the_models_shot(pipe, tmp_path, capsys):
    low = pipe.min_fps
    assert 0 < low < 1
    assert pipe(PROMPT, steps=1, fps=low)[0].n_frames == 2
    for fps in (1e-300, low * 0.99, 1001.0):
        with pytest.raises(InputError, match="fps must be"):
            pipe(PROMPT, steps=1, fps=fps)
    out = tmp_path / "shot.glb"
    code = cli_main(["generate", "Orbit.", "--fps", "1e-300", "--steps", "1", "-o", str(out)])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(err) == 1 and "fps" in err[0], err
    assert not out.exists()


def test_track_file_path_is_read_as_the_cli_reads_it(pipe, tmp_path):
    from cinecam.geometry.tracks import read_character_track

    path = tmp_path / "walk.json"
    frames = [{"head": [0.1 * i, 1.7, 0.0], "heading_deg": 3.0 * i} for i in range(40)]
    path.write_text(json.dumps({"fps": 30, "frames": frames}))
    out = pipe(PROMPT, steps=1, frames=30, track=path)
    again = pipe(PROMPT, steps=1, frames=30, track=str(path))
    want = read_character_track(path, 30, 30.0)
    for t in (out[0], again[0]):
        np.testing.assert_array_equal(t.track.head, want.head)
        t.validate()
    short = type(want)(want.head[:10], want.heading[:10])  # a moving track shorter than the shot
    with pytest.raises(InputError, match="10 poses"):
        pipe(PROMPT, steps=1, frames=30, track=short)


def test_clauses_beyond_the_slots_warn_and_read_as_lists_what_the_model_reads(
    pipe, tmp_path, capsys
):
    slots = pipe.clause_slots
    clauses = [f"The camera pushes in {i}." for i in range(slots + 2)]
    out, caught = prompt_warnings(pipe, clauses, steps=2, seed=1)  # a list: its own clauses
    assert len(caught) == 1 and f"first {slots}" in caught[0] and "dropped 2" in caught[0]
    assert out[0].extra["clauses"] == clauses[:slots]
    assert out[0].extra["dropped_clauses"] == clauses[slots:]
    kept = pipe(clauses[:slots], steps=2, seed=1)  # the model reads only those
    np.testing.assert_array_equal(out[0].local, kept[0].local)
    # typed as one string, the prompt reader reads it: one move, nothing dropped, no warning
    code = cli_main(
        ["generate", " ".join(clauses), "--model", str(pipe.source), "--steps", "1"]
        + ["-o", str(tmp_path / "o.json")]
    )
    cap = capsys.readouterr()
    read_as = [line for line in cap.out.splitlines() if line.startswith("conditioned on:")]
    assert code == 0 and read_as == ["conditioned on: The camera pushes in on the character."]
    assert not [line for line in cap.err.splitlines() if "warning" in line]


@pytest.mark.parametrize("prompt", ["\u200b\u200b", "\u200b. \u2060\ufeff", ["\u200b"], "🎥 🎬"])
def test_prompt_with_nothing_readable_refused(pipe, tmp_path, capsys, prompt):
    with pytest.raises(InputError, match="no letters or digits") as info:
        pipe(prompt, steps=1)
    one_line(info.value)
    if isinstance(prompt, str):
        out = tmp_path / "o.json"
        code = cli_main(["generate", prompt, "--model", str(pipe.source), "-o", str(out)])
        err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        # the CLI's prompt reader refuses it first, in its own words
        assert code == 2 and len(err) == 1, err
        assert "no letters" in err[0] or "describe the shot in words" in err[0], err
        assert not out.exists()



def test_prompt_byte_that_is_not_utf8_is_one_line(pipe, tmp_path, capsys):
    """A shell passes byte 0xFF as a lone surrogate (PEP 383); the encoder cannot take it."""
    prompt = "The camera pushes in \udcff."  # what argv holds for b"... \xff."
    with pytest.raises(InputError, match="byte 0xff") as info:
        pipe(prompt, steps=1)
    one_line(info.value)
    out = tmp_path / "o.json"
    code = cli_main(["generate", prompt, "--model", str(pipe.source), "-o", str(out)])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(err) == 1 and "not UTF-8" in err[0], err
    assert not out.exists()

UNREAD = [
    "banana spaceship",
    "La cámara se acerca lentamente al personaje.",
    "Die Kamera fährt langsam nach links.",
    "カメラがゆっくり近づく。",
]
CAMERA = [PROMPT, "Orbit.", "Dolly in slowly, a close-up.", "zoom out", "Crane up to a wide shot."]


def test_prompt_without_camera_words_warns_and_generates(pipe, tmp_path, capsys):
    for prompt in UNREAD:
        out, caught = prompt_warnings(pipe, prompt, steps=1)
        assert len(out) == 1 and out[0].n_frames > 0
        assert len(caught) == 1 and "English camera language" in caught[0], (prompt, caught)
    for prompt in CAMERA:  # the captions' words, and a user's movement words, do not warn
        assert prompt_warnings(pipe, prompt, steps=1)[1] == [], prompt
    path = tmp_path / "o.json"
    code = cli_main(
        ["generate", UNREAD[0], "--model", str(pipe.source), "--steps", "1", "-o", str(path)]
    )
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 0 and path.exists()
    assert len(err) == 1 and "warning" in err[0] and "camera language" in err[0], err
