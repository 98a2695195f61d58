"""Console fixtures: the helpers of tests/integration and tests/gcs/daemon on the path."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[2] / "integration"))
sys.path.insert(0, str(Path(__file__).parent))
# The daemon tests' helpers (free ports, polling with a deadline) and the data they import.
sys.path.insert(0, str(Path(__file__).parents[1] / "daemon"))
sys.path.insert(0, str(Path(__file__).parents[1] / "storage"))
