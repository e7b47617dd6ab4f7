"""The ``cinecam`` command: parses argv and calls the library.

Each subcommand lives in ``cinecam/commands/<name>.py`` and exposes ``register(subparsers)``,
which adds its parser and sets ``func`` to a callable taking the parsed ``argparse.Namespace``.
Bad input (:class:`cinecam.errors.InputError`) prints one line and exits 2; other errors exit 1
(``--debug`` shows the traceback).

Start-up: building the parser imports no torch (nor numpy), so a usage error or a bad value
that a command checks before loading its model is reported at once; each command imports the
library inside its ``run``.

Parsing rules shared by every command (:class:`_Parser`):

- a value that is a list of numbers starting with a minus sign (``-1.09,0.2,0.5,0,0``,
  ``-1e-3``) is a value, not an unknown option, so ``--start-keyframe -1.09,0.2,0.5,0,0`` works
  as ``--start-keyframe=-1.09,...`` does;
- help texts are plain text: the docstrings' reStructuredText markup (````code````,
  ``:mod:`name```) is shown without its backticks and roles (:func:`plain_text`).
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
import warnings

# Command modules, in the order ``cinecam --help`` lists them.
COMMAND_MODULES = [
    "cinecam.commands.convert",
    "cinecam.commands.data",
    "cinecam.commands.train",
    "cinecam.commands.generate",
    "cinecam.commands.vocabulary",
    "cinecam.commands.evaluate",
    "cinecam.commands.blend",
    "cinecam.commands.sequence",
    "cinecam.commands.plot",
    "cinecam.commands.preview",
    "cinecam.commands.view",
    "cinecam.commands.studio",
]


#: One number, as ``float`` reads it (no inf / nan words: those are not negative numbers).
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
#: A value argparse must not take for an option: a negative number or a list of numbers whose
#: first is negative, separated by commas and/or spaces ("-1.09,0.2,0.5,0,0").
NEGATIVE_NUMBERS = re.compile(rf"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?:[,\s]+{_NUMBER})*,?$")

_RST_ROLE = re.compile(r":[a-z]+(?::[a-z]+)?:`~?([^`]+)`")
_RST_LITERAL = re.compile(r"``(.+?)``", re.S)
_RST_TEXT = re.compile(r"`([^`]+)`")


def plain_text(text: str) -> str:
    """``text`` without reStructuredText inline markup, for a terminal: ````x```` -> ``x``,
    ``:mod:`a.b``` -> ``a.b`` (a leading ``~`` dropped), single-backtick ```x``` -> ``x``."""
    text = _RST_ROLE.sub(r"\1", text)
    text = _RST_LITERAL.sub(r"\1", text)
    return _RST_TEXT.sub(r"\1", text)


class _HelpFormatter(argparse.HelpFormatter):
    """argparse's formatter showing descriptions, epilogs and argument help as
    :func:`plain_text`."""

    def _format_text(self, text: str) -> str:
        return super()._format_text(plain_text(text))

    def _expand_help(self, action) -> str:
        return plain_text(super()._expand_help(action))


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line (exit 2), like every other bad input, whose
    help is plain text (:class:`_HelpFormatter`) and which reads a value such as
    ``-1.09,0.2,0.5,0,0`` as a value (:data:`NEGATIVE_NUMBERS`). Subcommands' parsers are of
    this class too (argparse makes them of their parent's class)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)
        # argparse's own pattern takes one negative number ("-1", "-.5") for a value; this
        # one also takes exponents and lists of numbers (no command has an option that looks
        # like a negative number, which would turn the rule off)
        self._negative_number_matcher = NEGATIVE_NUMBERS

    def format_help(self) -> str:
        """The help; an ``epilog`` that is a callable is called for its text only now (a
        command whose epilog lists what a heavy module defines keeps start-up light)."""
        if callable(self.epilog):
            self.epilog = self.epilog()
        return super().format_help()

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
