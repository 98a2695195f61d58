"""The mission's report: its own figures at the end, from the pilot (no simulator needed).

``mission_report(pilot)`` is what every front end has: the console's summary over real links
shows it, and the demo's report (``gcs.demo.run.demo_report``) is it with the simulators'
figures added (the true tracking error, the radio link's counts, the case flown).
"""

from __future__ import annotations

from typing import Any

from bridge.pilot.pilot import Pilot


def mission_report(pilot: Pilot) -> dict[str, Any]:
    """The mission's figures: buckets, tries, time, latency, phase, alarms."""
    snap, rep, alarms = pilot.snapshot(), pilot.mission.report, pilot.mission.alarms
    return {
        "buckets_delivered": len(rep.delivered),
        "grab_attempts": rep.grab_attempts,
        "place_attempts": rep.place_attempts,
        "realigns": rep.realigns,
        "mission_time_s": round(snap.elapsed_s, 1),
        "latency_estimate_s": round(snap.latency_s, 4) if snap.latency_estimated else None,
        "phase": snap.phase,
        "complete": len(rep.delivered) == 4,
        "buckets": dict(zip(("1", "2", "3", "4"), snap.buckets, strict=True)),
        "alarms": rep.alarms,
        "alarm_episodes_by_name": dict(alarms.episodes),
        "alarms_active": list(snap.alarms),
    }
