"""Guidance scale and guidance interval against attribute accuracy, on full and short prompts.

    python benchmarks/bench_guidance_interval.py --model cinecam-60 --data data/eval60 --n 800

Classifier-free guidance extrapolates the conditional prediction away from the unconditional
one. At the first step (t = 999) the x0 estimate is the condition's mean, and extrapolating it
can set a framing past the requested one (a push-in "to a close-up" that lands on an extreme
close-up) that the later steps never pull back. A guidance interval (Kynkaanniemi et al. 2024;
:mod:`cinecam.diffusion.guidance`) applies w only at the noise levels t / T inside (lo, hi).

Two prompt sets from the first ``--n`` held-out descriptions of ``--data``:

- ``full``: each description whole, cut as the model cuts it (the evaluator's prompts);
- ``short``: what a user types: the movement clause and 2 to 4 other clauses of the same
  description, drawn at random (seeded), cut the same way. Only the properties whose clause was
  kept are scored (:func:`short_prompt`).

Each ``--settings`` entry (``W``, ``W@LO,HI``, and either with ``+FRAC,W0``: the scale's ramp
from ``W0`` at the first frame to ``W`` over the first ``FRAC`` of the frames, the sampler's
``guidance_start``; without it, no ramp; and any of them with ``~ANCHOR``: what the guidance
extrapolates from, the sampler's ``guidance_anchor``; without it, ``none``) samples both sets at ``--steps`` DPM-Solver++
steps with the same seeds (so the settings are paired); scored by the evaluator's geometric
attribute accuracy (:func:`cinecam.eval.attributes.attribute_accuracy`) and the share whose
movement the shipped classifier names right. Writes benchmarks/results/guidance_interval.json
(one entry per model, with its own command and machine; other models' entries are kept). No figure is asserted.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import header, sample_descriptions, write_result  # noqa: E402

DEFAULT_SETTINGS = ("2", "2@0,0.95", "2@0.1,0.9", "2.5@0.1,0.9", "1")
#: a description's sentence property -> the label keys its clause names (scale / view: below)
_KEYS = {
    "angle": ("angle",),
    "screen_x": ("screen_x",),
    "screen_y": ("screen_y",),
    "velocity": ("velocity",),
    "direction": ("direction",),
    "duration": (),
}


def short_prompt(sentences, meta: dict, mode: str, rng: np.random.Generator, k_range=(2, 4)):
    """A user-length prompt from one description: (clauses, labels).

    The clauses are the description's movement clause and ``k`` (uniform in ``k_range``) of its
    other condition clauses, in description order, each sentence cut on its own for ``mode``
    (:func:`cinecam.text.clauses.cut_sentence`: the clauses stay the captions' own sentences). A change sentence cut in two gives two clauses, a start
    (``scale_start`` / ``view_start``) and an end; kept whole, it names both. The labels hold
    the movement, ``at`` and the properties of the kept clauses only.
    """
    from cinecam.text.clauses import cut_sentence

    units, movement = [], []
    for sentence, prop in zip(sentences, meta["sentence_properties"]):
        parts = cut_sentence(sentence, mode)
        if prop == "movement":
            movement = parts
        elif prop in ("scale", "view"):
            start, end = f"{prop}_start", f"{prop}_end"
            if len(parts) == 2:
                units += [([parts[0]], (start,)), ([parts[1]], (end,))]
            else:
                units.append((parts, tuple(k for k in (start, end) if meta[k] is not None)))
        else:
            units.append((parts, _KEYS[prop]))
    k = int(rng.integers(k_range[0], k_range[1] + 1))
    keep = sorted(rng.permutation(len(units))[:k])
    clauses = list(movement)
    labels = {"movement": meta["movement"], "at": meta["at"]}
    for j in keep:
        clauses += units[j][0]
        for key in units[j][1]:
            labels[key] = meta[key]
    return clauses, labels


def parse_setting(
    text: str, flag: str = "--settings"
) -> tuple[float, tuple[float, float], tuple[float, float], str]:
    """ "W", "W@LO,HI", "W+FRAC,W0" or "W@LO,HI+FRAC,W0", each optionally ending "~ANCHOR"
    -> (w, interval, start, anchor); a bad part is an InputError naming ``flag``."""
    from cinecam.diffusion.guidance import (
        FULL_INTERVAL,
        NO_START,
        check_guidance_anchor,
        parse_guidance_interval,
        parse_guidance_start,
    )
    from cinecam.errors import InputError

    body, _, anchor = text.partition("~")
    head, _, start = body.partition("+")
    w, _, interval = head.partition("@")
    try:
        guidance = float(w)
    except ValueError:
        guidance = float("nan")
    if not math.isfinite(guidance):
        raise InputError(f"{flag} wants W[@LO,HI][+FRAC,W0] with a number W, got {text!r}")
    return (
        guidance,
        parse_guidance_interval(interval, flag) if interval else FULL_INTERVAL,
        parse_guidance_start(start, flag) if start else NO_START,
        check_guidance_anchor(anchor or "none", f"{flag} {text!r}: anchor"),
    )


def score(pipe, clf, prompts, labels, setting, steps: int, batch: int) -> dict:
    """Attribute accuracy (%) and movement accuracy of one setting on one prompt set."""
    from cinecam.data.synthetic.properties import movement_class
    from cinecam.eval.attributes import attribute_accuracy
    from cinecam.eval.classifier import predict

    w, interval, start, anchor = setting
    local = sample_descriptions(
        pipe,
        prompts,
        batch,
        steps,
        w,
        cut=True,
        guidance_interval=interval,
        guidance_start=start,
        guidance_anchor=anchor,
    ).astype(np.float64)
    acc = attribute_accuracy(local, labels)
    row = {p: 100.0 * a["accuracy"] for p, a in acc.items() if a["count"]}
    row["counts"] = {p: a["count"] for p, a in acc.items() if a["count"]}
    want = np.array([movement_class(lab["movement"]) for lab in labels])
    row["movement"] = 100.0 * float(np.mean(predict(clf, local) == want))
    named = [v for p, v in row.items() if p not in ("counts", "movement")]
    row["attribute_mean"] = float(np.mean(named))
    return row


def main(argv: list[str] | None = None) -> int:
    from cinecam.data.dataset import load_dataset
    from cinecam.eval.classifier import load_classifier
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache
    from cinecam.text.clauses import condition_clauses

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="cinecam-60")
    ap.add_argument("--data", default="data/eval60")
    ap.add_argument("--n", type=int, default=800)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--batch", type=int, default=200)
    ap.add_argument("--settings", nargs="+", default=list(DEFAULT_SETTINGS))
    ap.add_argument("--seed", type=int, default=0, help="seed of the short prompts' draw")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="benchmarks/results/guidance_interval.json")
    ap.add_argument(
        "--key",
        help="the entry's name in --out (default: --model); e.g. 'cinecam-300 stage 7' for the "
        "weights of an earlier stage, kept beside the shipped model's entry",
    )
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    settings = [(s, parse_setting(s)) for s in args.settings]
    pipe = CameraPipeline.from_pretrained(args.model, cache=EmbeddingCache())
    clf = load_classifier()
    ds = load_dataset(args.data)
    n = min(args.n, len(ds.meta))
    mode = pipe.config.text_clauses
    rng = np.random.default_rng(args.seed)
    sets = {
        "full": (
            [condition_clauses(ds.sentences[i], mode) for i in range(n)],
            [ds.meta[i] for i in range(n)],
        ),
        "short": tuple(
            map(
                list, zip(*(short_prompt(ds.sentences[i], ds.meta[i], mode, rng) for i in range(n)))
            )
        ),
    }
    rows = {}
    for text, setting in settings:
        rows[text] = {
            "guidance": setting[0],
            "interval": list(setting[1]),
            "start": list(setting[2]),
            "anchor": setting[3],
        }
        for name, (prompts, labels) in sets.items():
            t0 = time.perf_counter()
            r = score(pipe, clf, prompts, labels, setting, args.steps, args.batch)
            r["seconds"] = time.perf_counter() - t0
            rows[text][name] = r
            props = " ".join(f"{p} {v:.1f}" for p, v in r.items() if p not in ("counts", "seconds"))
            print(f"{args.model} w {text:18s} {name:5s} {props}", flush=True)
    out = Path(args.out)
    result = json.loads(out.read_text()) if out.exists() else {}
    models = result.get("models", {})
    top = header("guidance interval", argv if argv is not None else sys.argv[1:])
    models[args.key or args.model] = {
        **{k: top[k] for k in ("date", "command", "machine")},
        "model": args.model,
        "data": args.data,
        "n": n,
        "steps": args.steps,
        "settings": rows,
        "example_short_prompt": sets["short"][0][0],
    }
    write_result(args.out, {**top, "models": models})
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
