"""The helicopter's traffic and the surveys: the second half of the recording schema.

Every MAVLink message is kept by type with its fields as JSON; GLOBAL_POSITION_INT and
ATTITUDE also get typed tables (SI units), which is what plots and tracking errors read.
A survey is versioned: each save is a new row with its reference mark, the eight point marks
with their spreads and the body offsets computed from them, and the upload's outcome.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import ForeignKey, Index, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from gcs.storage.models import Base, BigId


def _session_fk() -> Mapped[int]:
    return mapped_column(ForeignKey("sessions.id", ondelete="CASCADE"))


class VehicleMessageRow(Base):
    """Any MAVLink message from the helicopter link, fields as pymavlink names them."""

    __tablename__ = "vehicle_messages"
    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    session_id: Mapped[int] = _session_fk()
    link: Mapped[str] = mapped_column(String(64))
    t_s: Mapped[float]
    msg_type: Mapped[str] = mapped_column(String(64))
    system_id: Mapped[int]
    component_id: Mapped[int]
    fields: Mapped[dict[str, Any]]
    __table_args__ = (Index("ix_vehicle_messages_session_t", "session_id", "t_s"),)


class VehiclePositionRow(Base):
    """GLOBAL_POSITION_INT in SI units; heading NULL when the vehicle does not know it."""

    __tablename__ = "vehicle_positions"
    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    session_id: Mapped[int] = _session_fk()
    link: Mapped[str] = mapped_column(String(64))
    t_s: Mapped[float]
    system_id: Mapped[int]
    time_boot_ms: Mapped[int]
    lat_deg: Mapped[float]
    lon_deg: Mapped[float]
    alt_m: Mapped[float]
    relative_alt_m: Mapped[float]
    v_north_m_s: Mapped[float]
    v_east_m_s: Mapped[float]
    v_down_m_s: Mapped[float]
    heading_deg: Mapped[float | None]
    __table_args__ = (Index("ix_vehicle_positions_session_t", "session_id", "t_s"),)


class VehicleAttitudeRow(Base):
    """ATTITUDE: Euler angles and body rates; NULL where the vehicle sent NaN."""

    __tablename__ = "vehicle_attitudes"
    id: Mapped[int] = mapped_column(BigId, primary_key=True)
    session_id: Mapped[int] = _session_fk()
    link: Mapped[str] = mapped_column(String(64))
    t_s: Mapped[float]
    system_id: Mapped[int]
    time_boot_ms: Mapped[int]
    roll_rad: Mapped[float | None]
    pitch_rad: Mapped[float | None]
    yaw_rad: Mapped[float | None]
    roll_rate_rad_s: Mapped[float | None]
    pitch_rate_rad_s: Mapped[float | None]
    yaw_rate_rad_s: Mapped[float | None]
    __table_args__ = (Index("ix_vehicle_attitudes_session_t", "session_id", "t_s"),)


class SurveyRow(Base):
    """One saved version of a survey; ``survey_id`` is the id sent in the SURVEY message."""

    __tablename__ = "surveys"
    id: Mapped[int] = mapped_column(primary_key=True)
    session_id: Mapped[int | None] = mapped_column(ForeignKey("sessions.id", ondelete="SET NULL"))
    version: Mapped[int]
    survey_id: Mapped[int]
    created_at_s: Mapped[float]
    heading0_deg: Mapped[float]
    ref_lat_deg: Mapped[float]
    ref_lon_deg: Mapped[float]
    ref_alt_m: Mapped[float]
    ref_spread_m: Mapped[float]
    ref_n_fixes: Mapped[int]
    uploaded_at_s: Mapped[float | None]
    ack_at_s: Mapped[float | None]
    ack_result: Mapped[int | None]
    notes: Mapped[str | None] = mapped_column(Text)
    __table_args__ = (Index("ix_surveys_version", "version", unique=True),)


class SurveyPointRow(Base):
    """Bucket point 1..8 of a survey: its mark (mean fix and spread) and body offset."""

    __tablename__ = "survey_points"
    id: Mapped[int] = mapped_column(primary_key=True)
    survey_row_id: Mapped[int] = mapped_column(ForeignKey("surveys.id", ondelete="CASCADE"))
    point: Mapped[int]
    lat_deg: Mapped[float]
    lon_deg: Mapped[float]
    alt_m: Mapped[float]
    spread_m: Mapped[float]
    n_fixes: Mapped[int]
    forward_m: Mapped[float]
    right_m: Mapped[float]
    __table_args__ = (Index("ix_survey_points_survey", "survey_row_id", "point", unique=True),)
