"""Regenerate the console screenshots of docs/console.md (SVG, Textual's export_screenshot).

    python docs/img/make_screenshots.py

The state is the snapshot tests' fixed simulator state (tests/gcs/console/frozen_state.py).
"""

from __future__ import annotations

import asyncio
import sys
from collections.abc import Iterable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "gcs" / "console"))

from frozen_state import FrozenBackend, FrozenSurvey, finished, main_views, surveyed  # noqa: E402

from gcs.console.app import make_app  # noqa: E402

OUT = Path(__file__).resolve().parent


async def shot(
    name: str, size: tuple[int, int], keys: Iterable[str], survey: FrozenSurvey, ended: bool = False
) -> None:
    backend = FrozenBackend(main_views(), survey)
    if ended:
        finished(backend)
    app = make_app(backend, refresh_hz=1.0)
    async with app.run_test(size=size) as pilot:
        await pilot.pause()
        while not backend.exhausted:
            app.tick()
        for key in keys:
            await pilot.press(key)
        for _ in range(3):
            await pilot.pause()
            app.tick()
        await pilot.pause()
        (OUT / f"{name}.svg").write_text(app.export_screenshot(title=name), encoding="utf-8")


async def main() -> None:
    await shot("console-main", (160, 48), (), surveyed())
    await shot("console-compact", (80, 24), (), surveyed())
    await shot("console-survey-marking", (120, 36), ("s",), surveyed(4))
    await shot("console-survey-review", (120, 36), ("s",), surveyed())
    await shot("console-help", (120, 36), ("question_mark",), surveyed())
    await shot("console-confirm", (120, 36), ("m",), surveyed())
    await shot("console-summary", (120, 36), (), surveyed(), ended=True)


if __name__ == "__main__":
    asyncio.run(main())
