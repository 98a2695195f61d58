"""One module per ``deckhand`` sub-command.

Each module defines ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
Modules import only argparse-level things at import time; heavy imports (Textual, SQLAlchemy,
the simulators) happen inside ``run`` so that ``deckhand --help`` is fast and the headless
commands never load Textual.
"""
