"""A scripted survey for headless runs: the antenna on each bucket point in turn.

The script stops the car, waits until it stands still, keeps the antenna on its mount for
``dwell_s`` (the reference), then sets it on points 1 to 8 for ``dwell_s`` each, and puts it
back on its mount, which lets the car drive on. It is stepped with the simulation's time.
"""

from __future__ import annotations

from typing import Protocol


class SurveyTarget(Protocol):
    """What the script drives: ``PlatformSim``'s survey API."""

    def set_antenna_on(self, point: int | None) -> None: ...

    def set_motion(self, enabled: bool) -> None: ...

    @property
    def standing_still(self) -> bool: ...


class SurveyScript:
    """States: waiting -> stopping -> reference -> point 1 .. point 8 -> done."""

    def __init__(self, dwell_s: float, start_s: float = 0.0, n_points: int = 8) -> None:
        if dwell_s <= 0:
            raise ValueError(f"survey dwell must be positive, got {dwell_s:g}")
        self.dwell_s = dwell_s
        self.start_s = start_s
        self.n_points = n_points
        self.state = "waiting"
        self.point: int | None = None
        self._until = start_s
        self.log: list[tuple[float, str]] = []

    @property
    def done(self) -> bool:
        return self.state == "done"

    def update(self, target: SurveyTarget, now: float) -> None:
        """Advance the script; cheap when nothing is due."""
        if self.state == "done" or now < self._until:
            return
        if self.state == "waiting":
            target.set_motion(False)
            self._go("stopping", now, now)
        elif self.state == "stopping":
            if target.standing_still:
                self._go("reference", now, now + self.dwell_s)
        elif self.state == "reference" or (self.point is not None and self.point < self.n_points):
            self.point = 1 if self.point is None else self.point + 1
            target.set_antenna_on(self.point)
            self._go(f"point {self.point}", now, now + self.dwell_s)
        else:
            target.set_antenna_on(None)
            self.point = None
            self._go("done", now, now)

    def _go(self, state: str, now: float, until: float) -> None:
        self.state = state
        self._until = until
        self.log.append((now, state))
