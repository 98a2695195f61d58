"""Alembic's environment: runs on the connection ``gcs.storage.migrate`` hands it.

For developers making a new revision with the ``alembic`` tool, a ``sqlalchemy.url`` main
option works too (``alembic -x`` is not needed): see docs/operations.md, "Migrations".
"""

from __future__ import annotations

from alembic import context
from sqlalchemy import Connection

import gcs.storage.models_vehicle  # noqa: F401  (registers the vehicle and survey tables)
from gcs.storage.db import create_engine_for
from gcs.storage.models import Base


def _run(connection: Connection) -> None:
    context.configure(
        connection=connection,
        target_metadata=Base.metadata,
        render_as_batch=True,
        compare_type=True,
    )
    with context.begin_transaction():
        context.run_migrations()


def main() -> None:
    connection = context.config.attributes.get("connection")
    if connection is not None:
        _run(connection)
        return
    engine = create_engine_for(context.config.get_main_option("sqlalchemy.url"))
    with engine.begin() as conn:
        _run(conn)
    engine.dispose()


main()
