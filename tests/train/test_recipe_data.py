"""Recipes on a dataset folder, on a mix of parts, and fine-tuning a model (``init``)."""

from __future__ import annotations

import hashlib
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from cinecam.cli import main as cli_main
from cinecam.data.dataset import concat_datasets, load_dataset
from cinecam.data.importers import import_dataset
from cinecam.data.synthetic.generator import write_dataset
from cinecam.errors import InputError
from cinecam.model.checkpoint import export_for_inference, load_checkpoint
from cinecam.train.batching import TrainingBatcher
from cinecam.train.build import build_model
from cinecam.train.loop import prepare_data
from cinecam.train.recipe import load_recipe

ROOT = Path(__file__).resolve().parents[2]


def _importer_helpers():
    """tests/data/test_importers.py's fixture writers (E.T. clips from known shots)."""
    spec = importlib.util.spec_from_file_location(
        "importer_fixtures", ROOT / "tests" / "data" / "test_importers.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def et_set(tmp_path_factory):
    """Four imported E.T. clips at 60 frames (6 fps), ``source: "et"``."""
    h = _importer_helpers()
    root = tmp_path_factory.mktemp("et")
    shots = [(False, False), (True, False), (False, True), (True, True)]
    captions = [
        "The camera circles him.",
        "As the character moves right, the camera trucks left.",
        "A static shot of her face.",
        "The camera pushes in while he walks.",
    ]
    for k, ((walking, level), caption) in enumerate(zip(shots, captions)):
        shot = h.known_shot(60, 30.0, walking=walking, level_start=level)
        h.write_et_clip(root / "raw", f"clip{k}", *shot, caption=caption)
    out = root / "set"
    result = import_dataset("et", root / "raw", out, frames=60, source_fps=30.0)
    assert result.converted == 4
    return out


@pytest.fixture(scope="module")
def small_set(tmp_path_factory):
    """40 synthetic sequences (paper grammar, seed 1) written to a folder."""
    out = tmp_path_factory.mktemp("small") / "set"
    write_dataset(out, 40, seed=1, frames=60, grammar="paper")
    return out


def recipe_file(folder: Path, data: str, stage: str = "", init: str = "") -> Path:
    text = f"name: m\nconfig: tiny\ndata: {data}\n{init}stages:\n  - name: a\n    steps: 2\n{stage}"
    path = folder / "r.yaml"
    path.write_text(text)
    return path


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_path_recipe_trains_as_the_same_synthetic_recipe_does(tmp_path, small_set, embedding_cache):
    """``{path: DIR}`` on a generated set gives the weights of the recipe that generates it,
    bit for bit; the card names the folder, its source, count and dataset.json's sha256."""
    a = tmp_path / "a"
    a.mkdir()
    res = build_model(
        load_recipe(recipe_file(a, f"{{path: {small_set}}}")), a / "run", cache=embedding_cache
    )
    assert res.finished and not (a / "run" / "data").exists()  # nothing generated
    card = json.loads((a / "run" / "m.json").read_text())
    assert card["data"] == {
        "path": str(small_set),
        "source": "synthetic",
        "count": 40,
        "dataset_sha256": sha(small_set / "dataset.json"),
    }
    assert "init" not in card and card["stages"][0]["from"] is None
    b = tmp_path / "b"
    b.mkdir()
    build_model(
        load_recipe(recipe_file(b, "{sequences: 40, seed: 1}")), b / "run", cache=embedding_cache
    )
    wa, wb = (
        load_file(str(a / "run" / "m.safetensors")),
        load_file(str(b / "run" / "m.safetensors")),
    )
    assert wa.keys() == wb.keys()
    for k in wa:
        torch.testing.assert_close(wa[k], wb[k], rtol=0, atol=0)


def test_mix_of_synthetic_and_imported_trains_and_oversamples_the_source(
    tmp_path, et_set, embedding_cache, capsys
):
    rule = '    oversample: ["source=et:3"]\n'
    recipe = recipe_file(
        tmp_path, f"{{mix: [{{sequences: 30, seed: 2}}, {{path: {et_set}}}]}}", rule
    )
    out = tmp_path / "run"
    res = build_model(load_recipe(recipe), out, cache=embedding_cache)
    assert res.finished and (out / "data-0" / "dataset.json").is_file()
    assert not (out / "data").exists() and not (out / "data-1").exists()
    card = json.loads((out / "m.json").read_text())
    assert card["data"]["mix"][0] == (
        "cinecam data generate --sequences 30 --seed 2 --frames 60 --grammar paper"
    )
    assert card["data"]["mix"][1]["source"] == "et" and card["data"]["mix"][1]["count"] == 4
    assert card["stages"][0]["oversample"] == [["source", "et", 3.0]]
    # the parts are concatenated in order, every sequence tagged with its source
    ds = concat_datasets([load_dataset(out / "data-0"), load_dataset(et_set)])
    sources = [m["source"] for m in ds.meta]
    assert sources == ["synthetic"] * 30 + ["et"] * 4 and len(ds) == 34
    np.testing.assert_array_equal(ds.local[30:], load_dataset(et_set).local)
    # the rule weighs each E.T. sequence 3 times: its share of the draws goes from 4/34 to 12/42
    cfg = load_checkpoint(out / "a" / "checkpoint.safetensors").config
    weighted = prepare_data(ds, cfg, cache=embedding_cache)
    assert weighted.weights.tolist() == [1.0] * 30 + [3.0] * 4
    share = {}
    for name, w in (("uniform", None), ("weighted", weighted.weights)):
        batcher = TrainingBatcher(
            weighted.features, weighted.sentence_index, weighted.vocab, 8, weights=w
        )
        batcher.sample(20_000, torch.Generator().manual_seed(0))
        share[name] = float((batcher.last_index >= 30).float().mean())
    assert abs(share["uniform"] - 4 / 34) < 0.01 and abs(share["weighted"] - 12 / 42) < 0.01
    # --data replaces one part: a mix refuses it in one line, nothing written
    argv = ["train", "--recipe", str(recipe), "--out", str(tmp_path / "o"), "--data", str(et_set)]
    assert cli_main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mixes 2 parts" in err[0], err
    assert not (tmp_path / "o").exists()


def test_init_starts_the_first_stage_from_the_models_weights(
    tmp_path, tiny_run, small_set, embedding_cache
):
    """From an inference-only model file: the first step starts at the model's EMA weights
    (a 1e-12 learning rate leaves them there), the model's normaliser and text scales are
    kept, and the card records the model's name and sha256."""
    model = tmp_path / "tiny-model.safetensors"
    export_for_inference(tiny_run / "checkpoint.safetensors", model)
    parent = load_checkpoint(model)
    assert parent.ema is None and parent.optimizer is None
    recipe = recipe_file(
        tmp_path, f"{{path: {small_set}}}", "    lr: 1.0e-12\n", init=f"init: {model}\n"
    )
    out = tmp_path / "run"
    assert build_model(load_recipe(recipe), out, cache=embedding_cache).finished
    ck = load_checkpoint(out / "a" / "checkpoint.safetensors")
    assert ck.info["init_from"]["path"] == str(model)
    for k, v in parent.model.items():
        torch.testing.assert_close(ck.model[k], v, rtol=0, atol=1e-9)
        torch.testing.assert_close(ck.ema[k], v, rtol=0, atol=1e-9)
    assert ck.normaliser.to_dict() == parent.normaliser.to_dict()  # not refitted on small_set
    torch.testing.assert_close(ck.text_mean, parent.text_mean, rtol=0, atol=0)
    card = json.loads((out / "m.json").read_text())
    assert card["init"] == {"name": str(model), "sha256": sha(model)}
    assert card["stages"][0]["from"] == "init"
    # a fresh start is elsewhere: the check above can fail
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    build_model(
        load_recipe(recipe_file(fresh, f"{{path: {small_set}}}")),
        fresh / "run",
        cache=embedding_cache,
    )
    other = load_checkpoint(fresh / "run" / "a" / "checkpoint.safetensors").model
    assert any((other[k] - v).abs().max() > 1e-3 for k, v in parent.model.items())


def test_init_from_a_run_folder_through_the_cli(
    tmp_path, tiny_run, small_set, embedding_cache, monkeypatch
):
    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    recipe = recipe_file(tmp_path, f"{{path: {small_set}}}", init=f"init: {tiny_run}\n")
    out = tmp_path / "run"
    assert cli_main(["train", "--recipe", str(recipe), "--out", str(out), "--quiet"]) == 0
    card = json.loads((out / "m.json").read_text())
    ckpt = tiny_run / "checkpoint.safetensors"
    assert card["init"] == {"name": str(tiny_run), "sha256": sha(ckpt)}
    assert load_checkpoint(out / "a" / "checkpoint.safetensors").info["init_from"]["path"] == str(
        ckpt
    )


@pytest.mark.parametrize(
    "data,init,expect",
    [
        ("{path: SET, preset: paper}", "", "not both (path with 'preset')"),
        ("{path: SET, pth: 1}", "", "unknown key 'pth' (did you mean 'path'?)"),
        ("{mix: [{path: SET}]}", "", "two or more parts"),
        ("{mix: [{path: SET}, {sequences: 0}]}", "", "mix part 2: sequences must be"),
        ("{mix: [{path: SET}, {mix: []}]}", "", "a mix cannot hold a mix"),
        ("{path: SET30}", "", "dataset has 30-frame sequences"),
        ("{path: NOWHERE}", "", "no such dataset folder"),
        ("{mix: [{sequences: 10}, {path: NOWHERE}]}", "", "no such dataset folder"),
        ("{path: SET}", "init: NOWHERE\n", "init: model"),
        ("{path: SET}", "init: [1]\n", "init must name a model"),
    ],
)
def test_bad_data_and_init_are_refused_in_one_line(
    tmp_path, small_set, monkeypatch, capsys, data, init, expect
):
    monkeypatch.chdir(tmp_path)
    set30 = tmp_path / "set30"
    if "SET30" in data:
        write_dataset(set30, 5, seed=0, frames=30)
    data = data.replace("SET30", str(set30)).replace("SET", str(small_set))
    data = data.replace("NOWHERE", str(tmp_path / "nowhere"))
    init = init.replace("NOWHERE", str(tmp_path / "nowhere"))
    recipe_file(tmp_path, data, init=init)
    before = sorted(p.name for p in tmp_path.iterdir())
    code = cli_main(["train", "--recipe", "r.yaml", "--out", "run"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("cinecam train: error: ") and expect in err[0], err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_init_with_another_config_is_refused(tmp_path, small_set, capsys, monkeypatch):
    """A cpu60 recipe cannot start from the tiny model: another network, one line."""
    monkeypatch.chdir(tmp_path)
    model = ROOT / "src" / "cinecam" / "assets" / "models" / "cinecam-60.safetensors"
    recipe_file(tmp_path, f"{{path: {small_set}}}", init="init: cinecam-60\n")
    code = cli_main(["train", "--recipe", "r.yaml", "--out", "run"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "init cinecam-60: the model" in err[0] and "config cpu60" in err[0], err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.yaml"]
    assert model.is_file()


def test_the_example_fine_tuning_recipe_fits_the_shipped_model():
    """recipes/examples/finetune-on-imported.yaml: a folder, and cinecam-60's network and
    text encoder (init_model's checks pass; a mismatch would be refused in one line)."""
    from cinecam.model.checkpoint import read_metadata
    from cinecam.pipeline.loading import resolve_model_path
    from cinecam.train.build import init_model
    from cinecam.train.recipe import PathSpec, with_text_dim

    recipe = load_recipe(ROOT / "recipes" / "examples" / "finetune-on-imported.yaml")
    assert recipe.data == PathSpec("data/et") and recipe.init == "cinecam-60"
    model = resolve_model_path("cinecam-60")
    encoder = read_metadata(model)["text_encoder_id"]
    path, (normaliser, mean, std) = init_model(with_text_dim(recipe, 384), model, encoder)
    assert path == model and mean.shape == std.shape == (384,)
    assert recipe.stages[0].config.train.lr < 1e-4 and recipe.stages[0].steps <= 5000


def test_resume_refuses_a_folder_whose_data_changed(tmp_path, embedding_cache):
    data = tmp_path / "set"
    write_dataset(data, 20, seed=4, frames=60)
    recipe = load_recipe(recipe_file(tmp_path, f"{{path: {data}}}"))
    out = tmp_path / "run"
    assert not build_model(recipe, out, max_steps=1, cache=embedding_cache).finished
    assert json.loads((out / "inputs.json").read_text())["data"]["count"] == 20
    write_dataset(data, 21, seed=4, frames=60, overwrite=True)
    with pytest.raises(InputError, match="other contents of its data"):
        build_model(recipe, out, resume=True, cache=embedding_cache)
    write_dataset(data, 20, seed=4, frames=60, overwrite=True)  # the same set again: resumes
    assert build_model(recipe, out, resume=True, cache=embedding_cache).finished
