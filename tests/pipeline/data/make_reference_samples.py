"""Reference samples of the shipped models at 179469c (before the reorganisation)."""

import json

import numpy as np
import torch

from cinecam.pipeline import CameraPipeline

CASES = [
    dict(
        name="c60_plain",
        model="cinecam-60",
        prompt="The camera pushes in from a long shot to a close-up. Low angle. The character is on the left of the frame.",
        seed=0,
        kw=dict(num_samples=2),
    ),
    dict(
        name="c60_kf",
        model="cinecam-60",
        prompt="The camera orbits around the character. Medium shot.",
        seed=3,
        kw=dict(
            num_samples=2,
            start_keyframe=[0, 0.05, 1.0, 0.3, 0],
            end_keyframe=[0.8, 0.1, 0.6, -0.2, 0.0],
            frames=180,
        ),
    ),
    dict(
        name="c60_still_kf",
        model="cinecam-60",
        prompt="The camera stays still.",
        seed=1,
        kw=dict(
            num_samples=1,
            start_keyframe=[0.2, 0.0, 1.2, 0.0, 0.0],
            end_keyframe=[-0.5, 0.3, 0.8, 0.2, 0.1],
        ),
    ),
    dict(
        name="c60_inpaint_ddim",
        model="cinecam-60",
        prompt="Pull out to a long shot.",
        seed=2,
        kw=dict(
            num_samples=1,
            keyframe_mode="inpaint",
            sampler="ddim",
            steps=12,
            end_keyframe=[0.1, 0.0, 2.5, 0.0, 0.0],
            guidance=2.5,
            trim=True,
        ),
    ),
    dict(
        name="c300_plain",
        model="cinecam-300",
        prompt="Push in from a long shot to a close-up.",
        seed=0,
        kw=dict(num_samples=2),
    ),
    dict(
        name="c300_kf",
        model="cinecam-300",
        prompt="The camera pans. Medium shot. Low angle.",
        seed=4,
        kw=dict(num_samples=1, end_keyframe=[0.3, 0.0, 0.7, 0.0, 0.0]),
    ),
]
out = {}
meta = []
pipes = {}
for c in CASES:
    pipe = pipes.get(c["model"]) or pipes.setdefault(
        c["model"], CameraPipeline.from_pretrained(c["model"])
    )
    kw = dict(c["kw"])
    kw.setdefault("guidance", pipe.sampling.guidance)
    shots = pipe(c["prompt"], generator=torch.Generator().manual_seed(c["seed"]), **kw)
    out[c["name"]] = np.stack([s.local for s in shots]).astype(np.float64)
    meta.append({k: c[k] for k in ("name", "model", "prompt", "seed")} | {"kw": kw})
    print(c["name"], out[c["name"]].shape, float(np.abs(out[c["name"]]).sum()))
np.savez_compressed("tests/pipeline/data/reference_samples.npz", **out)
json.dump(
    {"made_at": "179469c", "cases": meta},
    open("tests/pipeline/data/reference_samples.json", "w"),
    indent=1,
)
