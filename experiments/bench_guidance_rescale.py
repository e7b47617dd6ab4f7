"""Does reshaping the guided prediction stop slow moves ending past their framing? (tried)

    python benchmarks/bench_guidance_rescale.py --model cinecam-60 --data data/eval60 --n 300

Most of a slow push-in's overshoot is the guidance's extrapolation (docs/MODEL.md, "Slow
moves: the end goes with the stop"): at w = 2 the guided x0 estimate carries the end distance
past the conditional one. Three published remedies reshape the guided prediction
``g = u + w (c - u)`` before the sampler uses it; each is tried here at the model's defaults,
with nothing else changed:

- ``rescale:PHI`` (Lin et al. 2024, "Common diffusion noise schedules and sample steps are
  flawed", diffusers' ``guidance_rescale``): ``g`` scaled to the conditional prediction's
  standard deviation over the whole sequence (frames and channels), mixed ``PHI`` : ``1 - PHI``
  with ``g``;
- ``channel:PHI``: the same per channel over the frames, about each channel's own mean, so that a
  distance channel whose range the guidance stretches (a push-in going past its close-up) gets
  the conditional range back and keeps the guided mean;
- ``apg:ETA`` (Sadat et al. 2025, "Eliminating oversaturation and artifacts of high guidance
  scales in diffusion models"): the guidance term ``c - u`` split into its part along ``c`` and
  the rest, the part along ``c`` weighted ``ETA`` (0: removed).

``plain`` is the shipped guidance. For each: ``bench_end_pose.py``'s hand prompts (``--k``
samples each, seeds as there) and its short held-out prompts' scale-end accuracy (``--n``). The
variants are ablations, not cinecam options: the benchmark swaps
``cinecam.diffusion.guidance.classifier_free_guidance`` for the duration of each row.

Writes benchmarks/results/guidance_rescale.json. No figure is asserted.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, run_cli, write_result  # noqa: E402

DEFAULT_VARIANTS = ("plain", "rescale:0.7", "channel:0.7", "channel:1", "apg:0")


def reshaped_guidance(kind: str, value: float):
    """The guidance function of variant ``kind`` (``rescale``, ``channel``, ``apg``) at
    ``value``, with :func:`cinecam.diffusion.guidance.classifier_free_guidance`'s signature."""
    from cinecam.diffusion.guidance import classifier_free_guidance as plain

    def rescale(cond, uncond, w):
        g = plain(cond, uncond, w)
        r = g * cond.std(dim=(1, 2), keepdim=True) / g.std(dim=(1, 2), keepdim=True).clamp_min(1e-8)
        return value * r + (1.0 - value) * g

    def channel(cond, uncond, w):
        g = plain(cond, uncond, w)
        mean = g.mean(dim=1, keepdim=True)
        ratio = cond.std(dim=1, keepdim=True) / g.std(dim=1, keepdim=True).clamp_min(1e-8)
        return value * (mean + (g - mean) * ratio) + (1.0 - value) * g

    def apg(cond, uncond, w):
        diff = (cond - uncond).flatten(1)
        unit = cond.flatten(1) / cond.flatten(1).norm(dim=1, keepdim=True).clamp_min(1e-8)
        along = (diff * unit).sum(dim=1, keepdim=True) * unit
        term = (diff - along + value * along).view_as(cond)
        # cond + (w - 1) term: the plain combination with ``cond - term`` as the unconditional
        return plain(cond, cond - term, w)

    return {"rescale": rescale, "channel": channel, "apg": apg}[kind]


def parse_variant(text: str) -> tuple[str, float | None]:
    """``plain`` or ``KIND:VALUE`` (KIND rescale, channel or apg); else InputError."""
    from cinecam.errors import InputError

    if text == "plain":
        return "plain", None
    kind, _, value = text.partition(":")
    try:
        number = float(value)
    except ValueError:
        number = float("nan")
    if kind not in ("rescale", "channel", "apg") or not np.isfinite(number):
        raise InputError(
            f"variant {text!r}: expected plain, rescale:PHI, channel:PHI or apg:ETA (a number)"
        )
    return kind, number


@contextlib.contextmanager
def guidance_variant(kind: str, value: float | None):
    """Within the block, guided sampling combines its two passes with variant ``kind``."""
    import cinecam.diffusion.guidance as guidance

    if kind == "plain":
        yield
        return
    saved = guidance.classifier_free_guidance
    guidance.classifier_free_guidance = reshaped_guidance(kind, value)
    try:
        yield
    finally:
        guidance.classifier_free_guidance = saved


def main(argv: list[str] | None = None) -> int:
    from benchmarks.bench_end_pose import hand_prompts, short_prompts
    from cinecam.data.dataset import load_dataset
    from cinecam.errors import InputError
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="cinecam-60")
    ap.add_argument("--data", default="data/eval60", help="held-out set for the short prompts")
    ap.add_argument("--n", type=int, default=300, help="short prompts (0: skip them)")
    ap.add_argument("--k", type=int, default=32, help="samples per hand prompt")
    ap.add_argument("--variants", nargs="+", default=list(DEFAULT_VARIANTS))
    ap.add_argument("--steps", type=int, default=None, help="sampling steps (the default: 20)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="benchmarks/results/guidance_rescale.json")
    args = ap.parse_args(argv)
    if args.k < 1 or args.n < 0:
        raise InputError(f"--k must be >= 1 and --n >= 0, got --k {args.k} --n {args.n}")
    variants = [(text, *parse_variant(text)) for text in args.variants]
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data) if args.n else None  # a bad folder fails before any sampling
    pipe = CameraPipeline.from_pretrained(args.model, cache=EmbeddingCache())
    result = header("guidance rescale", argv if argv is not None else sys.argv[1:])
    result.update({"model": args.model, "k": args.k, "n": args.n, "data": args.data})
    result["variants"] = {}
    for text, kind, value in variants:
        with guidance_variant(kind, value):
            rows = hand_prompts(pipe, args.k, args.steps)
            short = short_prompts(pipe, ds, args.n, args.steps) if ds is not None else None
        mean = float(np.mean([r["in_band"] for r in rows]))
        result["variants"][text] = {"hand_prompts": rows, "hand_mean": mean, "short_prompts": short}
        cells = "  ".join(f"{r['in_band']:5.1f}" for r in rows)
        print(f"{text:12s} hand prompts in band: mean {mean:5.1f}%  [{cells}]")
        if short is not None:
            print(
                f"{text:12s} short prompts scale end: without velocity "
                f"{short['without_velocity']['all']:.1f}%, with {short['with_velocity']['all']:.1f}%"
                f" (slow {short['with_velocity']['slow']['accuracy']:.1f}%)"
            )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
