"""The platform's bucket points and areas for other ground stations, sans-IO.

Two ways a ground station can draw them (``bridge.router.beacon`` sends what this computes):

- **named values**: ``named_values(targets, antenna)`` gives NAMED_VALUE_FLOAT pairs, the
  offsets in metres north and east of the platform's antenna (the beacon's own
  GLOBAL_POSITION_INT) of each bucket point (``PT1_N``, ``PT1_E`` ... ``PT8_E``) and of the
  centre of each area (``PICK_N``, ``PICK_E``, ``DROP_N``, ``DROP_E``). Metres, not degrees:
  a float32 latitude is only good to about half a metre, and the points are 0.6 m apart.
- **a fence and a rally set**, on request, by the mission protocol's download
  (``PlanServer``): MISSION_REQUEST_LIST addressed to the platform's system is answered with
  MISSION_COUNT, each MISSION_REQUEST_INT (or the deprecated MISSION_REQUEST) with
  MISSION_ITEM_INT, and the client's MISSION_ACK ends it. The fence (MAV_MISSION_TYPE_FENCE)
  is the two areas as inclusion polygons (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, four
  vertices each, one inclusion group per area); the rally set (MAV_MISSION_TYPE_RALLY) is the
  eight bucket points (MAV_CMD_NAV_RALLY_POINT at the antenna's altitude), point 1 first; the
  flight plan (MAV_MISSION_TYPE_MISSION) is empty. A download is a snapshot taken at its
  MISSION_REQUEST_LIST, so its items agree with each other while the platform moves; a ground
  station redraws by asking again. Uploads and clears are denied (MISSION_ACK
  MAV_MISSION_DENIED): the platform's points come from the platform.

An area is drawn as the console draws it (``gcs.console.mapdraw``): a rectangle of
``AREA_LENGTH_M`` along the heading by ``AREA_WIDTH_M`` round the centre of its four points.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Final

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol import Targets
from protocol.geodesy import body_to_ned, flat_earth_offset, flat_earth_point

M = mavlink
LatLon = tuple[float, float]
AREA_LENGTH_M: Final = 2.4  # along the platform's heading
AREA_WIDTH_M: Final = 1.2
#: Downloads in progress kept at once (one per client and plan type; the oldest goes first).
MAX_DOWNLOADS: Final = 16
_UPLOADS: Final = frozenset(
    {"MISSION_COUNT", "MISSION_ITEM", "MISSION_ITEM_INT", "MISSION_CLEAR_ALL",
     "MISSION_WRITE_PARTIAL_LIST"}
)  # fmt: skip
_REQUESTS: Final = frozenset({"MISSION_REQUEST_INT", "MISSION_REQUEST"})


@dataclass(frozen=True, slots=True)
class PlanItem:
    """One mission item of a fence or rally set, in degrees and metres."""

    command: int
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    param1: float = 0.0
    param2: float = 0.0


def _centre(points: tuple[LatLon, ...]) -> LatLon:
    return (sum(p[0] for p in points) / len(points), sum(p[1] for p in points) / len(points))


def area_corners(points: tuple[LatLon, ...], heading_deg: float) -> list[LatLon]:
    """The area round ``points``: front-left, front-right, rear-right, rear-left."""
    lat0, lon0 = _centre(points)
    corners = []
    for forward, right in ((1, -1), (1, 1), (-1, 1), (-1, -1)):
        north, east = body_to_ned(
            forward * AREA_LENGTH_M / 2, right * AREA_WIDTH_M / 2, heading_deg
        )
        corners.append(flat_earth_point(lat0, lon0, north, east))
    return corners


def named_values(targets: Targets, antenna: LatLon) -> list[tuple[str, float]]:
    """(name, metres) of each bucket point and area centre, north and east of ``antenna``."""
    out: list[tuple[str, float]] = []
    places = [(f"PT{i + 1}", p) for i, p in enumerate(targets.points)]
    places += [("PICK", _centre(targets.points[:4])), ("DROP", _centre(targets.points[4:]))]
    for name, (lat, lon) in places:
        north, east = flat_earth_offset(antenna[0], antenna[1], lat, lon)
        out += [(f"{name}_N", north), (f"{name}_E", east)]
    return out


def plan_items(mission_type: int, targets: Targets | None, alt_m: float) -> list[PlanItem]:
    """The items of one plan type for the platform as ``targets`` places it."""
    if targets is None or mission_type == M.MAV_MISSION_TYPE_MISSION:
        return []
    if mission_type == M.MAV_MISSION_TYPE_RALLY:
        return [PlanItem(M.MAV_CMD_NAV_RALLY_POINT, lat, lon, alt_m) for lat, lon in targets.points]
    if mission_type == M.MAV_MISSION_TYPE_FENCE:
        vertex = M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
        return [
            PlanItem(vertex, lat, lon, 0.0, param1=4, param2=group)
            for group, points in enumerate((targets.points[:4], targets.points[4:]))
            for lat, lon in area_corners(points, targets.heading_deg)
        ]
    return []


class PlanServer:
    """The download side of the mission protocol for the platform's plans.

    ``answer(msg, targets, alt_m)`` takes one message addressed to the platform and returns
    the replies (pymavlink messages encoded with ``mav``, to be packed and sent by the caller).
    """

    def __init__(self, mav: Any) -> None:
        self.mav = mav
        self._downloads: OrderedDict[tuple[int, int, int], list[PlanItem]] = OrderedDict()
        self.served = 0  # items sent

    def answer(self, msg: Any, targets: Targets | None, alt_m: float) -> list[Any]:
        kind = msg.get_type()
        client = (int(msg.get_srcSystem()), int(msg.get_srcComponent()))
        mission_type = int(getattr(msg, "mission_type", 0))
        key = (*client, mission_type)
        if kind == "MISSION_REQUEST_LIST":
            items = self._start(key, plan_items(mission_type, targets, alt_m))
            return [self.mav.mission_count_encode(*client, len(items), mission_type)]
        if kind in _REQUESTS:
            if key in self._downloads:
                items = self._downloads[key]
            else:  # no MISSION_REQUEST_LIST first (or forgotten): a snapshot of now
                items = self._start(key, plan_items(mission_type, targets, alt_m))
            if not 0 <= msg.seq < len(items):
                return [self._ack(client, M.MAV_MISSION_INVALID_SEQUENCE, mission_type)]
            self.served += 1
            return [self._item(client, msg.seq, items[msg.seq], mission_type)]
        if kind == "MISSION_ACK":
            self._downloads.pop(key, None)
            return []
        if kind in _UPLOADS:
            return [self._ack(client, M.MAV_MISSION_DENIED, mission_type)]
        return []

    def _start(self, key: tuple[int, int, int], items: list[PlanItem]) -> list[PlanItem]:
        self._downloads.pop(key, None)
        self._downloads[key] = items
        while len(self._downloads) > MAX_DOWNLOADS:
            self._downloads.popitem(last=False)
        return items

    def _item(self, client: tuple[int, int], seq: int, item: PlanItem, mission_type: int) -> Any:
        return self.mav.mission_item_int_encode(
            *client, seq, M.MAV_FRAME_GLOBAL_INT, item.command, 0, 1,
            item.param1, item.param2, 0.0, 0.0,
            round(item.lat_deg * 1e7), round(item.lon_deg * 1e7), item.alt_m, mission_type,
        )  # fmt: skip

    def _ack(self, client: tuple[int, int], result: int, mission_type: int) -> Any:
        return self.mav.mission_ack_encode(*client, result, mission_type)
