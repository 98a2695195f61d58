"""Saved surveys: versions, marks with spreads, offsets, upload and ACK, on both databases."""

from __future__ import annotations

import pytest

from gcs.storage.db import StorageError, open_database
from gcs.storage.surveys import (
    list_versions,
    load_survey,
    mark_acked,
    mark_uploaded,
    save_survey,
)
from protocol.survey import Mark, body_offsets

REF = Mark(32.0355716666667, 118.814568333333, 0.012, 200, 11.5)
POINTS = tuple(
    Mark(REF.lat_deg + 1e-5 * k, REF.lon_deg - 2e-5 * k, 0.01 + k / 1000, 100 + k, 11.0)
    for k in range(1, 9)
)


def test_saves_are_versioned_and_read_back_whole(db_url: str) -> None:
    engine = open_database(db_url)
    offsets = body_offsets(REF, 30.0, POINTS)
    with engine.begin() as conn:
        assert load_survey(conn) is None
        first = save_survey(
            conn, survey_id=7, reference=REF, heading0_deg=30.0, points=POINTS,
            offsets=offsets, created_at_s=1.8e9, notes="first",
        )  # fmt: skip
        second = save_survey(
            conn, survey_id=8, reference=REF, heading0_deg=31.0, points=POINTS,
            offsets=offsets, created_at_s=1.8e9 + 60,
        )  # fmt: skip
    assert (first.version, second.version) == (1, 2)
    with engine.begin() as conn:
        mark_uploaded(conn, 2, 1.8e9 + 61)
        mark_acked(conn, 2, 1.8e9 + 61.2, 0)
        with pytest.raises(StorageError, match="no survey version 9"):
            mark_acked(conn, 9, 1.0, 0)
    with engine.connect() as conn:
        newest = load_survey(conn)
        old = load_survey(conn, 1)
        assert list_versions(conn) == [1, 2]
    assert newest is not None and old is not None
    assert newest.survey_id == 8 and newest.ack_result == 0 and newest.uploaded_at_s is not None
    assert old.reference == REF and old.points == POINTS and old.notes == "first"
    assert old.offsets == tuple(offsets) and old.ack_result is None
    engine.dispose()


def test_a_survey_needs_eight_points(db_url: str) -> None:
    engine = open_database(db_url)
    with engine.begin() as conn, pytest.raises(ValueError, match="eight"):
        save_survey(
            conn, survey_id=1, reference=REF, heading0_deg=0.0, points=POINTS[:7],
            offsets=[(0.0, 0.0)] * 7, created_at_s=0.0,
        )  # fmt: skip
    engine.dispose()
