"""Text-conditioning speed: embedding a paper-scale dataset's sentences, cache lookups, latency.

The paper's data holds 206,570 sentences (appendix A), most of them repeats of a few thousand
distinct template sentences. This benchmark measures, for one encoder:

1. loading the encoder (cold, once per process);
2. embedding the distinct sentences through an empty :class:`EmbeddingCache` (what a first
   training run pays);
3. ~200,000 lookups through the warm cache (what every epoch / later run pays), and the same
   from a fresh cache object reading the shards from disk (a new process);
4. the warm per-prompt latency of ``cinecam generate``: one new prompt, and one cached prompt.

Sentences come from ``--sentences FILE`` (one per line, e.g. dumped from the generated dataset)
or, by default, from a synthetic set of template sentences built here (``--distinct`` of them).

    python benchmarks/bench_text.py                      # MiniLM on CPU
    python benchmarks/bench_text.py --encoder clip --path DIR --device cuda

Prints the figures and writes them to ``benchmarks/results/text.json``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from cinecam.atomic import atomic_write_text
from cinecam.text import EmbeddingCache, get_encoder

RESULTS = Path(__file__).resolve().parent / "results" / "text.json"
PAPER_SENTENCES = 206_570


def template_sentences(n: int, rng: np.random.Generator) -> list[str]:
    """``n`` distinct caption-like sentences from templates in the style of the paper's."""
    movement = [
        "pushes in to", "moves closer to", "dollies in towards", "pulls out from",
        "moves away from", "rotates around", "circles", "orbits", "booms up over",
        "cranes down to", "pans to follow", "locks off on", "tracks",
    ]  # fmt: skip
    subject = ["the character", "the actor", "him", "her", "the subject", "the person"]
    adverb = ["", " slowly", " quickly", " steadily", " at a normal pace", " gently"]
    scale = [
        "an extreme close-up", "a close-up", "a medium close-up", "a medium shot",
        "a long shot", "an extreme long shot",
    ]  # fmt: skip
    view = [
        "front",
        "right front",
        "right",
        "right back",
        "back",
        "left back",
        "left",
        "left front",
    ]
    angle = ["a high angle", "eye level", "a low angle"]
    screen = ["left", "center", "right", "top", "middle", "bottom"]
    camera = ["The camera", "The shot", "The cinematographer"]
    sentences = set()
    for cam, mv, subj, adv in itertools.product(camera, movement, subject, adverb):
        sentences.add(f"{cam} {mv} {subj}{adv}.")
    for cam, a, b in itertools.product(camera, scale, scale):
        if a != b:
            sentences.add(f"{cam} moves from {a} to {b}.")
    for cam, a, b in itertools.product(camera, view, view):
        if a != b:
            sentences.add(f"{cam} switches from the {a} view to the {b} view.")
    for cam, subj, ang in itertools.product(camera, subject, angle):
        sentences.add(f"{cam} shoots {subj} at {ang}.")
    people = ["The character", "The actor", "The subject"]
    for subj, pos, area in itertools.product(people, screen, ["screen", "frame", "image"]):
        sentences.add(f"{subj} is at the {pos} of the {area}.")
    for secs, adv in itertools.product(range(2, 11), adverb[1:]):
        sentences.add(f"The shot lasts {secs} seconds and the camera moves{adv}.")
    pool = sorted(sentences)
    if n > len(pool):
        # more distinct sentences than the templates give: number the extra variants
        pool += [f"{pool[i % len(pool)][:-1]}, take {i}." for i in range(n - len(pool))]
    return [pool[i] for i in rng.permutation(len(pool))[:n]]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--encoder", default="minilm")
    parser.add_argument("--path", default=None, help="encoder weights (folder or hub id)")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--sentences", default=None, help="file, one sentence per line")
    parser.add_argument("--distinct", type=int, default=5000)
    parser.add_argument("--lookups", type=int, default=200_000)
    parser.add_argument("--latency-prompts", type=int, default=30)
    parser.add_argument("--out", default=str(RESULTS))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)

    if args.sentences:
        lines = Path(args.sentences).read_text().splitlines()
        corpus = [s.strip() for s in lines if s.strip()]
        distinct = list(dict.fromkeys(corpus))
        source = f"file {args.sentences}"
        lookups = corpus
    else:
        distinct = template_sentences(args.distinct, rng)
        source = "synthetic template sentences (the dataset generator was not used)"
        lookups = [distinct[i] for i in rng.integers(0, len(distinct), size=args.lookups)]

    import torch

    t0 = time.perf_counter()
    encoder = get_encoder(args.encoder, path=args.path, device=args.device)
    encoder.encode(["warm up the encoder."])
    load_s = time.perf_counter() - t0

    with tempfile.TemporaryDirectory() as root:
        cache = EmbeddingCache(root)
        t0 = time.perf_counter()
        cache.encode(encoder, distinct)
        embed_s = time.perf_counter() - t0

        lookup_s = float("inf")
        for _ in range(3):  # best of 3: the machine is shared
            t0 = time.perf_counter()
            cache.encode(encoder, lookups)
            lookup_s = min(lookup_s, time.perf_counter() - t0)

        t0 = time.perf_counter()
        EmbeddingCache(root).encode(encoder, lookups)
        reload_s = time.perf_counter() - t0

        new_prompts = [
            f"The camera slowly circles the character, variant {i}."
            for i in range(args.latency_prompts)
        ]
        new_ms, cached_ms = [], []
        for prompt in new_prompts:
            t0 = time.perf_counter()
            cache.encode(encoder, [prompt])
            new_ms.append(1e3 * (time.perf_counter() - t0))
            t0 = time.perf_counter()
            cache.encode(encoder, [prompt])
            cached_ms.append(1e3 * (time.perf_counter() - t0))
        shard_bytes = sum(p.stat().st_size for p in Path(root).rglob("*") if p.is_file())

    result = {
        "encoder": encoder.id,
        "dim": encoder.dim,
        "device": args.device,
        "torch_threads": torch.get_num_threads(),
        "machine": f"{platform.machine()} {platform.processor() or platform.system()}",
        "cpu_count": os.cpu_count(),
        "load_average_1min_at_end": round(os.getloadavg()[0], 2),
        "sentence_source": source,
        "distinct_sentences": len(distinct),
        "lookups": len(lookups),
        "paper_sentences": PAPER_SENTENCES,
        "encoder_load_s": round(load_s, 3),
        "embed_distinct_s": round(embed_s, 3),
        "embed_sentences_per_s": round(len(distinct) / embed_s, 1),
        "cache_lookups_s": round(lookup_s, 3),
        "cache_lookups_per_s": round(len(lookups) / lookup_s),
        "cache_reload_and_lookups_s": round(reload_s, 3),
        "cache_disk_mb": round(shard_bytes / 2**20, 2),
        "new_prompt_latency_ms_median": round(float(np.median(new_ms)), 2),
        "new_prompt_latency_ms_p90": round(float(np.percentile(new_ms, 90)), 2),
        "cached_prompt_latency_ms_median": round(float(np.median(cached_ms)), 4),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(result, indent=2) + "\n")
    for key, value in result.items():
        print(f"{key:34s} {value}")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
