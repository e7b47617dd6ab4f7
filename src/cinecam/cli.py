"""The ``cinecam`` command: parses argv and calls the library.

Each subcommand lives in ``cinecam/commands/<name>.py`` and exposes ``register(subparsers)``,
which adds its parser and sets ``func`` to a callable taking the parsed ``argparse.Namespace``.
Bad input (:class:`cinecam.errors.InputError`) prints one line and exits 2; other errors exit 1
(``--debug`` shows the traceback).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

# Command modules, in the order ``cinecam --help`` lists them.
COMMAND_MODULES = [
    "cinecam.commands.convert",
    "cinecam.commands.data",
    "cinecam.commands.train",
    "cinecam.commands.generate",
    "cinecam.commands.evaluate",
    "cinecam.commands.blend",
    "cinecam.commands.sequence",
    "cinecam.commands.plot",
    "cinecam.commands.preview",
    "cinecam.commands.view",
    "cinecam.commands.studio",
]


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line (exit 2), like every other bad input."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="cinecam", description="Film language to camera motion (camera diffusion model)."
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    from cinecam import __version__

    parser.add_argument("--version", action="version", version=f"cinecam {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    parser.commands = sub.choices  # name -> its parser, for errors named after the command
    return parser


def main(argv: list[str] | None = None) -> int:
    from cinecam.errors import InputError

    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # named after the command, as its other errors are ("cinecam generate: error: ...")
        target = parser.commands.get(getattr(args, "command", None), parser)
        hint = ""
        if any(e.startswith("-") and not e.startswith("--") for e in extra):
            hint = "; text that starts with '-' goes after --, as in: -- \"-text\""
        target.error(f"unrecognized arguments: {' '.join(extra)}{hint}")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        with warnings.catch_warnings():  # a warning is one line on stderr, like an error
            warnings.showwarning = lambda message, *_a, **_k: print(
                f"cinecam {args.command}: warning: {message}", file=sys.stderr
            )
            result = args.func(args)
        return int(result or 0)
    except InputError as exc:
        print(f"cinecam {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cinecam {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # internal error
        if args.debug:
            raise
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(
            f"cinecam {args.command}: internal error: {type(exc).__name__}: {msg} "
            "(run with --debug for the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
