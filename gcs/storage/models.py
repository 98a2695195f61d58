"""The recording schema: SQLAlchemy 2.0 typed models, for SQLite and PostgreSQL alike.

Times are epoch seconds (``t_s``, UTC, as a double): the arrival stamp a link gave each chunk
and message, converted once from loop time. Rows are storage, not protocol values;
``gcs.storage.convert`` turns one into the other. Every time-series table is indexed by
(session_id, t_s), which is how sessions are listed, replayed and exported.
"""

from __future__ import annotations

from typing import Any, ClassVar

from sqlalchemy import (
    JSON,
    BigInteger,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Text,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

#: A 64-bit key on PostgreSQL; SQLite's rowid alias must be spelled INTEGER.
BigId = BigInteger().with_variant(Integer(), "sqlite")

NAMING = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING)
    type_annotation_map: ClassVar[dict[Any, Any]] = {
        dict[str, Any]: JSON,
        float: Float,
        bytes: LargeBinary,
    }


def _session_fk() -> Mapped[int]:
    return mapped_column(ForeignKey("sessions.id", ondelete="CASCADE"))


class SessionRow(Base):
    """One recording: a daemon run, a bridge run, or an imported capture."""

    __tablename__ = "sessions"
    id: Mapped[int] = mapped_column(primary_key=True)
    started_at_s: Mapped[float]
    ended_at_s: Mapped[float | None]
    source: Mapped[str] = mapped_column(String(32))
    software_version: Mapped[str] = mapped_column(String(64))
    host: Mapped[str | None] = mapped_column(String(255))
    notes: Mapped[str | None] = mapped_column(Text)


class SessionLinkRow(Base):
    """A link a session recorded: its name (as rows refer to it), role and URL."""

    __tablename__ = "session_links"
    id: Mapped[int] = mapped_column(primary_key=True)
    session_id: Mapped[int] = _session_fk()
    name: Mapped[str] = mapped_column(String(64))
    role: Mapped[str] = mapped_column(String(16))  # "platform" or "vehicle"
    url: Mapped[str] = mapped_column(String(512))
    __table_args__ = (Index("ix_session_links_session", "session_id", "name", unique=True),)


class RawChunkRow(Base):
    """Bytes as one read delivered them (or, ``outgoing``, as the station sent them); every
    session replays from these."""

    __tablename__ = "raw_chunks"
    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    session_id: Mapped[int] = _session_fk()
    link: Mapped[str] = mapped_column(String(64))
    t_s: Mapped[float]
    outgoing: Mapped[bool]
    data: Mapped[bytes]
    __table_args__ = (Index("ix_raw_chunks_session_t", "session_id", "t_s"),)


class TargetsRow(Base):
    """A decoded TARGETS frame: all eight points as absolute degrees, velocity, heading."""

    __tablename__ = "targets"
    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    session_id: Mapped[int] = _session_fk()
    link: Mapped[str] = mapped_column(String(64))
    t_s: Mapped[float]
    seq: Mapped[int]
    lat1_deg: Mapped[float]
    lon1_deg: Mapped[float]
    lat2_deg: Mapped[float]
    lon2_deg: Mapped[float]
    lat3_deg: Mapped[float]
    lon3_deg: Mapped[float]
    lat4_deg: Mapped[float]
    lon4_deg: Mapped[float]
    lat5_deg: Mapped[float]
    lon5_deg: Mapped[float]
    lat6_deg: Mapped[float]
    lon6_deg: Mapped[float]
    lat7_deg: Mapped[float]
    lon7_deg: Mapped[float]
    lat8_deg: Mapped[float]
    lon8_deg: Mapped[float]
    v_north_m_s: Mapped[float]
    v_east_m_s: Mapped[float]
    heading_deg: Mapped[float]
    __table_args__ = (Index("ix_targets_session_t", "session_id", "t_s"),)


class StatusRow(Base):
    """A decoded STATUS message; ``hdop`` is NULL when the platform reports it unknown."""

    __tablename__ = "statuses"
    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    session_id: Mapped[int] = _session_fk()
    link: Mapped[str] = mapped_column(String(64))
    t_s: Mapped[float]
    seq: Mapped[int]
    antenna_lat_deg: Mapped[float]
    antenna_lon_deg: Mapped[float]
    antenna_alt_m: Mapped[float]
    takeoff_lat_deg: Mapped[float]
    takeoff_lon_deg: Mapped[float]
    gps_tow_ms: Mapped[int] = mapped_column(BigInteger)
    fix_type: Mapped[int]
    satellites: Mapped[int]
    hdop: Mapped[float | None]
    flags: Mapped[int]
    survey_id: Mapped[int]
    __table_args__ = (Index("ix_statuses_session_t", "session_id", "t_s"),)


class EventRow(Base):
    """Link up and down, mission states, alarms, operator actions, ACKs seen on a link."""

    __tablename__ = "events"
    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    session_id: Mapped[int] = _session_fk()
    t_s: Mapped[float]
    kind: Mapped[str] = mapped_column(String(64))
    source: Mapped[str] = mapped_column(String(64))
    detail: Mapped[dict[str, Any] | None]
    __table_args__ = (Index("ix_events_session_t", "session_id", "t_s"),)
