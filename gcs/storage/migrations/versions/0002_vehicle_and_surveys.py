"""The helicopter's MAVLink traffic (all messages, typed position and attitude) and surveys.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

from gcs.storage.migrations.helpers import floats, ints, series_columns

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | None = None
depends_on: str | None = None

SERIES = ("vehicle_messages", "vehicle_positions", "vehicle_attitudes")


def upgrade() -> None:
    op.create_table(
        "vehicle_messages",
        *series_columns("vehicle_messages"),
        sa.Column("msg_type", sa.String(length=64), nullable=False),
        *ints("system_id", "component_id"),
        sa.Column("fields", sa.JSON(), nullable=False),
    )
    op.create_table(
        "vehicle_positions",
        *series_columns("vehicle_positions"),
        *ints("system_id", "time_boot_ms"),
        *floats("lat_deg", "lon_deg", "alt_m", "relative_alt_m"),
        *floats("v_north_m_s", "v_east_m_s", "v_down_m_s"),
        *floats("heading_deg", nullable=True),
    )
    op.create_table(
        "vehicle_attitudes",
        *series_columns("vehicle_attitudes"),
        *ints("system_id", "time_boot_ms"),
        *floats("roll_rad", "pitch_rad", "yaw_rad", nullable=True),
        *floats("roll_rate_rad_s", "pitch_rate_rad_s", "yaw_rate_rad_s", nullable=True),
    )
    for table in SERIES:
        op.create_index(f"ix_{table}_session_t", table, ["session_id", "t_s"])
    _surveys()


def _surveys() -> None:
    op.create_table(
        "surveys",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=True),
        *ints("version", "survey_id"),
        *floats("created_at_s", "heading0_deg", "ref_lat_deg", "ref_lon_deg", "ref_alt_m"),
        *floats("ref_spread_m"),
        *ints("ref_n_fixes"),
        *floats("uploaded_at_s", "ack_at_s", nullable=True),
        sa.Column("ack_result", sa.Integer(), nullable=True),
        sa.Column("notes", sa.Text(), nullable=True),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["sessions.id"],
            name=op.f("fk_surveys_session_id_sessions"),
            ondelete="SET NULL",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_surveys")),
    )
    op.create_index("ix_surveys_version", "surveys", ["version"], unique=True)
    op.create_table(
        "survey_points",
        sa.Column("id", sa.Integer(), nullable=False),
        *ints("survey_row_id", "point"),
        *floats("lat_deg", "lon_deg", "alt_m", "spread_m"),
        *ints("n_fixes"),
        *floats("forward_m", "right_m"),
        sa.ForeignKeyConstraint(
            ["survey_row_id"],
            ["surveys.id"],
            name=op.f("fk_survey_points_survey_row_id_surveys"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_survey_points")),
    )
    op.create_index(
        "ix_survey_points_survey", "survey_points", ["survey_row_id", "point"], unique=True
    )


def downgrade() -> None:
    for table in ("survey_points", "surveys", *reversed(SERIES)):
        op.drop_table(table)
