"""Saved surveys: each save a new version, with its marks, spreads, offsets and upload outcome.

The survey service (``gcs.survey.service``, behind the console's survey screen and ``deckhand
survey``) calls ``save_survey`` when the operator saves a guided survey, ``save_offsets`` for
offsets imported from a file (no marks: they are stored with ``n_fixes`` 0), ``mark_uploaded``
when the SURVEY message goes out and ``mark_acked`` when the platform answers; ``load_survey``
gives the newest (or a chosen) version back as plain values, ``list_surveys`` all of them. The
caller owns the transaction (``with engine.begin() as conn``), one per operator action.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from sqlalchemy import Connection, Table, func, insert, select, update

from gcs.storage.db import StorageError
from gcs.storage.models_vehicle import SurveyPointRow, SurveyRow
from protocol.survey import Mark

SURVEYS: Table = SurveyRow.__table__  # type: ignore[assignment]
POINTS: Table = SurveyPointRow.__table__  # type: ignore[assignment]
Offsets = tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class SavedSurvey:
    row_id: int
    version: int
    survey_id: int
    created_at_s: float
    heading0_deg: float
    reference: Mark
    points: tuple[Mark, ...]
    offsets: Offsets
    uploaded_at_s: float | None = None
    ack_at_s: float | None = None
    ack_result: int | None = None
    session_id: int | None = None
    notes: str | None = None

    @property
    def source(self) -> str:
        """Where the offsets came from: the notes an import left, else the guided survey."""
        return self.notes or "guided survey"


#: The mark an imported survey stores for its reference and points (none was measured).
NO_MARK = Mark(0.0, 0.0, 0.0, 0, 0.0)


def save_offsets(
    conn: Connection,
    *,
    survey_id: int,
    offsets: Sequence[tuple[float, float]],
    created_at_s: float,
    notes: str,
    session_id: int | None = None,
) -> SavedSurvey:
    """Store offsets that were not measured here (imported) as a new version, without marks."""
    return save_survey(
        conn, survey_id=survey_id, reference=NO_MARK, heading0_deg=0.0, points=(NO_MARK,) * 8,
        offsets=offsets, created_at_s=created_at_s, session_id=session_id, notes=notes,
    )  # fmt: skip


def save_survey(
    conn: Connection,
    *,
    survey_id: int,
    reference: Mark,
    heading0_deg: float,
    points: Sequence[Mark],
    offsets: Sequence[tuple[float, float]],
    created_at_s: float,
    session_id: int | None = None,
    notes: str | None = None,
) -> SavedSurvey:
    """Store a new version (the previous newest + 1) and return it as saved."""
    if len(points) != 8 or len(offsets) != 8:
        raise ValueError("a survey has eight point marks and eight offsets")
    latest = conn.execute(select(func.max(SURVEYS.c.version))).scalar_one()
    version = (latest or 0) + 1
    row = {
        "session_id": session_id,
        "version": version,
        "survey_id": survey_id,
        "created_at_s": created_at_s,
        "heading0_deg": heading0_deg,
        "ref_lat_deg": reference.lat_deg,
        "ref_lon_deg": reference.lon_deg,
        "ref_alt_m": reference.alt_m,
        "ref_spread_m": reference.spread_m,
        "ref_n_fixes": reference.n_fixes,
        "notes": notes,
    }
    key = conn.execute(insert(SURVEYS).values(row)).inserted_primary_key
    assert key is not None
    row_id = int(key[0])
    conn.execute(
        insert(POINTS),
        [
            {
                "survey_row_id": row_id,
                "point": k,
                "lat_deg": m.lat_deg,
                "lon_deg": m.lon_deg,
                "alt_m": m.alt_m,
                "spread_m": m.spread_m,
                "n_fixes": m.n_fixes,
                "forward_m": fwd,
                "right_m": right,
            }
            for k, (m, (fwd, right)) in enumerate(zip(points, offsets, strict=True), start=1)
        ],
    )
    return load_survey(conn, version)  # type: ignore[return-value]


def mark_uploaded(conn: Connection, version: int, t_s: float) -> None:
    _update(conn, version, uploaded_at_s=t_s)


def mark_acked(conn: Connection, version: int, t_s: float, result: int) -> None:
    """The platform's ACK to the SURVEY (0 accepted, 1 rejected, 2 unsupported)."""
    _update(conn, version, ack_at_s=t_s, ack_result=result)


def _update(conn: Connection, version: int, **values: float | int) -> None:
    done = conn.execute(update(SURVEYS).where(SURVEYS.c.version == version).values(**values))
    if done.rowcount != 1:
        raise StorageError(f"no survey version {version}")


def load_survey(conn: Connection, version: int | None = None) -> SavedSurvey | None:
    """A saved version (the newest when ``version`` is None), or None if there is none."""
    query = select(SURVEYS)
    query = (
        query.order_by(SURVEYS.c.version.desc()).limit(1)
        if version is None
        else query.where(SURVEYS.c.version == version)
    )
    s = conn.execute(query).one_or_none()
    if s is None:
        return None
    pts = conn.execute(
        select(POINTS).where(POINTS.c.survey_row_id == s.id).order_by(POINTS.c.point)
    ).all()
    return SavedSurvey(
        s.id,
        s.version,
        s.survey_id,
        s.created_at_s,
        s.heading0_deg,
        Mark(s.ref_lat_deg, s.ref_lon_deg, s.ref_spread_m, s.ref_n_fixes, s.ref_alt_m),
        tuple(Mark(p.lat_deg, p.lon_deg, p.spread_m, p.n_fixes, p.alt_m) for p in pts),
        tuple((p.forward_m, p.right_m) for p in pts),
        s.uploaded_at_s,
        s.ack_at_s,
        s.ack_result,
        s.session_id,
        s.notes,
    )


def list_surveys(conn: Connection) -> list[SavedSurvey]:
    """Every saved version, oldest first."""
    return [s for v in list_versions(conn) if (s := load_survey(conn, v)) is not None]


def list_versions(conn: Connection) -> list[int]:
    return list(conn.execute(select(SURVEYS.c.version).order_by(SURVEYS.c.version)).scalars())
