"""visualization_msgs markers of the simulator, for RViz and Foxglove's 3D panel.

Two latched MarkerArray topics (transient local, qos.MARKERS: a late viewer gets the latest):

- ``glider_markers``: the glider drawn in ``base_link`` (hull, wings, fin; ``frame_locked``, so
  it rides on /tf) and the path so far in ``odom``, one point every ``PATH_STEP`` s of sim
  time, republished with each new point;
- ``mission_markers`` in ``odom``: the operating depth band [d_min, d_max] (eq. 4.1) as two
  translucent planes, and once guidance reports a target, the target and in 3D the proximity
  cylinder (eq. 4.6) around it, from the surface down to d_max.

Positions are ENU (z up: depth d is z = -d), sizes in m.  The drawing sizes of the glider
are nominal (the model has no geometry; a Slocum-like 1.5 m hull with a 1 m wing span).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from glider_msgs.msg import GuidanceStatus
from rclpy.node import Node
from visualization_msgs.msg import Marker, MarkerArray

from glider_ros.model.guidance import GuidanceConfig
from glider_ros.ros import qos
from glider_ros.ros.conversions import ns_to_stamp, stamp_to_ns

GLIDER_TOPIC = 'glider_markers'
MISSION_TOPIC = 'mission_markers'
PATH_STEP = 10.0  # s of sim time between two points of the drawn path
HULL_LENGTH, HULL_DIAMETER = 1.5, 0.2  # m, drawing only
WING_SPAN, WING_CHORD, WING_THICKNESS = 1.0, 0.15, 0.01  # m, drawing only
FIN_HEIGHT, FIN_CHORD = 0.25, 0.12  # m, drawing only
BAND_MARGIN = 100.0  # m: the depth-band planes reach this far beyond start and target
TARGET_DIAMETER = 4.0  # m, drawing of the target point
_HALF = math.sqrt(0.5)

Rgba = tuple[float, float, float, float]
HULL_RGBA: Rgba = (1.0, 0.85, 0.1, 1.0)
WING_RGBA: Rgba = (0.2, 0.2, 0.2, 1.0)
PATH_RGBA: Rgba = (0.1, 0.6, 1.0, 1.0)
TARGET_RGBA: Rgba = (1.0, 0.1, 0.1, 1.0)
CYLINDER_RGBA: Rgba = (1.0, 0.4, 0.1, 0.25)
BAND_RGBA: Rgba = (0.3, 0.9, 0.5, 0.15)


def _marker(frame: str, ns: str, mid: int, kind: int, scale: Sequence[float], rgba: Rgba,
            position: Sequence[float] = (0.0, 0.0, 0.0),
            orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
            stamp: Time | None = None) -> Marker:
    m = Marker()
    m.header.frame_id = frame
    if stamp is not None:
        m.header.stamp = stamp
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    p, q = m.pose.position, m.pose.orientation
    p.x, p.y, p.z = (float(c) for c in position)
    q.x, q.y, q.z, q.w = (float(c) for c in orientation)
    m.scale.x, m.scale.y, m.scale.z = (float(c) for c in scale)
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    return m


def glider_body(base_frame: str) -> list[Marker]:
    """Hull (cylinder along x), wings (flat box across y) and fin, in ``base_frame`` (FLU)."""
    along_x = (0.0, _HALF, 0.0, _HALF)  # a cylinder's axis is z: a quarter turn about y
    parts = [
        _marker(base_frame, 'glider', 0, Marker.CYLINDER,
                (HULL_DIAMETER, HULL_DIAMETER, HULL_LENGTH), HULL_RGBA, orientation=along_x),
        _marker(base_frame, 'glider', 1, Marker.CUBE,
                (WING_CHORD, WING_SPAN, WING_THICKNESS), WING_RGBA),
        _marker(base_frame, 'glider', 2, Marker.CUBE,
                (FIN_CHORD, WING_THICKNESS, FIN_HEIGHT), WING_RGBA,
                position=(-0.4 * HULL_LENGTH, 0.0, 0.5 * (HULL_DIAMETER + FIN_HEIGHT))),
    ]
    for m in parts:
        m.frame_locked = True  # re-drawn at the latest base_link pose
    return parts


def path_line(frame: str, points: Sequence[Point]) -> Marker:
    """The path so far as a line strip in ``frame`` (ENU points, m)."""
    m = _marker(frame, 'path', 0, Marker.LINE_STRIP, (0.5, 0.0, 0.0), PATH_RGBA)
    m.points = list(points)
    return m


def mission_markers(frame: str, cfg: GuidanceConfig, planar: bool,
                    start_enu: Sequence[float], target_enu: Sequence[float] | None,
                    stamp: Time | None = None) -> list[Marker]:
    """Depth band, and with a target: the target and (3D) the proximity cylinder, ENU."""
    xs = [start_enu[0]] + ([target_enu[0]] if target_enu is not None else [])
    ys = [start_enu[1]] + ([target_enu[1]] if target_enu is not None else [])
    cx, cy = 0.5 * (min(xs) + max(xs)), 0.5 * (min(ys) + max(ys))
    sx = max(xs) - min(xs) + 2 * BAND_MARGIN
    sy = max(ys) - min(ys) + 2 * BAND_MARGIN
    out = [_marker(frame, 'depth_band', i, Marker.CUBE, (sx, sy, 0.01), BAND_RGBA,
                   position=(cx, cy, -depth), stamp=stamp)
           for i, depth in enumerate((cfg.d_min, cfg.d_max))]
    if target_enu is None:
        return out
    out.append(_marker(frame, 'target', 0, Marker.SPHERE, (TARGET_DIAMETER,) * 3, TARGET_RGBA,
                       position=target_enu, stamp=stamp))
    if not planar:
        r = cfg.cylinder_radius
        out.append(_marker(frame, 'proximity_cylinder', 0, Marker.CYLINDER,
                           (2 * r, 2 * r, cfg.d_max), CYLINDER_RGBA,
                           position=(target_enu[0], target_enu[1], -0.5 * cfg.d_max),
                           stamp=stamp))
    return out


class MarkerPublisher:
    """The simulator's two marker topics (module docstring).

    Call :meth:`on_state` with every published ``odom``'s stamp and position and
    :meth:`on_status` with every
    ``guidance_status``; both publish only when the drawing changes.
    """

    def __init__(self, node: Node, cfg: GuidanceConfig, planar: bool, odom_frame: str,
                 base_frame: str) -> None:
        self._cfg, self._planar, self._frame = cfg, planar, odom_frame
        self._body = glider_body(base_frame)
        self._path: list[Point] = []
        self._next_ns = 0
        self._next_target_ns = 0  # a moving target is redrawn once per PATH_STEP
        self._start: tuple[float, float, float] | None = None
        self._target: tuple[float, float, float] | None = None
        self._pub_glider = node.create_publisher(MarkerArray, GLIDER_TOPIC, qos.MARKERS)
        self._pub_mission = node.create_publisher(MarkerArray, MISSION_TOPIC, qos.MARKERS)

    def on_state(self, t_ns: int, position: Sequence[float]) -> None:
        """A state at ``t_ns`` (ns), ``position`` ENU (m): add a path point when PATH_STEP of
        sim time has passed; draw the band at first."""
        x, y, z = (float(c) for c in position)
        if self._start is None:
            self._start = (x, y, z)
            self._publish_mission(ns_to_stamp(t_ns))
        if t_ns < self._next_ns:
            return
        self._next_ns = t_ns + round(PATH_STEP * 1e9)
        self._path.append(Point(x=x, y=y, z=z))
        self._pub_glider.publish(MarkerArray(markers=[*self._body,
                                                      path_line(self._frame, self._path)]))

    def on_status(self, msg: GuidanceStatus) -> None:
        """Redraw the mission when guidance reports a new target: at once with an event
        (set, re-planned, the next waypoint); one that moves without (drifting with the
        current: a new one every status) at most once per PATH_STEP of sim time, as the path
        (a redraw every status filled the latched history faster than a starved recorder
        took it)."""
        if not msg.target.header.frame_id:
            return  # no target yet
        p = msg.target.point
        target = (p.x, p.y, p.z)
        t_ns = stamp_to_ns(msg.header.stamp)
        if target == self._target or self._start is None or (
                not msg.events and t_ns < self._next_target_ns):
            return
        self._target = target
        self._next_target_ns = t_ns + round(PATH_STEP * 1e9)
        self._publish_mission(msg.header.stamp)

    def _publish_mission(self, stamp: Time) -> None:
        assert self._start is not None
        self._pub_mission.publish(MarkerArray(markers=mission_markers(
            self._frame, self._cfg, self._planar, self._start, self._target, stamp)))
