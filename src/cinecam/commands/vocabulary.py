"""``cinecam vocabulary``: every term the prompt reader understands, with an example prompt each.

Grouped as moves, amounts and turning directions, framings, angles, views, screen, lens, roll,
speed, duration, style, negation, and the film terms it understands but cannot do yet.
``--markdown`` prints docs/VOCABULARY.md (the same list).
"""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "vocabulary",
        help="list every film term the prompt reader understands, with an example each",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument(
        "--markdown", action="store_true", help="print the list as Markdown (docs/VOCABULARY.md)"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from cinecam.text.lexicon import vocabulary, vocabulary_markdown

    if args.markdown:
        print(vocabulary_markdown(), end="")
        return 0
    for group, entries in vocabulary().items():
        print(f"{group}:")
        width = max(len(term) for term, _ in entries)
        for term, example in entries:
            print(f'  {term:<{width}}  e.g. "{example}"')
    return 0
