"""What an operator runs: the ``deckhand`` command, console, daemon, storage, replay, export."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("deckhand")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+src"
