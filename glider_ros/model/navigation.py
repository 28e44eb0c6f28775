"""Navigation as a glider has it: dead reckoning under water, GPS fixes at the surface and
the depth-averaged current (pure, no ROS).

The navigator knows only what :class:`~glider_ros.model.sensors.Sensors` measures (pressure,
roll, pitch, compass heading, GPS at the surface) and its own flight model (the vehicle's
hydrodynamic coefficients). Per sensor sample k (time t_k):

1. depth z_k from the pressure (hydrostatic law), depth rate ż = (z_k − z_{k−1}) / Δt;
2. the **flight model**: the straight glide flown at the measured pitch θ_{k−1}
   (θ = ξ + α(ξ), thesis eqs. 3.6/3.10, :class:`FlightModel`) gives the angle of attack α,
   so the direction of the velocity through the water is d = R(φ, θ, ψ) (cos α, 0, sin α)
   (sideslip neglected) and the speed V = ż / d_z; the horizontal velocity through the water
   is V (d_N, d_E) (the pressure-rate flight model of operational gliders);
3. where the glide angle is below ``min_glide_angle_deg`` the ratio is ill-conditioned
   (inflections, a level glider): near the surface (depth < ``surface_band``) the glider
   floats and does not move through the water; deeper it holds the last velocity, low-pass
   filtered over ``HOLD_FILTER_TIME``;
4. dead reckoning p ← p + (v_water + c) Δt with c the current estimated so far;
5. the position variance grows as σ² = σ_fix² + (``velocity_sigma`` · t_since_fix)², the
   1-σ velocity error under water (unknown current, speed error) integrated as a bias.

On each GPS fix the position resets to the fix (σ = ``sensors.gps_noise``). The first fix
after a dive (deeper than ``dive_depth`` since the previous fix) updates the depth-averaged
current: c ← c + (fix − p_DR) / T, T the time since the last fix before the dive; since p_DR
already carried c, this is (fix − p_DR without current) / T, the classic estimate (it also
absorbs the surface drift and any constant compass bias).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from glider_ros.model.current import UniformCurrent
from glider_ros.model.dynamics import X3_BODY, X3_POSITION, X3_QUATERNION
from glider_ros.model.equilibria import angle_of_attack, feasible_glide_angles
from glider_ros.model.frames import quat_from_euler, rotation_matrix
from glider_ros.model.guidance import Guidance3D, SurfacingPolicy
from glider_ros.model.params import NON_NEGATIVE, POSITIVE, GliderConfigError, Vehicle, param
from glider_ros.model.sensors import (
    AttitudeSample,
    GpsFix,
    SensorConfig,
    Sensors,
    SensorSample,
    depth_from_pressure,
    periods_per,
)

__all__ = [
    "HOLD_FILTER_TIME",
    "Briefing",
    "CurrentEstimate",
    "FlightModel",
    "NavEstimate",
    "NavigationConfig",
    "Navigator",
    "Onboard",
    "current_estimate_metrics",
    "dive_mean_current",
    "navigation_metrics",
]

HOLD_FILTER_TIME = 10.0  # s, low-pass of the velocity held through an inflection
_GRID = 4001  # points per branch of the pitch → glide table


@dataclasses.dataclass(frozen=True)
class NavigationConfig:
    """The ``navigation:`` section: what guidance and controller fly, the dead-reckoning
    figures and the surfacing policy (module docstring)."""

    source: str = param("-", "'truth' (the thesis) or 'estimate' (the navigator's)",
                        default="truth")
    min_glide_angle_deg: float = param("deg", "below it the pressure rate gives no speed",
                                       check=POSITIVE, default=11.5)
    surface_band: float = param("m", "shallower than this a level glider floats",
                                check=NON_NEGATIVE, default=1.0)
    dive_depth: float = param("m", "a fix after a dive deeper than this updates the current",
                              check=POSITIVE, default=1.0)
    velocity_sigma: float = param("m/s", "1-sigma velocity error under water",
                                  check=NON_NEGATIVE, default=0.05)
    surface_every: float = param("s", "surface at the first top after this long diving "
                                 "(0: only at the target)", check=NON_NEGATIVE, default=0.0)
    max_position_sigma: float = param("m", "surface at the next top once sigma exceeds this "
                                      "(0: no bound)", check=NON_NEGATIVE, default=0.0)
    surface_wait: float = param("s", "time at the surface after the first fix",
                                check=NON_NEGATIVE, default=0.0)
    surface_at_waypoints: bool = param("-", "surface at each waypoint of a mission but the "
                                       "last (a mission's surfacing each_waypoint)",
                                       default=False)
    current_estimate: bool = param("-", "false: dead reckoning and heading leave the "
                                   "estimated current out (the thesis guidance)", default=True)
    lost_after: float = param("s", "graph: sim time without a new estimate after which "
                              "guidance and controller hold the last one and the guidance "
                              "glides up to the surface", check=POSITIVE, default=60.0)

    def __post_init__(self) -> None:
        if self.source not in ("truth", "estimate"):
            raise GliderConfigError(f"navigation.source must be 'truth' or 'estimate' (got "
                                    f"{self.source!r})")
        if not self.min_glide_angle_deg < 90.0:
            raise GliderConfigError("navigation.min_glide_angle_deg must be < 90")

    @property
    def estimate(self) -> bool:
        """True when guidance and controller fly the estimate."""
        return self.source == "estimate"

    @property
    def onboard(self) -> bool:
        """True if the glider needs its own navigation (estimate, or a surfacing policy)."""
        return self.estimate or self.policy.active

    def check_graph(self, sensors: SensorConfig, control_period: float,
                    geo_referenced: bool) -> None:
        """Refuse what the node graph cannot fly with onboard navigation: GPS fixes are
        published in latitude / longitude (sensor_msgs/NavSatFix), so the scenario needs a
        ``datum:``; the navigator node answers every state sample, so the sensors sample
        every control period."""
        if not self.onboard:
            return
        if not geo_referenced:
            raise GliderConfigError(
                "navigation in the node graph needs a datum: section (the GPS fixes are "
                "published as latitude / longitude)")
        if periods_per(sensors.sample_period, control_period, "sensors.sample_period") != 1:
            raise GliderConfigError(
                f"navigation in the node graph needs sensors.sample_period = "
                f"timing.control_period ({control_period} s), not {sensors.sample_period} s")

    @property
    def policy(self) -> SurfacingPolicy:
        """The surfacing policy the 3D guidance applies."""
        return SurfacingPolicy(self.surface_every, self.max_position_sigma, self.surface_wait,
                               self.surface_at_waypoints)


class FlightModel:
    """The steady straight glide (ξ, α) flown at a pitch θ: θ = ξ + α(ξ) (eqs. 3.6/3.10).

    θ(ξ) increases monotonically on each feasible branch (down: ξ ≤ ξ_max,down; up:
    ξ ≥ ξ_min,up, eqs. 3.8/3.9), so it is tabulated once and inverted by interpolation; the
    branch is the sign of θ.
    """

    def __init__(self, veh: Vehicle) -> None:
        lo, hi = feasible_glide_angles(veh)
        edge = 1e-9
        self._branches = []
        for a, b in ((-0.5 * math.pi + 1e-6, lo - edge), (hi + edge, 0.5 * math.pi - 1e-6)):
            xi = np.linspace(a, b, _GRID)
            theta = xi + np.array([angle_of_attack(float(s), veh) for s in xi])
            self._branches.append((theta, xi))

    def glide(self, theta: float) -> tuple[float, float] | None:
        """(ξ, α) in rad for pitch θ (rad); None outside the branch's pitch range."""
        th, xi = self._branches[0 if theta < 0.0 else 1]
        if not th[0] <= theta <= th[-1]:
            return None
        x = float(np.interp(theta, th, xi))
        return x, theta - x


class NavEstimate(NamedTuple):
    """The navigator's estimate at time t (s): position NED (m; depth from pressure),
    attitude (rad), 1-σ horizontal position error (m), current estimate (m/s NED)."""

    t: float
    north: float
    east: float
    depth: float
    attitude: AttitudeSample
    sigma: float
    current: tuple[float, float]

    def state3d(self, x_true: tuple[float, ...]) -> tuple[float, ...]:
        """X3 as guidance and controller see it: position and attitude estimated, the
        internal state (rates, velocity through the water, r_P, P_P, m_b) as measured."""
        a = self.attitude
        q = quat_from_euler(a.heading, a.pitch, a.roll)
        return (self.north, self.east, self.depth, *q, *x_true[X3_BODY])


class CurrentEstimate(NamedTuple):
    """A depth-averaged current estimate made at a surfacing (time t, s)."""

    t: float
    north: float  # m/s
    east: float  # m/s
    dive_time: float  # s, since the last fix before the dive
    residual: tuple[float, float]  # m, fix − dead-reckoned position (N, E)


class Navigator:
    """Dead reckoning, fixes and the depth-averaged current (module docstring).

    Parameters
    ----------
    cfg : NavigationConfig
    sensors : SensorConfig
        For the hydrostatic law and the fix noise.
    veh : Vehicle
        The flight model's coefficients.
    start_ned : tuple of float
        Known start position (m, NED), taken as a fix at ``t0``.
    t0 : float
        s.
    """

    def __init__(self, cfg: NavigationConfig, sensors: SensorConfig, veh: Vehicle,
                 start_ned: tuple[float, float, float], t0: float = 0.0) -> None:
        self.cfg = cfg
        self.sensors = sensors
        self.flight = FlightModel(veh)
        self._sin_min = math.sin(math.radians(cfg.min_glide_angle_deg))
        self.north, self.east = float(start_ned[0]), float(start_ned[1])
        self.depth = float(start_ned[2])
        self.t = t0
        self.attitude = AttitudeSample(0.0, 0.0, 0.0)
        self.current = (0.0, 0.0)
        self.currents: list[CurrentEstimate] = []
        self.fixes: list[GpsFix] = []
        self._fix_sigma = sensors.gps_noise if sensors.noise else 0.0
        self._t_fix = t0
        self._max_depth_since_fix = self.depth
        self._prev: tuple[float, float, AttitudeSample] | None = None  # t, depth, attitude
        self._held = (0.0, 0.0)  # m/s, filtered velocity through the water (N, E)

    @property
    def applied_current(self) -> tuple[float, float]:
        """The current the dead reckoning adds (m/s N, E): the estimate, or zero without
        ``current_estimate``."""
        return self.current if self.cfg.current_estimate else (0.0, 0.0)

    @property
    def last_fix_time(self) -> float:
        """Time (s) of the latest fix (the start counts as one)."""
        return self._t_fix

    @property
    def sigma(self) -> float:
        """1-σ horizontal position error (m) at the last update."""
        dt = self.t - self._t_fix
        return math.hypot(self._fix_sigma, self.cfg.velocity_sigma * dt)

    @property
    def estimate(self) -> NavEstimate:
        """The current estimate."""
        return NavEstimate(self.t, self.north, self.east, self.depth, self.attitude,
                           self.sigma, self.current)

    def update(self, s: SensorSample) -> NavEstimate:
        """Take one sample of the sensors (what is None is not due) and return the estimate."""
        if s.pressure is not None and s.attitude is not None:
            self._dead_reckon(s.t, depth_from_pressure(s.pressure, self.sensors), s.attitude)
        if s.fix is not None:
            self._on_fix(s.fix)
        self._advance(s.t)
        return self.estimate

    def _advance(self, t: float) -> None:
        """Dead-reckon with the current estimate alone up to time t (s)."""
        dt = t - self.t
        if dt > 0.0:
            cn, ce = self.applied_current
            self.north += cn * dt
            self.east += ce * dt
            self.t = t

    def _water_velocity(self, dz_dt: float, att: AttitudeSample
                        ) -> tuple[float, float] | None:
        """Horizontal velocity through the water (m/s N, E) from the flight model, or None
        where the glide angle gives none (steps 2–3 of the module docstring)."""
        glide = self.flight.glide(att.pitch)
        if glide is not None:
            alpha = glide[1]
            r = rotation_matrix(quat_from_euler(att.heading, att.pitch, att.roll))
            ca, sa = math.cos(alpha), math.sin(alpha)
            d = r[:, 0] * ca + r[:, 2] * sa  # R (cos α, 0, sin α)
            if abs(d[2]) >= self._sin_min:
                speed = dz_dt / d[2]
                return speed * float(d[0]), speed * float(d[1])
        return None

    def _dead_reckon(self, t: float, depth: float, att: AttitudeSample) -> None:
        prev = self._prev
        self._prev = (t, depth, att)
        self.depth, self.attitude = depth, att
        self._max_depth_since_fix = max(self._max_depth_since_fix, depth)
        if prev is None or t <= prev[0]:
            self._advance(t)
            return
        dt = t - prev[0]
        v = self._water_velocity((depth - prev[1]) / dt, prev[2])
        if v is not None:
            w = min(1.0, dt / HOLD_FILTER_TIME)
            self._held = (self._held[0] + w * (v[0] - self._held[0]),
                          self._held[1] + w * (v[1] - self._held[1]))
            vn, ve = v
        elif prev[1] < self.cfg.surface_band:
            vn, ve = 0.0, 0.0  # floating
        else:
            vn, ve = self._held
        cn, ce = self.applied_current
        self.north += (vn + cn) * dt
        self.east += (ve + ce) * dt
        self.t = t

    def _on_fix(self, fix: GpsFix) -> None:
        self._advance(fix.t)  # the pressure sample of the same period came first
        if self._max_depth_since_fix > self.cfg.dive_depth and fix.t > self._t_fix:
            dive_time = fix.t - self._t_fix
            res = (fix.north - self.north, fix.east - self.east)
            cn, ce = self.applied_current
            self.current = (cn + res[0] / dive_time, ce + res[1] / dive_time)
            self.currents.append(CurrentEstimate(fix.t, *self.current, dive_time, res))
        self.fixes.append(fix)
        self.north, self.east = fix.north, fix.east
        self._t_fix = fix.t
        self._max_depth_since_fix = self.depth


def dive_mean_current(t: np.ndarray, current_ne: np.ndarray,
                      dives: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The true water velocity at the glider averaged over each dive (what a
    depth-averaged current estimate measures): ``dives`` as (time of the estimate, dive
    time) in s, ``current_ne`` (N, 2) m/s (north, east) at the times ``t`` (s)."""
    out = []
    for t_end, dive in dives:
        inside = (t > t_end - dive) & (t <= t_end)
        if not inside.any():
            out.append((math.nan, math.nan))
            continue
        tt, cc = t[inside], current_ne[inside]
        if len(tt) < 2:
            out.append((float(cc[0, 0]), float(cc[0, 1])))
            continue
        span = tt[-1] - tt[0]
        out.append(tuple(float(np.trapezoid(cc[:, i], tt) / span) for i in range(2)))
    return out


def navigation_metrics(source: str | None, estimates: Sequence[CurrentEstimate],
                       t: np.ndarray | None, current_ne: np.ndarray | None) -> dict[str, Any]:
    """The navigation figures of a mission, the same headless, in the mission runner and
    from a bag: ``navigation`` (``source``, left out if None), ``surfacings_for_fix``, per
    estimate the DR error at its surfacing (m, the fix minus the dead-reckoned position),
    the estimate (north, east m/s) and :func:`current_estimate_metrics` (``t``,
    ``current_ne``: the true current at the glider)."""
    out: dict[str, Any] = {} if source is None else {"navigation": source}
    out.update({
        "surfacings_for_fix": len(estimates),
        "dr_error_at_surfacing_m": [math.hypot(*c.residual) for c in estimates],
        "current_estimates_ned": [[c.north, c.east] for c in estimates],
        **current_estimate_metrics([(c.t, c.north, c.east, c.dive_time) for c in estimates],
                                   t, current_ne),
    })
    return out


def current_estimate_metrics(estimates: list[tuple[float, float, float, float]],
                             t: np.ndarray | None, current_ne: np.ndarray | None
                             ) -> dict[str, Any]:
    """Per depth-averaged current estimate (time s, north, east m/s, dive time s): the
    true current averaged over its dive and the estimate's error (m/s), when the true
    current at the glider is known (``t``, ``current_ne``; None: still water, truth 0)."""
    if not estimates:
        return {}
    if t is None or current_ne is None:
        truth = [(0.0, 0.0)] * len(estimates)
    else:
        truth = dive_mean_current(t, current_ne, [(e[0], e[3]) for e in estimates])
    return {
        "current_truth_dive_mean_ned": [list(c) for c in truth],
        "current_estimate_error_m_s": [math.hypot(e[1] - c[0], e[2] - c[1])
                                       for e, c in zip(estimates, truth, strict=True)],
    }


class Briefing:
    """What the guidance takes from the navigation before each of its steps: σ, the
    latest fix time and, flying the estimate with ``current_estimate``, each new
    depth-averaged current as the uniform current its heading allows for (crab angle).
    The headless loop briefs from its :class:`Navigator`, the guidance node from the
    navigator node's ``nav/current``.

    Parameters
    ----------
    cfg : NavigationConfig
    water_speed, min_made_good : float
        m/s, handed to the guidance with the current estimate
        (:meth:`~glider_ros.model.guidance.Guidance3D.set_current_estimate`).
    """

    def __init__(self, cfg: NavigationConfig, water_speed: float, min_made_good: float
                 ) -> None:
        self.cfg = cfg
        self.water_speed = water_speed
        self.min_made_good = min_made_good
        self._briefed = 0  # current estimates handed to the guidance so far

    def brief(self, guidance: Guidance3D, sigma: float, last_fix_time: float,
              estimates: int, current: tuple[float, float]) -> None:
        """Brief ``guidance``: σ (m), the latest fix time (s), the number of current
        estimates made so far and the latest (m/s N, E)."""
        guidance.position_sigma = sigma
        guidance.last_fix_time = last_fix_time
        if self.cfg.estimate and self.cfg.current_estimate and estimates > self._briefed:
            self._briefed = estimates
            guidance.set_current_estimate(UniformCurrent(*current), self.water_speed,
                                          self.min_made_good)


class Onboard:
    """The glider's own navigation inside the closed loop: its sensors sampled from the true
    state, the :class:`Navigator`, and the state guidance and controller fly.

    Parameters
    ----------
    cfg : NavigationConfig
    sensors : SensorConfig
    veh : Vehicle
    control_period : float
        s.
    start_ned : tuple of float
        Start position (m, NED), the navigator's first fix.
    t0 : float
        s.
    water_speed, min_made_good : float
        m/s, handed to the guidance with the current estimate
        (:meth:`~glider_ros.model.guidance.Guidance3D.set_current_estimate`).
    """

    def __init__(self, cfg: NavigationConfig, sensors: SensorConfig, veh: Vehicle,
                 control_period: float, start_ned: tuple[float, float, float],
                 t0: float = 0.0, water_speed: float = 0.0,
                 min_made_good: float = 0.0) -> None:
        self.cfg = cfg
        self.sensors = Sensors(sensors, control_period)
        self.navigator = Navigator(cfg, sensors, veh, start_ned, t0)
        self.briefing = Briefing(cfg, water_speed, min_made_good)

    def step(self, k: int, t: float, x: tuple[float, ...], afloat: bool) -> tuple[float, ...]:
        """Sample the sensors at control period k (time t, s) of the true state ``x`` (X3),
        update the navigator and return the state to fly: the estimate
        (:meth:`NavEstimate.state3d`) or ``x`` itself (``source: truth``)."""
        est = self.navigator.update(self.sensors.sample(k, t, x[X3_POSITION], x[X3_QUATERNION],
                                                        afloat))
        return est.state3d(x) if self.cfg.estimate else x

    def brief(self, guidance: Guidance3D) -> None:
        """Hand the guidance what it needs from the navigation (:class:`Briefing`)."""
        nav = self.navigator
        self.briefing.brief(guidance, nav.sigma, nav.last_fix_time, len(nav.currents),
                            nav.current)

    def metrics(self, t: np.ndarray | None = None, current_ne: np.ndarray | None = None
                ) -> dict[str, Any]:
        """Navigation figures of a mission: per surfacing the DR error (m), the current
        estimate (m/s, NED), the true current over its dive and the estimate's error
        (:func:`current_estimate_metrics`; the true current ``current_ne`` (N, 2) m/s at
        the times ``t`` s, None in still water)."""
        return navigation_metrics(self.cfg.source, self.navigator.currents, t, current_ne)
