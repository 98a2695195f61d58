"""Alembic migration scripts for the recording schema (run by ``gcs.storage.migrate``)."""
