"""The side panels' contents as Rich tables: pure functions of a ``ConsoleView``."""

from __future__ import annotations

from rich.table import Table
from rich.text import Text

from gcs.console.views import ConsoleView, MissionView
from protocol.messages import FIX_NAMES

#: Active alarms drawn in the mission panel (the newest; the rest are counted).
ALARM_ROWS = 2


def _grid(title: str) -> Table:
    t = Table.grid(padding=(0, 1))
    t.title = title
    t.title_style = "bold"
    t.title_justify = "left"
    t.add_column(style="dim", no_wrap=True, width=8)  # every label is at most 8 characters
    t.add_column(overflow="fold")  # a value too long for the panel wraps, never cut with …
    return t


def _num(v: float | None, fmt: str, unit: str = "") -> str:
    return "-" if v is None else f"{v:{fmt}}{unit}"


def platform_table(view: ConsoleView) -> Table:
    p = view.platform
    t = _grid("Platform")
    fix = FIX_NAMES.get(p.fix_type, "-") if p.fix_type is not None else "-"
    sats = f" {_num(p.satellites, 'd')} sat hdop {_num(p.hdop, '.1f')}"
    t.add_row("fix", Text(fix, style="green" if p.fix_type == 6 else "yellow") + sats)
    ant = p.antenna
    t.add_row("antenna", "-" if ant is None else f"{ant[0]:.7f}, {ant[1]:.7f}")
    t.add_row("speed", f"{p.speed_m_s:.2f} m/s  hdg {p.heading_deg % 360.0:5.1f}°")
    mode = Text(" SURVEY MODE", style="bold magenta") if p.survey_mode else Text("")
    t.add_row("survey", Text(_num(p.survey_id, "d")) + mode)
    return t


def heli_table(view: ConsoleView) -> Table:
    h = view.heli
    t = _grid("Helicopter")
    armed = Text("ARMED", style="bold red") if h.armed else Text("disarmed", style="green")
    age = h.heartbeat_age_s
    bad = not h.connected or (age or 0.0) > 2.0
    link = Text(" link lost" if not h.connected else f" hb {_num(age, '.1f', 's')}")
    link.stylize("bold red" if bad else "green")
    t.add_row("mode", Text(f"{h.mode} ") + armed + link)
    t.add_row("height", f"{_num(h.rel_alt_m, '.2f', ' m')}  gs {_num(h.ground_speed_m_s, '.2f')}")
    bat = f"{_num(h.battery_pct, '.0f', '%')} {_num(h.battery_v, '.1f', ' V')}"
    gps = f"{FIX_NAMES.get(h.gps_fix or 0, '-')} {_num(h.gps_sats, 'd')} sat"
    t.add_row("bat/gps", f"{bat}  {gps}")
    sp = h.setpoint
    t.add_row("target", "-" if sp is None else f"{sp[0]:.7f}, {sp[1]:.7f}")
    if h.status_texts:
        t.add_row("text", Text(h.status_texts[-1], style="italic"))
    return t


BUCKET_MARKS = {
    "waiting": ("○", "dim"),
    "carried": ("◉", "bold yellow"),
    "delivered": ("●", "bold green"),
    "skipped": ("×", "bold red"),
}


def buckets(m: MissionView) -> Text:
    """Each bucket's state as one mark: ○ waiting, ◉ carried, ● delivered, × skipped."""
    out = Text()
    for state in m.buckets:
        mark, style = BUCKET_MARKS.get(state, ("?", ""))
        out.append(mark, style=style)
    return out


def mission_table(view: ConsoleView) -> Table:
    m = view.mission
    t = _grid("Mission")
    bucket = f"  bucket {_num(m.bucket, 'd')}{' carried' if m.carrying else ''}"
    t.add_row("phase", Text(m.phase, style="bold") + bucket)
    cargo = Text(f"{m.delivered}/{m.total} delivered  tries {m.attempts}  ")
    t.add_row("cargo", cargo + buckets(m))
    mins, secs = divmod(int(m.elapsed_s), 60)
    t.add_row("elapsed", f"{mins}:{secs:02d}  err {_num(m.tracking_error_m, '.3f', ' m')}")
    source = "estimated" if m.latency_estimated else "configured"
    t.add_row("latency", f"{m.latency_s * 1000:.0f} ms {source}")
    if m.waiting_for:
        t.add_row("waiting", Text(m.waiting_for, style="italic"))
    shown = m.alarms[-ALARM_ROWS:]
    for line in shown:
        t.add_row("ALARM", Text(line, style="bold white on red"))
    if len(m.alarms) > len(shown):
        t.add_row("", Text(f"+{len(m.alarms) - len(shown)} more alarms", style="bold red"))
    return t
