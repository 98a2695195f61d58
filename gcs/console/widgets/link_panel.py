"""Link health, always visible: rate, loss, CRC errors, messages refused for their values
(``inval``) and age per link, coloured when bad; with endpoints (``--out``), one line of what
the router sends each and what it refused from each."""

from __future__ import annotations

from rich.console import Group
from rich.table import Table
from rich.text import Text

from gcs.console.views import ConsoleView, LinkView
from gcs.console.widgets.panels import ViewPanel, table_key

STALE_S = 1.0
LOSS_WARN_PCT = 2.0


def _age(link: LinkView) -> Text:
    if link.age_s is None:
        return Text("never", style="bold red")
    style = "bold red" if link.age_s > STALE_S else "green"
    return Text(f"{link.age_s:5.1f}s", style=style)


def link_table(view: ConsoleView, narrow: bool = False) -> Table:
    """The table the panel shows (a function so tests can render it alone); ``narrow``
    (below 100 columns) closes up its columns."""
    t = Table(box=None, padding=(0, 1 if narrow else 2), show_edge=False)
    for col, justify in (
        ("link", "left"),
        ("msg/s", "right"),
        ("B/s", "right"),
        ("loss", "right"),
        ("crc", "right"),
        ("inval", "right"),
        ("age", "right"),
    ):
        t.add_column(col, justify=justify, no_wrap=True)  # type: ignore[arg-type]
    for link in view.links:
        name = Text(f"{'●' if link.up else '○'} {link.name}", style="green" if link.up else "red")
        loss = Text(
            f"{link.loss_pct:4.1f}%", style="bold red" if link.loss_pct > LOSS_WARN_PCT else ""
        )
        crc = Text(str(link.crc_errors), style="yellow" if link.crc_errors else "")
        invalid = Text(str(link.invalid_values), style="bold red" if link.invalid_values else "")
        rate, bps = f"{link.msgs_per_s:5.1f}", f"{link.bytes_per_s:6.0f}"
        t.add_row(name, rate, bps, loss, crc, invalid, _age(link))
    return t


def endpoints_line(view: ConsoleView) -> Text | None:
    """The endpoints' outgoing rates and refusals (their incoming ones are in the table)."""
    ends = [lk for lk in view.links if lk.role == "endpoint"]
    if not ends:
        return None
    line = Text(" out ")
    for lk in ends:
        line += Text(f"{lk.name} {lk.sent_per_s:.1f} msg/s ")
        line += Text(f"refused {lk.refused}  ", style="yellow" if lk.refused else "")
    return line


def recording_line(view: ConsoleView) -> Text:
    """Whether the session is being recorded, and where."""
    rec = Text(
        " ● REC " if view.recording else " ○ not recording ",
        style="bold red" if view.recording else "dim",
    )
    return rec + Text(view.db_url or "no database", style="dim")


class LinkPanel(ViewPanel):
    """The always-visible link health strip."""

    def show(self, view: ConsoleView) -> None:
        table, rec = link_table(view, 0 < self.size.width < 100), recording_line(view)
        ends = endpoints_line(view)
        parts = (table, rec) if ends is None else (table, ends, rec)
        key = (*table_key(table), *(str(p) for p in parts[1:]))
        self.put(Group(*parts), key, table.row_count)
