"""Orbits: does the camera start and end on the named views, and go round the named way?

    python benchmarks/bench_orbit_views.py --models cinecam-60 --prompts 30 --k 10

The evaluator's view accuracy (``view_start`` / ``view_end``) mixes every movement; on the
held-out set almost all of its misses are orbits, the one movement whose view changes. An orbit's
description names a start view, an end view and a direction ("It circles to the left."), and
the arc follows from all three (front to left-rear clockwise is +225 degrees, counter-clockwise
-135). For the first ``--prompts`` orbit descriptions of ``--data`` (full descriptions),
``--k`` samples each (10 DPM-Solver++ steps, the model's guidance), this reports:

- **start view / end view**: the share of samples within the view band (±9 degrees, the
  evaluator's :data:`cinecam.data.synthetic.properties.VIEW_JITTER`) of the named view at the
  first / last frame;
- **arc**: the share whose signed azimuth change (unwrapped) is within 45 degrees of the real
  shot's;
- **same for every sample**: the share of prompts whose k start azimuths lie within 20 degrees
  of their circular mean (a consistent reading of the prompt, right or wrong).

Writes benchmarks/results/orbit_views.json.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, write_result  # noqa: E402


def azimuths(local: np.ndarray) -> np.ndarray:
    from cinecam.geometry.conventions import cartesian_to_spherical

    return cartesian_to_spherical(local[..., :3])[2]


def score(theta: np.ndarray, real_theta: np.ndarray, meta: list[dict]) -> dict:
    """theta (P, K, F) generated azimuths, real_theta (P, F); meta: the P descriptions."""
    from cinecam.data.synthetic import properties as P
    from cinecam.geometry.conventions import wrap_angle

    band = P.VIEW_JITTER + 1e-6
    start = np.array([P.VIEWS[m["view_start"]] for m in meta])[:, None]
    end = np.array([P.VIEWS[m["view_end"]] for m in meta])[:, None]
    arc = np.unwrap(theta, axis=-1)
    arc = arc[..., -1] - arc[..., 0]  # (P, K)
    real = np.unwrap(real_theta, axis=-1)
    real = (real[:, -1] - real[:, 0])[:, None]
    spread = np.abs(
        wrap_angle(theta[..., 0] - np.angle(np.exp(1j * theta[..., 0]).mean(1))[:, None])
    )
    return {
        "start_view": 100.0 * float(np.mean(np.abs(wrap_angle(theta[..., 0] - start)) <= band)),
        "end_view": 100.0 * float(np.mean(np.abs(wrap_angle(theta[..., -1] - end)) <= band)),
        "arc_within_45deg": 100.0 * float(np.mean(np.abs(arc - real) <= np.radians(45))),
        "consistent_prompts": 100.0 * float(np.mean(np.all(spread <= np.radians(20), axis=1))),
    }


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-60"])
    ap.add_argument("--data", default="data/eval60")
    ap.add_argument("--prompts", type=int, default=30)
    ap.add_argument("--k", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/orbit_views.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data)
    rows = [i for i, m in enumerate(ds.meta) if m["movement"] == "orbit"][: args.prompts]
    meta = [ds.meta[i] for i in rows]
    real_theta = azimuths(ds.local[rows].astype(np.float64))
    result = header("orbit views", argv if argv is not None else sys.argv[1:])
    result.update({"data": args.data, "prompts": len(rows), "k": args.k, "models": {}})
    result["real"] = score(real_theta[:, None], real_theta, meta)
    for name in args.models:
        pipe = CameraPipeline.from_pretrained(name, cache=EmbeddingCache())
        cond = pipe.conditioning([m["sentences"] for m in meta for _ in range(args.k)])
        res = pipe.sample_local(
            cond, 10, "dpmpp", pipe.default_guidance, generator=torch.Generator().manual_seed(3)
        )
        theta = azimuths(res.local.astype(np.float64)).reshape(len(rows), args.k, -1)
        result["models"][name] = score(theta, real_theta, meta)
    print("set                                  start view %  end view %  arc %  consistent %")
    for name, r in [("real", result["real"]), *result["models"].items()]:
        print(
            f"{name[-36:]:36s} {r['start_view']:12.1f} {r['end_view']:10.1f} "
            f"{r['arc_within_45deg']:6.1f} {r['consistent_prompts']:12.1f}"
        )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
