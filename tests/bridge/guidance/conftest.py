"""The guidance tests fly their platform in the mission tests' closed world (mission_world.py)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent.parent / "mission"))
