"""Who decides an orbit's direction, the text or the noise? Noise level by noise level.

    python benchmarks/bench_text_at_noise.py --models cinecam-60 cinecam-300

An orbit's direction is one clause of its description ("It turns clockwise."). For the first
``--n`` held-out orbit descriptions of the model's evaluation set (``data/eval60`` or
``data/eval300`` by the model's frames), each with its own direction clause and with it flipped
(clockwise <-> counter-clockwise, every other clause kept), this reports:

- **one-step readout** at noise levels t: x_t is the real shot noised to t (one fixed noise per
  shot), and the network's conditional x0 prediction is read for its direction
  (:func:`cinecam.eval.attributes.turn_direction`): the share that turns the way the own text
  says, and the share that turns the way the *flipped* text says. At t = 999 x_t holds no signal,
  so only the text can say; at lower t the real shot's turn shows through x_t.
- **sampled**: full sampling at the model's defaults (20 DPM-Solver++ steps, its guidance and
  guidance interval, one seed for both texts): the share that turns the own text's way, the
  flipped text's way, and the share of shots whose turn did not change when the text flipped.

A model whose flipped readout at t = 999 stays near 0 takes an orbit's direction from the
starting noise, not from the words (docs/MODEL.md, "Text at pure noise").

Writes benchmarks/results/text_at_noise.json.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, load_pipeline, write_result  # noqa: E402

LEVELS = (999, 990, 970, 950, 900, 800, 600)
FLIP = {"clockwise": "It turns counter-clockwise.", "counter_clockwise": "It turns clockwise."}
OTHER = {"clockwise": "counter_clockwise", "counter_clockwise": "clockwise"}


def orbit_descriptions(
    meta: list[dict], n: int
) -> tuple[list[int], list[list[str]], list[list[str]]]:
    """Indices of the first ``n`` orbits with one direction clause, their descriptions (sentence
    lists, as the evaluator feeds them to the pipeline), and the same descriptions with that
    clause flipped."""
    idx, own, flipped = [], [], []
    for i, m in enumerate(meta):
        props = m.get("sentence_properties") or []
        if m.get("movement") != "orbit" or props.count("direction") != 1:
            continue
        sents = list(m["sentences"])
        idx.append(i)
        own.append(sents)
        flipped.append(
            [FLIP[m["direction"]] if p == "direction" else s for s, p in zip(sents, props)]
        )
        if len(idx) == n:
            break
    return idx, own, flipped


def readout(pipe, x0: torch.Tensor, cond, t: int, noise: torch.Tensor) -> np.ndarray:
    """(N, F, 5) local frames of the network's conditional x0 prediction from x_t at ``t``."""
    from cinecam.data.representation import N_FEATURES
    from cinecam.diffusion.prediction import model_predictions

    tt = torch.full((x0.shape[0],), t, dtype=torch.long)
    x_t = pipe.schedule.q_sample(x0, tt, noise)
    with torch.no_grad():
        out = pipe.model(x_t, tt, cond)
    pred = model_predictions(out, x_t, tt, pipe.schedule, pipe.config.diffusion.prediction)
    return pipe.normaliser.decode(pred.pred_x0[..., :N_FEATURES].double()).numpy()


def measure(pipe, data: str, n: int, steps: int, seed: int) -> dict:
    from cinecam.data.dataset import load_dataset
    from cinecam.data.representation import hold_flags
    from cinecam.eval.attributes import turn_direction

    ds = load_dataset(data)
    if ds.frames != pipe.config.denoiser.frames:
        raise SystemExit(
            f"{data}: {ds.frames} frames, the model takes {pipe.config.denoiser.frames}"
        )
    idx, own, flipped = orbit_descriptions(ds.meta, n)
    want = np.array([ds.meta[i]["direction"] for i in idx], dtype=object)
    other = np.array([OTHER[w] for w in want], dtype=object)
    conds = {}
    for tag, texts in (("own", own), ("flipped", flipped)):
        conds[tag] = pipe.conditioning(texts)
    local = np.asarray(ds.local)[idx]
    x0 = torch.as_tensor(pipe.normaliser.encode(local), dtype=torch.float32)
    if pipe.config.denoiser.hold_channel:
        flags = torch.as_tensor(hold_flags(local), dtype=torch.float32)[..., None]
        x0 = torch.cat([x0, flags], dim=-1)
    noise = torch.randn(x0.shape, generator=torch.Generator().manual_seed(seed))
    moves = ["orbit"] * len(idx)
    levels = {}
    for t in LEVELS:
        a = turn_direction(readout(pipe, x0, conds["own"], t, noise), moves)
        b = turn_direction(readout(pipe, x0, conds["flipped"], t, noise), moves)
        levels[str(t)] = {
            "own_text_way": 100.0 * float(np.mean(a == want)),
            "flipped_text_way": 100.0 * float(np.mean(b == other)),
        }
        print(
            f"  t {t:4d}: one-step x0 turns the own text's way {levels[str(t)]['own_text_way']:5.1f}%, "
            f"the flipped text's way {levels[str(t)]['flipped_text_way']:5.1f}%",
            flush=True,
        )
    got = {}
    for tag in ("own", "flipped"):
        gen = torch.Generator().manual_seed(seed)
        res = pipe.sample_local(conds[tag], steps, "dpmpp", pipe.default_guidance, generator=gen)
        got[tag] = turn_direction(res.local, moves)
    sampled = {
        "own_text_way": 100.0 * float(np.mean(got["own"] == want)),
        "flipped_text_way": 100.0 * float(np.mean(got["flipped"] == other)),
        "unchanged_by_the_flip": 100.0 * float(np.mean(got["own"] == got["flipped"])),
    }
    print(
        f"  sampled: own text's way {sampled['own_text_way']:.1f}%, flipped text's way "
        f"{sampled['flipped_text_way']:.1f}%, unchanged by the flip "
        f"{sampled['unchanged_by_the_flip']:.1f}%",
        flush=True,
    )
    return {"data": data, "n": len(idx), "readout": levels, "sampled": sampled}


def main(argv: list[str] | None = None) -> int:
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-60", "cinecam-300"])
    ap.add_argument("--data", help="evaluation set (default: data/eval60 or data/eval300)")
    ap.add_argument("--n", type=int, default=128, help="orbit descriptions")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="benchmarks/results/text_at_noise.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    result = header("text at noise", argv if argv is not None else sys.argv[1:])
    result.update({"levels": list(LEVELS), "steps": args.steps, "models": {}})
    cache = EmbeddingCache()
    for name in args.models:
        pipe, note = load_pipeline(name, cache=cache)
        data = args.data or f"data/eval{pipe.config.denoiser.frames}"
        print(f"{name} ({note}, {data}):", flush=True)
        result["models"][name] = {
            "model": note,
            **measure(pipe, data, args.n, args.steps, args.seed),
        }
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
