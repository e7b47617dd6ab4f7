"""Start-scale accuracy by the words that name the start scale.

    python benchmarks/bench_scale_phrases.py --model cinecam-300 --data data/eval300 --n 1200

The captions name each shot scale with one of a few noun phrases
(:data:`cinecam.data.synthetic.templates.SCALE_NOUNS`: "a long shot", "a wide shot", "a full
shot", ...). Some of them share words with a neighbouring band's ("a wide shot" and "an
extreme wide shot", "a close-up" and "an extreme close-up"), and a mean-pooled sentence
embedding sees them as near neighbours. For the first ``--n`` held-out full descriptions of
``--data``, sampled once each at the model's defaults (``--steps`` DPM-Solver++ steps, the
model's guidance, seeded as :func:`benchmarks.common.sample_descriptions`), this finds the
phrase that names the start scale (:func:`start_phrase`: the first scale phrase of the
description's scale sentence) and reports, per band and phrase, how many shots use it and the
share whose first frame lies in the band, nearer than it or farther, then each band's total and
all bands' (``band_totals``: the rows' shares weighted by their counts).

    python benchmarks/bench_scale_phrases.py --totals-of benchmarks/results/scale_phrases-300*.json

prints the totals of earlier runs' files without sampling.

Writes benchmarks/results/scale_phrases.json. No figure is asserted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, sample_descriptions, write_result  # noqa: E402

#: A start scale named in words no scale phrase matches (e.g. "A head-to-toe shot of her.").
OTHER = "(other wording)"


def start_phrase(sentences, meta: dict) -> tuple[str | None, str]:
    """(band, phrase) of the words that name a description's start scale.

    The scale sentence is the one whose property is ``"scale"``; its first scale phrase (the
    earliest match, the longest at one position, compared in lower case) names the start.
    ``(None, OTHER)`` when the sentence holds none.
    """
    from cinecam.data.synthetic.templates import SCALE_NOUNS

    props = meta.get("sentence_properties") or []
    text = next((s for s, p in zip(sentences, props) if p == "scale"), None)
    if text is None:
        return None, OTHER
    low = f" {text.lower()} "
    best = None  # (position, -length, band, phrase)
    for band, phrases in SCALE_NOUNS.items():
        for phrase in phrases:
            at = low.find(f" {phrase.lower()}")
            while at >= 0:
                end = at + 1 + len(phrase)
                if not low[end].isalnum():  # a whole phrase, not the start of a longer word
                    cand = (at, -len(phrase), band, phrase)
                    best = cand if best is None or cand < best else best
                    break
                at = low.find(f" {phrase.lower()}", at + 1)
    if best is None:
        return None, OTHER
    return best[2], best[3]


def by_phrase(local: np.ndarray, sentences, meta: list[dict]) -> dict:
    """{band: {phrase: {n, scale_start, too_near, too_far}}} over the shots naming a start
    scale; a shot whose found phrase is another band's counts under its own band as OTHER."""
    from benchmarks.bench_attribute_steps import band_shares
    from cinecam.data.synthetic.properties import SCALES

    dist = np.linalg.norm(local[:, 0, :3], axis=-1)
    groups: dict[str, dict[str, list[float]]] = {}
    for i, m in enumerate(meta):
        band = m.get("scale_start")
        if not band:
            continue
        found, phrase = start_phrase(sentences[i], m)
        if found != band:
            phrase = OTHER
        groups.setdefault(band, {}).setdefault(phrase, []).append(float(dist[i]))
    out = {}
    for band in SCALES:
        if band not in groups:
            continue
        lo, hi = SCALES[band]
        out[band] = {}
        for phrase, ds in sorted(groups[band].items()):
            out[band][phrase] = {"n": len(ds), **band_shares(np.asarray(ds), lo, hi)}
    return out


def band_totals(table: dict) -> dict:
    """{band: {n, scale_start %}} and ``"all"`` of a :func:`by_phrase` table: each phrase's
    share weighted by its number of shots."""
    out = {}
    for band, rows in table.items():
        n = sum(r["n"] for r in rows.values())
        right = sum(r["n"] * r["scale_start"] for r in rows.values())
        out[band] = {"n": n, "scale_start": right / n if n else float("nan")}
    n = sum(v["n"] for v in out.values())
    right = sum(v["n"] * v["scale_start"] for v in out.values() if v["n"])
    out["all"] = {"n": n, "scale_start": right / n if n else float("nan")}
    return out


def _read_bands(path: str) -> dict:
    """The ``bands`` table of an earlier run's result file; a one-line InputError if the file
    is missing, not JSON or not this benchmark's."""
    import json

    from cinecam.errors import InputError

    try:
        bands = json.loads(Path(path).read_text())["bands"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(f"--totals-of {path}: not a scale_phrases result file ({exc})") from exc
    if not isinstance(bands, dict):
        raise InputError(f"--totals-of {path}: not a scale_phrases result file (no bands table)")
    return bands


def _print_totals(totals: dict, label: str = "") -> None:
    cells = "  ".join(f"{band} {v['scale_start']:.1f}% of {v['n']}" for band, v in totals.items())
    print(f"{label}totals: {cells}")


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="cinecam-300")
    ap.add_argument("--data", default="data/eval300")
    ap.add_argument("--n", type=int, default=1200)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--batch", type=int, default=400)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/scale_phrases.json")
    ap.add_argument("--totals-of", nargs="+", metavar="FILE", help="print earlier runs' totals")
    args = ap.parse_args(argv)
    if args.totals_of:
        for f in args.totals_of:
            _print_totals(band_totals(_read_bands(f)), f"{f}: ")
        return 0
    torch.set_num_threads(args.threads)
    ds = load_dataset(args.data)
    n = min(args.n, len(ds.meta))
    meta = [ds.meta[i] for i in range(n)]
    sentences = [m["sentences"] for m in meta]
    pipe = CameraPipeline.from_pretrained(args.model, cache=EmbeddingCache())
    local = sample_descriptions(pipe, sentences, args.batch, steps=args.steps).astype(np.float64)
    table = by_phrase(local, sentences, meta)
    result = header("start scale by phrase", argv if argv is not None else sys.argv[1:])
    result.update({"model": args.model, "data": args.data, "n": n, "steps": args.steps})
    result["guidance_start"] = list(pipe.default_guidance_start)
    result["bands"] = table
    result["band_totals"] = band_totals(table)
    for band, rows in table.items():
        for phrase, r in rows.items():
            print(
                f"{band:17s} {phrase:26s} n={r['n']:4d}  in band {r['scale_start']:5.1f}%  "
                f"nearer {r['too_near']:5.1f}%  farther {r['too_far']:5.1f}%"
            )
    _print_totals(result["band_totals"])
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
