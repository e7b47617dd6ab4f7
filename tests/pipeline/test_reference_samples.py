"""The shipped models' samples for fixed settings and seeds are the ones stored at 179469c.

``data/reference_samples.npz`` was made by ``data/make_reference_samples.py`` with the API of
that commit and ``generator=torch.Generator().manual_seed(seed)``; here each case runs through
today's API with ``seed=seed`` and no generator, and with the clauses that commit's text front
end made of the prompt (``prompt_clauses`` without a grammar: split on punctuation; today a
string goes through the prompt reader instead). Only float32 round-off may differ.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from cinecam.pipeline import ASSETS, SHIPPED_MODELS, CameraPipeline
from cinecam.pipeline.inputs import prompt_clauses

DATA = Path(__file__).parent / "data"
CASES = json.loads((DATA / "reference_samples.json").read_text())["cases"]
#: Sampling settings of the old keyword API, now fields of the pipeline's SamplingConfig.
SAMPLING_KEYS = ("sampler", "keyframe_mode", "keyframe_projection", "seam_filter")

pytestmark = pytest.mark.skipif(
    not all((ASSETS / f).is_file() for f in SHIPPED_MODELS.values()),
    reason="shipped models not installed",
)


@pytest.fixture(scope="module")
def pipes():
    return {name: CameraPipeline.from_pretrained(name) for name in SHIPPED_MODELS}


def call(pipe, case):
    kw = dict(case["kw"])
    sampling = {k: kw.pop(k) for k in SAMPLING_KEYS if k in kw}
    if sampling:
        kw["sampling"] = pipe.sampling.replace(**sampling)
    clauses = prompt_clauses(case["prompt"], pipe.config.text_clauses)  # the old front end
    return pipe(clauses, seed=case["seed"], **kw)


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_shipped_samples_match_the_reference(pipes, case):
    reference = np.load(DATA / "reference_samples.npz")[case["name"]]
    shots = call(pipes[case["model"]], case)
    got = np.stack([s.local for s in shots])
    assert got.shape == reference.shape
    np.testing.assert_allclose(got, reference, rtol=0, atol=1e-5)
