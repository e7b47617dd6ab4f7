"""The prompt reader (issue 43): free film language in, an honest structured reading out.

:data:`DEV_PROMPTS` is the reader's development set: the prompts its rules were tuned on. The
held-out benchmark (benchmarks/prompts/heldout.yaml, scored by benchmarks/reader.py) is never
used here, and a test checks that no development prompt is one of its prompts.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from cinecam.errors import InputError
from cinecam.text.reader import GRAMMARS, NOT_BY_MODEL, Reading, read_prompt

ROOT = Path(__file__).resolve().parents[2]

#: (prompt, the properties it names), canonical names of cinecam.text.lexicon: the examples
#: quoted in issues 42 and 43 (the held-out benchmark quotes them too: they are public).
ISSUE_EXAMPLES = [
    ("push in on her face", {"movement": ("push_in",), "scale_end": "close_up"}),
    ("Move in closer on his face", {"movement": ("push_in",), "scale_end": "close_up"}),
    ("Lower the camera down to his feet level", {"movement": ("pedestal_down",), "angle": "low"}),
    ("Stay in place and rotate to keep the actor in view", {"movement": ("pan",)}),
    ("dolly in on her face", {"movement": ("push_in",), "scale_end": "close_up"}),
    ("truck left past him", {"movement": ("truck_left",)}),
    ("tilt up from his feet to his face", {"movement": ("tilt_up",)}),
    ("zoom in", {"movement": ("zoom_in",)}),
    (
        "dutch angle close-up",
        {"movement": ("static",), "scale_start": "close_up", "roll_deg": 15.0},
    ),
    ("bird's eye view, top shot", {"movement": ("static",), "angle": "top_shot"}),
    ("a full 360 around the hero", {"movement": ("orbit",), "amount": "full"}),
    ("handheld following shot behind him", {"movement": ("follow",), "handheld": True}),
    ("we go around her", {"movement": ("orbit",)}),
    ("truck right and push in", {"movement": ("truck_right", "push_in")}),
    ("don't move the camera", {"movement": ("static",)}),
    ("move in closer", {"movement": ("push_in",)}),
    ("no zoom", {"movement": ("static",), "negated": ("zoom in",)}),
    ("a quarter turn", {"movement": ("orbit",), "amount": "quarter"}),
    ("all the way around", {"movement": ("orbit",), "amount": "full"}),
    ("to her eyes", {"scale_start": "extreme_close_up"}),
]
#: The development prompts: written for tuning the rules, none of them in the benchmark.
DEV_PROMPTS = [
    ("a quarter turn around him", {"movement": ("orbit",), "amount": "quarter"}),
    ("go all the way round her", {"movement": ("orbit",), "amount": "full"}),
    ("push in to her eyes", {"movement": ("push_in",), "scale_end": "extreme_close_up"}),
    ("pan right over 4 seconds", {"movement": ("pan_right",), "seconds": 4.0}),
    ("no zoom, dolly in", {"movement": ("push_in",), "negated": ("zoom in",)}),
    (
        "The camera looks straight at the actor, neither up nor down.",
        {"movement": ("static",), "angle": "eye_level"},
    ),
    # crew jargon
    (
        "dolly out from an mcu to a wide",
        {"movement": ("pull_out",), "scale_start": "medium_close_up", "scale_end": "long"},
    ),
    ("crab right", {"movement": ("truck_right",)}),
    ("pedestal up", {"movement": ("pedestal_up",)}),
    ("jib down", {"movement": ("pedestal_down",)}),
    ("crane up high over her", {"movement": ("pedestal_up",)}),
    (
        "arc counterclockwise around the actor",
        {"movement": ("orbit",), "direction": "counter_clockwise"},
    ),
    (
        "orbit to the left, a half turn",
        {"movement": ("orbit",), "direction": "clockwise", "amount": "half"},
    ),
    ("dolly zoom", {"movement": ("dolly_zoom",)}),
    ("dolly out and zoom in together", {"movement": ("dolly_zoom_out",)}),
    ("canted close up", {"movement": ("static",), "roll_deg": 15.0}),
    ("dutch angle of 20 degrees", {"movement": ("static",), "roll_deg": 20.0}),
    ("ots shot from her right", {"view_start": "right_back"}),
    ("ECU", {"movement": ("static",), "scale_start": "extreme_close_up"}),
    ("MCU at eye level", {"scale_start": "medium_close_up", "angle": "eye_level"}),
    ("CU from a high angle", {"scale_start": "close_up", "angle": "high"}),
    ("extreme long shot, low angle", {"scale_start": "extreme_long", "angle": "low"}),
    ("worm's eye shot of the tower guard", {"angle": "worms_eye"}),
    ("overhead shot", {"angle": "top_shot"}),
    ("tilt down slowly", {"movement": ("tilt_down",), "speed": "slow"}),
    ("roll left", {"movement": ("roll_left",)}),
    ("the camera rolls clockwise", {"movement": ("roll_right",)}),
    ("track alongside him on his right", {"movement": ("track_alongside_right",)}),
    ("lead her as she walks", {"movement": ("lead",)}),
    ("he walks by the camera", {"movement": ("walk_past",)}),
    ("zoom out to an extreme wide", {"movement": ("zoom_out",), "scale_end": "extreme_long"}),
    ("on a 50mm lens", {"focal_mm": 50.0}),
    ("shot with a 100 mm lens, close-up", {"focal_mm": 100.0, "scale_start": "close_up"}),
    # first person, imperatives, run-ons, punctuation
    (
        "we pull back slowly from his face to a long shot",
        {
            "movement": ("pull_out",),
            "speed": "slow",
            "scale_start": "close_up",
            "scale_end": "long",
        },
    ),
    ("PUSH IN FAST", {"movement": ("push_in",), "speed": "fast"}),
    (
        "push in slowly low angle from behind she is on the left of the frame",
        {
            "movement": ("push_in",),
            "speed": "slow",
            "angle": "low",
            "view_start": "back",
            "screen_x": "left",
        },
    ),
    ("orbit;clockwise;fast", {"movement": ("orbit",), "direction": "clockwise", "speed": "fast"}),
    ("go up", {"movement": ("pedestal_up",)}),
    ("come down to her", {"movement": ("pedestal_down",)}),
    ("inch towards him", {"movement": ("push_in",)}),
    ("get away from her", {"movement": ("pull_out",)}),
    ("rise up from a low angle", {"movement": ("pedestal_up",), "angle": "low"}),
    (
        "circle him slowly, he is centred",
        {"movement": ("orbit",), "speed": "slow", "screen_x": "center"},
    ),
    (
        "the man is on the right of the screen, his head near the top of the frame",
        {"screen_x": "right", "screen_y": "top"},
    ),
    ("lots of headroom", {"screen_y": "bottom"}),
    ("a 3 second hold on her", {"movement": ("static",), "seconds": 3.0}),
    ("a five second shot", {"seconds": 5.0}),
    # negation
    ("do not pan, tilt up", {"movement": ("tilt_up",), "negated": ("pan",)}),
    ("the camera doesn't move", {"movement": ("static",)}),
    ("no camera movement, medium shot", {"movement": ("static",), "scale_start": "medium"}),
    ("without zooming, push in", {"movement": ("push_in",)}),
    # compounds
    ("crane up while orbiting her", {"movement": ("pedestal_up", "orbit")}),
    ("pull back and tilt down on him", {"movement": ("pull_out", "tilt_down")}),
    ("truck left then dolly in", {"movement": ("truck_left", "push_in")}),
    # third round
    ("the camera pushes in tight on her", {"movement": ("push_in",), "scale_end": "close_up"}),
    ("a sweeping crane move upwards", {"movement": ("pedestal_up",)}),
    (
        "static wide, she walks past from left to right",
        {"movement": ("walk_past",), "scale_start": "long"},
    ),
    ("pan from left to right", {"movement": ("pan_right",)}),
    ("truck from right to left", {"movement": ("truck_left",)}),
    ("reverse tracking shot in front of him", {"movement": ("lead",)}),
    (
        "close-up, the face is on the right third",
        {"scale_start": "close_up", "screen_x": "right", "ignored": ()},
    ),
    ("the horizon tilts as we roll left", {"movement": ("roll_left",), "ignored": ()}),
    ("a dutch angle of minus 10 degrees", {"roll_deg": -10.0}),
    ("rotate the camera 90 degrees around him", {"movement": ("orbit",), "amount": "quarter"}),
    ("go around to his back", {"movement": ("orbit",), "view_start": None, "view_end": "back"}),
    ("a low, wide shot from the ground", {"angle": "low", "scale_start": "long"}),
    ("slowly zoom back", {"movement": ("zoom_out",), "speed": "slow"}),
    ("it lasts about five seconds, pull out", {"movement": ("pull_out",), "seconds": 5.0}),
    # second round of development prompts
    ("sweep the camera to the right as she runs", {"movement": ("pan_right",)}),
    (
        "orbit 180 degrees around the boxer from his front",
        {"movement": ("orbit",), "amount": "half", "view_start": "front"},
    ),
    ("circle around him twice", {"movement": ("orbit",), "unsupported": ("twice",)}),
    (
        "zoom slowly into a tight close up",
        {"movement": ("zoom_in",), "speed": "slow", "scale_end": "close_up"},
    ),
    ("dolly zoom in on the detective", {"movement": ("dolly_zoom_in",)}),
    ("roll the frame clockwise by 30 degrees", {"movement": ("roll_right",), "roll_deg": 30.0}),
    ("field of view of 30 degrees, static", {"movement": ("static",), "fov_deg": 30.0}),
    ("a shot from directly overhead", {"angle": "top_shot", "ignored": ()}),
    ("the camera trails her as she walks away", {"movement": ("follow",), "ignored": ()}),
    ("i need a fast whip pan left", {"movement": ("pan_left",), "speed": "fast"}),
    (
        "camera at eye level, off to the actor's right, not moving",
        {"movement": ("static",), "angle": "eye_level", "view_start": "right", "ignored": ()},
    ),
    (
        "the camera moves from her back to her front",
        {"movement": ("orbit",), "view_start": "back", "view_end": "front"},
    ),
    (
        "extreme close up on his eyes then pull back to a full shot",
        {"movement": ("pull_out",), "scale_start": "extreme_close_up", "scale_end": "long"},
    ),
    (
        "we back away from the old lady at a brisk pace",
        {"movement": ("pull_out",), "speed": "fast", "ignored": ()},
    ),
    (
        "a crash zoom into her eyes",
        {"movement": ("zoom_in",), "speed": "fast", "scale_end": "extreme_close_up"},
    ),
    (
        "start wide and end in a close up as we dolly forward",
        {"movement": ("push_in",), "scale_start": "long", "scale_end": "close_up"},
    ),
    (
        "the camera slowly creeps toward the actor until we see only his eyes",
        {"movement": ("push_in",), "speed": "slow", "scale_end": "extreme_close_up"},
    ),
    ("crab right while pushing in", {"movement": ("truck_right", "push_in")}),
    ("arc left while craning up", {"movement": ("orbit", "pedestal_up"), "direction": "clockwise"}),
    ("over his right shoulder, medium shot", {"view_start": "right_back", "scale_start": "medium"}),
    (
        "no panning and no zooming, only a slow push",
        {"movement": ("push_in",), "speed": "slow", "negated": ("pan", "zoom in")},
    ),
    ("let him walk by while the camera holds still", {"movement": ("walk_past",)}),
    ("we walk beside her on her right as she jogs", {"movement": ("track_alongside_right",)}),
]


def _check(reading: Reading, expect: dict) -> list[str]:
    return [
        f"{k}: {getattr(reading, k)!r} != {v!r}"
        for k, v in expect.items()
        if getattr(reading, k) != v
    ]


@pytest.mark.parametrize(
    "prompt, expect", ISSUE_EXAMPLES + DEV_PROMPTS, ids=[p for p, _ in ISSUE_EXAMPLES + DEV_PROMPTS]
)
def test_dev_prompts(prompt, expect):
    reading = read_prompt(prompt, grammar="film" if _film_available() else "paper")
    assert not _check(reading, expect), reading.summary()


def _film_available() -> bool:
    try:
        import cinecam.data.synthetic.film_templates  # noqa: F401
    except ImportError:
        return False
    return True


def test_dev_prompts_are_not_benchmark_prompts():
    yaml = pytest.importorskip("yaml")
    bench = yaml.safe_load((ROOT / "benchmarks/prompts/heldout.yaml").read_text())
    texts = {e["text"].lower() for part in ("prompts", "out_of_scope") for e in bench[part]}
    assert not texts & {p.lower() for p, _ in DEV_PROMPTS}
    assert texts & {p.lower() for p, _ in ISSUE_EXAMPLES} <= {p.lower() for p, _ in ISSUE_EXAMPLES}


def test_the_comma_does_not_cut_a_fact_apart():
    r = read_prompt(
        "The camera shoots the actor head on, at eye level, neither up nor down, push in"
    )
    assert r.angle == "eye_level" and r.movement == ("push_in",) and r.view_start == "front"
    assert read_prompt("at the actor, neither up nor down").angle == "eye_level"


def test_no_move_named_is_a_still_camera():
    for prompt in ("a medium shot of her", "low angle", "banana spaceship"):
        assert read_prompt(prompt).movement == ("static",)


@pytest.mark.parametrize(
    "prompt, term",
    [
        ("banana spaceship", "banana spaceship"),
        ("pan left, purple giraffe", "purple giraffe"),
        ("orbit the blorf", "blorf"),
    ],
)
def test_unknown_words_are_reported_as_ignored(prompt, term):
    r = read_prompt(prompt)
    assert term in r.ignored
    assert any(term in line for line in r.summary())


@pytest.mark.parametrize(
    "prompt, term",
    [
        ("rack focus onto the door", "rack focus"),
        ("a dolly in with a focus pull", "focus pull"),
        ("a two shot of them", "two shot"),
        ("slow motion close up", "slow motion"),
        ("use a 500mm lens", "500 mm lens"),
        ("hold for 45 seconds", "45 seconds"),
        ("dutch angle of 100 degrees", "100 degrees"),
    ],
)
def test_film_terms_it_cannot_do_are_reported(prompt, term):
    r = read_prompt(prompt)
    assert any(term in u for u in r.unsupported), r.unsupported
    assert any(line.startswith("not supported yet:") and term in line for line in r.summary())


@pytest.mark.parametrize(
    "prompt, move",
    [
        ("zoom in", "zoom in"),
        ("truck left", "truck left"),
        ("tilt up", "tilt up"),
        ("a vertigo shot", "dolly zoom"),
        ("roll right", "roll right"),
        ("follow him", "follow"),
        ("handheld close-up", "handheld"),
        ("top shot of her", "top shot"),
    ],
)
def test_paper_grammar_reports_the_moves_its_models_cannot_make(prompt, move):
    r = read_prompt(prompt, grammar="paper")
    assert any(u.startswith(NOT_BY_MODEL) and move in u for u in r.unsupported), r.unsupported
    assert any(line.startswith(NOT_BY_MODEL) for line in r.summary())


@pytest.mark.parametrize("prompt", ["on an 85mm lens", "dutch angle close-up"])
def test_a_held_lens_or_dutch_angle_is_not_reported(prompt):
    """The pipeline holds them on every frame (``lens=``), so any model can honour them."""
    r = read_prompt(prompt, grammar="paper")
    assert not r.unsupported and (r.fov_deg is not None or r.roll_deg is not None)


def test_paper_compound_keeps_one_move_and_reports_the_other():
    r = read_prompt("truck right and push in", grammar="paper")
    assert r.movement == ("truck_right", "push_in")
    assert r.clauses[0] == "The camera pushes in on the character."
    assert NOT_BY_MODEL + "truck right" in r.unsupported


def test_paper_clauses_are_caption_sentences():
    from cinecam.data.synthetic.captions import read_sentence

    r = read_prompt(
        "slowly dolly in from a long shot to a close up, low angle, from behind, "
        "she is frame left, over 5 seconds",
        grammar="paper",
    )
    props = ["movement", "angle", "scale", "view", "screen_x", "velocity", "duration"]
    assert len(r.clauses) == len(props)
    wants = ["push_in", "low", "long->close_up", "back", "left", "slow", "5"]
    for clause, prop, want in zip(r.clauses, props, wants):
        assert want in read_sentence(prop, clause), (prop, clause)


def test_paper_pan_and_orbit_state_their_direction():
    from cinecam.data.synthetic.captions import read_sentence

    r = read_prompt("pan left, wide", grammar="paper")
    assert read_sentence("direction", r.clauses[1]) == {"left"}
    assert r.clauses[2] == "It starts on a long shot."
    r = read_prompt("orbit her clockwise a quarter turn from the front", grammar="paper")
    assert read_sentence("direction", r.clauses[1]) == {"clockwise"}
    assert read_sentence("view", r.clauses[2]) == {"front->right"}


def test_reading_to_dict_and_summary():
    import json

    r = read_prompt("slow push in on her face over 3 seconds, banana spaceship, rack focus")
    d = json.loads(json.dumps(r.to_dict()))
    assert d["movement"] == ["push_in"] and d["speed"] == "slow" and d["seconds"] == 3.0
    lines = r.summary()
    assert lines[0].startswith("reading: push in")
    assert lines[1] == "ignored: 'banana spaceship'"
    assert lines[2] == "not supported yet: rack focus"


@pytest.mark.parametrize("bad", ["", " ,. ;", 7, None])
def test_empty_or_non_text_prompt(bad):
    with pytest.raises(InputError, match="prompt"):
        read_prompt(bad)


def test_unknown_grammar():
    with pytest.raises(InputError, match="grammar"):
        read_prompt("pan left", grammar="western")
    assert GRAMMARS == ("paper", "film")


def test_reading_is_fast():
    prompts = [p for p, _ in DEV_PROMPTS]
    read_prompt(prompts[0])
    t0 = time.perf_counter()
    for p in prompts:
        read_prompt(p)
    per_prompt = (time.perf_counter() - t0) / len(prompts)
    assert per_prompt < 0.05, f"{per_prompt * 1000:.1f} ms a prompt"


# -- the vocabulary ----------------------------------------------------------------------------


def test_every_term_is_used_by_its_example_and_read():
    import re

    from cinecam.text import lexicon as lx
    from cinecam.text.reader import normalise

    for term in lx.TERMS:
        text = " ".join(normalise(term.example))
        assert any(re.search(rf"(?<!\S)(?:{p})(?!\S)", text) for p in term.patterns), term.term
    for verb in lx.VERBS:
        words = normalise(verb.example)
        assert any(re.fullmatch(verb.forms, w) for w in words), verb.term
        assert read_prompt(verb.example).movement != ("static",), verb.example


def test_vocabulary_examples_are_not_benchmark_prompts():
    yaml = pytest.importorskip("yaml")
    from cinecam.text import lexicon as lx

    bench = yaml.safe_load((ROOT / "benchmarks/prompts/heldout.yaml").read_text())
    texts = {e["text"].lower() for part in ("prompts", "out_of_scope") for e in bench[part]}
    assert not texts & {e.example.lower() for e in (*lx.TERMS, *lx.VERBS)}


def test_vocabulary_doc_matches_the_lexicon():
    from cinecam.text.lexicon import vocabulary_markdown

    assert (ROOT / "docs" / "VOCABULARY.md").read_text() == vocabulary_markdown(), (
        "docs/VOCABULARY.md is stale: cinecam vocabulary --markdown > docs/VOCABULARY.md"
    )


def test_vocabulary_command_lists_every_group(capsys):
    import argparse

    from cinecam.commands import vocabulary
    from cinecam.text.lexicon import GROUPS, TERMS

    parser = argparse.ArgumentParser()
    vocabulary.register(parser.add_subparsers())
    args = parser.parse_args(["vocabulary"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    for group in GROUPS:
        assert f"{group}:\n" in out
    for term in TERMS:
        assert term.term in out and term.example in out
    args = parser.parse_args(["vocabulary", "--markdown"])
    assert args.func(args) == 0
    assert capsys.readouterr().out == (ROOT / "docs" / "VOCABULARY.md").read_text()


def test_film_clauses_are_the_film_captions():
    ft = pytest.importorskip("cinecam.data.synthetic.film_templates")
    from cinecam.text.reader_clauses import fill

    cases = {
        "truck right and push in": "truck_push_in_right",
        "zoom in": "zoom_in",
        "dutch angle close-up": "dutch",
        "bird's eye view": "top_shot",
        "pull out and tilt down": "pull_out_tilt_down",
        "roll left": "roll_left",
    }
    for prompt, fine in cases.items():
        r = read_prompt(prompt, grammar="film")
        assert r.clauses[0] == fill(ft.FILM_MOVEMENT_PHRASES[fine][0]), prompt
        assert not r.unsupported, r.unsupported
    r = read_prompt("handheld, orbit her clockwise a half turn", grammar="film")
    assert r.clauses[:2] == (
        "The camera orbits a half turn around the character clockwise.",
        fill(ft.HANDHELD_PHRASES[0]),
    )
    r = read_prompt("push in and pan left", grammar="film")
    assert NOT_BY_MODEL + "pan left (with push in)" in r.unsupported


# -- the captions typed as one string ----------------------------------------------------------
_PAPER_CLASS = {"pan_left": "pan", "pan_right": "pan", "pedestal_up": "boom_up"}
_PAPER_CLASS["pedestal_down"] = "boom_down"


def _descriptions(n: int = 200, seed: int = 77):
    from cinecam.data.synthetic.generator import generate_sequences

    return generate_sequences(n, seed=seed, frames=60).meta


def test_caption_descriptions_typed_as_one_string_read_back_to_their_labels():
    right, total = {}, {}
    for m in _descriptions():
        r = read_prompt(" ".join(m["sentences"]))
        got = {
            "angle": r.angle,
            "scale_start": r.scale_start,
            "view_start": r.view_start,
            "screen_x": r.screen_x,
            "screen_y": r.screen_y,
            "velocity": r.speed,
        }
        if m["movement"] != "static":  # a static caption may say "follows him" (a tracking view)
            got["movement"] = _PAPER_CLASS.get(r.movement[0], r.movement[0])
        if m["movement"] in ("push_in", "pull_out"):
            got["scale_end"] = r.scale_end
        if m["movement"] == "orbit":
            got["direction"] = r.direction
        for k, v in got.items():
            total[k] = total.get(k, 0) + 1
            right[k] = right.get(k, 0) + (v == m[k])
    low = {k: f"{right[k]}/{total[k]}" for k in total if right[k] < 0.98 * total[k]}
    assert not low, low


def test_paper_clauses_of_a_caption_description_are_caption_sentences():
    from cinecam.data.synthetic.captions import read_sentence

    props = ("movement", "direction", "angle", "scale", "view", "screen_x", "screen_y")
    props += ("velocity", "duration")
    for m in _descriptions(60, seed=5):
        r = read_prompt(" ".join(m["sentences"]), grammar="paper")
        assert not r.unsupported, r.unsupported
        for clause in r.clauses:
            assert clause.startswith("to ") or any(read_sentence(p, clause) for p in props), clause


@pytest.mark.slow
def test_reader_benchmark(tmp_path):
    import json
    import sys

    sys.path.insert(0, str(ROOT))
    from benchmarks import reader as bench

    out = tmp_path / "reader.json"
    assert bench.main(["--no-retrieval", "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["reading"]["movement"]["of"] >= 200
    assert result["reading"]["movement"]["pct"] >= 90.0
    assert result["out_of_scope"]["terms"] >= 40
    assert result["speed_ms_per_prompt"]["max"] < 100.0
    assert (
        result["routes_heldout"]["reader"]["movement_pct"]
        > (result["routes_heldout"]["clause_route"]["movement_pct"])
    )


def test_symbols_are_reported_and_strict_raises():
    r = read_prompt("push in 🎬 #")
    assert r.movement == ("push_in",) and r.ignored == ("🎬", "#")
    with pytest.raises(InputError, match="ignored"):
        r.check_strict()
    with pytest.raises(InputError, match="rack focus"):
        read_prompt("rack focus, push in").check_strict()
    read_prompt("slow push in on her face").check_strict()  # nothing to report


def test_film_caption_descriptions_read_back_to_their_moves():
    pytest.importorskip("cinecam.data.synthetic.film")
    from cinecam.data.synthetic.generator import generate_sequences
    from cinecam.text.reader_clauses import FILM_NAME

    compound = {fine: tuple(sorted(moves)) for moves, fine in FILM_NAME.items()}
    still = {"dutch": "static", "top_shot": "static", "worms_eye": "static"}
    wrong = []
    for m in generate_sequences(200, seed=91, frames=60, grammar="film").meta:
        r = read_prompt(" ".join(m["sentences"]), grammar="film")
        move = m["movement"]
        want = compound.get(move) or (still.get(move, move),)
        got = tuple(sorted(r.movement)) if move in compound else r.movement
        if got != want or r.unsupported or r.handheld != bool(m.get("handheld")):
            wrong.append((move, r.summary()))
    assert len(wrong) <= 2, wrong[:5]


def test_model_clauses_are_cut_as_the_models_captions_were():
    r = read_prompt("dolly in from a wide to a close up, slowly", grammar="paper")
    assert r.model_clauses("sentences") == list(r.clauses)
    assert r.model_clauses("transitions")[1:3] == [
        "The camera moves from a long shot.",
        "to a close-up.",
    ]


@pytest.mark.parametrize(
    "prompt, move",
    [
        ("As the character moves right, the camera trucks left to maintain a consistent framing.", "truck_left"),
        ("while she walks forward the camera follows her from behind", "follow"),
        ("push in as he walks toward the camera", "push_in"),
    ],
)  # fmt: skip
def test_the_characters_own_motion_is_not_a_camera_move(prompt, move):
    """E.T.'s captions open with the character's motion: the camera's move is read from the rest,
    and the character's motion is reported (cinecam takes it from a track, not from words)."""
    r = read_prompt(prompt, grammar="film")
    assert r.movement == (move,)
    # a film model reads it with a walking move; otherwise it is reported
    assert any("character's own motion" in u for u in r.unsupported) == (move != "follow")
    paper = read_prompt(prompt, grammar="paper")
    assert any("character's own motion" in u for u in paper.unsupported), paper.unsupported
