"""The ``deckhand`` command line: sub-commands, one-line errors, exit status 2 on misuse."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import signal
import sys
from collections.abc import Sequence
from typing import NoReturn

#: Sub-commands in the order ``--help`` lists them: (name, module under gcs.commands).
COMMANDS: list[tuple[str, str]] = [
    ("demo", "demo"),
    ("console", "console"),
    ("bridge", "bridge"),
    ("log", "log"),
    ("sessions", "sessions"),
    ("replay", "replay"),
    ("survey", "survey"),
    ("export", "export"),
    ("import", "import_"),
    ("decode", "decode"),
    ("sim", "sim"),
    ("db", "db"),
    ("config", "config"),
]


class UsageError(Exception):
    """A command line that cannot be run; exits with status 2."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line naming what is wrong."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _available() -> list[tuple[str, str]]:
    return [
        (name, mod)
        for name, mod in COMMANDS
        if importlib.util.find_spec(f"gcs.commands.{mod}") is not None
    ]


def build_parser() -> Parser:
    """The whole command tree."""
    from gcs import __version__

    parser = Parser(
        prog="deckhand",
        description="Ground station and telemetry bridge for helicopters working with moving "
        "platforms.",
    )
    parser.add_argument("--version", action="version", version=f"deckhand {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name, mod in _available():
        module = importlib.import_module(f"gcs.commands.{mod}")
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run, _prog=p.prog)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``deckhand`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        status = int(args._run(args) or 0)
        sys.stdout.flush()  # here, so that a reader gone away is caught below, not at exit
    except UsageError as exc:
        print(f"{args._prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        closed_pipe()
    return status


def closed_pipe() -> NoReturn:
    """End as ``cat`` does when its reader goes away (``deckhand sessions | head -1``).

    Python ignores SIGPIPE, so a write to a closed pipe raises BrokenPipeError; the convention
    is to die of SIGPIPE, quietly (the shell reports 141). Standard output goes to /dev/null
    first so that nothing tries to flush into the closed pipe again. SIGPIPE is set back to its
    default only here, at the end: for the whole run it would kill the bridge on a write to a
    closed TCP link instead of raising.
    """
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    sys.stderr.flush()
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    os.kill(os.getpid(), signal.SIGPIPE)
    raise SystemExit(128 + signal.SIGPIPE)  # not reached where SIGPIPE exists


if __name__ == "__main__":
    # Run as ``python -m gcs.cli``: use the module's canonical copy, so that commands'
    # ``gcs.cli.UsageError`` is the class caught here.
    from gcs.cli import main as _main

    sys.exit(_main())
