"""Can a text encoder's sentence embedding tell which way round a change goes?

    python benchmarks/bench_clause_probe.py                 # MiniLM, 3,000 generated sequences
    python benchmarks/bench_clause_probe.py --data data/paper60

The captions state a change of framing in one sentence ("The camera moves from a long shot to
a close-up.", "The view changes from the front to the left rear."). A mean-pooled sentence
embedding is close to a bag of words, so such a sentence may embed the same whichever framing
comes first. This measures it directly, before any model is trained: every distinct scale- or
view-change sentence of the dataset's captions, its start and end labels read back from the
sentence itself (:func:`cinecam.data.synthetic.captions.read_sentence`), and a leave-one-out
nearest-centroid probe on the standardised embeddings (each sentence is classified by the
cosine to the mean embedding of every label's other sentences) for

- **sentences**: the whole sentence, the token a ``text_clauses="sentences"`` model sees;
- **transitions**: the start part for the start label and the end part for the end label
  (:func:`cinecam.text.clauses.split_transition`), the tokens a ``"transitions"`` model sees.

A probe this simple is a floor on what a network can read, not a ceiling; the point is the gap
between the two columns. Chance is the share of the commonest label. Writes
``benchmarks/results/clause_probe.json``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import RESULTS_DIR, header, write_result  # noqa: E402


def probe_accuracy(x: np.ndarray, labels: list[str]) -> float:
    """Leave-one-out nearest-centroid accuracy (cosine) of ``labels`` from rows of ``x``."""
    x = np.asarray(x, np.float64)
    x = (x - x.mean(0)) / (x.std(0) + 1e-6)
    names = sorted(set(labels))
    y = np.array([names.index(v) for v in labels])
    sums = np.stack([x[y == k].sum(0) for k in range(len(names))])  # (K, E)
    counts = np.bincount(y, minlength=len(names)).astype(np.float64)
    hits = 0
    for i in range(len(x)):
        s = sums.copy()
        c = counts.copy()
        s[y[i]] -= x[i]
        c[y[i]] -= 1
        valid = c > 0
        cent = s / np.maximum(c, 1)[:, None]
        cos = cent @ x[i] / (np.linalg.norm(cent, axis=1) * np.linalg.norm(x[i]) + 1e-12)
        cos[~valid] = -np.inf
        hits += int(np.argmax(cos) == y[i])
    return hits / len(x)


def change_sentences(sentences, prop: str) -> list[tuple[str, str, str]]:
    """(sentence, start label, end label) for each distinct change sentence of ``prop``."""
    from cinecam.data.synthetic.captions import read_sentence

    out = []
    for s in sorted(set(sentences)):
        values = [v for v in read_sentence(prop, s) if "->" in v]
        if len(values) == 1:
            a, b = values[0].split("->")
            out.append((s, a, b))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", help="a generated dataset (default: 3,000 sequences made here)")
    parser.add_argument("--sequences", type=int, default=3000)
    parser.add_argument("--encoder", default="minilm")
    parser.add_argument("--encoder-path", default=None)
    parser.add_argument("--out", default=str(RESULTS_DIR / "clause_probe.json"))
    args = parser.parse_args(argv)

    from cinecam.data.dataset import load_dataset
    from cinecam.text import get_encoder
    from cinecam.text.cache import EmbeddingCache
    from cinecam.text.clauses import split_transition

    with tempfile.TemporaryDirectory() as tmp:
        if args.data:
            data = args.data
        else:
            from cinecam.data.synthetic.generator import write_dataset

            data = Path(tmp) / "probe"
            write_dataset(data, args.sequences, seed=0, frames=60)
        sentences = [s for sents in load_dataset(data).sentences for s in sents]
    encoder = get_encoder(args.encoder, path=args.encoder_path)
    cache = EmbeddingCache()
    result = header("clause probe", argv, script="benchmarks/bench_clause_probe.py")
    result.update(encoder=encoder.id, data=str(args.data or f"generated, {args.sequences}"))
    print(f"{'':8s}{'':6s}{'n':>6s}{'chance':>8s}{'sentences':>11s}{'transitions':>13s}")
    for prop in ("scale", "view"):
        rows = change_sentences(sentences, prop)
        whole = np.asarray(cache.encode(encoder, [s for s, _, _ in rows]))
        parts = [split_transition(s) for s, _, _ in rows]
        if any(len(p) != 2 for p in parts):
            raise SystemExit(f"{prop}: a change sentence was not cut in two")
        first = np.asarray(cache.encode(encoder, [p[0] for p in parts]))
        second = np.asarray(cache.encode(encoder, [p[1] for p in parts]))
        result[prop] = {"sentences_probed": len(rows)}
        for end, column, x_part in (("start", 1, first), ("end", 2, second)):
            labels = [r[column] for r in rows]
            chance = max(labels.count(v) for v in set(labels)) / len(labels)
            entry = {
                "chance": round(100 * chance, 1),
                "sentences": round(100 * probe_accuracy(whole, labels), 1),
                "transitions": round(100 * probe_accuracy(x_part, labels), 1),
            }
            result[prop][end] = entry
            print(
                f"{prop:8s}{end:6s}{len(rows):6d}{entry['chance']:8.1f}"
                f"{entry['sentences']:11.1f}{entry['transitions']:13.1f}"
            )
    print(f"wrote {write_result(args.out, result)}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
