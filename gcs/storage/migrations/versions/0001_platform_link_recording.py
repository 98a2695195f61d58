"""Sessions, their links, raw chunks, decoded platform TARGETS and STATUS, events.

Revision ID: 0001
Revises:
Create Date: 2026-12-13
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

from gcs.storage.migrations.helpers import floats, ints, series_columns

revision: str = "0001"
down_revision: str | None = None
branch_labels: str | None = None
depends_on: str | None = None


def upgrade() -> None:
    op.create_table(
        "sessions",
        sa.Column("id", sa.Integer(), nullable=False),
        *floats("started_at_s"),
        *floats("ended_at_s", nullable=True),
        sa.Column("source", sa.String(length=32), nullable=False),
        sa.Column("software_version", sa.String(length=64), nullable=False),
        sa.Column("host", sa.String(length=255), nullable=True),
        sa.Column("notes", sa.Text(), nullable=True),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_sessions")),
    )
    op.create_table(
        "session_links",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=64), nullable=False),
        sa.Column("role", sa.String(length=16), nullable=False),
        sa.Column("url", sa.String(length=512), nullable=False),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["sessions.id"],
            name=op.f("fk_session_links_session_id_sessions"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_session_links")),
    )
    op.create_index(
        "ix_session_links_session", "session_links", ["session_id", "name"], unique=True
    )
    op.create_table(
        "raw_chunks",
        *series_columns("raw_chunks"),
        sa.Column("outgoing", sa.Boolean(), nullable=False),
        sa.Column("data", sa.LargeBinary(), nullable=False),
    )
    points = [f"{axis}{k}_deg" for k in range(1, 9) for axis in ("lat", "lon")]
    op.create_table(
        "targets",
        *series_columns("targets"),
        *ints("seq"),
        *floats(*points, "v_north_m_s", "v_east_m_s", "heading_deg"),
    )
    op.create_table(
        "statuses",
        *series_columns("statuses"),
        *ints("seq"),
        *floats(
            "antenna_lat_deg",
            "antenna_lon_deg",
            "antenna_alt_m",
            "takeoff_lat_deg",
            "takeoff_lon_deg",
        ),
        sa.Column("gps_tow_ms", sa.BigInteger(), nullable=False),
        *ints("fix_type", "satellites"),
        *floats("hdop", nullable=True),
        *ints("flags", "survey_id"),
    )
    op.create_table(
        "events",
        *series_columns("events", link=False),
        sa.Column("kind", sa.String(length=64), nullable=False),
        sa.Column("source", sa.String(length=64), nullable=False),
        sa.Column("detail", sa.JSON(), nullable=True),
    )
    for table in ("raw_chunks", "targets", "statuses", "events"):
        op.create_index(f"ix_{table}_session_t", table, ["session_id", "t_s"])


def downgrade() -> None:
    for table in ("events", "statuses", "targets", "raw_chunks", "session_links", "sessions"):
        op.drop_table(table)
