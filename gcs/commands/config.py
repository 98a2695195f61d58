"""``deckhand config show``: the effective configuration (file, then options) as TOML."""

from __future__ import annotations

import argparse
import contextlib
import sys

from bridge.config import Config, ConfigError, add_config_arguments, config_from_args, to_toml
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
    config = _with_default_database(args, config)
    with contextlib.suppress(BrokenPipeError):
        sys.stdout.write(to_toml(config))
    return 0


def _with_default_database(args: argparse.Namespace, config: Config) -> Config:
    """The database every command would use: with neither ``--db`` nor a URL in the file,
    ``$DECKHAND_DB`` when it is set (the commands' one default)."""
    import dataclasses
    import os

    from bridge.config import DatabaseConfig
    from gcs.commands.common import database_of
    from gcs.storage.db import ENV_DB

    env = os.environ.get(ENV_DB)
    if database_of(args, config) is not None or not env:
        return config
    url = env if "://" in env else f"sqlite:///{env}"
    return dataclasses.replace(config, database=DatabaseConfig(url))
