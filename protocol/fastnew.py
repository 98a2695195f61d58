"""Building message values fast, without the frozen dataclass ``__init__``.

A frozen dataclass's ``__init__`` sets every field through ``object.__setattr__``, which costs
more than decoding the payload. The decoders here build the same objects from
``object.__new__`` and the slots' own descriptors (C calls, no Python frame per field). The
result is indistinguishable from calling the class: same type, same fields, equal and hashable
the same way (the message classes have no ``__post_init__``; a test holds that).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import fields
from itertools import repeat
from typing import Any, TypeVar

from protocol.messages import Ack, LatLon, Status, Survey, Targets

M = TypeVar("M", Targets, Status, Survey, Ack)
_new = object.__new__


def _setters(cls: type[Any]) -> tuple[Callable[[object, object], None], ...]:
    setters = tuple(getattr(cls, f.name).__set__ for f in fields(cls))
    assert len(setters) == len(cls.__slots__), f"{cls.__name__}: a field is not a slot"
    return setters


_TARGETS = _setters(Targets)
_STATUS = _setters(Status)
_SURVEY = _setters(Survey)
_ACK = _setters(Ack)
_BY_CLASS: dict[type[Any], tuple[Callable[[object, object], None], ...]] = {
    Targets: _TARGETS,
    Status: _STATUS,
    Survey: _SURVEY,
    Ack: _ACK,
}


def targets_setters() -> tuple[Callable[[object, object], None], ...]:
    """The slot setters of Targets, in field order, for a decoder that inlines the build."""
    return _TARGETS


def new_targets(
    points: tuple[LatLon, ...], v_north_m_s: float, v_east_m_s: float, heading_deg: float, seq: int
) -> Targets:
    """``Targets(points, v_north_m_s, v_east_m_s, heading_deg, seq)``, built fast."""
    p, vn, ve, hd, sq = _TARGETS
    m: Targets = _new(Targets)
    p(m, points)
    vn(m, v_north_m_s)
    ve(m, v_east_m_s)
    hd(m, heading_deg)
    sq(m, seq)
    return m


def new_survey(survey_id: int, offsets: tuple[tuple[float, float], ...], seq: int) -> Survey:
    """``Survey(survey_id, offsets, seq)``, built fast."""
    sid, off, sq = _SURVEY
    m: Survey = _new(Survey)
    sid(m, survey_id)
    off(m, offsets)
    sq(m, seq)
    return m


def new_ack(acked_msg_id: int, acked_seq: int, result: int, seq: int) -> Ack:
    """``Ack(acked_msg_id, acked_seq, result, seq)``, built fast."""
    mid, aseq, res, sq = _ACK
    m: Ack = _new(Ack)
    mid(m, acked_msg_id)
    aseq(m, acked_seq)
    res(m, result)
    sq(m, seq)
    return m


def new_status(values: Sequence[object]) -> Status:
    """``Status(*values)`` with all twelve fields given, built fast."""
    m: Status = _new(Status)
    for setter, value in zip(_STATUS, values, strict=True):
        setter(m, value)
    return m


def build_many(cls: type[M], columns: Sequence[Iterable[object]], count: int) -> list[M]:
    """``count`` instances of ``cls``, field k of instance j taken from ``columns[k]``'s j-th.

    Every column must give ``count`` values, in the class's field order.
    """
    setters = _BY_CLASS[cls]
    if len(columns) != len(setters):
        raise ValueError(f"{cls.__name__} has {len(setters)} fields, got {len(columns)} columns")
    objs: list[M] = list(map(_new, repeat(cls, count)))
    for setter, column in zip(setters, columns, strict=True):
        deque(map(setter, objs, column), maxlen=0)
    return objs
