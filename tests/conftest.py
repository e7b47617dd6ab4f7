"""Shared fixtures: a small generated dataset and a tiny trained run, built once per session."""

from __future__ import annotations

import contextlib
import os

import pytest
import torch

os.environ.setdefault("HF_HUB_OFFLINE", "1")
torch.set_num_threads(min(2, torch.get_num_threads()))


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """300 synthetic sequences at 60 frames (the tiny config's length)."""
    from cinecam.data.synthetic.generator import write_dataset

    out = tmp_path_factory.mktemp("data") / "tiny60"
    write_dataset(out, 300, seed=0, frames=60)
    return out


@pytest.fixture(scope="session")
def embedding_cache(tmp_path_factory):
    from cinecam.text.cache import EmbeddingCache

    return EmbeddingCache(tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory, tiny_dataset, embedding_cache):
    """A tiny model trained for 60 steps; returns its run folder."""
    from cinecam.model.config import get_config
    from cinecam.train.loop import Trainer, prepare_data

    cfg = get_config("tiny")
    data = prepare_data(tiny_dataset, cfg, cache=embedding_cache)
    out = tmp_path_factory.mktemp("runs") / "tiny"
    Trainer(cfg, data, out).run()
    return out


@pytest.fixture
def model_card():
    """``with model_card(pipe, key=value, ...):`` runs the block with those entries in the
    pipeline's model card (``pipe.info``), as if the model had been shipped with them."""

    @contextlib.contextmanager
    def entries(pipe, **values):
        saved = dict(pipe.info)
        pipe.info.update(values)
        try:
            yield
        finally:
            pipe.info.clear()
            pipe.info.update(saved)

    return entries


def pytest_collection_modifyitems(items):
    """Tests that drive a browser (the ``browser_context`` fixture) belong to the slow tier,
    with the ones that start processes, torchrun or a benchmark (marked where they stand)."""
    for item in items:
        if "browser_context" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.slow)
