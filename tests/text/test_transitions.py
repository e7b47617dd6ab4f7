"""Cutting a stated change ("from A to B") into its start and its end clause."""

from __future__ import annotations

import dataclasses
import json

import pytest

from cinecam.data.synthetic.captions import read_sentence
from cinecam.errors import InputError
from cinecam.text.clauses import (
    CLAUSE_MODES,
    condition_clauses,
    split_clauses,
    split_transition,
    split_velocity,
    start_framing,
)


@pytest.mark.parametrize(
    "clause, parts",
    [
        (
            "The camera moves from a long shot to a close-up.",
            ["The camera moves from a long shot.", "to a close-up."],
        ),
        ("From the front round to the left side.", ["From the front.", "to the left side."]),
        (
            "It starts from the front and ends on the right side.",
            ["It starts from the front.", "ends on the right side."],
        ),
        (
            "Starting from behind, it ends up head-on.",
            ["Starting from behind.", "it ends up head-on."],
        ),
        ("An ELS going to a CU.", ["An ELS.", "to a CU."]),
        ("a full shot to an extreme wide shot", ["a full shot", "to an extreme wide shot"]),
        # a user's movement and start framing in one clause: the movement becomes its own
        (
            "push in from a long shot to a close-up",
            ["push in", "From a long shot", "to a close-up"],
        ),
        (
            "The camera pushes in from a long shot to a close-up.",
            ["The camera pushes in.", "From a long shot.", "to a close-up."],
        ),
        ("Orbit from the front to the left side", ["Orbit", "From the front", "to the left side"]),
        # a movement that names only its end framing: the movement, then the end
        ("The camera pushes in to a close-up.", ["The camera pushes in.", "to a close-up."]),
        ("push in into an extreme close-up", ["push in", "to an extreme close-up"]),
        ("The camera pulls back to a wide shot.", ["The camera pulls back.", "to a wide shot."]),
        ("It dollies in to a MCU", ["It dollies in", "to a MCU"]),
        (
            "The shot starts on a head-and-shoulders shot and ends on a CU.",
            ["The shot starts on a head-and-shoulders shot.", "ends on a CU."],
        ),
    ],
)
def test_changes_are_cut_in_two(clause, parts):
    assert split_transition(clause) == parts


@pytest.mark.parametrize(
    "clause",
    [
        "The camera pans to the left.",
        "The cam swivels to the left with him.",  # "swivELS" is not a shot name
        "It turns to follow him.",
        "The camera pulls back from the character.",
        "The actor sits in the central third, left to right.",
        "It begins as a head-and-shoulders shot.",
        "The camera pushes in to the person.",
        "The camera moves closer to the character.",
        "The camera orbits to the back.",
    ],
)
def test_other_clauses_stay_whole(clause):
    assert split_transition(clause) == [clause]


@pytest.mark.parametrize(
    "clause, rewritten",
    [
        ("The camera pans from left to right.", "The camera pans to the right."),
        ("pan from the right to the left", "pan to the left"),
        ("Whip pan left to right.", "Whip pan to the right."),
        (
            "The camera swivels from right to left to follow him.",
            "The camera swivels to the left to follow him.",
        ),
        ("Panning from the left side over to the right side.", "Panning to the right."),
    ],
)
def test_a_pan_from_one_side_to_the_other_names_its_direction(clause, rewritten):
    # not two views ("From left." / "to right."): the captions' way of saying it, one clause
    assert split_transition(clause) == [rewritten]
    assert split_transition(rewritten) == [rewritten]


@pytest.mark.parametrize(
    "clause, parts, speed",
    [
        # the captions' velocity sentence, from the user's adjective or adverb
        (
            "slow push in from a long shot to a close-up",
            ["push in", "From a long shot", "to a close-up", "A slow move"],
            "slow",
        ),
        (
            "slow push in into an extreme close-up",
            ["push in", "to an extreme close-up", "A slow move"],
            "slow",
        ),
        ("Slow pan from the left to the right.", ["Pan to the right.", "A slow move."], "slow"),
        (
            "The camera slowly pushes in to a close-up.",
            ["The camera pushes in.", "to a close-up.", "The camera moves slowly."],
            "slow",
        ),
        ("A fast push in to a close-up.", ["A push in.", "to a close-up.", "A fast move."], "fast"),
        (
            "The camera quickly pans to the left.",
            ["The camera pans to the left.", "The camera moves quickly."],
            "fast",
        ),
        (
            "The camera orbits around him gently.",
            ["The camera orbits around him.", "The camera moves gently."],
            "slow",
        ),
        (
            "The camera pushes in at a relaxed pace.",
            ["The camera pushes in.", "The camera moves at a relaxed pace."],
            "slow",
        ),
        ("A gradual crane up.", ["A crane up.", "A gradual move."], "slow"),
        (
            "The camera moves in slowly.",
            ["The camera moves in.", "The camera moves slowly."],
            "slow",
        ),
        ("steady dolly in", ["dolly in", "A steady move"], "normal"),
    ],
)
def test_a_speed_inside_the_movement_becomes_the_captions_velocity_sentence(clause, parts, speed):
    assert split_transition(clause) == parts
    # idempotent (a pan's way named in it: the direction rule appends its sentence)
    assert condition_clauses(parts, "transitions")[: len(parts)] == parts
    # the new clause is a sentence the captions use for that speed
    sentence = parts[-1] if parts[-1].endswith(".") else parts[-1] + "."
    assert read_sentence("velocity", sentence) == {speed}


@pytest.mark.parametrize(
    "clause, sentence, speed",
    [
        # a speed as a clause of its own: the captions' velocity sentence alone
        ("slowly.", "The camera moves slowly.", "slow"),
        ("Slowly", "The camera moves slowly", "slow"),
        ("Fast!", "A fast move!", "fast"),
        ("very slow", "A slow move", "slow"),
        ("nice and slow", "A slow move", "slow"),
        ("at a steady pace.", "The camera moves at a steady pace.", "normal"),
        ("Quite gradual.", "A gradual move.", "slow"),
    ],
)
def test_a_bare_speed_becomes_the_captions_velocity_sentence(clause, sentence, speed):
    assert split_velocity(clause) == [sentence]
    assert split_transition(clause) == [sentence]
    assert condition_clauses([sentence], "transitions") == [sentence]  # idempotent
    assert read_sentence("velocity", sentence.rstrip(".!") + ".") == {speed}


def test_a_bare_speed_after_a_move_is_its_own_sentence():
    clauses = condition_clauses(
        split_clauses("The camera pushes in to a close-up, slowly."), "transitions"
    )
    assert clauses == ["The camera pushes in", "to a close-up", "The camera moves slowly"]


@pytest.mark.parametrize(
    "clause",
    [
        "The camera moves slowly.",  # the captions' own velocity sentence: no movement in it
        "A slow move.",
        "Steady camera movement.",
        "slow motion",
        "Neither fast nor slow.",
        "slow and fast push in",  # two speeds: left for the model to read whole
        "The camera pans quickly and steadily.",
        "A slowish push in.",  # not one of the captions' words
        "The camera pushes in slowly-ish.",
    ],
)
def test_clauses_without_one_speed_and_a_movement_stay_whole(clause):
    assert split_velocity(clause) == [clause]


@pytest.mark.parametrize(
    "clauses, rewritten",
    [
        (["The camera pans to the right.", "long shot."], "It starts on a long shot."),
        (["The camera booms up.", "Long shot."], "It starts on a long shot."),
        (["Pan right.", "ECU"], "It starts on an ECU"),
        (["pan to the left.", "a wide shot."], "It starts on a wide shot."),
        (["The camera cranes down.", "low angle."], "The camera starts at a low angle."),
        (["The camera pans left.", "eye level."], "The camera starts at eye level."),
        (["The camera pans left.", "High-angle shot."], "The camera starts at a high angle."),
        (["The camera orbits around him.", "front view."], "It starts from the front."),
        (["The camera circles him.", "Shot from behind."], "It starts from behind."),
        (["The camera orbits him.", "a left side view"], "It starts from the left side"),
        (["The camera orbits him.", "Rear right view."], "It starts from the back right."),
        (["The camera pans left.", "rear view."], "It starts from behind."),
    ],
)
def test_a_pan_or_boom_names_its_framing_at_the_start(clauses, rewritten):
    # the captions' phrasing for the moves whose framing changes (LABEL_FRAMES: "first")
    assert start_framing(clauses) == [clauses[0], rewritten]
    # (a pan's way named in it: the direction rule appends its sentence)
    assert condition_clauses(clauses, "transitions")[:2] == [clauses[0], rewritten]
    assert condition_clauses(clauses, "sentences") == clauses  # whole-sentence models: as typed
    prop = "scale" if "starts on" in rewritten else "view" if "from" in rewritten else "angle"
    assert len(read_sentence(prop, rewritten.rstrip(".") + ".")) == 1  # one of the captions


@pytest.mark.parametrize(
    "clauses",
    [
        ["The camera orbits around him.", "long shot."],  # an orbit holds its framing
        ["The camera stays still.", "A close-up."],
        ["The camera pushes in.", "close-up."],
        ["The camera pans.", "The camera orbits.", "long shot."],  # two movements: not a pan
        ["The camera pans to the left.", "a close-up of him."],  # more than a framing
        ["The camera pans to the left.", "It starts on a long shot."],
        ["A long shot."],
        ["The camera orbits him.", "Shot from above."],  # an angle, and an orbit holds it
        ["The camera orbits him.", "From the front."],  # already the captions' start clause
        ["The camera booms up.", "front view."],  # a boom holds its view
    ],
)
def test_other_framings_stay_as_typed(clauses):
    assert start_framing(clauses) == clauses


def test_the_start_rule_follows_the_generators_label_frames():
    """The properties the rule rewrites per movement are those the captions state at the start."""
    from cinecam.data.synthetic.generator import LABEL_FRAMES
    from cinecam.text.clauses import _START_ONLY

    for name, movements in (
        ("pan", ["pan"]),
        ("boom", ["boom_up", "boom_down"]),
        ("orbit", ["orbit"]),
    ):
        for m in movements:
            first = {
                p
                for p in ("scale", "angle", "view")
                if LABEL_FRAMES[m]["angle" if p == "angle" else f"{p}_start"] == "first"
            }
            assert set(_START_ONLY[name]) == first, m
    held = [m for m, at in LABEL_FRAMES.items() if all(v in ("all", None) for v in at.values())]
    assert held == ["static"]  # no rule for a static shot: it holds everything


def test_no_caption_sequence_is_rewritten_by_the_start_rule(tiny_dataset):
    from cinecam.data.dataset import load_dataset

    seqs = load_dataset(tiny_dataset).sentences
    pans = 0
    for sents in seqs:
        parts = [p for c in sents for p in split_transition(c)]
        assert start_framing(parts) == parts, sents
        pans += any("pan" in c.lower() for c in sents)
    assert pans > 5


def test_an_orbit_from_side_to_side_is_still_two_views():
    assert split_transition("The camera orbits from the left side to the right side.") == [
        "The camera orbits.",
        "From the left side.",
        "to the right side.",
    ]


def test_exactly_the_change_sentences_of_the_captions_are_cut(tiny_dataset):
    """Over every distinct caption sentence: cut iff it states a scale or view change."""
    from cinecam.data.dataset import load_dataset

    vocab = sorted({s for sents in load_dataset(tiny_dataset).sentences for s in sents})
    changes = 0
    for s in vocab:
        is_change = any("->" in v for p in ("scale", "view") for v in read_sentence(p, s))
        parts = split_transition(s)
        assert (len(parts) == 2) == is_change, s
        if not is_change:
            assert parts == [s]  # nothing rewritten either
        if is_change:
            changes += 1
            assert condition_clauses(parts, "transitions") == parts  # idempotent
    assert changes > 50


def test_condition_clauses_modes():
    clauses = ["The camera pushes in.", "It goes from a long shot to a CU."]
    assert condition_clauses(clauses, "sentences") == clauses
    assert condition_clauses(clauses, "transitions") == [
        "The camera pushes in.",
        "It goes from a long shot.",
        "to a CU.",
    ]
    assert set(CLAUSE_MODES) == {"sentences", "transitions"}
    with pytest.raises(InputError, match="text clause mode 'words'"):
        condition_clauses(clauses, "words")


def test_run_config_records_the_mode():
    from cinecam.model.config import RunConfig, get_config

    cfg = dataclasses.replace(get_config("tiny"), text_clauses="transitions")
    assert RunConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))).text_clauses == "transitions"
    old = cfg.to_dict()
    del old["text_clauses"]  # checkpoints written before the field
    assert RunConfig.from_dict(old).text_clauses == "sentences"
    with pytest.raises(InputError, match="text_clauses 'bag'"):
        dataclasses.replace(cfg, text_clauses="bag")


def test_training_and_generation_use_the_cut(
    tmp_path, tiny_dataset, tiny_run, embedding_cache, monkeypatch, capsys
):
    """A transitions model trains on the parts and cuts a user's prompt the same way."""
    from cinecam.cli import main as cli_main
    from cinecam.model.config import get_config
    from cinecam.pipeline import CameraPipeline
    from cinecam.train.loop import prepare_data

    cfg = dataclasses.replace(get_config("tiny"), text_clauses="transitions")
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    assert not any(len(split_transition(c)) > 1 for c in data.vocabulary)
    assert "to a close-up." in data.vocabulary or "to a closeup." in data.vocabulary
    plain = prepare_data(tiny_dataset, get_config("tiny"), cache=embedding_cache)
    assert data.sentence_index.shape[1] > plain.sentence_index.shape[1]

    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    recipe = tmp_path / "r.yaml"
    head = "name: m\nconfig: tiny\ndata: {sequences: 300, seed: 0}\nstages:\n  - name: only\n"
    recipe.write_text(head + "    steps: 4\n    text_clauses: transitions\n")
    argv = ["train", "--recipe", str(recipe), "--data", str(tiny_dataset), "--quiet"]
    assert cli_main([*argv, "--out", str(tmp_path / "out")]) == 0
    run = tmp_path / "out" / "only"
    pipe = CameraPipeline.from_pretrained(run)
    assert pipe.config.text_clauses == "transitions"
    prompt = "slow push in from a long shot to a close-up, low angle"
    # the prompt reader's caption sentences, the change cut into its two ends
    assert pipe.prompt_clauses(prompt) == [
        "The camera pushes in on the character.",
        "The camera shoots the character at a low angle.",
        "The camera moves from a long shot.",
        "to a close-up.",
        "The camera moves slowly.",
    ]
    (shot,) = pipe(prompt, steps=2, generator=__import__("torch").Generator().manual_seed(0))
    shot.validate()
    # a model trained on whole sentences (the default) keeps the change as one token
    old = CameraPipeline.from_pretrained(tiny_run)
    assert old.config.text_clauses == "sentences"
    assert "The camera moves from a long shot to a close-up." in old.prompt_clauses(prompt)
    # an unknown mode is refused by the command line, before anything is written
    recipe.write_text(head + "    steps: 4\n    text_clauses: words\n")
    assert cli_main([*argv, "--out", str(tmp_path / "bad")]) == 2
    assert not (tmp_path / "bad").exists()
    assert "text_clauses 'words'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "clause, parts",
    [
        # every rule reads the one table of movement words (MOVEMENT_WORDS), so a word's other
        # forms are cut like its present tense
        (
            "The camera pushed in from a long shot to a close-up.",
            ["The camera pushed in.", "From a long shot.", "to a close-up."],
        ),
        (
            "The camera swivels from a long shot to a close-up.",
            ["The camera swivels.", "From a long shot.", "to a close-up."],
        ),
        (
            "The camera arcs around him from the front to the back.",
            ["The camera arcs around him.", "From the front.", "to the back."],
        ),
        ("The camera tracks back to a close-up.", ["The camera tracks back.", "to a close-up."]),
        ("The camera fast panned to the left.", ["The camera panned to the left.", "A fast move."]),
        (
            "The camera slowly dollied in to a close-up.",
            ["The camera dollied in.", "to a close-up.", "The camera moves slowly."],
        ),
    ],
)
def test_every_form_of_a_movement_word_is_cut_alike(clause, parts):
    assert split_transition(clause) == parts


def test_the_start_rule_takes_the_movement_table_words():
    assert start_framing(["The camera panned right.", "long shot."]) == [
        "The camera panned right.",
        "It starts on a long shot.",
    ]
    assert start_framing(["The camera jibs up.", "low angle."]) == [
        "The camera jibs up.",
        "The camera starts at a low angle.",
    ]
    # a second movement from the table (a track) leaves the prompt as typed
    clauses = ["The camera pans right and tracks him.", "long shot."]
    assert start_framing(clauses) == clauses


@pytest.mark.parametrize(
    "clauses, sentence",
    [
        (["The camera orbits clockwise around the character."], "It turns clockwise."),
        (["The camera orbits the subject counter-clockwise."], "It turns counter-clockwise."),
        (["Orbit anticlockwise.", "Low angle."], "It turns counter-clockwise."),
        (["The camera orbits him counter clockwise."], "It turns counter-clockwise."),
        (["The camera circles to the left around him."], "It turns clockwise."),  # its own left
        (["The camera circles him to the right."], "It turns counter-clockwise."),
        (["The camera pans to the left."], "It pans to the left."),
        (["The camera panned right.", "A fast move."], "It pans to the right."),
        (["The cam swivels leftwards."], "It pans to the left."),
    ],
)
def test_a_way_named_in_the_movement_gets_the_captions_direction_sentence(clauses, sentence):
    from cinecam.data.synthetic.captions import read_sentence
    from cinecam.text.clauses import name_direction

    assert name_direction(clauses) == [*clauses, sentence]
    label = {"It turns clockwise.": "clockwise", "It turns counter-clockwise.": "counter_clockwise"}
    label |= {"It pans to the left.": "left", "It pans to the right.": "right"}
    assert read_sentence("direction", sentence) == {label[sentence]}  # the captions' own


@pytest.mark.parametrize(
    "clauses",
    [
        ["The camera orbits around him."],  # no way named
        ["The camera orbits clockwise.", "It turns clockwise."],  # already said
        ["The camera pans left.", "The pan goes left."],
        ["The camera pushes in.", "The character is on the left of the frame."],  # no turn
        ["The camera pans.", "The character is on the left of the frame."],  # not the pan's way
        ["The camera orbits clockwise, then counter-clockwise."],  # both ways
        ["The camera pans left.", "The camera orbits clockwise."],  # two turning moves
    ],
)
def test_no_direction_sentence_where_the_way_is_said_or_unclear(clauses):
    from cinecam.text.clauses import name_direction

    assert name_direction(clauses) == clauses


def test_the_direction_rule_runs_in_the_front_end_only_for_the_cut_mode():
    from cinecam.text.clauses import cut_sentence

    prompt = split_clauses("The camera orbits clockwise around him, front view.")
    assert condition_clauses(prompt, "transitions") == [
        "The camera orbits clockwise around him",
        "It starts from the front",
        "It turns clockwise.",
    ]
    assert condition_clauses(prompt, "sentences") == prompt
    # one sentence on its own keeps the captions' sentence: no prompt-level rule
    assert cut_sentence("The camera orbits him clockwise.", "transitions") == [
        "The camera orbits him clockwise."
    ]
    assert cut_sentence("It goes from a long shot to a CU.", "transitions") == [
        "It goes from a long shot.",
        "to a CU.",
    ]
    assert cut_sentence("It goes from a long shot to a CU.", "sentences") == [
        "It goes from a long shot to a CU."
    ]


def test_no_caption_sequence_is_changed_by_the_direction_rule(tiny_dataset):
    """Every caption of a pan or an orbit with a way has its direction sentence already."""
    from cinecam.data.dataset import load_dataset
    from cinecam.text.clauses import name_direction

    ds = load_dataset(tiny_dataset)
    directed = 0
    for sents, meta in zip(ds.sentences, ds.meta):
        parts = [p for c in sents for p in split_transition(c)]
        assert name_direction(parts) == parts, sents
        directed += meta.get("direction") is not None
    assert directed > 20
