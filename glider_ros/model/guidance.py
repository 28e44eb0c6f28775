"""Guidance of the thesis' chapter 4: pure logic, no ROS.

2D (vertical plane, thesis §4.1): boundary check (eq. 4.1) + sector-of-sight with the
course-index memory u0 (eqs. 4.2–4.5), starting downwards (u0 = 2); once the target is
reached the glider glides up to the surface.

3D (thesis §4.2): boundary check + proximity cylinder (eqs. 4.6–4.7); inside the cylinder an
upward spiral that is kept until the surface (pitfall 6 of docs/PITFALLS.md: the helix is
wider than the cylinder, read literally 4.7 would dive again). A glider not facing the
target first turns with the line-of-sight law r_P2d = K·wrap(ψ_d − ψ) (eq. 4.8) while
gliding down (the boundary check holds in the turn too: at d_max it climbs on, turning);
during the whole transit the heading stays held (``hold_heading``; pitfall 4: without it a glider
that turned drifts off the line of sight), with the sign of K flipped on upward legs
(pitfall 5). The controller applies the heading law every control period from the
set-point's ψ_d, so the guidance may run slower. With the model integrated here the
sampled-data loop is stable at the 0.1 s period with or without the heading hold; a 0.2 s hold
is not, on upward glides (``bench/bench_closed_loop.py`` prints the margin).

Values the thesis lost, chosen here (config/slocum_3d.yaml): K = 0.02 m/rad with
|r_P2d| ≤ 0.02 m (``nonaligned_3d``: a 180° turn in ~515 s, roll at most ~34° while r_P2d is
saturated early in the turn, below 6° on the legs after it; with K = 0.04 the turn takes
~420 s but the held heading oscillates on the later legs with rolls up to ~80°); final-spiral
roll 25° (helix radius 24 m: the surfacing point lies within r + 2R of the target; larger
rolls leave the small-angle hydrodynamics, pitfall 6); the ballast speed V_d = 0.3 m/s at
ξ = −30° in 3D as in 2D (m_bd = 1.0373 kg, m_bu = 0.9627 kg).

"Target reached" in 2D (the thesis leaves it open): the range to the target stops decreasing
while it is below ``reach_radius`` (the closest approach of that pass: outcome ``REACHED``), or
— if the glider misses by more — it passes the vertical through the target (its along-track
coordinate crosses x_p: ``MISSED``, with the miss distance). Either ends the transit and starts
the upward glide to the surface. A target a planar glider cannot reach is ``UNREACHABLE`` as
soon as it is set (:meth:`Guidance2D.unreachable_reason`: behind it, or farther than
``reach_radius`` outside the wedge of its down and up glides) and the glider surfaces at once.
In 3D the target is ``REACHED`` on entering the proximity cylinder. The outcome numbers are
those of :mod:`glider_ros.model.outcome`.

Each course index maps to a straight-glide (or spiral) equilibrium computed once, outside this
module, into a :class:`GlideTable` (see ``glider_ros.model.simulate.build_glide_set``): the
same ballast for all down glides and for all up glides (m_0 keeps its magnitude), r_P3 fixed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from enum import IntEnum
from typing import Any

from glider_ros.model.current import Current
from glider_ros.model.current_guidance import band_mean_current, crab_course, ground_path_angle
from glider_ros.model.dynamics import X2_POSITION, X3_POSITION, X3_QUATERNION
from glider_ros.model.frames import wrap_angle
from glider_ros.model.outcome import Outcome, OutcomeReason
from glider_ros.model.params import NON_NEGATIVE, POSITIVE, GliderConfigError, param

__all__ = [
    "BAND_OVERSHOOT_M",
    "GlideMode",
    "GlideTable",
    "Guidance2D",
    "Guidance3D",
    "GuidanceConfig",
    "GuidanceEvent",
    "MissionState",
    "ScheduleGuidance",
    "Setpoint",
    "SurfacingPolicy",
    "make_guidance",
    "position_ned",
    "position_xz",
]

#: m: how far the depth may leave [d_min, d_max] after a leg switch, in every mode (the glide
#: turns over within this; measured at most 0.94 m over the scenarios, test_depth_band.py)
BAND_OVERSHOOT_M = 1.0

REACH_CHECK_PERIOD = 30.0  # s between checks of the target's reachability against the current


def position_ned(state: Any) -> tuple[float, float, float]:
    """Position (north, east, down) (m) of a 3D state X3, as floats."""
    north, east, down = state[X3_POSITION]
    return float(north), float(east), float(down)


def position_xz(state: Any) -> tuple[float, float]:
    """Position (x, z) (m; x north, z down) of a planar state X2, as floats."""
    x, z = state[X2_POSITION]
    return float(x), float(z)


class GlideMode(IntEnum):
    """Course of the glider; same numbers as the GlideSetpoint MODE_* constants."""

    HOLD = 0  # no mission: hold the current trim
    UP = 1  # thesis course index u = 1: upward straight glide
    DOWN = 2  # u = 2: downward straight glide
    SPIRAL_UP = 3  # u = 3: upward spiral to the surface
    TURN = 4  # initial line-of-sight turn (eq. 4.8) while gliding down
    SURFACE = 5  # after the target: upward straight glide to the surface (2D)


class MissionState(IntEnum):
    """Mission state, as in GuidanceStatus."""

    IDLE = 0
    TRANSIT = 1
    SURFACING = 2
    COMPLETE = 3


@dataclass(frozen=True)
class Setpoint:
    """What the guidance asks the controller for (one glide equilibrium).

    Attributes
    ----------
    mode : GlideMode
    xi_d : float
        Glide path angle, rad, positive up.
    r_p_d : tuple of float
        Equilibrium movable-mass position, m, body FRD.
    m_b_d : float
        Ballast set-point, kg.
    psi_d : float
        Desired heading (NED yaw), rad.
    hold_heading : bool
        The controller adds r_P2d += sign·K·wrap(ψ_d − ψ) each period, sign −1 on upward
        glides (ξ_d > 0), +1 otherwise (thesis eq. 4.8, pitfall 5).
    heading_gain : float
        K of eq. 4.8, m/rad.
    """

    mode: GlideMode
    xi_d: float
    r_p_d: tuple[float, float, float]
    m_b_d: float
    psi_d: float = 0.0
    hold_heading: bool = False
    heading_gain: float = 0.0


@dataclass(frozen=True)
class GlideTable:
    """Equilibrium set-points of the course indices: (ξ_d rad, r_P m body FRD, m_b kg).

    ``spiral`` is None in 2D.
    """

    down: tuple[float, tuple[float, float, float], float]
    up: tuple[float, tuple[float, float, float], float]
    spiral: tuple[float, tuple[float, float, float], float] | None = None


def _radians(field_deg: str, doc: str) -> property:
    """Read-only property giving the degree field ``field_deg`` in radians."""
    return property(lambda self: math.radians(getattr(self, field_deg)), doc=doc)


@dataclass(frozen=True)
class GuidanceConfig:
    """The ``guidance:`` section of a parameter file (SI units; angles in degrees with a
    ``_deg`` suffix as people write them, radians through the properties)."""

    d_min: float = param("m", "upper depth boundary (eq. 4.1)", check=NON_NEGATIVE)
    d_max: float = param("m", "lower depth boundary (eq. 4.1)", check=POSITIVE)
    xi_up_deg: float = param("deg", "glide path angle of upward legs", check=POSITIVE)
    xi_down_deg: float = param("deg", "glide path angle of downward legs (negative)")
    r_p3: float = param("m", "fixed movable-mass position along e3")
    V_d: float = param("m/s", "speed fixing the down-glide ballast at xi_down", check=POSITIVE)
    theta_v1_deg: float = param("deg", "sector-of-sight upper ray (eq. 4.3)", default=30.0)
    theta_v2_deg: float = param("deg", "sector-of-sight lower ray (eq. 4.4)", default=-30.0)
    reach_radius: float = param(
        "m", "2D: target reached at the closest approach within this range", check=POSITIVE,
        default=2.0,
    )
    cylinder_radius: float = param(
        "m", "3D proximity cylinder radius (eq. 4.6)", check=POSITIVE, default=10.0
    )
    spiral_roll_deg: float = param("deg", "roll of the final upward spiral (3D)", default=25.0)
    heading_gain: float = param(
        "m/rad", "line-of-sight gain K of eq. 4.8", check=NON_NEGATIVE, default=0.02
    )
    turn_tolerance_deg: float = param(
        "deg", "turn complete below this heading error ...", check=POSITIVE, default=5.0
    )
    turn_rate_tolerance_deg_s: float = param(
        "deg/s", "... and below this turn rate", check=POSITIVE, default=0.5
    )
    surface_depth: float = param("m", "surfaced when z <= this (0 .. d_min)", check=NON_NEGATIVE,
                                 default=0.0)

    def __post_init__(self) -> None:
        if not self.d_min < self.d_max:
            raise GliderConfigError(f"need d_min < d_max, got {self.d_min}, {self.d_max}")
        if not self.surface_depth <= self.d_min:  # else each climb's top counts as surfaced
            raise GliderConfigError(f"need surface_depth <= d_min, got {self.surface_depth}, "
                                    f"{self.d_min}")
        if not self.xi_down_deg < 0.0:
            raise GliderConfigError(f"xi_down_deg must be < 0, got {self.xi_down_deg}")
        if not self.theta_v2_deg < self.theta_v1_deg:
            raise GliderConfigError("need theta_v2_deg < theta_v1_deg")

    # the same angles in rad, for the code
    xi_up = _radians("xi_up_deg", "Upward glide path angle, rad.")
    xi_down = _radians("xi_down_deg", "Downward glide path angle, rad.")
    theta_v1 = _radians("theta_v1_deg", "Sector-of-sight upper ray, rad.")
    theta_v2 = _radians("theta_v2_deg", "Sector-of-sight lower ray, rad.")
    spiral_roll = _radians("spiral_roll_deg", "Final-spiral roll, rad.")
    turn_tolerance = _radians("turn_tolerance_deg", "Heading error below which the turn is "
                              "complete, rad.")
    turn_rate_tolerance = _radians("turn_rate_tolerance_deg_s", "Turn rate below which the "
                                   "turn is complete, rad/s.")


@dataclass(frozen=True)
class SurfacingPolicy:
    """When a 3D glider surfaces for a GPS fix before the target (docs/MODEL.md "Surface
    phase"): at the first top of a climb after ``surface_every`` s of diving or once the
    navigation's 1-σ position error reaches ``max_position_sigma`` m (0 = never, each), and
    with ``at_waypoints`` at each waypoint of a mission but the last (docs/MISSIONS.md);
    after the first fix it waits ``surface_wait`` s and dives again."""

    surface_every: float = 0.0
    max_position_sigma: float = 0.0
    surface_wait: float = 0.0
    at_waypoints: bool = False

    @property
    def active(self) -> bool:
        """True if it ever surfaces before the target."""
        return self.surface_every > 0.0 or self.max_position_sigma > 0.0 or self.at_waypoints


@dataclass(frozen=True)
class GuidanceEvent:
    """Something the guidance decided: ``kind`` is one of target_set, mode, boundary,
    target_reached, target_missed, unreachable, cylinder_entered, turn_complete, surfaced,
    switch, schedule_end, surfacing (a climb to the surface for a fix) and dive (after the
    fix); ``data`` holds figures (SI, angles in degrees with ``_deg``)."""

    t: float
    kind: str
    data: dict[str, Any] = field(default_factory=dict)


class _GuidanceBase:
    """Common state: target, mission state, mode memory, events."""

    def __init__(self, cfg: GuidanceConfig, table: GlideTable) -> None:
        self.cfg = cfg
        self.table = table
        self.events: list[GuidanceEvent] = []
        self.mission_state = MissionState.IDLE
        self.mode = GlideMode.HOLD
        self.target_ned: tuple[float, float, float] | None = None
        self.distance_to_target = math.nan
        self.outcome = Outcome.NONE
        self.outcome_reason = OutcomeReason.NONE
        self.miss_distance = math.nan  # m: closest approach of a reached or missed pass
        self._setpoint: Setpoint | None = None
        # moving water (model/current_guidance.py): the estimate flown, None = still water
        self.estimate: Current | None = None
        self.water_speed = 0.0  # m/s, horizontal speed of the legs through the water
        self.min_made_good = 0.0  # m/s, less than this along the course: unreachable
        self.crab = 0.0  # rad, heading minus course over ground of the last update
        self.unreachable: dict[str, float] | None = None  # figures, once declared
        self._reach_checked = -math.inf  # s, time of the last reachability check
        #: m, how deep the depth flown reads at the surface: 0 on the true state, the
        #: pressure sensor's :func:`~glider_ros.model.sensors.surface_reading` on the estimate
        self.surface_tolerance = 0.0

    def at_surface(self, z: float) -> bool:
        """Whether depth ``z`` (m, as flown) is at the surface: z <= ``surface_depth`` +
        :attr:`surface_tolerance`."""
        return z <= self.cfg.surface_depth + self.surface_tolerance

    def set_current_estimate(self, estimate: Current | None, water_speed: float,
                             min_made_good: float) -> None:
        """Fly the current ``estimate`` (None: still water); ``water_speed`` (m/s) is the
        legs' horizontal speed through the water, ``min_made_good`` (m/s) the least speed
        along the course below which the target is unreachable against the current."""
        self.estimate = estimate
        self.water_speed = water_speed
        self.min_made_good = min_made_good

    def _check_reachable(self, t: float, x: float, y: float, chi: float) -> bool:
        """Declare the target unreachable (event, upward glide to the surface) when the
        band-mean estimate leaves less than ``min_made_good`` along the course ``chi``."""
        if self.estimate is None or self.unreachable is not None:
            return self.unreachable is None
        if t < self._reach_checked + REACH_CHECK_PERIOD:
            return True
        self._reach_checked = t
        cn, ce = band_mean_current(self.estimate, t, x, y, self.cfg.d_min, self.cfg.d_max)
        course = crab_course(chi, self.water_speed, cn, ce)
        if abs(course.cross) < self.water_speed and course.made_good >= self.min_made_good:
            return True
        self.unreachable = {"made_good_m_s": course.made_good, "current_along_m_s":
                            course.along, "current_cross_m_s": course.cross,
                            "water_speed_m_s": self.water_speed,
                            "distance_m": self.distance_to_target}
        self._emit(t, "unreachable_against_current", **self.unreachable)
        self._decide(Outcome.UNREACHABLE, OutcomeReason.AGAINST_CURRENT)
        self._set_mode(t, GlideMode.SURFACE)
        self._setpoint = self._straight(GlideMode.SURFACE, 0.0, False)
        return False

    def battery_low(self, t: float, fraction: float) -> None:
        """The battery is below the mission's limit (state of charge ``fraction``, 0-1): a
        mission in transit ends ABORTED (LOW_BATTERY) and the glider glides up to the
        surface, as for an unreachable target; otherwise nothing changes."""
        if self.target_ned is None or self.mission_state != MissionState.TRANSIT:
            return
        self._emit(t, "battery_low", state_of_charge=fraction)
        self._decide(Outcome.ABORTED, OutcomeReason.LOW_BATTERY)
        self._set_mode(t, GlideMode.SURFACE)
        self._setpoint = self._straight(GlideMode.SURFACE, 0.0, False)

    def _start(self) -> None:
        """A new mission: TRANSIT, no outcome yet."""
        self.mission_state = MissionState.TRANSIT
        self.outcome = Outcome.NONE
        self.outcome_reason = OutcomeReason.NONE
        self.miss_distance = math.nan

    def _decide(self, outcome: Outcome, reason: OutcomeReason = OutcomeReason.NONE,
                miss_distance: float = math.nan) -> None:
        """End the transit with ``outcome``: the glider climbs to the surface."""
        self.outcome, self.outcome_reason = outcome, reason
        self.miss_distance = miss_distance
        self.mission_state = MissionState.SURFACING

    def unreachable_reason(self, state: Any) -> OutcomeReason | None:
        """Why the target cannot be reached from ``state``, or None (checked when a target is
        set; against the current: :meth:`_check_reachable`, on every update)."""
        return None

    def _emit(self, t: float, kind: str, **data: Any) -> None:
        self.events.append(GuidanceEvent(t, kind, data))

    def _set_mode(self, t: float, mode: GlideMode) -> None:
        if mode != self.mode:
            self._emit(t, "mode", mode=mode.name, previous=self.mode.name)
            self.mode = mode

    def _straight(self, mode: GlideMode, psi_d: float, hold: bool) -> Setpoint:
        xi, r_p, m_b = self.table.up if mode in (GlideMode.UP, GlideMode.SURFACE) else (
            self.table.down
        )
        return Setpoint(mode, xi, r_p, m_b, psi_d, hold, self.cfg.heading_gain if hold else 0.0)

    def _in_mission(self) -> bool:
        """A target is set and the mission is in TRANSIT or SURFACING."""
        return self.target_ned is not None and self.mission_state in (
            MissionState.TRANSIT, MissionState.SURFACING)

    def navigation_lost(self, t: float, silent: float) -> None:
        """The navigation gave no estimate for ``silent`` s (at time t, s): end the transit
        (ABORTED, NAVIGATION_LOST) and glide up to the surface (:meth:`abort_setpoint`;
        the following updates complete the mission there)."""
        if self.mission_state == MissionState.TRANSIT:
            self._emit(t, "navigation_lost", silent_s=silent)
            self._decide(Outcome.ABORTED, OutcomeReason.NAVIGATION_LOST)
            self._set_mode(t, GlideMode.SURFACE)
            self._setpoint = self.abort_setpoint()

    def abort_setpoint(self) -> Setpoint:
        """Set-point to fly without guidance (the controller's fallback when guidance is lost):
        the upward straight glide to the surface, heading law off."""
        return self._straight(GlideMode.SURFACE, 0.0, False)

    def hold_setpoint(self) -> Setpoint:
        """Set-point while IDLE or COMPLETE: keep the last equilibrium (the down glide before
        any mission), heading law off."""
        sp = self._setpoint or self._straight(GlideMode.DOWN, 0.0, False)
        return Setpoint(GlideMode.HOLD, sp.xi_d, sp.r_p_d, sp.m_b_d, sp.psi_d, False, 0.0)


class Guidance2D(_GuidanceBase):
    """Sector-of-sight + boundary check in the vertical plane (thesis eqs. 4.1–4.5).

    The state passed to :meth:`update` is the planar state ``X2 = [x, z, θ, …]``
    (only x and z are read).
    """

    def __init__(self, cfg: GuidanceConfig, table: GlideTable) -> None:
        super().__init__(cfg, table)
        self._u0 = GlideMode.DOWN
        self._prev_range = math.inf
        self._closest = math.inf  # m: smallest range sampled in this transit
        self._along_sign = 1.0

    def set_target(self, t: float, target_ned: tuple[float, float, float], state: Any) -> None:
        """Start (or re-plan) a mission to ``target_ned`` (x, y, z NED, m; y ignored) from the
        current position in ``state``; the first leg goes down (thesis: u0 = 2)."""
        x, z = position_xz(state)
        self.target_ned = (float(target_ned[0]), 0.0, float(target_ned[2]))
        self._u0 = GlideMode.DOWN
        self._prev_range = self._closest = math.inf
        self._along_sign = 1.0 if self.target_ned[0] >= x else -1.0
        self._start()
        self._emit(t, "target_set", target_ned=self.target_ned, from_xz=(x, z))
        why = self.unreachable_reason(state)
        if why is not None:
            self._decide(Outcome.UNREACHABLE, why)
            self._emit(t, "unreachable", reason=why.name.lower())

    def unreachable_reason(self, state: Any) -> OutcomeReason | None:
        """A planar glider only glides forward (+x), at ξ_down or ξ_up: a target behind it, or
        farther than ``reach_radius`` outside the wedge of those two glides from the current
        position, cannot be reached."""
        assert self.target_ned is not None
        cfg = self.cfg
        x, z = position_xz(state)
        dx = self.target_ned[0] - x
        dz = self.target_ned[2] - z  # > 0: the target is deeper
        if math.hypot(dx, dz) <= cfg.reach_radius:
            return None
        if dx <= 0.0:
            return OutcomeReason.BEHIND
        # distance from the target to the nearer ray of the wedge (0 inside it)
        a_down, a_up = -cfg.xi_down, cfg.xi_up
        below = (dz - dx * math.tan(a_down)) * math.cos(a_down)
        above = (-dz - dx * math.tan(a_up)) * math.cos(a_up)
        if max(below, above) > cfg.reach_radius:
            return OutcomeReason.TOO_STEEP
        return None

    def update(self, t: float, state: Any) -> Setpoint:
        """One guidance step at time t (s) from the planar state; returns the set-point."""
        if not self._in_mission():
            return self.hold_setpoint()
        cfg = self.cfg
        x, z = position_xz(state)
        xp, zp = self.target_ned[0], self.target_ned[2]
        rng = math.hypot(xp - x, zp - z)
        self.distance_to_target = rng
        if self.mission_state == MissionState.TRANSIT:
            self._closest = min(self._closest, rng)
            passed = (xp - x) * self._along_sign <= 0.0
            closest = rng >= self._prev_range and self._prev_range <= cfg.reach_radius
            if passed or closest:
                reached = self._closest <= cfg.reach_radius
                self._emit(t, "target_reached" if reached else "target_missed", range_m=rng,
                           position_xz=(x, z), criterion="passed" if passed else "closest")
                self._decide(Outcome.REACHED if reached else Outcome.MISSED,
                             miss_distance=self._closest)
            self._prev_range = rng
        if self.mission_state == MissionState.TRANSIT:  # may end it: surfacing below
            self._check_reachable(t, x, 0.0, 0.0 if self._along_sign > 0 else math.pi)
        if self.mission_state == MissionState.SURFACING:
            if self.at_surface(z):
                self._emit(t, "surfaced", sample_position_xz=(x, z), sample_range_m=rng)
                self.mission_state = MissionState.COMPLETE
                return self.hold_setpoint()
            self._set_mode(t, GlideMode.SURFACE)
            self._setpoint = self._straight(GlideMode.SURFACE, 0.0, False)
            return self._setpoint
        # thesis eq. 4.1: boundary check, else sector-of-sight (4.2–4.5) with memory u0
        if z > cfg.d_max:
            u = GlideMode.UP
            if self._u0 != u:
                self._emit(t, "boundary", which="d_max", depth_m=z)
        elif z < cfg.d_min:
            u = GlideMode.DOWN
            if self._u0 != u:
                self._emit(t, "boundary", which="d_min", depth_m=z)
        else:
            # angles positive up: z is down, so the rise of the line of sight is zg − zp
            theta_los = math.atan2(z - zp, (xp - x) * self._along_sign)  # eq. 4.2
            v1, v2 = cfg.theta_v1, cfg.theta_v2
            if self.estimate is not None:  # the rays as glide paths over ground
                c_along = self.estimate.velocity(t, x, 0.0, z)[0] * self._along_sign
                v1 = ground_path_angle(v1, self.water_speed, c_along)
                v2 = ground_path_angle(v2, self.water_speed, c_along)
            th1 = v1 - theta_los  # eq. 4.3
            th2 = v2 - theta_los  # eq. 4.4
            if th1 > 0.0 and th2 < 0.0:  # eq. 4.5: inside the sector, keep the course
                u = self._u0
            elif abs(th1) < abs(th2):
                u = GlideMode.UP
            else:
                u = GlideMode.DOWN
        self._u0 = u
        self._set_mode(t, u)
        self._setpoint = self._straight(u, 0.0, False)
        return self._setpoint


class Guidance3D(_GuidanceBase):
    """Boundary check + proximity cylinder + spiral + line-of-sight turn (eqs. 4.6–4.8).

    The state passed to :meth:`update` is the 3D state ``X3`` (position NED and the
    unit quaternion body→NED, scalar first, are read).
    """

    def __init__(self, cfg: GuidanceConfig, table: GlideTable,
                 policy: SurfacingPolicy | None = None) -> None:
        if table.spiral is None:
            raise GliderConfigError("3D guidance needs a spiral equilibrium in its GlideTable")
        super().__init__(cfg, table)
        self._u0 = GlideMode.DOWN
        self._prev_psi: tuple[float, float] | None = None
        self._turning = False
        self.policy = policy
        #: m, 1-σ position error of the navigation (the policy's uncertainty bound)
        self.position_sigma = 0.0
        #: s, time of the navigation's latest GPS fix
        self.last_fix_time = -math.inf
        #: on the climb to the surface for a fix (mode SURFACE) or afloat waiting for one
        self.to_surface = False
        self._dive_start = 0.0
        self._surfacing_since = 0.0
        self._first_fix: float | None = None  # s, first fix of this surfacing
        #: rad, the heading held on the climb of this surfacing (None: the line of sight)
        self._surface_heading: float | None = None
        #: the target is the last waypoint: its proximity cylinder (eq. 4.6) ends the transit
        self.final_leg = True
        self.cylinder_radius = cfg.cylinder_radius  # m, of the final leg's cylinder

    def set_target(self, t: float, target_ned: tuple[float, float, float], state: Any) -> None:
        """Start (or re-plan) a mission to ``target_ned`` (x, y NED, m; the target is on the
        surface, its z is ignored) from the current position: a line-of-sight turn while
        gliding down if the heading error exceeds ``turn_tolerance``, else straight down."""
        self.target_ned = (float(target_ned[0]), float(target_ned[1]), 0.0)
        self._start()
        self._u0 = GlideMode.DOWN
        self._prev_psi = None
        err = self._heading_error(state, t)
        self._emit(t, "target_set", target_ned=self.target_ned,
                   from_ned=position_ned(state),
                   heading_error_deg=math.degrees(err))
        self.mode = GlideMode.HOLD
        self._turning = abs(err) >= self.cfg.turn_tolerance
        self.to_surface = False
        self._surface_heading = None
        self._dive_start = t
        why = self.unreachable_reason(state)
        if why is not None:
            self._decide(Outcome.UNREACHABLE, why)
            self._emit(t, "unreachable", reason=why.name.lower())
            self._setpoint = self.abort_setpoint()

    def retarget(self, t: float, target_ned: tuple[float, float, float], state: Any) -> float:
        """Fly on to ``target_ned`` (x, y NED, m) within the mission in flight (the next
        waypoint): the depth phase and its memory u0 are kept, and a line-of-sight turn
        (eq. 4.8) starts if the heading error exceeds ``turn_tolerance``. Returns that
        error, rad."""
        self.target_ned = (float(target_ned[0]), float(target_ned[1]), 0.0)
        self._prev_psi = None
        err = self._heading_error(state, t)
        self._turning = abs(err) >= self.cfg.turn_tolerance
        return err

    @staticmethod
    def yaw(state: Any) -> float:
        """NED yaw ψ (rad) of the quaternion of X3 (thesis eq. 2.11 convention)."""
        q0, q1, q2, q3 = (float(c) for c in state[X3_QUATERNION])
        return math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))

    def course(self, state: Any) -> float:
        """Line of sight to the target over ground, rad (thesis §4.2.3)."""
        assert self.target_ned is not None
        north, east, _ = position_ned(state)
        return math.atan2(self.target_ned[1] - east, self.target_ned[0] - north)

    def psi_d(self, state: Any, t: float = 0.0) -> float:
        """Heading to fly, rad: the line of sight (thesis §4.2.3), in moving water corrected
        by the crab angle so that the ground track points at the target (sets ``crab``)."""
        chi = self.course(state)
        if self.estimate is None:
            return chi
        cn, ce = self.estimate.velocity(t, *position_ned(state))
        c = crab_course(chi, self.water_speed, cn, ce)
        self.crab = c.crab
        return c.psi

    def _heading_error(self, state: Any, t: float) -> float:
        return wrap_angle(self.psi_d(state, t) - self.yaw(state))

    def _surfacing_due(self, t: float) -> str | None:
        """Why the policy surfaces at this top of a climb, or None."""
        p = self.policy
        if p is None:
            return None
        if p.surface_every > 0.0 and t - self._dive_start >= p.surface_every:
            return "time"
        if p.max_position_sigma > 0.0 and self.position_sigma >= p.max_position_sigma:
            return "uncertainty"
        return None

    def _surface_for_fix(self, t: float, state: Any, psi_d: float) -> Setpoint | None:
        """The climb to the surface and the wait there for a fix; None once it dives."""
        assert self.policy is not None
        if self._first_fix is None and self.last_fix_time > self._surfacing_since:
            self._first_fix = self.last_fix_time
        if self._first_fix is None or t - self._first_fix < self.policy.surface_wait:
            self._set_mode(t, GlideMode.SURFACE)
            self._setpoint = self._straight(GlideMode.SURFACE, psi_d, True)
            return self._setpoint
        self.to_surface = False
        self._surface_heading = None
        if not self._before_dive(t, state):
            return self._setpoint  # the mission ended afloat: complete at the next update
        self._dive_start = t
        self._u0 = GlideMode.DOWN
        self._prev_psi = None
        err = self._heading_error(state, t)
        self._turning = abs(err) >= self.cfg.turn_tolerance
        self._emit(t, "dive", position_ned=position_ned(state)[:2],
                   fix_time_s=self._first_fix, heading_error_deg=math.degrees(err))
        return None

    def _before_dive(self, t: float, state: Any) -> bool:
        """Hook at the end of a surfacing for a fix, before the dive is planned (the
        waypoint guidance decides there whether the fix reached its waypoint): False if the
        glider stays at the surface (the mission ended there)."""
        return True

    def begin_surfacing(self, t: float, reason: str, depth: float,
                        heading: float | None = None) -> None:
        """Climb to the surface for a fix from here (``reason`` for the event, ``depth``
        m), holding ``heading`` (rad; None: the line of sight) on the way up."""
        self.to_surface = True
        self._surfacing_since = t
        self._first_fix = None
        self._surface_heading = heading
        self._emit(t, "surfacing", reason=reason, depth_m=depth,
                   position_sigma_m=self.position_sigma)

    def update(self, t: float, state: Any) -> Setpoint:
        """One guidance step at time t (s) from the 3D state; returns the set-point."""
        if not self._in_mission():
            return self.hold_setpoint()
        cfg = self.cfg
        x, y, z = position_ned(state)
        xp, yp = self.target_ned[0], self.target_ned[1]
        self.distance_to_target = math.hypot(xp - x, yp - y)
        psi = self.yaw(state)
        psi_d = self.psi_d(state, t)
        if self.mission_state == MissionState.TRANSIT:
            self._check_reachable(t, x, y, self.course(state))
        if self.mission_state == MissionState.SURFACING:
            if self.at_surface(z):
                # the first guidance sample at the surface, not the crossing the
                # surfacing_* metrics interpolate (docs/MODEL.md "Surfacing")
                self._emit(t, "surfaced", sample_position_ned=(x, y, z),
                           sample_distance_m=self.distance_to_target)
                self.mission_state = MissionState.COMPLETE
                return self.hold_setpoint()
            return self._setpoint  # type: ignore[return-value]
        # thesis eq. 4.6/4.7: proximity cylinder first
        if self.final_leg and (x - xp) ** 2 + (y - yp) ** 2 <= self.cylinder_radius**2:
            self._emit(t, "cylinder_entered", position_ned=(x, y, z),
                       distance_m=self.distance_to_target)
            self._decide(Outcome.REACHED, miss_distance=self.distance_to_target)
            self._set_mode(t, GlideMode.SPIRAL_UP)
            assert self.table.spiral is not None
            xi, r_p, m_b = self.table.spiral
            self._setpoint = Setpoint(GlideMode.SPIRAL_UP, xi, r_p, m_b, psi_d, False, 0.0)
            return self._setpoint
        if self.to_surface:
            held = self._surface_heading
            sp = self._surface_for_fix(t, state, psi_d if held is None else held)
            if sp is not None:
                return sp
        if self._turning:
            err = wrap_angle(psi_d - psi)
            rate = math.inf
            if self._prev_psi is not None and t > self._prev_psi[0]:
                rate = wrap_angle(psi - self._prev_psi[1]) / (t - self._prev_psi[0])
            self._prev_psi = (t, psi)
            if abs(err) < cfg.turn_tolerance and abs(rate) < cfg.turn_rate_tolerance:
                self._turning = False
                self._emit(t, "turn_complete", heading_error_deg=math.degrees(err),
                           turn_rate_deg_s=math.degrees(rate))
        # boundary check (eq. 4.1 inside 4.7) with memory u0, in every mode: the turn too
        # (a turn that reaches d_max goes on climbing, the heading law's sign flipped)
        if z > cfg.d_max:
            u = GlideMode.UP
            if self._u0 != u:
                self._emit(t, "boundary", which="d_max", depth_m=z)
        elif z < cfg.d_min and self._u0 != GlideMode.DOWN:
            reason = self._surfacing_due(t)
            if reason is not None:  # the top of this climb is a surfacing (docs/MODEL.md)
                self.begin_surfacing(t, reason, z)
                return self._surface_for_fix(t, state, psi_d)  # type: ignore[return-value]
            u = GlideMode.DOWN
            self._emit(t, "boundary", which="d_min", depth_m=z)
        else:
            u = self._u0
        self._u0 = u
        # the line-of-sight turn (eq. 4.8) is the down leg with the heading held to ψ_d
        mode = GlideMode.TURN if self._turning and u == GlideMode.DOWN else u
        self._set_mode(t, mode)
        self._setpoint = replace(self._straight(u, psi_d, True), mode=mode)
        return self._setpoint


class ScheduleGuidance(_GuidanceBase):
    """Open-loop glide schedule (thesis §4.1.2, Figs. 4.5–4.7): set-point i from time t_i.

    Used to reproduce the thesis' glide switches without a target. The mission is COMPLETE
    after ``t_end`` (s).
    """

    def __init__(self, cfg: GuidanceConfig, steps: Sequence[tuple[float, Setpoint]],
                 t_end: float) -> None:
        if not steps or any(b[0] <= a[0] for a, b in itertools.pairwise(steps)):
            raise GliderConfigError("a glide schedule needs increasing start times")
        sp0 = steps[0][1]
        super().__init__(cfg, GlideTable((sp0.xi_d, sp0.r_p_d, sp0.m_b_d),
                                         (sp0.xi_d, sp0.r_p_d, sp0.m_b_d)))
        self.steps = list(steps)
        self.t_end = t_end
        self._i = -1

    def set_target(self, t: float, target_ned: tuple[float, float, float], state: Any) -> None:
        """Start the schedule (the target is not used)."""
        self._start()
        self._i = -1

    def update(self, t: float, state: Any) -> Setpoint:
        """Set-point of the schedule at time t (s)."""
        if self.mission_state != MissionState.TRANSIT:
            return self.hold_setpoint()
        if t >= self.t_end:
            self.mission_state = MissionState.COMPLETE
            self.outcome = Outcome.FINISHED
            self._emit(t, "schedule_end")
            return self.hold_setpoint()
        i = self._i
        while i + 1 < len(self.steps) and self.steps[i + 1][0] <= t:
            i += 1
        if i != self._i:
            self._i = i
            sp = self.steps[i][1]
            self._emit(t, "switch", xi_deg=math.degrees(sp.xi_d), r_p_d=sp.r_p_d,
                       m_b_d=sp.m_b_d)
            self._set_mode(t, sp.mode)
            self._setpoint = sp
        return self._setpoint  # type: ignore[return-value]


def make_guidance(model: str, cfg: GuidanceConfig, table: GlideTable) -> Guidance2D | Guidance3D:
    """The guidance for ``model`` ('planar' or '3d')."""
    if model == "planar":
        return Guidance2D(cfg, table)
    if model == "3d":
        return Guidance3D(cfg, table)
    raise GliderConfigError(f"model must be '3d' or 'planar', got {model!r}")
