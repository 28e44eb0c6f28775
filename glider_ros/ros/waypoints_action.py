"""The ``follow_waypoints`` action (glider_msgs/action/FollowWaypoints) <-> the model's mission.

:func:`plan_from_goal` checks a goal and turns it into a
:class:`~glider_ros.model.mission.MissionPlan` (or raises :class:`ConversionError` with the
reason: an empty list, a waypoint that does not convert, names or radii of the wrong length,
a bad radius or dive band, an unknown surfacing rule); :func:`feedback_msg` and
:func:`result_msg` read the :class:`~glider_ros.model.waypoint_guidance.WaypointGuidance`;
:func:`plan_msgs` are the plan in flight as the guidance publishes it (``mission_path``,
``mission_legs``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from geometry_msgs.msg import PoseStamped
from glider_msgs.action import FollowWaypoints
from nav_msgs.msg import Path
from std_msgs.msg import String

from glider_ros.model.geo import Datum
from glider_ros.model.mission import Leg, MissionPlan, Surfacing, Waypoint
from glider_ros.model.outcome import Outcome, OutcomeReason
from glider_ros.model.waypoint_guidance import WaypointGuidance
from glider_ros.model.waypoint_metrics import legs_to_text
from glider_ros.ros.conversions import ConversionError, ned_to_enu, ns_to_stamp, target_to_ned

__all__ = ["feedback_msg", "goal_from_plan", "legs_text", "outcome_text", "plan_from_goal",
           "plan_msgs", "result_msg"]

Goal = FollowWaypoints.Goal
#: the goal's surfacing numbers and the mission file's rules
SURFACING = {Goal.SURFACING_NEVER: "never", Goal.SURFACING_EACH_WAYPOINT: "each_waypoint",
             Goal.SURFACING_EVERY: "every"}


def plan_from_goal(goal: Goal, enu_frame: str, ned_frame: str, datum: Datum | None,
                   cylinder_radius: float) -> tuple[MissionPlan, tuple[float, float] | None]:
    """(the mission, its dive band or None for the scenario's) of ``goal``.

    Raises
    ------
    ConversionError
        Why the goal is refused (one line).
    """
    n = len(goal.waypoints)
    if n == 0:
        raise ConversionError("the waypoint list is empty")
    for what, seq in (("names", goal.names), ("arrival_radii", goal.arrival_radii)):
        if len(seq) not in (0, n):
            raise ConversionError(f"{what} has {len(seq)} entries for {n} waypoints")
    default = goal.arrival_radius if goal.arrival_radius != 0.0 else cylinder_radius
    if not (math.isfinite(default) and default > 0.0):
        raise ConversionError(f"arrival_radius must be > 0 m (got {goal.arrival_radius:g})")
    waypoints = []
    for i, p in enumerate(goal.waypoints):
        try:
            north, east, _ = target_to_ned(p, enu_frame, ned_frame, datum)
        except ConversionError as exc:
            raise ConversionError(f"waypoint {i}: {exc}") from None
        radius = goal.arrival_radii[i] if goal.arrival_radii else None
        if radius is not None and not (math.isfinite(radius) and radius > 0.0):
            raise ConversionError(f"waypoint {i}: arrival radius must be > 0 m (got "
                                  f"{radius:g})")
        waypoints.append(Waypoint(north, east, "odom_ned", radius,
                                  goal.names[i] if goal.names else ""))
    band = None
    if goal.d_min != 0.0 or goal.d_max != 0.0:
        if not (math.isfinite(goal.d_min) and math.isfinite(goal.d_max)
                and 0.0 <= goal.d_min < goal.d_max):
            raise ConversionError(f"dive band needs 0 <= d_min < d_max (got {goal.d_min:g}, "
                                  f"{goal.d_max:g})")
        band = (goal.d_min, goal.d_max)
    rule = SURFACING.get(goal.surfacing)
    if rule is None:
        raise ConversionError(f"surfacing {goal.surfacing}: not a SURFACING_* value")
    every = goal.surface_every if rule == "every" else 0.0
    if rule == "every" and not (math.isfinite(every) and every > 0.0):
        raise ConversionError(f"surfacing every needs surface_every > 0 s (got "
                              f"{goal.surface_every:g})")
    return MissionPlan("follow_waypoints", tuple(waypoints), default, loops=max(1, goal.loops),
                       surfacing=Surfacing(rule, every)), band


def goal_from_plan(plan: MissionPlan, datum: Datum | None,
                   band: tuple[float, float] | None = None) -> Goal:
    """The goal that flies ``plan``: waypoints in odom_ned (WGS84 ones converted about
    ``datum``, or the plan's; without either they go as wgs84 points for the guidance's), in
    the dive band ``band`` (m), else the plan's (none: the guidance's scenario band)."""
    from geometry_msgs.msg import PointStamped

    goal = Goal()
    datum = datum or plan.datum
    for w in plan.waypoints:
        p = PointStamped()
        if w.frame == "wgs84" and datum is None:
            p.header.frame_id = "wgs84"
            p.point.x, p.point.y = w.x, w.y
        else:
            north, east = w.ned(datum)
            p.header.frame_id = "odom_ned"
            p.point.x, p.point.y = float(north), float(east)
        goal.waypoints.append(p)
        goal.names.append(w.name)
    radii = [w.arrival_radius for w in plan.waypoints]
    if any(r is not None for r in radii):
        goal.arrival_radii = [float(plan.arrival_radius if r is None else r) for r in radii]
    goal.arrival_radius = float(plan.arrival_radius)
    goal.loops = plan.loops
    goal.surfacing = next(k for k, v in SURFACING.items() if v == plan.surfacing.rule)
    goal.surface_every = float(plan.surfacing.every_s)
    band = band if band is not None else plan.dive_band
    if band is not None:
        goal.d_min, goal.d_max = (float(v) for v in band)
    return goal


def plan_msgs(legs: Sequence[Leg], start_ne: tuple[float, float], t: float,
              frame_id: str) -> tuple[Path, String]:
    """The plan in flight: one pass of its ``legs`` (none: no waypoint mission).

    A nav_msgs/Path in ``frame_id`` (the odom ENU frame) stamped ``t`` (s, sim time), a
    pose per waypoint at the surface, heading along the leg from ``start_ne`` (north, east
    m) or the waypoint before, for RViz and Foxglove; and a std_msgs/String of the legs as
    :func:`~glider_ros.model.waypoint_metrics.legs_to_text` writes them (index, name, north,
    east, arrival radius), what the bag analysis reads (``[]``: none).
    """
    path = Path()
    path.header.frame_id = frame_id
    path.header.stamp = ns_to_stamp(round(t * 1e9))
    prev = start_ne
    for leg in legs:
        pose = PoseStamped()
        pose.header = path.header
        east, north, up = ned_to_enu((leg.north, leg.east, 0.0))
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = east, north, up
        yaw = math.atan2(leg.north - prev[0], leg.east - prev[1])  # ENU, from east
        pose.pose.orientation.z, pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        path.poses.append(pose)
        prev = (leg.north, leg.east)
    return path, String(data=legs_to_text(legs))


def feedback_msg(g: WaypointGuidance, water_speed: float,
                 out: FollowWaypoints.Feedback | None = None) -> FollowWaypoints.Feedback:
    """The feedback of the mission in flight (distance, bearing and ETA to the active
    waypoint at the horizontal speed ``water_speed`` m/s)."""
    fb = out if out is not None else FollowWaypoints.Feedback()
    leg = g.leg
    fb.leg = g.leg_number
    fb.waypoint_index = leg.index if leg is not None else 0
    fb.waypoint_name = leg.name if leg is not None else ""
    fb.distance = float(g.distance_to_target)
    fb.bearing = math.nan
    if leg is not None and g.position_ne is not None:
        fb.bearing = math.atan2(leg.east - g.position_ne[1], leg.north - g.position_ne[0])
    fb.eta = fb.distance / water_speed if water_speed > 0.0 else math.nan
    fb.mode = int(g.mode)
    fb.mission_state = int(g.mission_state)
    fb.surfacings = g.surfacings
    return fb


def result_msg(g: WaypointGuidance, message: str,
               outcome: tuple[Outcome, OutcomeReason] | None = None) -> FollowWaypoints.Result:
    """The result of the mission ``g`` flew (its outcome, or ``outcome``), per leg begun."""
    res = FollowWaypoints.Result()
    o, r = outcome if outcome is not None else (g.outcome, g.outcome_reason)
    res.outcome, res.outcome_reason = int(o), int(r)
    res.message = message
    reached = {a["leg"]: a["t_s"] for a in g.arrivals}
    res.leg_waypoint = [leg.index for leg in g.legs]
    res.closest_approach = [float(c) for c in g.closest]
    res.reached_time = [float(reached.get(k, math.nan)) for k in range(len(g.legs))]
    return res


def outcome_text(result: FollowWaypoints.Result) -> str:
    """'reached', 'aborted (cancelled)', ... of a result (GuidanceStatus numbers)."""
    try:
        text = Outcome(result.outcome).name.lower()
        reason = OutcomeReason(result.outcome_reason)
    except ValueError:
        return f"outcome {result.outcome}"
    return text if reason == OutcomeReason.NONE else f"{text} ({reason.name.lower()})"


def legs_text(result: FollowWaypoints.Result, names: Sequence[str] = ()) -> list[str]:
    """One line per leg of a result: waypoint, closest approach, reached time."""
    out = []
    for k, (i, d, t) in enumerate(zip(result.leg_waypoint, result.closest_approach,
                                      result.reached_time, strict=True)):
        name = names[i] if i < len(names) and names[i] else f"wp{i}"
        when = "not reached" if math.isnan(t) else f"reached at t = {t:.1f} s"
        out.append(f"  leg {k}: {name} closest {d:.2f} m, {when}")
    return out
