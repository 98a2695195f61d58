"""Daemon fixtures: the helpers module beside this file and the storage test data."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).parent
# import-mode=importlib puts no test folder on the path; these two hold plain helper modules.
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "storage"))
