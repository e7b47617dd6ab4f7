"""How the text front end cuts a user's prompt, and what the model then does with it.

    python benchmarks/bench_prompt_cuts.py --models cinecam-60 cinecam-300

For plain user prompts ("The camera pans from left to right.", the README's quick-start
prompt, ...), ``--k`` samples each at the model's defaults (20 DPM-Solver++ steps, its
guidance), this checks every property the prompt names with the evaluator's geometric
attribute accuracy (:func:`cinecam.eval.attributes.attribute_accuracy`; for pans and orbits
also their direction, :func:`~cinecam.eval.attributes.turn_direction`) and the movement with
the shipped classifier. Where a rule of :func:`cinecam.text.clauses.split_transition` changes
how a prompt is cut, the prompt is also run cut without that rule ("without ..." rows):

- the pan rule: "pans from left to right" names a direction ("pans to the right"); without it
  the cut reads "From left." / "to right." as a start and an end view;
- the movement rule: a clause that names the movement and a change ("pushes in from a long
  shot to a close-up") is cut in three; without it the movement stays in the start clause;
- the end rule: a movement that names only its end framing ("pushes in to a close-up") is cut
  into the movement and "to a close-up."; whole, it reads as a shot held on that framing;
- the velocity rule: a speed inside the movement clause ("slow push in", "The camera slowly
  pushes in") leaves it as the captions' own velocity sentence ("A slow move.", "The camera
  moves slowly."); without it the speed stays in the movement clause;
- the bare speed rule: a speed as a clause of its own ("..., slowly.", "Fast.") becomes that
  sentence too; without it the bare word is embedded as typed;
- the start rule: for a pan, a boom or an orbit, a bare framing, angle or view that the move
  changes ("long shot.", "low angle.", "front view.") becomes the captions' start phrasing ("It
  starts on a long shot.", "It starts from the front."); without it the clause reads as a
  property held all through;
- the direction rule: a pan or an orbit whose way is named only inside the movement clause
  ("The camera orbits clockwise around him.") gets the captions' direction sentence ("It turns
  clockwise."); without it the way is left inside the movement clause.

``--setting W@LO,HI[+FRAC,W0]`` samples at that guidance instead of each model's (``1@0,1``:
the conditional prediction alone, which tells the network's own framing from the guidance's
push past it). ``--match TEXT...`` runs only the prompts that hold one of the texts, each from
its own seed, so its rows are those of a full run. Writes benchmarks/results/prompt_cuts.json.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.bench_pan_paths import parse_setting  # noqa: E402
from benchmarks.common import header, write_result  # noqa: E402

_QUICK = {"movement": "push_in", "scale_start": "long", "scale_end": "close_up"}
_QUICK.update(angle="low", screen_x="left")
#: (prompt, the labels its words name: movement and properties, as the synthetic metadata)
PROMPTS = (
    ("The camera pans to the left.", {"movement": "pan", "direction": "left"}),
    ("The camera pans to the right.", {"movement": "pan", "direction": "right"}),
    ("The camera pans from right to left.", {"movement": "pan", "direction": "left"}),
    ("The camera pans from left to right.", {"movement": "pan", "direction": "right"}),
    (
        "Slow pan from the left to the right, long shot.",
        {"movement": "pan", "direction": "right", "scale_start": "long", "velocity": "slow"},
    ),
    (
        "The camera orbits clockwise around the character.",
        {"movement": "orbit", "direction": "clockwise"},
    ),
    (
        "The camera orbits counter-clockwise around the character.",
        {"movement": "orbit", "direction": "counter_clockwise"},
    ),
    ("The camera circles to the left around him.", {"movement": "orbit", "direction": "clockwise"}),
    (
        "The camera circles to the right around him.",
        {"movement": "orbit", "direction": "counter_clockwise"},
    ),
    (
        "The camera pushes in from a long shot to a close-up. Low angle. "
        "The character is on the left of the frame.",
        _QUICK,
    ),
    (
        "slow push in from a long shot to a close-up, low angle, character on the left of the "
        "frame",
        {**_QUICK, "velocity": "slow"},
    ),
    ("The camera pushes in to a close-up.", {"movement": "push_in", "scale_end": "close_up"}),
    ("The camera pulls out to a long shot.", {"movement": "pull_out", "scale_end": "long"}),
    # the quick-start prompt without its angle and screen clauses (last, so that the rows above
    # keep their seeds)
    (
        "The camera pushes in from a long shot to a close-up.",
        {k: _QUICK[k] for k in list(_QUICK)[:3]},
    ),
    # a speed inside the movement clause, as an adverb and as an adjective (the velocity rule)
    (
        "The camera slowly pushes in to a close-up.",
        {"movement": "push_in", "scale_end": "close_up", "velocity": "slow"},
    ),
    (
        "A fast push in to a close-up.",
        {"movement": "push_in", "scale_end": "close_up", "velocity": "fast"},
    ),
    (
        "The camera quickly pans to the left.",
        {"movement": "pan", "direction": "left", "velocity": "fast"},
    ),
    # a pan or a boom with a bare framing or angle (the start rule)
    (
        "The camera pans to the right, long shot.",
        {"movement": "pan", "direction": "right", "scale_start": "long"},
    ),
    ("The camera booms up. Long shot.", {"movement": "boom_up", "scale_start": "long"}),
    (
        "The camera pans to the left, low angle.",
        {"movement": "pan", "direction": "left", "angle": "low"},
    ),
    ("The camera orbits around him, front view.", {"movement": "orbit", "view_start": "front"}),
    (
        "The camera orbits around him. Shot from behind.",
        {"movement": "orbit", "view_start": "back"},
    ),
    # a speed as a clause of its own (the bare speed rule)
    (
        "The camera pushes in to a close-up, slowly.",
        {"movement": "push_in", "scale_end": "close_up", "velocity": "slow"},
    ),
    (
        "The camera pans to the left. Fast.",
        {"movement": "pan", "direction": "left", "velocity": "fast"},
    ),
    (
        "The camera pulls out to a long shot, nice and slow.",
        {"movement": "pull_out", "scale_end": "long", "velocity": "slow"},
    ),
)
#: the rules of text.clauses a row can be cut without: name -> module attribute
RULES = {
    "the pan rule": ("_PAN_FROM_TO",),
    "the movement rule": ("_MOVEMENT_HEAD",),
    "the end rule": ("_MOVEMENT_TO",),
    # before the velocity rule, whose switch turns the bare speed rule off too: a prompt both
    # change the same way runs once, as "without the bare speed rule"
    "the bare speed rule": ("_BARE_VELOCITY_REST",),
    "the velocity rule": ("_VELOCITY_WORD",),
    "the start rule": ("_BARE_SCALE", "_BARE_ANGLE", "_BARE_VIEW"),
    "the direction rule": ("_TURNING_MOVE",),
}


def clauses_without(pipe, prompt: str, rule: str) -> list[str]:
    """The prompt's condition clauses as the front end cuts them with ``rule`` (a key of
    :data:`RULES`) switched off."""
    import cinecam.text.clauses as C

    saved = {attr: getattr(C, attr) for attr in RULES[rule]}
    for attr in saved:
        setattr(C, attr, re.compile(r"(?!)"))  # matches nothing
    try:
        return pipe.prompt_clauses(prompt)
    finally:
        for attr, value in saved.items():
            setattr(C, attr, value)


def score(
    pipe, clf, clauses, labels: dict, k: int, steps: int, seed: int, sampling: dict | None = None
) -> dict:
    """Per named property: the share of ``k`` samples that match (percent). ``sampling``: the
    guidance keywords of :meth:`~cinecam.pipeline.CameraPipeline.sample_local` (default: the
    model's)."""
    from cinecam.data.synthetic.properties import movement_class
    from cinecam.eval.attributes import attribute_accuracy, turn_direction
    from cinecam.eval.classifier import predict

    tokens = pipe.embedder.tokens([clauses] * k)
    cond = pipe.conditioning([clauses] * k, text_tokens=tokens)
    gen = torch.Generator().manual_seed(seed)
    sampling = dict(sampling or {"guidance": pipe.default_guidance})
    w = sampling.pop("guidance")
    local = pipe.sample_local(cond, steps, "dpmpp", w, generator=gen, **sampling).local
    local = local.astype(np.float64)
    acc = attribute_accuracy(local, [labels] * k)
    out = {p: 100.0 * a["accuracy"] for p, a in acc.items() if a["count"]}
    movement = labels["movement"]
    taken = predict(clf, local)
    out["movement"] = 100.0 * float(np.mean(taken == movement_class(movement)))
    # what the classifier took each sample for (a misread pan: static, orbit, ...)
    out["movements"] = {
        clf.classes[c]: int(np.sum(taken == c)) for c in sorted(set(taken.tolist()))
    }
    if "scale_start" in labels or "scale_end" in labels:  # where a miss lands
        d = np.linalg.norm(local[..., :3], axis=-1)
        out["distance_first_last_median"] = [float(np.median(d[:, 0])), float(np.median(d[:, -1]))]
    if "direction" in labels:
        got = turn_direction(local, [movement] * k)
        out["directions"] = {str(v): int(np.sum(got == v)) for v in sorted(set(got), key=str)}
    return out


def main(argv: list[str] | None = None) -> int:
    from cinecam.errors import InputError
    from cinecam.eval.classifier import load_classifier
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-60", "cinecam-300"])
    ap.add_argument("--k", type=int, default=32)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument(
        "--setting",
        default="default",
        help="default (each model's guidance) or W@LO,HI[+FRAC,W0], e.g. 1@0,1: no guidance",
    )
    ap.add_argument(
        "--match",
        nargs="+",
        metavar="TEXT",
        help="only the prompts that contain one of the TEXTs (each keeps its seed)",
    )
    ap.add_argument("--out", default="benchmarks/results/prompt_cuts.json")
    args = ap.parse_args(argv)
    # (seed, prompt, labels): a prompt keeps its seed, its index in PROMPTS, under --match too
    chosen = [
        (j, prompt, labels)
        for j, (prompt, labels) in enumerate(PROMPTS)
        if not args.match or any(text in prompt for text in args.match)
    ]
    if not chosen:
        raise InputError(f"--match {' / '.join(args.match)}: no prompt of the benchmark holds it")
    torch.set_num_threads(args.threads)
    clf = load_classifier()
    result = header("prompt cuts", argv if argv is not None else sys.argv[1:])
    result.update({"k": args.k, "steps": args.steps, "setting": args.setting, "models": {}})
    for name in args.models:
        pipe = CameraPipeline.from_pretrained(name, cache=EmbeddingCache())
        sampling = parse_setting(args.setting, pipe)
        rows = []
        for j, prompt, labels in chosen:
            clauses = pipe.prompt_clauses(prompt)
            variants = [("", clauses)]
            for rule in RULES:
                other = clauses_without(pipe, prompt, rule)
                if all(other != cut for _, cut in variants):
                    variants.append((f" (without {rule})", other))
            for tag, cut in variants:
                r = score(pipe, clf, cut, labels, args.k, args.steps, seed=j, sampling=sampling)
                rows.append({"prompt": prompt + tag, "clauses": cut, "labels": labels, **r})
                named = ", ".join(f"{p} {v:.0f}%" for p, v in r.items() if isinstance(v, float))
                print(f"{name:12s} {(prompt + tag)[:70]:70s} {named}")
        plain = [r for r in rows if "(without" not in r["prompt"]]
        dirs = [r["direction"] for r in plain if "direction" in r]
        result["models"][name] = {
            "rows": rows,
            "direction_mean": float(np.mean(dirs)) if dirs else None,  # --match: maybe none
            "movement_mean": float(np.mean([r["movement"] for r in plain])),
        }
        turns = f"direction {np.mean(dirs):.1f}% (mean of {len(dirs)} prompts), " if dirs else ""
        print(f"{name}: {turns}movement {result['models'][name]['movement_mean']:.1f}%")
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
