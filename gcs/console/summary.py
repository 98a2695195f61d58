"""The mission summary: the end-of-mission report's figures as a Rich table (no Textual here).

A console over real links has the mission's own figures (``gcs.runtime.report``); the demo
hands the console its fuller report (the true tracking error, the radio link's counts).
``summary_table(report)`` draws either: a key the report lacks is left out.
"""

from __future__ import annotations

from typing import Any

from rich.table import Table
from rich.text import Text


def _metres(figures: dict[str, float | None]) -> str:
    return "  ".join(f"{k} {'-' if v is None else f'{v:.3f} m'}" for k, v in figures.items())


def _rows(r: dict[str, Any]) -> list[tuple[str, str | Text]]:
    rows: list[tuple[str, str | Text]] = []
    done = r.get("buckets_delivered", 0)
    ok = bool(r.get("complete"))
    result = Text(f"{done}/4 delivered", style="bold green" if ok else "bold yellow")
    rows.append(("result", result + Text(f"  phase {r.get('phase', '-')}")))
    if "buckets" in r:
        rows.append(("buckets", "  ".join(f"{k} {v}" for k, v in r["buckets"].items())))
    mins, secs = divmod(round(float(r.get("mission_time_s", 0.0))), 60)
    rows.append(("time", f"{mins}:{secs:02d} ({r.get('mission_time_s', 0.0):.1f} s)"))
    tries = (r.get("grab_attempts", 0), r.get("place_attempts", 0), r.get("realigns", 0))
    rows.append(("tries", "grabs {}  places {}  realigns {}".format(*tries)))
    if r.get("tracking_error_m"):
        rows.append(("tracking", _metres(r["tracking_error_m"])))
    if r.get("tracking_error_low_m"):
        rows.append(("near deck", _metres(r["tracking_error_low_m"])))
    lat = r.get("latency_estimate_s")
    rows.append(("latency", "configured" if lat is None else f"{lat * 1000:.0f} ms estimated"))
    link = r.get("platform_link")
    if link:
        counts = "sent {sent}  received {received}  crc {crc_errors}  gaps {seq_gaps}  "
        rows.append(("platform", (counts + "invalid {invalid_values}").format(**link)))
    by_name = r.get("alarm_episodes_by_name") or {}
    named = ", ".join(f"{n} {k}" for n, k in by_name.items())
    rows.append(("alarms", f"{r.get('alarms', 0)}" + (f" ({named})" if named else "")))
    for line in r.get("alarms_active", []):
        rows.append(("ACTIVE", Text(line, style="bold white on red")))
    for key in ("skipped", "dropped"):
        if r.get(key):
            rows.append((key, ", ".join(str(b) for b in r[key])))
    if r.get("db"):
        rows.append(("recorded", str(r["db"])))
    return rows


def summary_table(report: dict[str, Any]) -> Table:
    """The report's figures, one labelled row each (long values wrap, none is cut)."""
    t = Table.grid(padding=(0, 1))
    t.title = "Mission summary"
    t.title_style = "bold"
    t.title_justify = "left"
    t.add_column(style="dim", no_wrap=True)
    t.add_column(overflow="fold")
    for label, value in _rows(report):
        t.add_row(label, value)
    return t
