"""Direction words: does a pan turn, and an orbit go round, the way the prompt says?

    python benchmarks/bench_direction_prompts.py --models cinecam-60 cinecam-300

For plain user prompts that name a pan's or an orbit's direction ("The camera pans from left
to right.", "The camera circles to the left around him."), ``--k`` samples each at the
model's defaults (20 DPM-Solver++ steps, its guidance), this reports the share that turn the
named way (:func:`cinecam.eval.attributes.turn_direction`, read as the named movement) and the
share the shipped movement classifier calls that movement. Rows marked "as views" embed the
prompt as the text front end cut it before its pan rule: "From left." / "to right." as a start
and an end view (:func:`cinecam.text.clauses.split_transition`), which is how the shipped
models first read such a prompt. Writes benchmarks/results/direction_prompts.json.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, write_result  # noqa: E402

#: (prompt, movement, direction the words name)
PROMPTS = (
    ("The camera pans to the left.", "pan", "left"),
    ("The camera pans to the right.", "pan", "right"),
    ("The camera pans from right to left.", "pan", "left"),
    ("The camera pans from left to right.", "pan", "right"),
    ("Slow pan from the left to the right, long shot.", "pan", "right"),
    ("The camera orbits clockwise around the character.", "orbit", "clockwise"),
    ("The camera orbits counter-clockwise around the character.", "orbit", "counter_clockwise"),
    ("The camera circles to the left around him.", "orbit", "clockwise"),
    ("The camera circles to the right around him.", "orbit", "counter_clockwise"),
)


def clauses_as_views(pipe, prompt: str) -> list[str]:
    """The prompt's condition clauses as the front end cut them without its pan rule."""
    import cinecam.text.clauses as C

    saved = C._PAN_FROM_TO
    C._PAN_FROM_TO = re.compile(r"(?!)")  # matches nothing
    try:
        return pipe.prompt_clauses(prompt)
    finally:
        C._PAN_FROM_TO = saved


def score(pipe, clf, clauses, movement: str, direction: str, k: int, steps: int, seed: int):
    from cinecam.data.synthetic.properties import MOVEMENT_CLASSES
    from cinecam.eval.attributes import turn_direction
    from cinecam.eval.classifier import predict

    tokens = pipe.embedder.tokens([clauses] * k)
    cond = pipe.conditioning([clauses] * k, text_tokens=tokens)
    gen = torch.Generator().manual_seed(seed)
    local = pipe.sample_local(cond, steps, "dpmpp", pipe.default_guidance, generator=gen).local
    got = turn_direction(local.astype(np.float64), [movement] * k)
    cls = predict(clf, local)
    return {
        "clauses": clauses,
        "direction": 100.0 * float(np.mean(got == direction)),
        "movement": 100.0 * float(np.mean(cls == MOVEMENT_CLASSES.index(movement))),
        "directions": {str(v): int(np.sum(got == v)) for v in sorted(set(got), key=str)},
    }


def main(argv: list[str] | None = None) -> int:
    from cinecam.eval.classifier import load_classifier
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-60", "cinecam-300"])
    ap.add_argument("--k", type=int, default=32)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="benchmarks/results/direction_prompts.json")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    clf = load_classifier()
    result = header("direction prompts", argv if argv is not None else sys.argv[1:])
    result.update({"k": args.k, "steps": args.steps, "models": {}})
    for name in args.models:
        pipe = CameraPipeline.from_pretrained(name, cache=EmbeddingCache())
        rows = []
        for j, (prompt, movement, direction) in enumerate(PROMPTS):
            variants = [("", pipe.prompt_clauses(prompt))]
            old = clauses_as_views(pipe, prompt)
            if old != variants[0][1]:
                variants.append((" (as views)", old))
            for tag, clauses in variants:
                r = score(pipe, clf, clauses, movement, direction, args.k, args.steps, seed=j)
                rows.append({"prompt": prompt + tag, "wanted": direction, **r})
                print(
                    f"{name:12s} {prompt + tag:62s} direction {r['direction']:5.1f}%  "
                    f"{movement} {r['movement']:5.1f}%  {r['directions']}"
                )
        plain = [r for r in rows if not r["prompt"].endswith("(as views)")]
        result["models"][name] = {
            "rows": rows,
            "direction_mean": float(np.mean([r["direction"] for r in plain])),
            "movement_mean": float(np.mean([r["movement"] for r in plain])),
        }
        print(
            f"{name}: mean direction {result['models'][name]['direction_mean']:.1f}%, "
            f"movement {result['models'][name]['movement_mean']:.1f}%"
        )
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
