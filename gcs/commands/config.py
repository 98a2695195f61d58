"""``deckhand config show``: the effective configuration (file, then options) as TOML."""

from __future__ import annotations

import argparse
import contextlib
import sys

from bridge.config import ConfigError, add_config_arguments, config_from_args, to_toml
from bridge.config_mission import add_mission_options
from gcs.cli import UsageError

HELP = "show the effective configuration (a --config file with options over it) as TOML"


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="config_action", metavar="ACTION", parser_class=type(p))
    show = sub.add_parser("show", help="print the effective configuration as TOML")
    add_config_arguments(show)
    add_mission_options(show)


def run(args: argparse.Namespace) -> int:
    if getattr(args, "config_action", None) != "show":
        raise UsageError("choose an action: show")
    try:
        config = config_from_args(args)
    except ConfigError as exc:
        raise UsageError(str(exc)) from None
    with contextlib.suppress(BrokenPipeError):
        sys.stdout.write(to_toml(config))
    return 0
