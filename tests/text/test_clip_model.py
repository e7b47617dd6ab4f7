"""A model trained on the CLIP encoder, end to end at the command line: training with a local
CLIP folder (the model's text width follows the encoder), text prompts, and example-based
generation from reference images (paper §5.3.2). The CLIP is a tiny random one saved with
``save_pretrained``; the paper's ViT-B/32 takes the same path."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from cinecam.cli import main as cli_main
from cinecam.data.trajectory import load_trajectories
from cinecam.model.checkpoint import load_checkpoint


def _cli(argv, capsys):
    try:
        code = cli_main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return code, err


def _png(path, seed):
    rng = np.random.default_rng(seed)
    Image.fromarray(rng.integers(0, 255, (40, 48, 3), dtype=np.uint8)).save(path)
    return path


@pytest.fixture(scope="module")
def clip_run(tmp_path_factory, tiny_dataset, tiny_clip_dir, embedding_cache):
    """A tiny model trained 8 steps on CLIP's sentence vectors; its stage folder. The recipe
    names the encoder's folder relative to the working directory (``./tiny-clip``)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("CINECAM_CACHE", str(embedding_cache.root))
    home = tmp_path_factory.mktemp("clip-run")
    (home / tiny_clip_dir.name).symlink_to(tiny_clip_dir)
    (home / "recipe.yaml").write_text(CLIP_RECIPE.format(name=tiny_clip_dir.name))
    mp.chdir(home)
    argv = ["train", "--recipe", "recipe.yaml", "--data", tiny_dataset, "--out", "run", "--quiet"]
    assert cli_main([str(a) for a in argv]) == 0
    mp.undo()
    return home / "run" / "only"


CLIP_RECIPE = """\
name: tiny-clip-model
config: tiny
data: {{sequences: 300, seed: 0}}
text_encoder: clip
text_encoder_path: ./{name}
stages:
  - name: only
    steps: 8
"""


@pytest.fixture
def images(tmp_path, monkeypatch, embedding_cache):
    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    monkeypatch.chdir(tmp_path)
    return [_png(tmp_path / f"ref{i}.png", i) for i in range(3)]


def test_training_on_clip_records_the_encoder_and_its_width(clip_run, tiny_clip_dir):
    ck = load_checkpoint(clip_run / "checkpoint.safetensors")
    assert ck.text_encoder_id.startswith(f"clip:{tiny_clip_dir.name}@")
    assert ck.config.denoiser.text_dim == 512 and ck.text_mean.shape == (512,)


def test_generate_from_reference_images_and_from_text(clip_run, tiny_clip_dir, images, capsys):
    common = ["--model", clip_run, "--text-encoder-path", tiny_clip_dir, "--steps", "3"]
    common += ["--frames", "30", "--seed", "5"]
    code, err = _cli(
        ["generate", "--reference-image", *images[:2], "-o", "a.json", *common], capsys
    )
    assert code == 0, err
    code, err = _cli(
        ["generate", "--reference-image", *images[:2], "-o", "b.json", *common], capsys
    )
    assert code == 0, err
    code, err = _cli(["generate", "--reference-image", images[2], "-o", "c.json", *common], capsys)
    assert code == 0, err
    code, err = _cli(["generate", "The camera pushes in.", "-o", "t.json", *common], capsys)
    assert code == 0, err
    a, b, c, t = (load_trajectories(f"{n}.json")[0] for n in "abct")
    assert a.local.shape == (30, 5) and np.all(np.isfinite(a.local))
    np.testing.assert_array_equal(a.local, b.local)  # same images, same seed
    assert not np.allclose(a.local, c.local)  # other images: another condition
    assert not np.allclose(a.local, t.local)
    # images and a prompt together: the prompt's clauses are extra tokens
    argv = ["generate", "Low angle.", "--reference-image", images[0], "-o", "p.json", *common]
    code, err = _cli(argv, capsys)
    assert code == 0, err


def test_reference_images_on_a_text_only_model_are_refused_in_one_line(images, capsys):
    code, err = _cli(["generate", "--reference-image", images[0], "-o", "out.json"], capsys)
    assert code == 2 and len(err) == 1 and "no image tower" in err[0], err
    assert not (images[0].parent / "out.json").exists()


def test_unreadable_reference_image_is_one_line(clip_run, tiny_clip_dir, images, capsys):
    (images[0].parent / "notes.png").write_text("not an image")
    argv = ["generate", "--reference-image", "notes.png", "-o", "out.json", "--model", clip_run]
    code, err = _cli([*argv, "--text-encoder-path", tiny_clip_dir, "--steps", "2"], capsys)
    assert code == 2 and len(err) == 1 and "cannot read as an image" in err[0], err
    assert not (images[0].parent / "out.json").exists()


def test_resuming_with_another_encoder_is_refused(
    clip_run, tiny_clip_dir, tiny_dataset, make_tiny_clip, tmp_path, embedding_cache, monkeypatch, capsys
):
    import shutil

    monkeypatch.setenv("CINECAM_CACHE", str(embedding_cache.root))
    # the same recipe, resumed where ./tiny-clip is another CLIP: refused, not re-embedded
    shutil.copytree(clip_run.parent, tmp_path / "run", symlinks=True)
    shutil.copy(clip_run.parent.parent / "recipe.yaml", tmp_path / "recipe.yaml")
    make_tiny_clip(tmp_path / tiny_clip_dir.name, seed=1)
    capsys.readouterr()  # save_pretrained's progress bars
    monkeypatch.chdir(tmp_path)
    argv = ["train", "--recipe", "recipe.yaml", "--data", tiny_dataset, "--out", "run"]
    code, err = _cli([*argv, "--resume", "--quiet"], capsys)
    assert code == 2 and len(err) == 1 and "trained with text encoder clip:" in err[0], err
