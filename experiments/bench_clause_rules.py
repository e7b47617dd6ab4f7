"""Do the front end's user-prompt rules leave the training captions alone?

    python benchmarks/bench_clause_rules.py --data data/paper60 data/eval60

The velocity rule (:func:`cinecam.text.clauses.split_velocity`) and the start rule
(:func:`cinecam.text.clauses.start_framing`) rewrite what users type into the captions' phrasing.
A ``"transitions"`` model applies the same cut to its training sentences
(:func:`cinecam.text.clauses.condition_clauses`), so a rule that touched a caption would change
what the shipped models were trained on and what the evaluator prompts them with. Per dataset
this counts the distinct caption sentences the velocity rule cuts and the sequences whose
clauses the start rule rewrites (both should be 0), and lists up to 5 of each.

A change to the front end's rules is checked with two runs: ``--snapshot FILE`` before it writes
the condition clauses of every caption sequence of ``--data`` and of every prompt the repository
holds (the string literals of ``benchmarks/`` and ``tests/``, the quoted text of the README,
``docs/`` and ``examples/``: :func:`repository_prompts`); ``--against FILE`` after it counts and
lists the entries now cut differently. No caption may change (the shipped models were trained on
those clauses); a changed repository prompt means its benchmark figures must be rerun.

Writes ``benchmarks/results/clause_rules.json``. No figure is asserted.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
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


ROOT = Path(__file__).resolve().parent.parent


def repository_prompts(root: Path = ROOT) -> list[str]:
    """Sorted distinct texts of 7 to 399 characters that the repository may prompt with: the
    string literals of ``benchmarks/*.py`` and ``tests/**/*.py``, and the double-quoted text of
    ``README.md``, ``docs/*.md`` and ``examples/*``. Most are not prompts; all are cut alike."""
    texts: set[str] = set()
    for path in sorted([*root.glob("benchmarks/*.py"), *root.glob("tests/**/*.py")]):
        try:
            tree = ast.parse(path.read_text(encoding="utf-8"))
        except (SyntaxError, UnicodeDecodeError):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                if 6 < len(node.value) < 400:
                    texts.add(node.value)
    for path in sorted([root / "README.md", *root.glob("docs/*.md"), *root.glob("examples/*")]):
        if path.is_file():
            texts.update(re.findall(r'"([^"\n]{7,399})"', path.read_text(encoding="utf-8")))
    return sorted(texts)


def clause_snapshot(datasets: dict[str, list[list[str]]], prompts: list[str]) -> dict:
    """{"captions": {dataset: [clauses per sequence]}, "prompts": {prompt: clauses}}: what a
    ``"transitions"`` model embeds for each (a prompt the front end refuses maps to None)."""
    from cinecam.errors import InputError
    from cinecam.text.clauses import condition_clauses, split_clauses

    captions = {
        name: [condition_clauses(s, "transitions") for s in sents]
        for name, sents in datasets.items()
    }
    cut = {}
    for p in prompts:
        try:
            cut[p] = condition_clauses(split_clauses(p), "transitions")
        except InputError:
            cut[p] = None
    return {"captions": captions, "prompts": cut}


def snapshot_changes(before: dict, after: dict) -> dict:
    """Entries of ``after`` cut differently from ``before`` (:func:`clause_snapshot`): per
    dataset the changed caption sequences, then the changed prompts among those in both; up to
    20 examples of each as [entry, before, after]."""
    out = {"captions": {}, "prompts": {}}
    for name, now in after["captions"].items():
        then = before["captions"].get(name)
        if then is None or len(then) != len(now):
            out["captions"][name] = {"changed": None, "note": "not in the snapshot"}
            continue
        changed = [i for i, (a, b) in enumerate(zip(then, now)) if a != b]
        out["captions"][name] = {
            "sequences": len(now),
            "changed": len(changed),
            "examples": [[i, then[i], now[i]] for i in changed[:20]],
        }
    common = sorted(set(before["prompts"]) & set(after["prompts"]))
    changed = [p for p in common if before["prompts"][p] != after["prompts"][p]]
    out["prompts"] = {
        "compared": len(common),
        "changed": len(changed),
        "examples": [[p, before["prompts"][p], after["prompts"][p]] for p in changed[:20]],
    }
    return out


def read_snapshot(path: str) -> dict:
    """A ``--snapshot`` file as written; else InputError (missing, unreadable, another file)."""
    from cinecam.errors import InputError

    try:
        snap = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: snapshot not found (write one with --snapshot)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: cannot read the snapshot ({exc})") from None
    if not isinstance(snap, dict) or not {"captions", "prompts"} <= set(snap):
        raise InputError(f"{path}: not a --snapshot file (no 'captions' and 'prompts')")
    return snap


def main(argv: list[str] | None = None) -> int:
    from cinecam.atomic import atomic_write_text
    from cinecam.data.dataset import load_dataset

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", nargs="+", default=["data/paper60", "data/eval60"])
    ap.add_argument("--out", default="benchmarks/results/clause_rules.json")
    ap.add_argument("--snapshot", metavar="FILE", help="write every caption's and prompt's clauses")
    ap.add_argument("--against", metavar="FILE", help="count what is cut unlike a --snapshot FILE")
    args = ap.parse_args(argv)
    before = read_snapshot(args.against) if args.against else None  # before the long work
    result = header("clause rules on the captions", argv if argv is not None else sys.argv[1:])
    result["datasets"] = {}
    sentences = {path: load_dataset(path).sentences for path in args.data}
    for path in args.data:
        r = rule_counts(sentences[path])
        result["datasets"][path] = r
        print(
            f"{path}: {r['sequences']} sequences, {r['distinct_sentences']} distinct sentences; "
            f"velocity rule cuts {r['velocity_rule_cuts']}, start rule rewrites "
            f"{r['start_rule_rewrites']} sequences"
        )
    if args.snapshot or args.against:
        snap = clause_snapshot(sentences, repository_prompts())
        if args.against:
            result["against"] = snapshot_changes(before, snap)
            for name, c in result["against"]["captions"].items():
                print(
                    f"against {args.against}: {name}: {c['changed']} caption sequences cut differently"
                )
            c = result["against"]["prompts"]
            print(
                f"against {args.against}: {c['changed']} of {c['compared']} prompts cut differently"
            )
            for p, a, b in c["examples"]:
                print(f"  {p!r}: {a} -> {b}")
        if args.snapshot:
            atomic_write_text(args.snapshot, json.dumps(snap))
            print(f"wrote the snapshot {args.snapshot}")
    write_result(args.out, result)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    from benchmarks.common import run_cli

    raise SystemExit(run_cli(main))
