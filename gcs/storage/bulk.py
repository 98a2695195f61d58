"""Bulk inserts at the speed of the driver's ``executemany``.

``conn.execute(insert(table), rows)`` rebuilds every row's parameters in Python
(``construct_params``), which costs more than SQLite's own insert. Here the INSERT is compiled
by SQLAlchemy Core once per (table, columns, dialect) and run with ``exec_driver_sql``: rows
become tuples in C (``operator.itemgetter``) and go straight to the cursor's ``executemany``,
with the column types' bind processors applied where one does real work (JSON, for instance;
floats, integers, booleans, strings and bytes are bound by sqlite3 as they are).
PostgreSQL keeps SQLAlchemy's own path: psycopg pipelines ``executemany`` itself.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache
from operator import itemgetter
from typing import Any

from sqlalchemy import (
    Boolean,
    Connection,
    Dialect,
    Float,
    Integer,
    LargeBinary,
    String,
    Table,
    insert,
)

#: Types whose Python values sqlite3 binds as they are (their processors only re-check them).
_NATIVE = (Float, Integer, Boolean, String, LargeBinary)

Row = dict[str, Any]
Processor = Callable[[Any], Any]


@lru_cache(maxsize=256)
def _plan(
    table: Table, cols: tuple[str, ...], dialect: Dialect
) -> tuple[str, tuple[Processor | None, ...]]:
    # Columns in the order given (SQLAlchemy's compiled INSERT would follow the table's order,
    # which the caller's tuples need not share).
    q = dialect.identifier_preparer
    names = ", ".join(q.quote(table.c[c].name) for c in cols)
    marks = ", ".join("?" for _ in cols)
    sql = f"INSERT INTO {q.format_table(table)} ({names}) VALUES ({marks})"
    procs = tuple(
        None
        if isinstance(table.c[c].type, _NATIVE)
        else table.c[c].type._cached_bind_processor(dialect)
        for c in cols
    )
    return sql, procs


def bulk_insert(conn: Connection, table: Table, rows: Sequence[Row]) -> None:
    """Insert rows (dicts with the same keys) in one ``executemany``."""
    if not rows:
        return
    if conn.dialect.paramstyle != "qmark":
        conn.execute(insert(table), list(rows))
        return
    cols = tuple(rows[0])
    sql, procs = _plan(table, cols, conn.dialect)
    get = itemgetter(*cols)
    if len(cols) == 1:
        params: list[tuple[Any, ...]] = [(get(r),) for r in rows]
    else:
        params = [get(r) for r in rows]
    if any(procs):
        params = [
            tuple(p(v) if p is not None else v for p, v in zip(procs, row, strict=True))
            for row in params
        ]
    conn.exec_driver_sql(sql, params)


def bulk_insert_values(
    conn: Connection, table: Table, cols: tuple[str, ...], params: list[tuple[Any, ...]]
) -> None:
    """Insert rows given as value tuples in ``cols`` order (no dicts at all on SQLite)."""
    if not params:
        return
    if conn.dialect.paramstyle != "qmark":
        conn.execute(insert(table), [dict(zip(cols, p, strict=True)) for p in params])
        return
    sql, procs = _plan(table, cols, conn.dialect)
    assert not any(procs), f"{table.name}: a column needs its bind processor"
    conn.exec_driver_sql(sql, params)
