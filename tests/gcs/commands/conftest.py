"""Command fixtures: the helpers module beside this file."""

from __future__ import annotations

import sys
from pathlib import Path

# import-mode=importlib puts no test folder on the path; cli_helpers is a plain module.
sys.path.insert(0, str(Path(__file__).parent))
