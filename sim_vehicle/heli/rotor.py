"""Rotor-speed control: ArduPilot's motor interlock and run-up, PX4's spool-up after arming.

The governor's set-point ramps from 0 to 1 over the run-up time once the rotor may turn (the
interlock engaged, ardupilot; armed, px4) and back down when it may not; the rotor itself
follows with a lag (dynamics.py). ``runup_complete`` is what lets a take-off climb.
"""

from __future__ import annotations


class RotorControl:
    """The governor set-point's ramp and the run-up events it reports."""

    def __init__(self) -> None:
        self.setpoint = 0.0
        self.runup_complete = False
        self.running = False

    def step(self, enabled: bool, runup_time_s: float, dt: float) -> str | None:
        """Advance the ramp; returns a STATUSTEXT to report when run-up starts or completes."""
        event = None
        if enabled and not self.running:
            self.running = True
            event = f"Rotor run-up started ({runup_time_s:.0f} s)"
        elif not enabled and self.running:
            self.running = False
            event = "Rotor stopping"
        rate = dt / max(runup_time_s, 0.1)
        if enabled:
            self.setpoint = min(1.0, self.setpoint + rate)
            if self.setpoint >= 1.0 and not self.runup_complete:
                self.runup_complete = True
                event = "Rotor run-up complete"
        else:
            self.setpoint = max(0.0, self.setpoint - 2.0 * rate)
            self.runup_complete = False
        return event
