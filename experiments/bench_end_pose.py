"""Where moves end, by velocity word: does a slow push-in still stop on the named framing?

    python benchmarks/bench_end_pose.py --models cinecam-60 --data data/eval60 --n 600

A prompt names a move's end framing ("... to a close-up"), which the data holds whatever the
speed: in the training set a push-in from a long shot to a close-up ends at a median 0.25
character heights whether it is slow, normal or fast. A network that integrates a speed
instead of aiming at the end stops nearer when the move is slow. Three measures, per velocity
word ("none": the prompt has no velocity sentence; "slow+duration": slow, and a duration
sentence in the middle of the slow range, as a full description has):

- **hand prompts**: the README's quick-start prompt, "The camera pushes in to a close-up." and
  "The camera pulls out to a long shot.", each as written and with a velocity sentence
  appended, ``--k`` samples each through ``CameraPipeline.__call__`` at the model's defaults
  (``torch.Generator().manual_seed(row)``); the share whose end lies in the named band (the
  evaluator's scale-end check), the share past it (nearer for a push-in, farther for a
  pull-out), the median end distance and the correlation of the samples' frames of motion
  with their log end distance (:func:`stop_end_correlation`: a move that aims at its end has
  none, one that goes on at a rate until it stops has one);
- **the data itself**: the held-out set's push-ins from a long shot to a close-up, per
  velocity label, their median end distance, how many frames they hold after the move and the
  same correlation;
- **short prompts of the held-out set**: its first ``--n`` moving shots with an end framing,
  each prompted with its own movement and scale sentences, then with its velocity sentence
  too, one sample each; the evaluator's scale-end accuracy per velocity label;
- **which clause** (``clauses``): the slow quick-start prompt with its angle and screen clauses
  left out in turn, and the casual form a user types, ``--k`` samples each at w = 1 (the
  conditional prediction alone) and at the model's default guidance, scored like the hand
  prompts; and the held-out push-ins from a long shot to a close-up per velocity (slow,
  normal) and angle, prompted with their own movement, scale and velocity sentences, then with
  the angle sentence, then the screen-x sentence too: the mean log ratio of the sampled end
  distance to the shot's own (:func:`clause_ends`), at the same two guidance scales, and that of
  the network's one-step x0 estimate from the shot noised to each of a few levels.

Writes benchmarks/results/end_pose.json. No figure is asserted.
"""

from __future__ import annotations

import argparse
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

QUICK = (
    "The camera pushes in from a long shot to a close-up. Low angle. "
    "The character is on the left of the frame."
)
#: (prompt, movement, named end band)
PROMPTS = (
    (QUICK, "push_in", "close_up"),
    ("The camera pushes in to a close-up.", "push_in", "close_up"),
    ("The camera pulls out to a long shot.", "pull_out", "long"),
)
#: a training caption's velocity sentence per word ("none": no sentence)
VELOCITY_SENTENCES = {
    "none": None,
    "slow": "The camera moves slowly.",
    "normal": "The motion is normal.",
    "fast": "The move is rapid.",
    # the full descriptions name a duration too; a slow one's middle (255 to 284 frames of 300)
    "slow+duration": "The camera moves slowly. Over about nine seconds.",
}


SLOW_QUICK = f"{QUICK} {VELOCITY_SENTENCES['slow']}"
#: (variant, prompt): the slow quick-start prompt as written, without each of its other clauses,
#: and in the casual words a user types
CLAUSE_PROMPTS = (
    ("as written", SLOW_QUICK),
    (
        "without the angle",
        "The camera pushes in from a long shot to a close-up. The character is on the left of "
        "the frame. The camera moves slowly.",
    ),
    (
        "without the screen position",
        "The camera pushes in from a long shot to a close-up. Low angle. The camera moves slowly.",
    ),
    (
        "without either",
        "The camera pushes in from a long shot to a close-up. The camera moves slowly.",
    ),
    (
        "in casual words",
        "slow push in from a long shot to a close-up, low angle, character on the left of the frame",
    ),
)
#: noise levels t of the one-step x0 estimate in :func:`clause_ends`
ONE_STEP_LEVELS = (999, 900, 700, 500, 300)
#: the held-out shots' own sentences, a clause at a time
CLAUSE_SETS = (
    ("movement", "scale", "velocity"),
    ("movement", "scale", "velocity", "angle"),
    ("movement", "scale", "velocity", "angle", "screen_x"),
)


def stop_end_correlation(local: np.ndarray) -> float:
    """Pearson correlation, over the sequences of (N, T, 5) local frames, between the frames of
    motion (:func:`cinecam.data.motion.motion_length`) and the log end distance: near 0 when
    a move aims at its end whenever it stops (the data), negative for a push-in whose end
    depends on how long it went on. NaN when either is constant."""
    from cinecam.data.motion import motion_length

    x = np.asarray(local, dtype=np.float64)
    length = motion_length(x).astype(np.float64)
    log_end = np.log(np.linalg.norm(x[:, -1, :3], axis=-1))
    if len(x) < 2 or np.ptp(length) == 0 or np.ptp(log_end) == 0:
        return float("nan")
    return float(np.corrcoef(length, log_end)[0, 1])


def _end_scores(local: np.ndarray, movement: str, band: str) -> dict:
    """Share in ``band`` at the end (the evaluator's check), share past it, median end, and how
    the end goes with the stop (:func:`stop_end_correlation`)."""
    from cinecam.data.synthetic.properties import SCALES
    from cinecam.eval.attributes import attribute_accuracy

    labels = [{"movement": movement, "scale_end": band, "at": {"scale_end": "end"}}] * len(local)
    acc = attribute_accuracy(local, labels)["scale_end"]["accuracy"]
    d_end = np.linalg.norm(local[:, -1, :3], axis=-1)
    lo, hi = SCALES[band]
    past = d_end < lo if movement == "push_in" else d_end >= hi
    return {
        "in_band": 100.0 * acc,
        "past": 100.0 * float(np.mean(past)),
        "end_distance_median": float(np.median(d_end)),
        "stop_end_correlation": stop_end_correlation(local),
    }


def _prompt_end_scores(pipe, text: str, movement: str, band: str, k: int, seed: int, **kw) -> dict:
    """:func:`_end_scores` of ``k`` samples of ``text`` through ``CameraPipeline.__call__``
    (``torch.Generator().manual_seed(seed)``; ``kw``: its other arguments)."""
    trajs = pipe(text, num_samples=k, generator=torch.Generator().manual_seed(seed), **kw)
    return _end_scores(np.stack([t.local for t in trajs]).astype(np.float64), movement, band)


def long_to_close_push_ins(meta, velocity: str, angle: str | None = None) -> list[int]:
    """Indices of the push-ins from a long shot to a close-up at ``velocity`` (and ``angle``,
    when given) in a dataset's ``meta``."""
    return [
        i
        for i, m in enumerate(meta)
        if m.get("movement") == "push_in"
        and (m.get("scale_start"), m.get("scale_end"), m.get("velocity"))
        == ("long", "close_up", velocity)
        and angle in (None, m.get("angle"))
    ]


def hand_prompts(pipe, k: int, steps: int | None = None) -> list[dict]:
    rows = []
    for j, (prompt, movement, band) in enumerate(PROMPTS):
        for word, sentence in VELOCITY_SENTENCES.items():
            text = prompt if sentence is None else f"{prompt} {sentence}"
            scores = _prompt_end_scores(pipe, text, movement, band, k, j, steps=steps)
            rows.append({"prompt": text, "velocity": word, **scores})
    return rows


def clause_prompts(pipe, k: int, steps: int | None = None) -> list[dict]:
    """The rows of :data:`CLAUSE_PROMPTS` at w = 1 and at the model's guidance, ``k`` samples
    each (seeded per row), scored like the hand prompts."""
    rows = []
    for j, (variant, text) in enumerate(CLAUSE_PROMPTS):
        for w in (1.0, pipe.default_guidance):
            scores = _prompt_end_scores(
                pipe, text, "push_in", "close_up", k, j, steps=steps, guidance=w
            )
            rows.append({"variant": variant, "prompt": text, "guidance": w, **scores})
    return rows


def clause_ends(
    pipe, ds, steps: int | None = None, repeats: int = 8, batch: int = 256
) -> list[dict]:
    """Per velocity (slow, normal), angle and sentence set of :data:`CLAUSE_SETS`: the held-out
    push-ins from a long shot to a close-up, prompted with those of their own sentences,
    ``repeats`` samples each at w = 1 and at the model's guidance; the mean log ratio of the
    sampled end distance to the shot's own (negative: nearer, past a close-up) and its standard
    error over the samples (a cell holds some 20 to 35 shots: one sample each would leave it
    about 0.04 wide); and the same ratio for the network's one-step x0 estimate from the shot
    noised with q at each of :data:`ONE_STEP_LEVELS`, over ``repeats`` noise draws
    (:func:`benchmarks.bench_exposure_bias.one_step`): a bias there is the denoiser's own, one
    that its training loss sees, not the chain's."""
    from benchmarks.bench_exposure_bias import log_distance, one_step

    rows = []
    for word in ("slow", "normal"):
        for angle in ("low", "eye_level", "high"):
            idx = long_to_close_push_ins(ds.meta, word, angle)
            if not idx:
                continue
            local = ds.local[idx].astype(np.float64)
            own = np.repeat(log_distance(local, -1), repeats)
            for props in CLAUSE_SETS:
                said = [stated_sentences(ds.meta[i], props) for i in idx for _ in range(repeats)]
                row = {"velocity": word, "angle": angle, "sentences": list(props)}
                row.update(count=len(idx), samples=len(said))
                steps_once = [
                    one_step(pipe, local, said[::repeats], ONE_STEP_LEVELS, seed=1000 * r)
                    for r in range(repeats)
                ]
                row["one_step_end_log_ratio"] = {
                    str(t): float(np.mean([o[str(t)]["end"] for o in steps_once]))
                    for t in ONE_STEP_LEVELS
                }
                for tag, w in (("w1", 1.0), ("default", pipe.default_guidance)):
                    got = sample_descriptions(pipe, said, batch, steps, w)
                    ratio = log_distance(got, -1) - own
                    row[f"end_log_ratio_{tag}"] = float(np.mean(ratio))
                    row[f"end_log_ratio_{tag}_se"] = float(np.std(ratio) / np.sqrt(len(ratio)))
                rows.append(row)
    return rows


def real_ends(ds) -> dict:
    """Per velocity label, over the dataset's push-ins from a long shot to a close-up: how many,
    their median end distance (character heights) and median held frames after the move."""
    from cinecam.data.motion import motion_length

    lengths = motion_length(ds.local.astype(np.float64))
    d_end = np.linalg.norm(ds.local[:, -1, :3].astype(np.float64), axis=-1)
    frames = ds.local.shape[1]
    out = {}
    for word in ("slow", "normal", "fast"):
        idx = long_to_close_push_ins(ds.meta, word)
        out[word] = {
            "count": len(idx),
            "end_distance_median": float(np.median(d_end[idx])) if idx else float("nan"),
            "held_frames_median": float(np.median(frames - lengths[idx] + 1))
            if idx
            else float("nan"),
            "stop_end_correlation": stop_end_correlation(ds.local[idx]) if idx else float("nan"),
        }
    return out


def short_prompts(pipe, ds, n: int, steps: int | None = None, seed: int = 0) -> dict:
    """Scale-end accuracy per velocity label of the first ``n`` moving shots with an end
    framing of dataset ``ds``, prompted with their movement and scale sentences, without and
    with velocity."""
    from cinecam.eval.attributes import attribute_accuracy

    rows = [
        i
        for i, m in enumerate(ds.meta)
        if m.get("scale_end") is not None and m.get("velocity") is not None
    ][:n]
    if not rows:
        from cinecam.errors import InputError

        raise InputError("the dataset has no moving shot with an end framing")
    meta = [ds.meta[i] for i in rows]
    out = {}
    for tag, keep in (
        ("without", ("movement", "scale")),
        ("with", ("movement", "scale", "velocity")),
    ):
        clauses = []
        for m in meta:
            said = stated_sentences(m, keep)
            clauses.append([c for s in said for c in pipe.prompt_clauses(s)])
        cond = pipe.conditioning(clauses, text_tokens=pipe.embedder.tokens(clauses))
        gen = torch.Generator().manual_seed(seed)
        local = pipe.sample_local(cond, steps, "dpmpp", pipe.default_guidance, generator=gen).local
        local = local.astype(np.float64)
        labels = [
            {"scale_end": m["scale_end"], "at": m["at"], "movement": m["movement"]} for m in meta
        ]
        per = {}
        for word in ("slow", "normal", "fast"):
            idx = [r for r, m in enumerate(meta) if m["velocity"] == word]
            acc = attribute_accuracy(local[idx], [labels[r] for r in idx])["scale_end"]
            per[word] = {"accuracy": 100.0 * acc["accuracy"], "count": acc["count"]}
        all_acc = attribute_accuracy(local, labels)["scale_end"]
        out[f"{tag}_velocity"] = {"all": 100.0 * all_acc["accuracy"], **per}
    return out


def main(argv: list[str] | None = None) -> int:
    from cinecam.diffusion.guidance import check_guidance_anchor
    from cinecam.pipeline import CameraPipeline
    from cinecam.text.cache import EmbeddingCache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["cinecam-60"])
    ap.add_argument("--data", default="data/eval60", help="held-out set for the short prompts")
    ap.add_argument("--n", type=int, default=600, help="short prompts (0: skip them)")
    ap.add_argument("--k", type=int, default=32, help="samples per hand prompt")
    ap.add_argument("--steps", type=int, default=None, help="sampling steps (the default: 20)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument(
        "--guidance-anchor",
        default=None,
        help="what the guidance extrapolates from: none, movement or end (the default: each model's)",
    )
    ap.add_argument("--out", default="benchmarks/results/end_pose.json")
    args = ap.parse_args(argv)
    if args.k < 1 or args.n < 0:
        from cinecam.errors import InputError

        raise InputError(f"--k must be >= 1 and --n >= 0, got --k {args.k} --n {args.n}")
    torch.set_num_threads(args.threads)
    from cinecam.data.dataset import load_dataset

    ds = load_dataset(args.data) if args.n else None  # a bad folder fails before any sampling
    result = header("end pose", argv if argv is not None else sys.argv[1:])
    result.update({"k": args.k, "n": args.n, "data": args.data, "models": {}})
    if ds is not None:  # what the data itself does: the end does not depend on the speed
        result["real_long_to_close_push_ins"] = real_ends(ds)
        for word, r in result["real_long_to_close_push_ins"].items():
            print(
                f"real data, {word:6s} push-ins long -> close-up: {r['count']:4d}, end "
                f"{r['end_distance_median']:.3f}, held {r['held_frames_median']:.0f} frames, "
                f"stop-end correlation {r['stop_end_correlation']:+.2f}"
            )
    for name in args.models:
        pipe = CameraPipeline.from_pretrained(name, cache=EmbeddingCache())
        if args.guidance_anchor is not None:  # every sampling call below takes the default
            pipe.info["default_guidance_anchor"] = check_guidance_anchor(
                args.guidance_anchor, "--guidance-anchor"
            )
        rows = hand_prompts(pipe, args.k, args.steps)
        for r in rows:
            print(
                f"{name[:28]:28s} {r['prompt'][-60:]:60s} in band {r['in_band']:5.1f}%  "
                f"past {r['past']:5.1f}%  end {r['end_distance_median']:.3f}  "
                f"stop-end r {r['stop_end_correlation']:+.2f}"
            )
        entry = {
            "guidance_anchor": pipe.default_guidance_anchor,
            "hand_prompts": rows,
            "clauses": {"prompts": clause_prompts(pipe, args.k, args.steps)},
        }
        for r in entry["clauses"]["prompts"]:
            print(
                f"{name[:28]:28s} slow quick-start {r['variant']:27s} w {r['guidance']:g}: "
                f"in band {r['in_band']:5.1f}%  past {r['past']:5.1f}%  end "
                f"{r['end_distance_median']:.3f}"
            )
        if args.n:
            entry["short_prompts"] = short_prompts(pipe, ds, args.n, args.steps)
            for tag, per in entry["short_prompts"].items():
                cells = "  ".join(
                    f"{w} {per[w]['accuracy']:.1f}% ({per[w]['count']})"
                    for w in ("slow", "normal", "fast")
                )
                print(
                    f"{name[:28]:28s} short prompts {tag} velocity: all {per['all']:.1f}%  {cells}"
                )
            entry["clauses"]["held_out"] = clause_ends(pipe, ds, args.steps)
            for r in entry["clauses"]["held_out"]:
                print(
                    f"{name[:28]:28s} held-out {r['velocity']:6s} {r['angle']:9s} "
                    f"{'+'.join(r['sentences']):38s} ({r['count']:3d}) end log ratio w 1 "
                    f"{r['end_log_ratio_w1']:+.3f} ± {r['end_log_ratio_w1_se']:.3f}, default "
                    f"{r['end_log_ratio_default']:+.3f} ± {r['end_log_ratio_default_se']:.3f}; "
                    "one step "
                    + " ".join(f"{t}: {v:+.3f}" for t, v in r["one_step_end_log_ratio"].items())
                )
        result["models"][name] = entry
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
