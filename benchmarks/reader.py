"""Benchmark: reading accuracy of the prompt reader on the held-out prompts (no model needed).

    python -m benchmarks.reader [--prompts benchmarks/prompts/heldout.yaml] [--no-retrieval]
                                [--out benchmarks/results/reader.json]

Scores :func:`cinecam.text.reader.read_prompt` on benchmarks/prompts/heldout.yaml: for each
property a prompt names, whether the reading gives it (with a 95% Wilson interval), and for each
"out of scope" prompt whether every term it lists is reported (in ``ignored`` or
``unsupported``). For the prompts whose move is one of the paper's six it also compares the
movement with two other routes on the same prompts and on the reader's development prompts
(tests/text/test_reader.py):

* ``clause_route``: today's front end, ``condition_clauses(split_clauses(p), "transitions")``,
  read back with the captions' own reader (``captions.read_sentence``): the move a clause states
  in the captions' language (none: the model gets a sentence it never saw);
* ``retrieval``: the nearest caption movement sentence to any clause by MiniLM cosine (the
  bundled encoder); ``--no-retrieval`` skips it.

Also times the reader (milliseconds a prompt). Prints the figures and writes them as JSON.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE.parent) not in sys.path:  # run as a script from the repository root
    sys.path.insert(0, str(HERE.parent))

from benchmarks.common import header, write_result  # noqa: E402

PROPERTIES = (
    "movement", "direction", "amount", "scale_start", "scale_end", "angle", "view", "screen_x",
    "screen_y", "speed", "seconds", "focal_mm", "lens", "roll", "handheld",
)  # fmt: skip
#: the paper's movement classes, from a canonical move name
_PAPER = {"pan_left": "pan", "pan_right": "pan", "pedestal_up": "boom_up",
          "pedestal_down": "boom_down"}  # fmt: skip
_PAPER_CLASSES = ("static", "push_in", "pull_out", "pan", "boom_up", "boom_down", "orbit")
#: words a reported term may leave out (grammar)
_GLUE = {"the", "a", "an", "of", "and", "to", "in", "on", "with", "through", "for"}


def wilson(k: int, n: int, z: float = 1.96) -> list[float]:
    """95% Wilson interval of k successes in n, in percent."""
    if n == 0:
        return [0.0, 0.0]
    p = k / n
    mid = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [round(100 * (mid - half), 1), round(100 * (mid + half), 1)]


def _moves(value) -> tuple[str, ...]:
    return tuple(value) if isinstance(value, list) else (value,)


def _move_right(want, got: tuple[str, ...]) -> bool:
    want = _moves(want)
    if len(want) != len(got):
        return False
    return all(g == w or g.startswith(w + "_") for w, g in zip(want, got))


def property_right(prop: str, want, r) -> bool:
    """Whether reading ``r`` gives property ``prop`` as the benchmark names it (``want``)."""
    if prop == "movement":
        return _move_right(want, r.movement)
    if prop == "view":
        return r.view_start == want
    if prop == "lens":
        return r.fov_deg is not None and (r.fov_deg >= 60 if want == "wide" else r.fov_deg <= 25)
    if prop == "roll":
        return bool(r.roll_deg)
    if prop in ("seconds", "focal_mm"):
        value = getattr(r, prop)
        return value is not None and abs(value - float(want)) < 1e-6
    return getattr(r, prop) == want


def reported(term: str, r) -> bool:
    """Whether every word of ``term`` (less :data:`_GLUE`) is in ``r.ignored`` / ``r.unsupported``."""
    from cinecam.text.reader import normalise

    said = set(normalise(" ".join(r.ignored + r.unsupported)))
    return all(w in said for w in normalise(term) if w not in _GLUE)


def paper_class(names: tuple[str, ...]) -> str | None:
    first = _PAPER.get(names[0], names[0])
    return first if first in _PAPER_CLASSES else None


def clause_route(prompt: str) -> str | None:
    """The paper movement the current front end's clauses state in caption language, or None."""
    from cinecam.data.synthetic.captions import read_sentence
    from cinecam.text.clauses import condition_clauses, split_clauses

    found = set()
    for clause in condition_clauses(split_clauses(prompt), "transitions"):
        found |= {v.split(":")[0] for v in read_sentence("movement", clause)}
    return found.pop() if len(found) == 1 else None


def retrieval_route():
    """A function prompt -> the paper movement of the nearest caption movement sentence
    (MiniLM cosine, best over the prompt's clauses)."""
    import numpy as np

    from cinecam.data.synthetic import templates as tp
    from cinecam.text.clauses import split_clauses
    from cinecam.text.reader_clauses import fill
    from cinecam.text.registry import get_encoder

    sentences, labels = [], []
    for move, phrases in tp.MOVEMENT_PHRASES.items():
        for t in phrases:
            sentences.append(fill(t))
            labels.append(move)
    for move, phrases in tp.DIRECTED_MOVEMENT_PHRASES.items():
        for t in phrases:
            for words in tp.DIRECTION_WORDS.values():
                sentences.append(fill(t, dir=words[0]))
                labels.append(move)
    encoder = get_encoder("minilm")
    bank = np.asarray(encoder.encode(sentences))

    def nearest(prompt: str) -> str:
        q = np.asarray(encoder.encode(split_clauses(prompt)))
        sims = q @ bank.T
        return labels[int(np.argmax(sims.max(axis=0)))]

    return nearest


def compare_routes(items: list[tuple[str, tuple[str, ...]]], retrieval) -> dict:
    """Movement accuracy of the reader, the clause route and retrieval on paper-move prompts."""
    from cinecam.text.reader import read_prompt

    items = [(p, m) for p, m in items if len(m) == 1 and paper_class(m)]
    want = [paper_class(m) for _, m in items]
    routes = {
        "reader": lambda p: paper_class(read_prompt(p).movement),
        "clause_route": clause_route,
    }
    if retrieval is not None:
        routes["retrieval"] = retrieval
    out = {"prompts": len(items)}
    for name, route in routes.items():
        got = [route(p) for p, _ in items]
        k = sum(g == w for g, w in zip(got, want))
        out[name] = {"movement_pct": round(100 * k / len(items), 1), "ci95": wilson(k, len(items))}
    return out


def _dev_module():
    sys.path.insert(0, str(HERE.parent / "tests" / "text"))
    import test_reader

    return test_reader


def issue_examples() -> list[tuple[str, dict]]:
    """The prompts quoted in issues 42 and 43 (the benchmark quotes some of them too)."""
    return _dev_module().ISSUE_EXAMPLES


def dev_prompts() -> list[tuple[str, tuple[str, ...]]]:
    """The reader's development prompts with a movement (tests/text/test_reader.py)."""
    mod = _dev_module()
    return [(p, e["movement"]) for p, e in mod.ISSUE_EXAMPLES + mod.DEV_PROMPTS if "movement" in e]


def main(argv: list[str] | None = None) -> int:
    import yaml

    from cinecam.text.reader import read_prompt

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prompts", default=str(HERE / "prompts" / "heldout.yaml"))
    parser.add_argument("--no-retrieval", action="store_true", help="skip the MiniLM route")
    parser.add_argument("--out", default=str(HERE / "results" / "reader.json"))
    args = parser.parse_args(argv)
    bench = yaml.safe_load(Path(args.prompts).read_text())
    result = header("reader", argv, script="-m benchmarks.reader")
    result["prompts_file"] = str(Path(args.prompts).resolve().relative_to(HERE.parent))

    scores = {p: [0, 0] for p in PROPERTIES}
    misses = []
    for entry in bench["prompts"] + bench["out_of_scope"]:
        r = read_prompt(entry["text"])
        for prop in PROPERTIES:
            if prop in entry:
                ok = property_right(prop, entry[prop], r)
                scores[prop][0] += ok
                scores[prop][1] += 1
                if not ok:
                    misses.append(f"{prop}: {entry['text']!r} -> {r.summary()[0]}")
    k_all = sum(k for k, _ in scores.values())
    n_all = sum(n for _, n in scores.values())
    per_prompt = [
        all(property_right(p, e[p], read_prompt(e["text"])) for p in PROPERTIES if p in e)
        for e in bench["prompts"]
    ]
    result["reading"] = {
        prop: {"right": k, "of": n, "pct": round(100 * k / n, 1), "ci95": wilson(k, n)}
        for prop, (k, n) in scores.items()
        if n
    }
    result["reading"]["all_properties"] = {
        "right": k_all, "of": n_all, "pct": round(100 * k_all / n_all, 1),
        "ci95": wilson(k_all, n_all),
    }  # fmt: skip
    result["reading"]["prompts_fully_right"] = {
        "right": sum(per_prompt), "of": len(per_prompt),
        "pct": round(100 * sum(per_prompt) / len(per_prompt), 1),
    }  # fmt: skip
    issue = {p.lower() for p, _ in issue_examples()}
    rest = [e for e in bench["prompts"] if e["text"].lower() not in issue]
    k = sum(property_right("movement", e["movement"], read_prompt(e["text"])) for e in rest)
    result["reading"]["movement_without_issue_examples"] = {
        "right": k, "of": len(rest), "pct": round(100 * k / len(rest), 1),
        "ci95": wilson(k, len(rest)),
    }  # fmt: skip
    terms = [(e["text"], t) for e in bench["out_of_scope"] for t in e.get("report", [])]
    missed_terms = [f"{t!r} in {p!r}" for p, t in terms if not reported(t, read_prompt(p))]
    result["out_of_scope"] = {
        "terms": len(terms),
        "reported": len(terms) - len(missed_terms),
        "pct": round(100 * (len(terms) - len(missed_terms)) / len(terms), 1),
        "missed": missed_terms,
    }
    result["misreadings"] = misses

    texts = [e["text"] for e in bench["prompts"] + bench["out_of_scope"]]
    times = []
    for _ in range(3):
        for t in texts:
            t0 = time.perf_counter()
            read_prompt(t)
            times.append(time.perf_counter() - t0)
    result["speed_ms_per_prompt"] = {
        "mean": round(1000 * sum(times) / len(times), 3), "max": round(1000 * max(times), 3),
    }  # fmt: skip

    retrieval = None if args.no_retrieval else retrieval_route()
    heldout_items = [(e["text"], _moves(e["movement"])) for e in bench["prompts"]]
    result["routes_heldout"] = compare_routes(heldout_items, retrieval)
    result["routes_dev"] = compare_routes(dev_prompts(), retrieval)

    path = write_result(args.out, result)
    for prop, s in result["reading"].items():
        print(f"{prop:20s} {s['right']:4d}/{s['of']:<4d} {s['pct']:5.1f}%")
    oos = result["out_of_scope"]
    print(f"out of scope terms reported: {oos['reported']}/{oos['terms']} ({oos['pct']}%)")
    for name in ("routes_heldout", "routes_dev"):
        parts = [f"{k} {v['movement_pct']}%" for k, v in result[name].items() if k != "prompts"]
        print(f"{name} ({result[name]['prompts']} paper-move prompts): " + ", ".join(parts))
    print(f"reader speed: {result['speed_ms_per_prompt']}")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
