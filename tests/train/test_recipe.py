"""Recipes: a tiny one built end to end and resumed, the shipped ones against their cards, and
bad ones refused in one line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from cinecam.cli import main as cli_main
from cinecam.data.trajectory import load_trajectories
from cinecam.errors import InputError
from cinecam.model.checkpoint import load_checkpoint, read_metadata
from cinecam.model.config import RunConfig
from cinecam.train.build import build_model
from cinecam.train.card import stage_settings
from cinecam.train.recipe import load_recipe

ROOT = Path(__file__).resolve().parents[2]
ASSETS = ROOT / "src" / "cinecam" / "assets" / "models"

#: several stages: a base, two branches from it (one grows the hold channel and is stopped
#: before the end of its schedule), their weighted average, and a stage from the average
TINY = """\
name: tiny-model
config: tiny
data: {sequences: 120, seed: 3}
sampling: {guidance: 1.5, steps: 4}
stages:
  - name: base
    steps: 10
  - name: branch-a
    steps: 6
    lr: 1e-3
    hold_channel: true
    end_weight: 4
  - name: branch-b
    from: base
    steps: 12
    stop_at: 7
    hold_channel: true
    seed: 3
    oversample: [movement=orbit:2]
  - name: soup
    average: {branch-a: 1, branch-b: 3}
  - name: last
    steps: 5
    text_clauses: transitions
"""


def weights(path: Path) -> dict[str, torch.Tensor]:
    return load_file(str(path))


def test_tiny_recipe_runs_end_to_end_and_resumes_to_the_same_weights(
    tmp_path, embedding_cache, monkeypatch, capsys
):
    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    recipe = tmp_path / "tiny.yaml"
    recipe.write_text(TINY)
    full = tmp_path / "full"
    argv = ["train", "--recipe", str(recipe), "--quiet", "--threads", "1"]
    assert cli_main([*argv, "--out", str(full)]) == 0
    model, card_path = full / "tiny-model.safetensors", full / "tiny-model.json"
    card = json.loads(card_path.read_text())
    assert [s["stage"] for s in card["stages"]] == ["base", "branch-a", "branch-b", "soup", "last"]
    assert [s["steps"] for s in card["stages"]] == [10, 6, 7, 0, 5] and card["steps"] == 28
    assert card["stages"][2]["from"] == "base" and card["stages"][4]["from"] == "soup"
    assert card["stages"][3]["average"] == [
        {"stage": "branch-a", "weight": 0.25},
        {"stage": "branch-b", "weight": 0.75},
    ]
    assert (
        card["data"] == "cinecam data generate --sequences 120 --seed 3 --frames 60 --grammar paper"
    )
    assert card["recipe_sha256"] == __import__("hashlib").sha256(recipe.read_bytes()).hexdigest()
    assert card["training_command"] == f"cinecam train --recipe {recipe} --out {full}"
    assert card["sampling"] == {"guidance": 1.5, "steps": 4}
    assert read_metadata(model)["info"] == card  # the weights carry the same card
    # the stages ran with the recipe's settings, each from its parent's weights
    b = load_checkpoint(full / "branch-b" / "checkpoint.safetensors")
    assert b.step == 7 and b.config.train.steps == 12 and b.config.train.seed == 3
    assert b.config.denoiser.hold_channel and b.config.train.oversample[0][2] == 2.0
    assert load_checkpoint(full / "branch-a" / "checkpoint.safetensors").config.train.lr == 1e-3
    last = load_checkpoint(model)
    assert last.config.text_clauses == "transitions" and last.ema is None
    assert last.config.train.seed == 0 and last.config.train.oversample == ()
    # the average is the weighted mean of its members' EMA weights
    wa = load_checkpoint(full / "branch-a" / "checkpoint.safetensors").ema
    soup = load_checkpoint(full / "soup" / "checkpoint.safetensors").model
    for k in wa:
        mean = (0.25 * wa[k].double() + 0.75 * b.ema[k].double()).to(wa[k].dtype)
        torch.testing.assert_close(soup[k], mean)
    # the run folder is a model: `generate --model DIR` samples the recipe's last weights
    shot = tmp_path / "shot.json"
    assert (
        cli_main(["generate", "The camera pushes in.", "--model", str(full), "-o", str(shot)]) == 0
    )
    assert load_trajectories(shot)[0].local.shape == (300, 5)
    # stopped in the middle of branch-b, then resumed from the command line
    part = tmp_path / "part"
    from cinecam.train.recipe import load_recipe

    stopped = build_model(load_recipe(recipe), part, max_steps=20, cache=embedding_cache)
    assert not stopped.finished and (stopped.stage, stopped.step) == ("branch-b", 4)
    assert not (part / "tiny-model.safetensors").exists()
    assert cli_main([*argv, "--out", str(part)]) == 2  # not empty: needs --resume
    assert "--resume" in capsys.readouterr().err
    assert cli_main([*argv, "--out", str(part), "--resume"]) == 0
    a_w, b_w = weights(model), weights(part / "tiny-model.safetensors")
    assert a_w.keys() == b_w.keys()
    for k in a_w:
        torch.testing.assert_close(a_w[k], b_w[k], rtol=0, atol=0)
    # resuming a finished run trains nothing; another recipe is refused by its hash
    before = (part / "base" / "checkpoint.safetensors").stat().st_mtime_ns
    assert cli_main([*argv, "--out", str(part), "--resume"]) == 0
    assert (part / "base" / "checkpoint.safetensors").stat().st_mtime_ns == before
    other = tmp_path / "other.yaml"
    other.write_text(TINY.replace("steps: 5", "steps: 6"))
    capsys.readouterr()
    assert cli_main(["train", "--recipe", str(other), "--out", str(part), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "made from another recipe" in err[0]


def test_resume_of_a_killed_stage_continues_in_a_new_process(tmp_path, embedding_cache):
    """A stage stopped at its first steps (as a kill would leave it) continues from its
    checkpoint, not from its parent; the data made by the first call is reused."""
    recipe = tmp_path / "r.yaml"
    recipe.write_text(TINY)
    rec = load_recipe(recipe)
    out = tmp_path / "run"
    assert not build_model(rec, out, max_steps=3, cache=embedding_cache).finished
    data_stamp = (out / "data" / "dataset.json").stat().st_mtime_ns
    assert load_checkpoint(out / "base" / "checkpoint.safetensors").step == 3
    with pytest.raises(InputError, match="--resume"):
        build_model(rec, out, cache=embedding_cache)
    res = build_model(rec, out, resume=True, max_steps=9, cache=embedding_cache)
    assert (res.stage, res.step) == ("branch-a", 2)
    assert load_checkpoint(out / "base" / "checkpoint.safetensors").step == 10
    assert (out / "data" / "dataset.json").stat().st_mtime_ns == data_stamp


# -- the shipped recipes ------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["cinecam-60", "cinecam-300"])
def test_shipped_recipe_expands_to_the_stages_the_model_shipped_with(name):
    """Each stage of the recipe has the card's settings, steps and start weights (field by
    field), and the last one the whole RunConfig stored in the shipped weights."""
    recipe = load_recipe(ROOT / "recipes" / f"{name}.yaml")
    card = json.loads((ASSETS / f"{name}.json").read_text())
    assert recipe.name == name and recipe.config == card["config"]
    assert recipe.data.command() == card["data"]
    assert card["recipe"] == f"recipes/{name}.yaml"
    assert (
        card["training_command"] == f"cinecam train --recipe recipes/{name}.yaml --out runs/{name}"
    )
    shipped = card["stages"]
    assert [st["stage"] for st in shipped] == [st.name for st in recipe.stages]
    optional = (
        "high_noise",
        "start_weight",
        "end_weight",
        "path_weight",
        "path_only",
        "oversample",
    )
    for stage, entry in zip(recipe.stages, shipped, strict=True):
        assert stage.steps == entry["steps"], stage.name
        mine = stage_settings(stage)
        if stage.average:
            members = [(m["stage"], m["weight"]) for m in entry["average"]]
            assert list(stage.average) == members, stage.name
            continue
        for key, value in entry.items():
            if key in ("run", "stage", "steps", "train_seconds"):
                continue
            assert mine[key] == value, (stage.name, key)
        for key in optional:  # what the card does not list, the stage does not set
            assert (key in mine) == (key in entry), (stage.name, key)
    assert card["steps"] == sum(st.steps for st in recipe.stages)
    meta = read_metadata(ASSETS / f"{name}.safetensors")
    assert recipe.final.config == RunConfig.from_dict(meta["config"])
    assert meta["info"] == card  # the card in the weights' header is the .json card
    assert recipe.sampling == card["sampling"]  # the card's sampling defaults are the recipe's
    assert not any(key.startswith("default_guidance") for key in card)  # nothing overrides them
    assert card["recipe_sha256"] == recipe.sha256  # the card names this very file


def test_shipped_recipes_start_no_stage_from_outside_weights():
    for name in ("cinecam-60", "cinecam-300"):
        recipe = load_recipe(ROOT / "recipes" / f"{name}.yaml")
        names = [st.name for st in recipe.stages]
        assert recipe.stages[0].init is None
        for i, st in enumerate(recipe.stages[1:], 1):
            refs = [m for m, _ in st.average] if st.average else [st.init]
            assert all(r in names[:i] for r in refs), st.name


# -- bad recipes -------------------------------------------------------------------------------

GOOD_STAGE = "  - name: a\n    steps: 2\n"
HEAD = "name: m\nconfig: tiny\ndata: {sequences: 10}\nstages:\n"


@pytest.mark.parametrize(
    "text,expect",
    [
        (HEAD + "  - name: a\n    stpes: 2\n", "unknown key 'stpes' (did you mean 'steps'?)"),
        (HEAD.replace("config", "confg"), "unknown key 'confg' (did you mean 'config'?)"),
        (HEAD.replace("{sequences: 10}", "{sequnces: 10}"), "did you mean 'sequences'"),
        (HEAD + GOOD_STAGE + "  - name: b\n    from: c\n", "stage 'b': no stage named 'c'"),
        (HEAD + GOOD_STAGE + "  - name: b\n    from: aa\n", "did you mean 'a'"),
        (
            HEAD + "  - name: a\n    from: b\n  - name: b\n    from: a\n",
            "cycle: a -> b -> a",
        ),
        (HEAD + "  - name: a\n    from: b\n  - name: b\n    from: null\n", "listed later"),
        (HEAD + GOOD_STAGE + "  - name: s\n    average: {}\n", "two or more stages, got 0"),
        (HEAD + GOOD_STAGE + "  - name: s\n    average: [a]\n", "two or more stages, got 1"),
        (HEAD + GOOD_STAGE + "  - name: b\n  - name: s\n    average: {a: 1, b: 0}\n", "> 0"),
        (
            HEAD + GOOD_STAGE + "  - name: b\n  - name: s\n    average: [a, b]\n    lr: 1\n",
            "trains nothing",
        ),
        (HEAD + "  - name: a\n    lr: 0\n", "lr must be a finite number > 0, got 0"),
        (HEAD + "  - name: a\n    steps: -3\n", "steps must be a positive whole number"),
        (HEAD + "  - name: a\n    high_noise_share: 2\n", "high_noise_share must be a number in"),
        (HEAD + "  - name: a\n    smooth_strides: [1, 0]\n", "smooth_strides must be"),
        (HEAD + "  - name: a\n    oversample: [orbit:3]\n", "KEY=VALUE:FACTOR"),
        (HEAD + "  - name: a\n    path_only: movement=pan\n", "give path_weight > 0 too"),
        (HEAD + "  - name: a\n    end_weight: 8\n", "end_weight needs the hold channel"),
        (HEAD + "  - name: a\n    steps: 4\n    stop_at: 5\n", "stop_at must be"),
        (
            HEAD + "  - name: a\n    hold_channel: true\n  - name: b\n    hold_channel: false\n",
            "its parent 'a' has the hold channel",
        ),
        (HEAD + GOOD_STAGE + GOOD_STAGE, "used twice"),
        (HEAD + "  - name: data\n", "not 'data'"),
        (HEAD.replace("tiny", "tinyy"), "unknown config 'tinyy'"),
        (HEAD.replace("{sequences: 10}", "{sequences: 10, frames: 300}"), "config's 60"),
        ("stages: [\n", "not valid JSON/YAML"),
        (HEAD + "  - name: a\n    text_clauses: words\n", "text_clauses"),
    ],
)
def test_bad_recipes_are_refused_in_one_line(tmp_path, monkeypatch, capsys, text, expect):
    monkeypatch.chdir(tmp_path)
    Path("bad.yaml").write_text(text)
    code = cli_main(["train", "--recipe", "bad.yaml", "--out", "run"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("cinecam train: error: bad.yaml: ") and expect in err[0], err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]  # nothing written


def test_train_refuses_a_missing_recipe_a_file_as_out_and_other_data(
    tmp_path, tiny_dataset, capsys
):
    recipe = tmp_path / "r.yaml"
    recipe.write_text(HEAD + GOOD_STAGE)
    (tmp_path / "file").write_text("x")
    for argv, expect in (
        (["--recipe", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "o")], "not found"),
        (["--recipe", str(recipe), "--out", str(tmp_path / "file")], "not a folder"),
        (
            ["--recipe", str(recipe), "--out", str(tmp_path / "o"), "--data", str(tiny_dataset)],
            "dataset has count 300",
        ),
        (["--recipe", str(recipe), "--out", str(tmp_path / "o"), "--threads", "0"], "--threads"),
    ):
        assert cli_main(["train", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and expect in err[0], err
    assert not (tmp_path / "o").exists()
