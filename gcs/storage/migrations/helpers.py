"""Column helpers shared by the migration scripts (kept stable: old revisions use them)."""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

BIG_ID = sa.BigInteger().with_variant(sa.Integer(), "sqlite")


def series_columns(table: str, link: bool = True) -> list[sa.Column[object] | sa.Constraint]:
    """id, session_id, (link,) t_s: the head of every time-series table."""
    cols: list[sa.Column[object] | sa.Constraint] = [
        sa.Column("id", BIG_ID, nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=False),
    ]
    if link:
        cols.append(sa.Column("link", sa.String(length=64), nullable=False))
    cols += [
        sa.Column("t_s", sa.Float(), nullable=False),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["sessions.id"],
            name=op.f(f"fk_{table}_session_id_sessions"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f(f"pk_{table}")),
    ]
    return cols


def floats(*names: str, nullable: bool = False) -> list[sa.Column[float]]:
    return [sa.Column(n, sa.Float(), nullable=nullable) for n in names]


def ints(*names: str) -> list[sa.Column[int]]:
    return [sa.Column(n, sa.Integer(), nullable=False) for n in names]
