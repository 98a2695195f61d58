"""``deckhand config show``: the effective configuration (file, then options) as TOML;
``deckhand config reference``: every key, its default, unit and option, as Markdown (the
generated docs/configuration.md, ``gcs.config_reference``)."""

from __future__ import annotations

import argparse
import contextlib
import sys

from bridge.config import Config, ConfigError, add_config_arguments, config_from_args, to_toml
from bridge.config_mission import add_mission_options
from gcs.cli import UsageError

HELP = "the effective configuration (a --config file with options over it) as TOML; its reference"


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="config_action", metavar="ACTION", parser_class=type(p))
    show = sub.add_parser("show", help="print the effective configuration as TOML")
    add_config_arguments(show)
    add_mission_options(show)
    sub.add_parser(
        "reference", help="print every key, its default, unit and option (docs/configuration.md)"
    )


def run(args: argparse.Namespace) -> int:
    action = getattr(args, "config_action", None)
    if action == "reference":
        from gcs.config_reference import reference

        with contextlib.suppress(BrokenPipeError):
            sys.stdout.write(reference())
        return 0
    if action != "show":
        raise UsageError("choose an action: show, reference")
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

    from bridge.config import ENV_DB, DatabaseConfig
    from gcs.commands.common import database_of

    env = os.environ.get(ENV_DB)
    if database_of(args, config) is not None or not env:
        return config
    url = env if "://" in env else f"sqlite:///{env}"
    return dataclasses.replace(config, database=DatabaseConfig(url))
