"""Do the front end's user-prompt rules leave the training captions alone?

    python benchmarks/bench_clause_rules.py --data data/paper60 data/eval60

The velocity rule (:func:`cinecam.text.clauses.split_velocity`) and the start rule
(:func:`cinecam.text.clauses.start_framing`) rewrite what users type into the captions' phrasing.
A ``"transitions"`` model applies the same cut to its training sentences
(:func:`cinecam.text.clauses.condition_clauses`), so a rule that touched a caption would change
what the shipped models were trained on and what the evaluator prompts them with. Per dataset
this counts the distinct caption sentences the velocity rule cuts and the sequences whose
clauses the start rule rewrites (both should be 0), and lists up to 5 of each. Writes
``benchmarks/results/clause_rules.json``. No figure is asserted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, write_result  # noqa: E402


def rule_counts(sentences: list[list[str]]) -> dict:
    """The velocity rule's cuts over the distinct sentences, the start rule's rewrites over the
    sequences (each sequence's sentences cut as a ``"transitions"`` model cuts them)."""
    from cinecam.text.clauses import split_transition, split_velocity, start_framing

    vocab = sorted({s for sents in sentences for s in sents})
    cut = [s for s in vocab if len(split_velocity(s)) > 1]
    rewritten = []
    for sents in sentences:
        parts = [p for c in sents for p in split_transition(c)]
        if start_framing(parts) != parts:
            rewritten.append(sents)
    return {
        "sequences": len(sentences),
        "distinct_sentences": len(vocab),
        "velocity_rule_cuts": len(cut),
        "velocity_rule_examples": cut[:5],
        "start_rule_rewrites": len(rewritten),
        "start_rule_examples": rewritten[:5],
    }


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", nargs="+", default=["data/paper60", "data/eval60"])
    ap.add_argument("--out", default="benchmarks/results/clause_rules.json")
    args = ap.parse_args(argv)
    result = header("clause rules on the captions", argv if argv is not None else sys.argv[1:])
    result["datasets"] = {}
    for path in args.data:
        r = rule_counts(load_dataset(path).sentences)
        result["datasets"][path] = r
        print(
            f"{path}: {r['sequences']} sequences, {r['distinct_sentences']} distinct sentences; "
            f"velocity rule cuts {r['velocity_rule_cuts']}, start rule rewrites "
            f"{r['start_rule_rewrites']} sequences"
        )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
