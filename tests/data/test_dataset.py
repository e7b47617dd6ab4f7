"""Dataset folders: round trip, refusal of incomplete or damaged folders, prompt augmentation."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cinecam.data.dataset import (
    augment_prompt,
    load_dataset,
    sentence_indices,
    sentence_vocabulary,
)
from cinecam.data.synthetic.generator import generate_sequences, write_dataset
from cinecam.errors import InputError


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "set"
    write_dataset(out, 130, seed=5, shard_size=50)
    return out


def test_round_trip_matches_the_in_memory_generator(folder):
    ds = load_dataset(folder)
    ref = generate_sequences(130, seed=5)
    assert len(ds) == 130 and ds.frames == 300 and ds.fps == 30.0
    np.testing.assert_array_equal(ds.local, ref.local)
    np.testing.assert_array_equal(ds.length, ref.length)
    assert ds.local.dtype == np.float32 and ds.length.dtype == np.int32
    assert ds.meta == json.loads(json.dumps(ref.meta))
    assert ds.sentences[0] == ref.meta[0]["sentences"]
    assert ds.movement_class.shape == (130,)
    info = json.loads((folder / "dataset.json").read_text())
    assert info["complete"] is True and [s["count"] for s in info["shards"]] == [50, 50, 30]
    # readable with numpy alone
    with np.load(folder / "shard-00002.npz") as z:
        assert z["local"].shape == (30, 300, 5)


def test_determinism_across_workers_and_shard_sizes(tmp_path, folder):
    other = tmp_path / "w2"
    write_dataset(other, 130, seed=5, workers=2, shard_size=40)
    a, b = load_dataset(folder), load_dataset(other)
    np.testing.assert_array_equal(a.local, b.local)
    np.testing.assert_array_equal(a.length, b.length)
    assert a.meta == b.meta
    assert (folder / "meta.jsonl").read_bytes() == (other / "meta.jsonl").read_bytes()


def test_loader_refuses_an_incomplete_folder(tmp_path):
    out = tmp_path / "broken"

    def interrupt(done):
        raise KeyboardInterrupt  # as if the user pressed ctrl-c after the first shard

    with pytest.raises(KeyboardInterrupt):
        write_dataset(out, 100, seed=0, shard_size=30, progress=interrupt)
    assert not out.exists()  # the dataset is built beside the folder and renamed in at the end
    assert not list(tmp_path.glob(".*"))  # no temporary folder or lock left
    write_dataset(out, 100, seed=0, shard_size=30)
    (out / "dataset.json").unlink()  # as a killed writer of an older version left it
    with pytest.raises(InputError, match="incomplete dataset \\(interrupted run\\?\\)"):
        load_dataset(out)


def test_overwrite_keeps_the_old_dataset_until_the_new_one_is_complete(tmp_path):
    out = tmp_path / "ow"
    write_dataset(out, 20, seed=0)
    with pytest.raises(InputError, match="not empty"):
        write_dataset(out, 20, seed=1)

    def interrupt(done):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_dataset(out, 60, seed=1, shard_size=20, overwrite=True, progress=interrupt)
    assert len(load_dataset(out)) == 20  # the old dataset, untouched
    write_dataset(out, 30, seed=1, shard_size=20, overwrite=True)
    assert len(load_dataset(out)) == 30
    assert sorted(p.name for p in out.iterdir()) == [
        "dataset.json",
        "meta.jsonl",
        "shard-00000.npz",
        "shard-00001.npz",
    ]


def test_loader_rejects_damaged_folders(tmp_path):
    out = tmp_path / "d"
    write_dataset(out, 10, seed=0)
    info = json.loads((out / "dataset.json").read_text())

    (out / "dataset.json").write_text(json.dumps({**info, "complete": False}))
    with pytest.raises(InputError, match="incomplete"):
        load_dataset(out)
    (out / "dataset.json").write_text(json.dumps({**info, "count": 11}))
    with pytest.raises(InputError, match="shards hold 10 sequences, expected 11"):
        load_dataset(out)
    (out / "dataset.json").write_text(json.dumps(info))
    np.savez(
        out / "shard-00000.npz",
        local=np.zeros((10, 300, 4), np.float32),
        length=np.ones(10, np.int32),
    )
    with pytest.raises(InputError, match="shard-00000.npz: local must be float32"):
        load_dataset(out)
    with pytest.raises(InputError, match="not a cinecam dataset"):
        load_dataset(tmp_path)
    with pytest.raises(InputError, match="no such dataset folder"):
        load_dataset(tmp_path / "missing")


def test_loader_names_the_bad_meta_line(tmp_path):
    out = tmp_path / "m"
    write_dataset(out, 3, seed=0)
    lines = (out / "meta.jsonl").read_text().splitlines()
    lines[1] = "{not json"
    (out / "meta.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="meta.jsonl: line 2"):
        load_dataset(out)


def test_augment_prompt_modes():
    sentences = ["a", "b", "c", "d", "e"]
    rng = np.random.default_rng(0)
    assert augment_prompt(sentences, rng, mode="1-to-1") == sentences
    sizes, orders = set(), set()
    for _ in range(400):
        p = augment_prompt(sentences, rng)
        assert 1 <= len(p) <= 5 and len(set(p)) == len(p) and set(p) <= set(sentences)
        sizes.add(len(p))
        orders.add(tuple(p))
    assert sizes == {1, 2, 3, 4, 5}
    assert ("b", "a") in orders or ("c", "a") in orders  # random order, not only the given one
    with pytest.raises(InputError, match="mode"):
        augment_prompt(sentences, rng, mode="all")
    with pytest.raises(InputError):
        augment_prompt([], rng)
    a = augment_prompt(sentences, np.random.default_rng(3))
    assert a == augment_prompt(sentences, np.random.default_rng(3))


def test_sentence_vocabulary_and_indices(folder):
    ds = load_dataset(folder)
    vocab = sentence_vocabulary(ds)
    assert vocab == sorted(set(vocab))
    idx = sentence_indices(ds, vocab)
    assert len(idx) == len(ds)
    for sentences, ids in zip(ds.sentences, idx):
        assert [vocab[i] for i in ids] == sentences
    with pytest.raises(InputError, match="not in the vocabulary"):
        sentence_indices(ds, vocab[1:])
