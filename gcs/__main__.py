"""``python -m gcs``: the ``deckhand`` command."""

import sys

from gcs.cli import main

sys.exit(main())
