"""The thesis' 3D guidance over a sequence of waypoints (docs/MISSIONS.md "Guidance").

Between consecutive waypoints the glider flies the 3D guidance of thesis §4.2 to the active
waypoint: boundary check with memory in the dive band (eq. 4.1 inside 4.7), heading held to
the line of sight (§4.2.3, the crab angle in moving water). A waypoint is reached when the
horizontal distance to it is within its arrival radius; the next one becomes active at once,
the depth phase goes on (a climb keeps climbing) and, when the heading error to the new line
of sight exceeds ``turn_tolerance``, the line-of-sight turn of eq. 4.8 starts (mode TURN on
down legs; on an up leg the heading law turns the glider with its sign flipped, pitfall 5).
Only the last waypoint has the proximity cylinder (eq. 4.6, radius ``cylinder_radius``, no
wider than its arrival radius) and the upward spiral to the surface (eq. 4.7): its entry is
the mission's REACHED. A single target (``set_target``) is a one-waypoint mission, flown
exactly as :class:`~glider_ros.model.guidance.Guidance3D` flies it. A new mission preempts the
one in flight and re-plans from where the glider is.

Surfacing at each waypoint (the policy's ``at_waypoints``, a mission's ``surfacing:
each_waypoint``): every waypoint, the last too, is not passed under water but surfaced at
(no proximity cylinder, no spiral). The
glider begins the climb to the surface (mode SURFACE, the heading of that moment held) once
the horizontal distance to the waypoint is within the climb's own horizontal run from the
depth z (:meth:`WaypointGuidance.climb_run`: z / tan ξ_up, scaled by the speed made good in
moving water), so that it broaches at the waypoint, floats, waits for a GPS fix (the
surface phase), and there decides: the waypoint is **reached** if the position after the fix
is within its arrival radius, and the glider dives toward the next (at the last the
mission is REACHED and complete there); otherwise (the dead reckoning was off) it dives
toward the same waypoint again (event ``waypoint_retry``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Iterator
from typing import Any

from glider_ros.model.current_guidance import crab_course
from glider_ros.model.guidance import (
    GlideMode,
    GlideTable,
    Guidance3D,
    GuidanceConfig,
    MissionState,
    Setpoint,
    SurfacingPolicy,
    position_ned,
)
from glider_ros.model.mission import Leg
from glider_ros.model.outcome import Outcome, OutcomeReason

__all__ = ["WaypointGuidance", "single_leg"]


def single_leg(target_ned: tuple[float, float, float], cylinder_radius: float) -> Leg:
    """The one leg of a single-target mission (arrival = the proximity cylinder)."""
    return Leg(0, float(target_ned[0]), float(target_ned[1]), cylinder_radius, "target", True)


class WaypointGuidance(Guidance3D):
    """:class:`~glider_ros.model.guidance.Guidance3D` over a route of legs (module docstring).

    Attributes
    ----------
    leg : Leg or None
        The active leg.
    leg_number : int
        Legs begun so far minus one (0 on the first leg).
    legs : list of Leg
        The legs begun so far, in order.
    arrivals : list of dict
        Per reached waypoint: ``leg``, ``index``, ``name``, ``t_s``, ``distance_m``,
        ``position_ne`` (m).
    closest : list of float
        Per leg begun, the smallest horizontal distance (m) to its waypoint the guidance
        sampled while it was active.
    """

    def __init__(self, cfg: GuidanceConfig, table: GlideTable,
                 policy: SurfacingPolicy | None = None) -> None:
        super().__init__(cfg, table, policy)
        self.leg: Leg | None = None
        self.leg_number = 0
        self.legs: list[Leg] = []
        self.arrivals: list[dict[str, Any]] = []
        self.closest: list[float] = []
        self.position_ne: tuple[float, float] | None = None  # m, the latest position seen
        self.base_cfg = cfg  # the scenario's; a mission may fly another dive band
        self.base_policy = policy  # the scenario's; a mission may surface otherwise
        self._for_waypoint = False  # the surfacing in progress is the active waypoint's
        self.single = True  # a single target: its events are Guidance3D's, no waypoint ones
        self._route: Iterator[Leg] = iter(())

    def set_mission(self, t: float, route: Iterable[Leg], state: Any,
                    band: tuple[float, float] | None = None,
                    policy: SurfacingPolicy | None = None, single: bool = False) -> None:
        """Start (or preempt with) the mission of ``route`` from the current ``state``, in
        the dive band ``band`` (d_min, d_max m; None: the scenario's), surfacing by
        ``policy`` (None: the scenario's); ``single``: a single target's."""
        self._route = iter(route)
        first = next(self._route, None)
        if first is None:
            raise ValueError("a mission needs at least one leg")
        self.cfg = self.base_cfg if band is None else dataclasses.replace(
            self.base_cfg, d_min=band[0], d_max=band[1])
        self.policy = self.base_policy if policy is None else policy
        self._for_waypoint = False
        self.leg_number = 0
        self.legs = []
        self.arrivals = []
        self.closest = []
        self.single = single
        self._begin(first)
        Guidance3D.set_target(self, t, (first.north, first.east, 0.0), state)

    def set_target(self, t: float, target_ned: tuple[float, float, float], state: Any) -> None:
        """A single target: the one-waypoint mission to ``target_ned`` (NED m, on the
        surface)."""
        self.set_mission(t, [single_leg(target_ned, self.cfg.cylinder_radius)], state,
                         single=True)

    def cancel(self, t: float) -> None:
        """End the mission in flight: ABORTED (CANCELLED), the upward straight glide to the
        surface, then COMPLETE there."""
        if not self._in_mission() or self.mission_state == MissionState.COMPLETE:
            return
        self._emit(t, "cancelled", leg=self.leg_number)
        self._decide(Outcome.ABORTED, OutcomeReason.CANCELLED)
        self._set_mode(t, GlideMode.SURFACE)
        self._setpoint = self.abort_setpoint()

    @property
    def surfacings(self) -> int:
        """Climbs to the surface for a fix so far."""
        return sum(1 for e in self.events if e.kind == "surfacing")

    def _begin(self, leg: Leg) -> None:
        self.leg = leg
        self.legs.append(leg)
        self.closest.append(math.inf)
        self.final_leg = leg.last and not self.at_waypoints
        self.cylinder_radius = min(self.cfg.cylinder_radius, leg.arrival_radius)

    def _arrived(self, t: float, x: float, y: float) -> None:
        leg = self.leg
        assert leg is not None
        d = math.hypot(leg.north - x, leg.east - y)
        record = {"leg": self.leg_number, "index": leg.index, "name": leg.name, "t_s": t,
                  "distance_m": d, "position_ne": (x, y)}
        self.arrivals.append(record)
        if not self.single:
            self._emit(t, "waypoint_reached", **record)

    def _next_leg(self, t: float, state: Any) -> None:
        """The active waypoint is reached at ``state``: on to the next one."""
        self._arrived(t, *position_ned(state)[:2])
        nxt = next(self._route)  # a leg that is not last has a successor
        self.leg_number += 1
        self._begin(nxt)
        err = self.retarget(t, (nxt.north, nxt.east, 0.0), state)
        self._emit(t, "next_waypoint", leg=self.leg_number, index=nxt.index,
                   name=nxt.name, heading_error_deg=math.degrees(err))

    def climb_run(self, t: float, state: Any) -> float:
        """Horizontal distance over ground (m) of a straight climb to the surface from the
        depth of ``state`` toward the active waypoint: z / tan ξ_up through the water, in
        moving water scaled by the speed made good along the line of sight over the
        speed through the water (the estimate flown, :func:`crab_course`)."""
        north, east, down = position_ned(state)
        run = max(down, 0.0) / math.tan(self.cfg.xi_up)
        if self.estimate is None or self.water_speed <= 0.0:
            return run
        cn, ce = self.estimate.velocity(t, north, east, down)
        made_good = crab_course(self.course(state), self.water_speed, cn, ce).made_good
        return run * max(made_good, 0.0) / self.water_speed

    @property
    def at_waypoints(self) -> bool:
        """Whether the mission surfaces at its waypoints (not a single target)."""
        return not self.single and self.policy is not None and self.policy.at_waypoints

    def _before_dive(self, t: float, state: Any) -> bool:
        """After the fix of a surfacing, surfacing at waypoints: a fix within the arrival
        radius reaches the waypoint (on to the next; the last ends the mission here, False);
        the waypoint's own surfacing that ended outside it dives toward it again."""
        ours, self._for_waypoint = self._for_waypoint, False
        leg = self.leg
        if leg is None or not self.at_waypoints:
            return True
        north, east, _ = position_ned(state)
        d = math.hypot(leg.north - north, leg.east - east)
        if d <= leg.arrival_radius and leg.last:
            self._decide(Outcome.REACHED, miss_distance=d)
            return False
        if d <= leg.arrival_radius:
            self._next_leg(t, state)
        elif ours:
            self._emit(t, "waypoint_retry", leg=self.leg_number, index=leg.index,
                       name=leg.name, distance_m=d)
        return True

    def update(self, t: float, state: Any) -> Setpoint:
        """One guidance step at t (s): the next waypoint once the active one is reached
        (or, surfacing at waypoints, the climb to it), then the 3D guidance to it."""
        leg = self.leg
        north, east, down = position_ned(state)
        self.position_ne = (north, east)
        if leg is not None and self.mission_state in (MissionState.TRANSIT,
                                                      MissionState.SURFACING):
            # the climb counts: the last waypoint's spiral comes closest after the decision
            x, y = self.position_ne
            d = math.hypot(leg.north - x, leg.east - y)
            self.closest[-1] = min(self.closest[-1], d)
        if leg is not None and self.mission_state == MissionState.TRANSIT:
            if not self.at_waypoints:
                if not leg.last and d <= leg.arrival_radius:
                    self._next_leg(t, state)
            elif not self.to_surface and d <= self.climb_run(t, state):
                self._for_waypoint = True
                self.begin_surfacing(t, "waypoint", down, self.psi_d(state, t))
        was = self.outcome
        sp = super().update(t, state)
        if leg is not None and self.leg is leg and leg.last and was == Outcome.NONE \
                and self.outcome == Outcome.REACHED:
            self._arrived(t, north, east)
        return sp
