"""Fixtures for the station tests; shares tests/bridge/links/link_helpers.py."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "links"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
