"""Benchmark: does conditioning on the prompt reader's clauses beat the route before it, with a model?

    python -m benchmarks.reader_model [--samples 16] [--model cinecam-60] [--seed 0]
                                      [--limit N] [--batch 512] [--prompts FILE] [--out FILE]

For each prompt of benchmarks/prompts/heldout.yaml whose named properties the paper grammar can
express (:func:`paper_labels`), ``--samples`` K samples of the model (the model card's sampling)
by two routes, scored with :func:`cinecam.eval.prompts.score_prompt` (movement by the shipped
classifier, each property by the geometric checks of :mod:`cinecam.eval.attributes`):

* route A, ``raw_prompt``: the prompt string as typed, split on its punctuation, the route before
  the reader (``prompt_clauses(text, mode)`` without a grammar: ``split_clauses`` +
  ``condition_clauses``);
* route B, ``reader``: ``read_prompt(text).model_clauses(pipe.config.text_clauses)``, handed to
  the pipeline as a list of ready clauses: what ``pipe(text)`` conditions on today.

Both routes draw the same noise (one ``torch.Generator().manual_seed(seed)`` per route, the
same batch layout), so the comparison is paired. Reported per route: the movement % and the
every-named-property % (a sample meets the movement and every property its prompt names), each
property's accuracy, all with 95% bootstrap intervals over prompts (2000 resamples), and the
paired difference B - A. The "out_of_scope" part's in-scope properties are scored the same way
(a prompt there that names no move is scored on its properties only). Prints the figures and
writes benchmarks/results/reader_model.json with every prompt's clauses and scores.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE.parent) not in sys.path:  # run as a script from the repository root
    sys.path.insert(0, str(HERE.parent))

from benchmarks.common import header, load_pipeline, write_result  # noqa: E402

ROUTES = ("raw_prompt", "reader")
#: the reader's single moves the paper's classes hold -> (paper movement, pan direction)
PAPER_MOVE = {
    "static": ("static", None),
    "push_in": ("push_in", None),
    "pull_out": ("pull_out", None),
    "pan": ("pan", None),
    "pan_left": ("pan", "left"),
    "pan_right": ("pan", "right"),
    "pedestal_up": ("boom_up", None),
    "pedestal_down": ("boom_down", None),
    "orbit": ("orbit", None),
}
#: benchmark property -> (paper label key, the values the paper's checks know)
PAPER_PROPERTIES = {
    "direction": ("direction", ("clockwise", "counter_clockwise")),
    "scale_start": ("scale_start", None),
    "scale_end": ("scale_end", None),
    "angle": ("angle", None),
    "view": ("view_start", None),
    "screen_x": ("screen_x", None),
    "screen_y": ("screen_y", None),
    "speed": ("velocity", None),
}
#: properties the paper labels lack (dropped from the scoring)
DROPPED = ("amount", "seconds", "focal_mm", "lens", "roll", "handheld")


def _paper_values() -> dict[str, tuple[str, ...]]:
    from cinecam.data.synthetic import properties as P

    return {
        "scale_start": tuple(P.SCALES), "scale_end": tuple(P.SCALES), "angle": tuple(P.ANGLES),
        "view_start": tuple(P.VIEWS), "screen_x": tuple(P.SCREEN_X),
        "screen_y": tuple(P.SCREEN_Y), "velocity": tuple(P.VELOCITIES),
    }  # fmt: skip


def paper_labels(entry: dict, require_movement: bool = True) -> tuple[dict, list[str]] | None:
    """The paper labels (keys of :func:`score_prompt`) of one benchmark entry, and the named
    properties left out (not in the paper's labels or values); None when the entry's movement
    is not one of the paper's six moves (a compound move, a truck, a zoom...), or, with
    ``require_movement``, when it names none. A pan's side becomes its ``direction``; a view is
    the start view; a speed is the velocity."""
    values = _paper_values()
    labels: dict = {}
    dropped: list[str] = []
    move = entry.get("movement")
    if move is None:
        if require_movement:
            return None
    elif not isinstance(move, str) or move not in PAPER_MOVE:
        return None
    else:
        labels["movement"], side = PAPER_MOVE[move]
        if side:
            labels["direction"] = side
    for prop, want in entry.items():
        if prop in ("text", "movement", "report"):
            continue
        if prop not in PAPER_PROPERTIES:
            dropped.append(prop)
            continue
        key, allowed = PAPER_PROPERTIES[prop]
        allowed = allowed or values[key]
        if want not in allowed or (key == "velocity" and labels.get("movement") == "static"):
            dropped.append(prop)
            continue
        labels[key] = want
    return labels, dropped


def bootstrap_ci(per_prompt: np.ndarray, resamples: int = 2000, seed: int = 0) -> list[float]:
    """95% percentile interval of the mean of ``per_prompt`` (P,) values, prompts resampled."""
    x = np.asarray(per_prompt, dtype=np.float64)
    if len(x) == 0:
        return [float("nan"), float("nan")]
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), size=(resamples, len(x)))].mean(axis=1)
    return [round(float(v), 1) for v in np.percentile(means, [2.5, 97.5])]


def _figure(values) -> dict:
    values = np.asarray(values, dtype=np.float64)
    return {
        "pct": round(float(values.mean()), 1) if len(values) else None,
        "ci95": bootstrap_ci(values),
        "prompts": int(len(values)),
    }


def route_clauses(pipe, text: str) -> dict[str, list[str]]:
    """The clauses the model embeds for ``text`` by each route (the pipeline's own cutting)."""
    from cinecam.pipeline.inputs import prompt_clauses
    from cinecam.text.reader import read_prompt

    mode = pipe.config.text_clauses
    reader = read_prompt(text).model_clauses(mode)
    return {"raw_prompt": prompt_clauses(text, mode), "reader": pipe.prompt_clauses(list(reader))}


def generate(pipe, clause_lists: list[list[str]], k: int, seed: int, batch: int) -> np.ndarray:
    """(P, K, F, 5) local samples: ``k`` for each clause list, the model card's sampling, the
    noise of one ``torch.Generator().manual_seed(seed)`` drawn in order, ``batch`` samples (a
    multiple of ``k``) a sampling call."""
    import torch

    tokens = [pipe.embedder.tokens([c]) for c in clause_lists]  # one embedding a prompt
    g = torch.Generator().manual_seed(seed)
    per = max(1, batch // k)
    out = []
    for s in range(0, len(tokens), per):
        part = tokens[s : s + per]
        slots = max(t.shape[1] for t, _ in part)
        text = torch.cat([_pad(t, slots).repeat(k, 1, 1) for t, _ in part])
        mask = torch.cat([_pad(m, slots).repeat(k, 1) for _, m in part])
        cond = pipe.conditioning([None] * len(text), text_tokens=(text, mask))
        out.append(pipe.sample_local(cond, None, g).local)
    local = np.concatenate(out, axis=0)
    return local.reshape(len(clause_lists), k, *local.shape[1:])


def _pad(x, slots: int):
    """Pad a (1, S, ...) token tensor along S to ``slots`` with zeros (a False mask)."""
    import torch

    if x.shape[1] == slots:
        return x
    pad = torch.zeros((x.shape[0], slots - x.shape[1], *x.shape[2:]), dtype=x.dtype)
    return torch.cat([x, pad], dim=1)


def summarise(rows: list[dict]) -> dict:
    """Per route: movement %, every-named-property %, per-property accuracy, with intervals;
    and the paired difference reader - raw_prompt."""
    out: dict = {}
    with_move = [r for r in rows if "movement" in r["labels"]]
    for route in ROUTES:
        res = {
            "movement_pct": _figure([r[route]["metrics"]["movement_pct"] for r in with_move]),
            "every_named_pct": _figure([r[route]["metrics"]["named_pct"] for r in with_move]),
            "properties": {},
        }
        props = sorted({p for r in rows for p in r[route]["attributes"]})
        for prop in props:
            vals = [100 * r[route]["attributes"][prop]["accuracy"] for r in rows
                    if prop in r[route]["attributes"]]  # fmt: skip
            res["properties"][prop] = _figure(vals)
        out[route] = res
    diff = {}
    for metric in ("movement_pct", "named_pct"):
        d = [r["reader"]["metrics"][metric] - r["raw_prompt"]["metrics"][metric] for r in with_move]
        diff["every_named_pct" if metric == "named_pct" else metric] = _figure(d)
    out["reader_minus_raw"] = diff
    out["prompts"] = len(rows)
    out["prompts_with_movement"] = len(with_move)
    return out


def run(pipe, classifier, entries: list[dict], k: int, seed: int, batch: int) -> list[dict]:
    """Score every (entry, labels) of ``entries`` by both routes: one row a prompt."""
    from cinecam.eval.prompts import score_prompt

    clauses = [route_clauses(pipe, e["text"]) for e in entries]
    rows = [
        {"text": e["text"], "labels": e["labels"], "dropped": e["dropped"], "clauses": c}
        for e, c in zip(entries, clauses)
    ]
    for route in ROUTES:
        local = generate(pipe, [c[route] for c in clauses], k, seed, batch)
        for row, x in zip(rows, local):
            labels = row["labels"]
            if "movement" in labels:
                row[route] = score_prompt(x, labels, classifier)
            else:  # no move named: its properties only (the movement is not scored)
                scored = score_prompt(x, {**labels, "movement": "static"}, classifier)
                row[route] = {"metrics": {}, "attributes": scored["attributes"]}
    return rows


def select(bench: dict, part: str, limit: int | None = None) -> list[dict]:
    """The entries of ``part`` the paper grammar can score, with their labels."""
    out = []
    for e in bench[part]:
        got = paper_labels(e, require_movement=part == "prompts")
        if got is None or (len(got[0]) == 0):
            continue
        out.append({"text": e["text"], "labels": got[0], "dropped": got[1]})
    return out[:limit] if limit else out


def _print(name: str, summary: dict) -> None:
    print(
        f"== {name}: {summary['prompts']} prompts ({summary['prompts_with_movement']} name a move)"
    )
    for route in ROUTES:
        s = summary[route]
        m, e = s["movement_pct"], s["every_named_pct"]
        print(
            f"  {route:10s} movement {m['pct']}% {m['ci95']}  every named {e['pct']}% {e['ci95']}"
        )
        for prop, f in s["properties"].items():
            print(f"  {'':10s}   {prop:12s} {f['pct']:5.1f}% {f['ci95']}  ({f['prompts']} prompts)")
    d = summary["reader_minus_raw"]
    print(
        f"  reader - raw: movement {d['movement_pct']['pct']:+} {d['movement_pct']['ci95']}, "
        f"every named {d['every_named_pct']['pct']:+} {d['every_named_pct']['ci95']}"
    )


def main(argv: list[str] | None = None) -> int:
    import torch
    import yaml

    from cinecam.errors import InputError
    from cinecam.eval.classifier import load_classifier

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=16, help="samples a prompt and route")
    parser.add_argument("--model", default="cinecam-60")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--batch", type=int, default=512, help="samples a sampling call")
    parser.add_argument("--limit", type=int, default=None, help="first N prompts a part")
    parser.add_argument("--prompts", default=str(HERE / "prompts" / "heldout.yaml"))
    parser.add_argument("--out", default=str(HERE / "results" / "reader_model.json"))
    args = parser.parse_args(argv)
    try:
        if args.samples < 1 or args.batch < 1 or (args.limit is not None and args.limit < 1):
            raise InputError("--samples, --batch and --limit must be at least 1")
        bench = yaml.safe_load(Path(args.prompts).read_text())
        pipe, note = load_pipeline(args.model)
        classifier = load_classifier()
    except (InputError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    result = header("reader_model", argv, script="-m benchmarks.reader_model")
    result.update(model=args.model, model_path=note, samples=args.samples, seed=args.seed,
                  sampling=pipe.sampling.to_dict(), text_clauses=pipe.config.text_clauses,
                  torch_threads=torch.get_num_threads())  # fmt: skip
    t0 = time.perf_counter()
    for part in ("prompts", "out_of_scope"):
        entries = select(bench, part, args.limit)
        rows = run(pipe, classifier, entries, args.samples, args.seed, args.batch)
        result[part] = {"summary": summarise(rows), "rows": rows}
        _print(part, result[part]["summary"])
    result["seconds"] = round(time.perf_counter() - t0, 1)
    path = write_result(args.out, result)
    print(f"{result['seconds']} s; wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
