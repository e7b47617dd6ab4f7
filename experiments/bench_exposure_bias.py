"""Where an exaggerated move comes from: one denoising step against the whole sampling chain.

    python benchmarks/bench_exposure_bias.py --model cinecam-60 --data data/eval60 --n 200

A push-in "to a close-up" that lands on an extreme close-up, or one that starts farther away
than named, is a move stretched at its ends. Two places could stretch it:

- ``one_step``: the denoiser itself. Each held-out sequence of a movement is noised to level t
  with the forward process q (``x_t = sqrt(ab) x0 + sqrt(1 - ab) eps``) and the network, given
  the sequence's own description, predicts x0 once. The mean log ratio of the predicted first
  (last) camera distance to the sequence's is the bias of one step, at each ``--levels`` t.
- ``sampled``: the chain. The same descriptions are sampled from pure noise (20 DPM-Solver++
  steps) at w = 1 (the conditional prediction alone) and at the model's default guidance. The
  mean log ratio of the sample's first (last) distance to its sequence's is the bias of the
  whole chain.

A w = 1 chain bias well beyond every one-step bias means the steps add up: at sampling time
x_t is made from the network's own earlier estimates, not from q, and a small bias of each step
is carried on and grown by the next (exposure bias; ``cinecam train --input-perturbation``).
A default-guidance bias beyond the w = 1 one is the guidance's: it extrapolates away from the
unconditional prediction, whose framing is the data's average. A log ratio of -0.1 is a
distance about 10% short of the sequence's.

``--velocity slow`` keeps the moves of one speed, and ``--prompts short`` gives each only its
movement, scale and velocity sentences (what a user types; "The camera pushes in from a long
shot to a close-up. The camera moves slowly.").

Writes benchmarks/results/exposure_bias.json (one entry per ``--key``, other entries kept).
No figure is asserted.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import (  # noqa: E402
    header,
    sample_descriptions,
    stated_sentences,
    write_result,
)

MOVEMENTS = ("push_in", "pull_out")
LEVELS = (900, 700, 500, 300, 100)


def log_distance(local: np.ndarray, frame: int) -> np.ndarray:
    """(N,) log camera distance of one frame of (N, T, 5) local frames."""
    return np.log(np.linalg.norm(np.asarray(local, dtype=np.float64)[:, frame, :3], axis=-1))


#: the sentences of a short prompt: what a user types for a move (``--prompts short``)
SHORT_PROPERTIES = ("movement", "scale", "velocity")
PROMPT_KINDS = ("full", "short")


def prompt_sentences(meta: dict, prompts: str) -> list[str]:
    """A sequence's description ("full") or its movement, scale and velocity sentences
    ("short")."""
    if prompts == "full":
        return list(meta["sentences"])
    return stated_sentences(meta, SHORT_PROPERTIES)


def one_step(pipe, local: np.ndarray, sentences, levels, seed: int = 0) -> dict:
    """Per level t: mean log ratio of the one-step x0 estimate's first / last distance to the
    sequence's own, from x_t drawn with q (the network's input in training)."""
    from cinecam.data.representation import N_FEATURES, model_features

    x = np.asarray(local, dtype=np.float64)
    z = model_features(x, pipe.normaliser, pipe.config.denoiser.hold_channel)
    z = torch.as_tensor(z, dtype=torch.float32)
    cond = pipe.conditioning([list(s) for s in sentences])  # cut by the model's front end
    ab = pipe.schedule.alphas_cumprod
    out = {}
    for t in levels:
        noise = torch.randn(z.shape, generator=torch.Generator().manual_seed(seed + int(t)))
        x_t = ab[t].sqrt() * z + (1 - ab[t]).sqrt() * noise
        with torch.no_grad():
            pred = pipe.model(x_t, torch.full((len(z),), int(t)), cond)
        est = pipe.normaliser.decode(pred[..., :N_FEATURES].double()).numpy()
        out[str(t)] = {
            side: float(np.mean(log_distance(est, f) - log_distance(x, f)))
            for side, f in (("start", 0), ("end", -1))
        }
    return out


def sampled(pipe, local: np.ndarray, sentences, guidance: float, batch: int) -> dict:
    """Mean log ratio of the sampled first / last distance to the sequence's own."""
    got = sample_descriptions(pipe, sentences, batch, steps=20, guidance=guidance)
    return {
        side: float(np.mean(log_distance(got, f) - log_distance(local, f)))
        for side, f in (("start", 0), ("end", -1))
    }


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.errors import InputError
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="cinecam-60")
    ap.add_argument("--data", default="data/eval60")
    ap.add_argument("--n", type=int, default=200, help="held-out sequences per movement")
    ap.add_argument("--levels", type=int, nargs="+", default=list(LEVELS))
    ap.add_argument("--batch", type=int, default=200)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--velocity", help="only the moves of this speed: slow, normal or fast")
    ap.add_argument(
        "--prompts",
        default="full",
        help="full (the whole description) or short (its movement, scale and velocity sentences)",
    )
    ap.add_argument("--key", help="the entry's name in --out (default: --model)")
    ap.add_argument("--out", default="benchmarks/results/exposure_bias.json")
    args = ap.parse_args(argv)
    if args.n < 1:
        raise InputError(f"--n must be >= 1, got {args.n}")
    if args.velocity not in (None, "slow", "normal", "fast"):
        raise InputError(f"--velocity must be slow, normal or fast, got {args.velocity!r}")
    if args.prompts not in PROMPT_KINDS:
        raise InputError(f"--prompts must be full or short, got {args.prompts!r}")
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data)
    pipe = CameraPipeline.from_pretrained(args.model, cache=EmbeddingCache())
    if any(not 0 <= t < pipe.schedule.num_train_steps for t in args.levels):
        raise SystemExit(f"--levels must lie in [0, {pipe.schedule.num_train_steps - 1}]")
    top = header("exposure bias", argv if argv is not None else sys.argv[1:])
    entry = {**top, "model": args.model, "data": args.data, "movements": {}}
    entry.update(velocity=args.velocity, prompts=args.prompts)
    for mv in MOVEMENTS:
        rows = [
            i
            for i, m in enumerate(ds.meta)
            if m["movement"] == mv and args.velocity in (None, m.get("velocity"))
        ][: args.n]
        if not rows:
            raise InputError(f"{args.data} has no {args.velocity or ''} {mv} to measure")
        local = ds.local[rows].astype(np.float64)
        sentences = [prompt_sentences(ds.meta[i], args.prompts) for i in rows]
        cell = {
            "n": len(rows),
            "one_step": one_step(pipe, local, sentences, args.levels),
            "sampled_w1": sampled(pipe, local, sentences, 1.0, args.batch),
            "sampled_default": sampled(pipe, local, sentences, pipe.default_guidance, args.batch),
        }
        entry["movements"][mv] = cell
        steps = "  ".join(f"t={t}: {v['end']:+.3f}" for t, v in cell["one_step"].items())
        print(f"{mv:9s} end, one step: {steps}")
        for k in ("sampled_w1", "sampled_default"):
            print(f"{mv:9s} {k}: start {cell[k]['start']:+.3f}, end {cell[k]['end']:+.3f}")
    out = Path(args.out)
    models = json.loads(out.read_text()).get("models", {}) if out.is_file() else {}
    models[args.key or args.model] = entry
    write_result(out, {**top, "models": models})  # the head is the last run's
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
