"""Mission time series and metrics from a bag alone (no ROS graph, no rclpy).

Odometry is ENU/FLU (REP-103/105) and is turned back into the thesis frames here: NED
position (x = ENU y, y = ENU x, z = depth = −ENU z) and Euler angles of the NED←FRD
attitude (thesis eq. 2.11). :func:`load_series` reads the bag, :func:`series_track` makes it the
one :class:`~glider_ros.model.track.MissionTrack` and :func:`mission_metrics` gives the metrics
of :func:`glider_ros.model.metrics.mission_metrics` (the same set as the headless loop and the
mission runner: the outcome is the guidance status', the events follow from its mission
states and set-point modes) plus the bag's extras: ``dives``, ``ballast_pumped_kg``
(∫|ṁ_b| dt) and ``mass_travel_m`` (path length of r_P); the ``depth_overshoot_*`` metrics when
the bag carries ``d_min``/``d_max``; ``energy`` (by consumer, Wh per km, endurance:
:mod:`glider_ros.model.energy`) with the figures the bag carries (a bag without them: the
defaults, said in ``energy.energy_figures``); with the navigator's topics (``nav/odom``,
``nav/current``, ``gps/fix``) the navigation metrics of the headless loop and the estimate's error
(:func:`navigation_metrics`); a waypoint mission's per-waypoint figures, its legs from the
``custom_data`` ``waypoints`` or else the guidance's last ``mission_legs`` message. The
metrics are the mission's: the samples up to its first
COMPLETE status (:meth:`MissionSeries.until`), as headless, though the graph steps a few
periods more before the simulator hears of the end. The target is the last one the guidance
status reported. A bag that ends before the guidance reported COMPLETE has the outcome the
mission runner wrote into its ``custom_data`` when it stopped the run (``stopped_by``,
``stop_reason``: :func:`stop_custom_data`; Ctrl-C: ``aborted``, ``cancelled``), as its
summary has; a bag without them ``none`` unless its last status decided one.

What the bag "carries" besides its messages (:mod:`glider_ros.bag.mission_info`): its
metadata.yaml ``custom_data`` (glider-mission's recorder), over the entries of the guidance's
last ``mission_info`` message (any recorder of a hand-started graph).

Speed: only the four topics used are read, chunk by chunk (:func:`reader.read_topics`), and
of each message only the fields used (:class:`reader.CdrReader`), not a full decode.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glider_ros.atomic import atomic_open
from glider_ros.bag import reader
from glider_ros.bag.mission_info import MISSION_INFO_TOPIC, info_from_text
from glider_ros.model import metrics
from glider_ros.model.current_metrics import current_metrics
from glider_ros.model.energy import EnergyConfig, energy_metrics
from glider_ros.model.geo import Datum, geodetic_to_ned
from glider_ros.model.guidance import GlideMode, GuidanceEvent, MissionState
from glider_ros.model.navigation import CurrentEstimate
from glider_ros.model.navigation import navigation_metrics as model_navigation_metrics
from glider_ros.model.outcome import Outcome, OutcomeReason, final_outcome
from glider_ros.model.params import GliderConfigError, section_to_dataclass
from glider_ros.model.track import MissionTrack, events_from_series
from glider_ros.model.waypoint_metrics import (
    leg_ends,
    leg_rows,
    legs_from_text,
    waypoint_metrics,
)

ODOMETRY = 'nav_msgs/msg/Odometry'
INTERNAL_STATE = 'glider_msgs/msg/InternalState'
SETPOINT = 'glider_msgs/msg/GlideSetpoint'
STATUS = 'glider_msgs/msg/GuidanceStatus'
VECTOR3_STAMPED = 'geometry_msgs/msg/Vector3Stamped'
BATTERY_STATE = 'sensor_msgs/msg/BatteryState'
CURRENT_ESTIMATE = 'glider_msgs/msg/CurrentEstimate'
NAV_SAT_FIX = 'sensor_msgs/msg/NavSatFix'
FEEDBACK = 'glider_msgs/action/FollowWaypoints_FeedbackMessage'
GOAL_STATUS = 'action_msgs/msg/GoalStatusArray'
#: action_msgs/GoalStatus STATUS_* -> name
GOAL_STATUS_NAMES = {0: 'unknown', 1: 'accepted', 2: 'executing', 3: 'canceling',
                     4: 'succeeded', 5: 'canceled', 6: 'aborted'}
CTD = 'glider_msgs/msg/Ctd'
STRING = 'std_msgs/msg/String'
MODE_NAMES = {int(m): m.name for m in GlideMode}
STATE_NAMES = {int(s): s.name for s in MissionState}
_DIVE_MODES = (GlideMode.DOWN, GlideMode.TURN)  # the line-of-sight turn glides down
# ENU->NED: swap x, y; negate z
_P = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])

Array = NDArray[np.float64]


@dataclass
class MissionSeries:
    """Time series of one mission, times in s from the first odometry sample."""

    t: Array                      # odometry times
    pos_ned: Array                # (N, 3) m
    euler: Array                  # (N, 3) ψ, θ, φ in rad
    t_internal: Array = field(default_factory=lambda: np.zeros(0))
    r_p: Array = field(default_factory=lambda: np.zeros((0, 3)))   # m, body FRD
    m_b: Array = field(default_factory=lambda: np.zeros(0))        # kg
    m_b_dot: Array = field(default_factory=lambda: np.zeros(0))    # kg/s
    t_mode: Array = field(default_factory=lambda: np.zeros(0))
    mode: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    #: commanded (setpoint) ξ_d (rad), r_Pd (m, body FRD), m_bd (kg), ψ_d (rad; NaN while
    #: the heading is not held), at t_mode
    xi_d: Array = field(default_factory=lambda: np.zeros(0))
    r_pd: Array = field(default_factory=lambda: np.zeros((0, 3)))
    m_bd: Array = field(default_factory=lambda: np.zeros(0))
    psi_d: Array = field(default_factory=lambda: np.zeros(0))
    t_state: Array = field(default_factory=lambda: np.zeros(0))   # guidance status times
    state: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    outcome: Outcome = Outcome.NONE           # of the last status
    outcome_reason: OutcomeReason = OutcomeReason.NONE
    miss_distance: float = math.nan
    t_complete: float | None = None
    target_ned: Array | None = None
    #: (len(t_state), 3) m NED: the target of each status (NaN before the first one)
    status_target: Array = field(default_factory=lambda: np.zeros((0, 3)))
    #: (time, kind) of each event the statuses report (GuidanceStatus events); None: a bag
    #: whose statuses carry no events field
    status_events: list[tuple[float, str]] | None = None
    custom_data: dict[str, str] = field(default_factory=dict)
    #: the legs of the waypoint mission flown, one pass (waypoint_metrics.legs_to_text):
    #: custom_data ``waypoints`` (glider-mission's), else the last ``mission_legs`` message
    #: (the guidance's plan, any recorder's bag); None: not a waypoint mission
    waypoints: str | None = None
    #: the true water velocity at the glider (north, east m/s; topic water_current), if any
    t_current: Array = field(default_factory=lambda: np.zeros(0))
    current_ne: Array = field(default_factory=lambda: np.zeros((0, 2)))
    #: the navigator's estimate (nav/odom), if any: position NED (m), σ (m) at t_nav
    t_nav: Array = field(default_factory=lambda: np.zeros(0))
    nav_pos_ned: Array = field(default_factory=lambda: np.zeros((0, 3)))
    nav_sigma: Array = field(default_factory=lambda: np.zeros(0))
    #: its depth-averaged current estimates (nav/current), one row each: time (s from the
    #: first odometry sample), north, east (m/s), dive time (s), residual north, east (m)
    estimates: Array = field(default_factory=lambda: np.zeros((0, 6)))
    #: times of the GPS fixes (gps/fix) and where they put the glider (north, east m about
    #: the bag's datum; NaN without one)
    t_fix: Array = field(default_factory=lambda: np.zeros(0))
    fix_ne: Array = field(default_factory=lambda: np.zeros((0, 2)))
    #: the simulator's battery (topic battery), if any: state of charge (0-1) and the power
    #: drawn (W, −voltage × current) at t_battery
    t_battery: Array = field(default_factory=lambda: np.zeros(0))
    battery_fraction: Array = field(default_factory=lambda: np.zeros(0))
    battery_power: Array = field(default_factory=lambda: np.zeros(0))
    #: the synthetic CTD (topic ctd), if any: (M, 5) pressure dbar, temperature degC,
    #: conductivity S/m, salinity PSU, density kg/m^3 at t_ctd (one sample a stamp)
    t_ctd: Array = field(default_factory=lambda: np.zeros(0))
    ctd: Array = field(default_factory=lambda: np.zeros((0, 5)))
    #: the follow_waypoints action's feedback (<action>/_action/feedback), if recorded: (K, 8)
    #: leg, waypoint index, distance (m), bearing (rad), ETA (s), mode, mission state,
    #: surfacings at t_feedback (the feedback's stamps), and the goal (number, in order of
    #: first appearance) each came from
    t_feedback: Array = field(default_factory=lambda: np.zeros(0))
    feedback: Array = field(default_factory=lambda: np.zeros((0, 8)))
    feedback_goal: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0,
                                                                              dtype=np.int64))
    #: the action's goal status (<action>/_action/status): per goal id (hex) the status
    #: names in the order they came, from the status arrays recorded
    goal_status: dict[str, list[str]] = field(default_factory=dict)

    def until(self, t_end: float) -> MissionSeries:
        """The samples of this series up to ``t_end`` (s, included); a series left empty
        (not recorded) stays so."""
        cut: dict[str, Any] = {}
        for base, names in _SAMPLED_ON.items():
            keep = getattr(self, base) <= t_end + 1e-9
            for name in (base, *names):
                values = getattr(self, name)
                cut[name] = values[keep] if len(values) == len(keep) else values
        cut['estimates'] = self.estimates[self.estimates[:, 0] <= t_end + 1e-9]
        if self.status_events is not None:
            cut['status_events'] = [e for e in self.status_events if e[0] <= t_end + 1e-9]
        return dataclasses.replace(self, **cut)


#: each time base of a :class:`MissionSeries` and the series sampled at it
_SAMPLED_ON = {
    't': ('pos_ned', 'euler'), 't_internal': ('r_p', 'm_b', 'm_b_dot'),
    't_mode': ('mode', 'xi_d', 'r_pd', 'm_bd', 'psi_d'), 't_state': ('state', 'status_target'),
    't_current': ('current_ne',), 't_nav': ('nav_pos_ned', 'nav_sigma'), 't_fix': ('fix_ne',),
    't_battery': ('battery_fraction', 'battery_power'), 't_ctd': ('ctd',),
    't_feedback': ('feedback', 'feedback_goal'),
}


def target_to_ned(point: Sequence[float], frame_id: str) -> Array:
    """A target point (m) in ``odom`` (ENU) or ``odom_ned`` (NED) as NED (m)."""
    p = np.asarray(point, dtype=float)
    return p if frame_id.endswith('_ned') else _P @ p


def _topics_of_type(topics: dict[str, reader.TopicRecord], type_name: str) -> str | None:
    names = [n for n, t in topics.items() if t.type == type_name]
    return min(names, key=lambda n: (n.endswith('/nav/odom'), not n.endswith('/odom'), n)
               ) if names else None  # the simulator's odom, not the navigator's estimate


def _topic(topics: dict[str, reader.TopicRecord], type_name: str, leaf: str) -> str | None:
    """The topic of ``type_name`` whose name ends with ``leaf`` (the first by name)."""
    return min((n for n, rec in topics.items() if rec.type == type_name
                and n.endswith(leaf)), default=None)


def _read_odometry(data: bytes) -> tuple[int, tuple[float, ...]]:
    """Stamp (ns) and pose (position x, y, z, orientation x, y, z, w; ENU/FLU)."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    c.string()  # child_frame_id
    return stamp, c.float64s(7)


def _read_nav_odometry(data: bytes) -> tuple[int, tuple[float, ...]]:
    """Stamp (ns), position (ENU) and the horizontal variance σ² (m²) of nav/odom."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    c.string()  # child_frame_id
    position = c.float64s(3)
    c.float64s(4)  # orientation
    return stamp, (*position, c.float64s(1)[0])  # covariance[0]


def _read_current_estimate(data: bytes) -> tuple[int, tuple[float, ...]]:
    """Stamp (ns) and of a glider_msgs/CurrentEstimate: estimates, estimate time (s),
    velocity north, east (m/s), dive time (s), residual north, east (m)."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    east, north, _ = c.float64s(3)
    n = c.uint32()
    t_est = c.stamp() * 1e-9
    (dive,) = c.float64s(1)
    r_east, r_north, _ = c.float64s(3)
    return stamp, (n, t_est, north, east, dive, r_north, r_east)


def _read_internal_state(data: bytes) -> tuple[int, tuple[float, ...]]:
    """Stamp (ns) and r_p (3), r_p_dot (3), m_b, m_b_dot."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    return stamp, c.float64s(8)


def _read_setpoint(data: bytes) -> tuple[int, int, tuple[float, ...]]:
    """Stamp (ns), mode and ξ_d, r_Pd (3), m_bd, ψ_d (NaN unless the heading is held)."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    mode = c.uint8()
    values = c.float64s(6)
    held = c.uint8()
    return stamp, mode, values if held else (*values[:5], math.nan)


def _read_status(data: bytes) -> tuple[int, int, str, tuple[float, ...],
                                       tuple[int, int, float], list[str] | None]:
    """Stamp (ns), mission_state, target frame_id, target point, (outcome, reason, miss
    distance) and the kinds of the step's events; a status recorded before the outcome
    fields has (0, 0, NaN), one recorded before the events field None."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    state = c.uint8()
    c.uint8()        # mode
    c.float64s(1)    # distance_to_target
    _, frame = c.header()
    point = c.float64s(3)
    c.string()       # message
    outcome: tuple[int, int, float] = (0, 0, math.nan)
    events = None
    if len(c.data) - c.pos >= 2:
        outcome = (c.uint8(), c.uint8(), c.float64s(1)[0])
        if len(c.data) - c.pos >= 8 + 4:  # crab_angle, then the events (a sequence)
            c.float64s(1)
            events = [c.string() for _ in range(c.uint32())]
    return stamp, state, frame, point, outcome, events


def _read_fix(data: bytes) -> tuple[int, tuple[float, float]]:
    """Stamp (ns), latitude and longitude (deg) of a sensor_msgs/NavSatFix."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    c.uint8()  # status.status (int8)
    c.pos += -c.pos % 2 + 2  # status.service (uint16, aligned to 2)
    lat, lon, _ = c.float64s(3)
    return stamp, (lat, lon)


def _read_water_current(data: bytes) -> tuple[int, tuple[float, float]]:
    """Stamp (ns) and water velocity (north, east) m/s of a Vector3Stamped in ENU."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    east, north, _ = c.float64s(3)
    return stamp, (north, east)


def _read_battery(data: bytes) -> tuple[int, tuple[float, float]]:
    """Stamp (ns), state of charge (0-1) and power drawn (W) of a BatteryState."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    voltage, _, current, _, _, _, percentage = c.float32s(7)
    return stamp, (percentage, -voltage * current)


def _read_ctd(data: bytes) -> tuple[int, tuple[float, ...]]:
    """Stamp (ns) and pressure, temperature, conductivity, salinity, density of a Ctd."""
    c = reader.CdrReader(data)
    stamp, _ = c.header()
    return stamp, c.float64s(5)


def _read_feedback(data: bytes) -> tuple[int, tuple[float, ...], str]:
    """Stamp (ns), (leg, waypoint index, distance, bearing, ETA, mode, mission state,
    surfacings) and the goal id (hex) of a FollowWaypoints_FeedbackMessage."""
    c = reader.CdrReader(data)
    goal = c.octets(16).hex()  # unique_identifier_msgs/UUID
    stamp, _ = c.header()
    leg, index = c.uint32(), c.uint32()
    c.string()  # waypoint_name
    distance, bearing, eta = c.float64s(3)
    mode, state = c.uint8(), c.uint8()
    return stamp, (leg, index, distance, bearing, eta, mode, state, c.uint32()), goal


def _read_goal_status(data: bytes) -> list[tuple[str, int]]:
    """(goal id hex, status) of each goal of an action_msgs/GoalStatusArray."""
    c = reader.CdrReader(data)
    out = []
    for _ in range(c.uint32()):
        goal = c.octets(16).hex()
        c.stamp()
        out.append((goal, c.uint8()))
    return out


def euler_ned_frd(quat_enu_flu: Array) -> Array:
    """(N, 3) Euler angles ψ, θ, φ (rad, thesis eq. 2.11) of the NED←FRD attitude from
    (N, 4) ENU←FLU quaternions (x, y, z, w); R_ned_frd = P R_enu_flu F with P the ENU→NED
    swap and F = diag(1, −1, −1), so its entries used are entries of R_enu_flu."""
    x, y, z, w = quat_enu_flu.T
    r20 = -2.0 * (x * z - w * y)              # R_ned_frd[2, 0] = −R[2, 0]
    r21 = 2.0 * (y * z + w * x)               # R_ned_frd[2, 1] = R[2, 1]
    r22 = 1.0 - 2.0 * (x * x + y * y)         # R_ned_frd[2, 2] = R[2, 2]
    r10 = 1.0 - 2.0 * (y * y + z * z)         # R_ned_frd[1, 0] = R[0, 0]
    r00 = 2.0 * (x * y + w * z)               # R_ned_frd[0, 0] = R[1, 0]
    return np.column_stack([np.arctan2(r10, r00), -np.arcsin(np.clip(r20, -1.0, 1.0)),
                            np.arctan2(r21, r22)])


def load_series(bag: str | os.PathLike[str]) -> MissionSeries:
    """Read odometry, internal state, setpoints and guidance status from a bag.

    Only those four topics are read (never /clock) and of each message only the fields used.
    """
    topics = reader.topics(bag)
    chosen = {kind: _topics_of_type(topics, kind)
              for kind in (ODOMETRY, INTERNAL_STATE, SETPOINT, STATUS)}
    if chosen[ODOMETRY] is None:
        raise ValueError(f'{bag}: no {ODOMETRY} topic')
    current_topic = min((n for n, rec in topics.items() if rec.type == VECTOR3_STAMPED
                         and n.endswith('/water_current')), default=None)
    battery_topic = min((n for n, rec in topics.items() if rec.type == BATTERY_STATE
                         and n.endswith('/battery')), default=None)
    ctd_topic = min((n for n, rec in topics.items() if rec.type == CTD), default=None)
    legs_topic = _topic(topics, STRING, '/mission_legs')
    info_topic = _topic(topics, STRING, f'/{MISSION_INFO_TOPIC}')
    feedback_topic = _topic(topics, FEEDBACK, '/follow_waypoints/_action/feedback')
    goal_topic = _topic(topics, GOAL_STATUS, '/follow_waypoints/_action/status')
    nav_topics = (_topic(topics, ODOMETRY, '/nav/odom'),
                  _topic(topics, CURRENT_ESTIMATE, '/nav/current'),
                  _topic(topics, NAV_SAT_FIX, '/gps/fix'))
    raw = reader.read_topics(bag, [n for n in (*chosen.values(), current_topic,
                                               battery_topic, ctd_topic, *nav_topics,
                                               feedback_topic, goal_topic, legs_topic, info_topic)
                                   if n is not None])
    nav_odom, nav_current, fixes = (raw.get(n or '', reader.TopicData()) for n in nav_topics)
    nav_rows = [_read_nav_odometry(d) for d in nav_odom.data]
    est_rows = [_read_current_estimate(d) for d in nav_current.data]
    fix_rows = [_read_fix(d) for d in fixes.data]
    custom = {**_mission_info(raw.get(info_topic or '', reader.TopicData())),
              **reader.summary(bag).custom_data}  # the runner's entries win
    waypoints = custom.get('waypoints')
    plans = raw.get(legs_topic or '', reader.TopicData())
    if waypoints is None and plans.data:  # the guidance's plan: the last one recorded
        plans.sort()
        last = reader.CdrReader(plans.data[-1]).string()
        waypoints = last if last != '[]' else None
    got = {kind: raw.get(name or '', reader.TopicData()) for kind, name in chosen.items()}
    odom, internal, setpoints, status = (got[k] for k in (ODOMETRY, INTERNAL_STATE, SETPOINT,
                                                          STATUS))
    odom_rows = [_read_odometry(d) for d in odom.data]
    int_rows = [_read_internal_state(d) for d in internal.data]
    sp_rows = [_read_setpoint(d) for d in setpoints.data]
    st_rows = [_read_status(d) for d in status.data]
    water = raw.get(current_topic or '', reader.TopicData())
    cur_rows = [_read_water_current(d) for d in water.data]
    battery = raw.get(battery_topic or '', reader.TopicData())
    bat_rows = [_read_battery(d) for d in battery.data]
    bat = np.asarray([r[1] for r in bat_rows], dtype=float).reshape(-1, 2)
    ctd = raw.get(ctd_topic or '', reader.TopicData())
    ctd_rows = [_read_ctd(d) for d in ctd.data]
    fb = raw.get(feedback_topic or '', reader.TopicData())
    fb_rows = [_read_feedback(d) for d in fb.data]
    goals: dict[str, int] = {}  # goal id -> number, in order of first feedback
    for _, _, goal in fb_rows:
        goals.setdefault(goal, len(goals))
    goal_status: dict[str, list[str]] = {}
    for d in raw.get(goal_topic or '', reader.TopicData()).data:
        for goal, code in _read_goal_status(d):
            names = goal_status.setdefault(goal, [])
            name = GOAL_STATUS_NAMES.get(code, str(code))
            if not names or names[-1] != name:
                names.append(name)
    # times: header stamps (sim time), or receive times if the odometry is not stamped
    stamped = any(stamp for stamp, _ in odom_rows)

    def times(rows: list[Any], topic: reader.TopicData) -> NDArray[np.int64]:
        if stamped:
            return np.asarray([r[0] for r in rows], dtype=np.int64)
        return np.asarray(topic.log_time_ns, dtype=np.int64)

    # a CTD sample is republished with its state while the simulator waits: the first of each
    # stamp, in stamp order
    _, ctd_first = np.unique(times(ctd_rows, ctd), return_index=True)
    odom_t = times(odom_rows, odom)
    if not len(odom_t):
        raise ValueError(f'{bag}: no {ODOMETRY} message on {chosen[ODOMETRY]}')
    order = np.argsort(odom_t, kind='stable')
    t0 = int(odom_t[order[0]])

    def rel(ns: NDArray[np.int64]) -> Array:
        return (ns - t0) * 1e-9

    pose = np.asarray([r[1] for r in odom_rows], dtype=float).reshape(-1, 7)[order]
    nav = np.asarray([r[1] for r in nav_rows], dtype=float).reshape(-1, 4)
    made: dict[int, tuple[float, ...]] = {}  # estimate number -> (t, n, e, dive, r_n, r_e)
    for _, (n, t_est, *rest) in est_rows:
        if n and n not in made:
            made[int(n)] = (t_est - t0 * 1e-9, *rest)
    t_fix, first = np.unique(rel(times(fix_rows, fixes)), return_index=True)  # republished
    fix_ne = np.full((len(t_fix), 2), np.nan)
    datum = _datum(custom)
    if datum is not None:
        for i, k in enumerate(first.tolist()):
            fix_ne[i] = geodetic_to_ned(datum, *fix_rows[k][1])[:2]
    values = np.asarray([r[1] for r in int_rows], dtype=float).reshape(-1, 8)
    commands = np.asarray([r[2] for r in sp_rows], dtype=float).reshape(-1, 6)
    target = None
    t_complete = None
    t_status = rel(times(st_rows, status))
    status_target = np.full((len(st_rows), 3), np.nan)
    reported = None if not st_rows or st_rows[0][5] is None else [
        (float(t), kind) for row, t in zip(st_rows, t_status, strict=True) for kind in row[5]]
    for i, ((_, state, frame, point, _, _), t) in enumerate(zip(st_rows, t_status,
                                                                strict=True)):
        if frame:
            target = target_to_ned(point, frame)
        if target is not None:
            status_target[i] = target
        if state == MissionState.COMPLETE and t_complete is None:
            t_complete = t
    outcome, reason, miss = st_rows[-1][4] if st_rows else (0, 0, math.nan)
    outcome, reason = run_outcome(custom, _enum(Outcome, outcome), _enum(OutcomeReason, reason))
    return MissionSeries(
        t=rel(odom_t)[order], pos_ned=pose[:, [1, 0, 2]] * (1.0, 1.0, -1.0),
        euler=euler_ned_frd(pose[:, 3:7]), t_internal=rel(times(int_rows, internal)),
        r_p=values[:, 0:3], m_b=values[:, 6], m_b_dot=values[:, 7],
        t_mode=rel(times(sp_rows, setpoints)),
        mode=np.asarray([r[1] for r in sp_rows], dtype=np.int64),
        xi_d=commands[:, 0], r_pd=commands[:, 1:4], m_bd=commands[:, 4], psi_d=commands[:, 5],
        t_state=rel(times(st_rows, status)),
        state=np.asarray([r[1] for r in st_rows], dtype=np.int64),
        outcome=outcome, outcome_reason=reason, miss_distance=float(miss),
        t_complete=None if t_complete is None else float(t_complete),
        target_ned=target, status_target=status_target, status_events=reported,
        custom_data=custom, waypoints=waypoints, t_current=rel(times(cur_rows, water)),
        current_ne=np.asarray([r[1] for r in cur_rows], dtype=float).reshape(-1, 2),
        t_nav=rel(times(nav_rows, nav_odom)),
        nav_pos_ned=nav[:, [1, 0, 2]] * (1.0, 1.0, -1.0), nav_sigma=np.sqrt(nav[:, 3]),
        estimates=np.asarray([made[k] for k in sorted(made)], dtype=float).reshape(-1, 6),
        t_fix=t_fix, fix_ne=fix_ne,
        t_battery=rel(times(bat_rows, battery)), battery_fraction=bat[:, 0],
        battery_power=bat[:, 1], t_ctd=rel(times(ctd_rows, ctd))[ctd_first],
        ctd=np.asarray([r[1] for r in ctd_rows], dtype=float).reshape(-1, 5)[ctd_first],
        t_feedback=rel(times(fb_rows, fb)),
        feedback=np.asarray([r[1] for r in fb_rows], dtype=float).reshape(-1, 8),
        feedback_goal=np.asarray([goals[r[2]] for r in fb_rows], dtype=np.int64),
        goal_status=goal_status)


def _mission_info(data: reader.TopicData) -> dict[str, str]:
    """The entries of the guidance's last ``mission_info`` message (a bag any recorder made
    of a hand-started graph: the depth band and the rest that glider-mission's custom_data
    carries, :mod:`glider_ros.bag.mission_info`); none recorded: {}."""
    if not data.data:
        return {}
    data.sort()
    return info_from_text(reader.CdrReader(data.data[-1]).string())


def stop_custom_data(stopped_by: str, stop: OutcomeReason) -> dict[str, str]:
    """The ``custom_data`` entries the mission runner adds to its bag when it stopped the run
    before the guidance completed the mission: what stopped it (``stopped_by``, as its
    summary: ``interrupted``, ``wall_limit``, ...) and the outcome reason that makes
    (``stop_reason``, :class:`~glider_ros.model.outcome.OutcomeReason` name, lower case)."""
    return {'stopped_by': stopped_by, 'stop_reason': stop.name.lower()}


def recorder_losses(custom: Mapping[str, str]) -> dict[str, int] | None:
    """Messages the recorder was told lost, per topic, from a bag's ``custom_data``
    (``messages_lost``, ``messages_lost_by_topic``); None when the bag does not say (a bag
    of another recorder, or one killed before it could write its metadata)."""
    if 'messages_lost' not in custom:
        return None
    pairs = (kv.rsplit('=', 1) for kv in custom.get('messages_lost_by_topic', '').split(',')
             if '=' in kv)
    return {topic: int(n) for topic, n in pairs}


def losses_text(lost: Mapping[str, int]) -> str:
    """``the recorder lost N message(s) (topic=n, ...)`` of :func:`recorder_losses`' count, in
    its order."""
    return (f'the recorder lost {sum(lost.values())} message(s) ('
            + ', '.join(f'{topic}={n}' for topic, n in lost.items()) + ')')


def run_outcome(custom: dict[str, str], outcome: Outcome, reason: OutcomeReason
                ) -> tuple[Outcome, OutcomeReason]:
    """The mission's outcome from the guidance's last (``outcome``, ``reason``) and the bag's
    ``custom_data``: the runner's ``stop_reason`` (:func:`stop_custom_data`) decides it as it
    decided the run's summary (:func:`glider_ros.model.outcome.final_outcome`); without one,
    or with one this version does not know, the guidance's stands."""
    try:
        stop = OutcomeReason[custom['stop_reason'].upper()]
        return final_outcome(False, outcome, reason, stop)
    except (KeyError, ValueError):
        return outcome, reason


def _datum(custom: dict[str, str]) -> Datum | None:
    """The odom origin on WGS84 the bag's custom_data carries (``datum_*``), if any."""
    try:
        return Datum(float(custom['datum_latitude_deg']),
                     float(custom['datum_longitude_deg']),
                     float(custom.get('datum_height', 0.0)))
    except (KeyError, ValueError, GliderConfigError):
        return None


def is_planar(s: MissionSeries) -> bool:
    """A vertical-plane run: ``custom_data`` model ``planar``, else y and roll stay zero."""
    model = s.custom_data.get('model')
    if model:
        return model == 'planar'
    return bool(np.all(np.abs(s.pos_ned[:, 1]) < 1e-9) and np.all(np.abs(s.euler[:, 2]) < 1e-9))


def count_dives(t_mode: Array, mode: NDArray[np.int64]) -> int:
    """Number of downward legs: maximal runs of setpoints in DOWN or TURN."""
    diving = np.isin(mode, _DIVE_MODES).astype(np.int8)
    return int(np.count_nonzero(np.diff(np.concatenate(([0], diving))) == 1))


def depth_bounds(s: MissionSeries) -> tuple[float, float] | None:
    """(d_min, d_max) in m from the bag's ``custom_data``, if it carries them."""
    c = s.custom_data
    return (float(c['d_min']), float(c['d_max'])) if 'd_min' in c and 'd_max' in c else None


def _at_samples(t: Array, t_events: Array, values: NDArray[Any], before: Any) -> NDArray[Any]:
    """The latest of ``values`` (stamped ``t_events``) at each of the times ``t``; ``before``
    where none came yet."""
    k = np.searchsorted(t_events, t + 1e-9, side='right') - 1  # stamps equal: that one
    return np.where(k >= 0, np.append(values, before)[k], before)


def series_track(s: MissionSeries) -> MissionTrack:
    """The :class:`~glider_ros.model.track.MissionTrack` of a bag's series: one row per
    odometry sample, mode and ξ_d of the latest set-point, mission state of the latest status,
    r_P and m_b of the internal state of the same stamp (NaN if missing)."""
    n = len(s.t)
    model = '3d' if not is_planar(s) else 'planar'
    mode = _at_samples(s.t, s.t_mode, s.mode, int(GlideMode.HOLD)).astype(np.int64)
    xi_d = _at_samples(s.t, s.t_mode, s.xi_d, math.nan).astype(float)
    state = _at_samples(s.t, s.t_state, s.state,
                        int(MissionState.IDLE)).astype(np.int64)
    r_p, m_b = np.full((n, 3), np.nan), np.full(n, np.nan)
    if len(s.t_internal):
        j = np.clip(np.searchsorted(s.t_internal, s.t - 1e-9), 0, len(s.t_internal) - 1)
        same = np.abs(s.t_internal[j] - s.t) < 1e-6
        r_p[same], m_b[same] = s.r_p[j[same]], s.m_b[j[same]]
    target = np.full((n, 3), np.nan)
    moves = s.custom_data.get('target_drifts') == 'true'  # fixed in the water
    if (s.waypoints is not None or moves) and len(s.t_state):  # each sample's target
        for c in range(3):
            target[:, c] = _at_samples(s.t, s.t_state, s.status_target[:, c], math.nan)
    elif s.target_ned is not None:
        target[:] = s.target_ned
    schedule = s.target_ned is None
    reported = None if s.status_events is None else [GuidanceEvent(t, kind)
                                                      for t, kind in s.status_events]
    events = events_from_series(model, s.t, mode, state, xi_d, s.outcome, schedule, reported)
    return MissionTrack(model=model, t=s.t, pos_ned=s.pos_ned, euler=s.euler, mode=mode,
                        mission_state=state, target_ned=target, r_p=r_p, m_b=m_b, xi_d=xi_d,
                        events=events, outcome=s.outcome, outcome_reason=s.outcome_reason,
                        miss_distance=s.miss_distance, target_moves=moves)


def mission_metrics(s: MissionSeries, surface_depth: float | None = None,
                    bounds: tuple[float, float] | None = None) -> dict[str, Any]:
    """The metrics of the module docstring; ``surface_depth`` (m) and the depth ``bounds``
    (d_min, d_max in m) default to the bag's ``custom_data`` (surface depth 0)."""
    if surface_depth is None:
        surface_depth = float(s.custom_data.get('surface_depth', 0.0))
    if s.t_complete is not None:
        # the mission ends at its first COMPLETE status, as headless: the graph steps a few
        # periods more before the simulator hears of it (a loaded machine: 249 in CI)
        s = s.until(s.t_complete)
    m = metrics.mission_metrics(series_track(s), bounds or depth_bounds(s), surface_depth)
    m['dives'] = count_dives(s.t_mode, s.mode)
    m['ballast_pumped_kg'] = (float(np.trapezoid(np.abs(s.m_b_dot), s.t_internal))
                              if len(s.t_internal) > 1 else 0.0)
    m['mass_travel_m'] = float(np.linalg.norm(np.diff(s.r_p, axis=0), axis=1).sum())
    for key in ('scenario', 'mission'):  # a waypoint mission's name, and its base scenario
        if key in s.custom_data:
            m[key] = s.custom_data[key]
    lost = recorder_losses(s.custom_data)
    if lost is not None:  # the figures and metrics have gaps where these are missing
        m['messages_lost'] = sum(lost.values())
        m['messages_lost_by_topic'] = lost
    via = None
    if s.waypoints is not None:  # a waypoint mission: per-waypoint figures
        track = series_track(s)
        legs = legs_from_text(s.waypoints, len(leg_rows(track)))
        m['waypoints'] = waypoint_metrics(track, legs)
        via = leg_ends(track)
        if len(s.t_feedback):
            m['action'] = action_metrics(s, m['waypoints'])
    energy = bag_energy(s, surface_depth, bounds or depth_bounds(s), via)
    if energy is not None:
        m['energy'] = energy
    if len(s.t_current) > 1:  # moving water: drift, cross-track error
        t, pos, t_cur = s.t, s.pos_ned, s.t_current
        at = np.column_stack([np.interp(t_cur, t, pos[:, i]) for i in range(3)])
        m.update(current_metrics(t_cur, at, s.current_ne, cross_track_target(s),
                                 m.get('closest_approach_time_s')))
    m.update(navigation_metrics(s))
    return m


def cross_track_target(s: MissionSeries) -> tuple[float, float, float] | None:
    """The end of the cross-track line (NED m): the target, or for a target fixed in the
    water (custom_data ``target_drifts``) where it was when the mission began, as headless
    (the series' ``target_ned`` is its last reported position)."""
    if s.target_ned is None:
        return None
    if s.custom_data.get('target_drifts') == 'true':
        known = np.nonzero(np.isfinite(s.status_target[:, 0]))[0]
        if known.size:
            return tuple(float(c) for c in s.status_target[known[0]])
    return tuple(float(c) for c in s.target_ned)


def action_metrics(s: MissionSeries, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """From the recorded feedback and goal status of the follow_waypoints action: the
    feedback's count and median period (s, sim time), the goals' status sequences, and per
    leg of ``rows`` (the waypoint metrics, given ``feedback_eta_s`` and
    ``feedback_time_to_reach_s`` here) the ETA the first feedback of the leg announced and
    the time it then took to reach the waypoint (None if not reached); the feedback of the
    last goal only (an earlier one was preempted)."""
    last = s.feedback_goal == s.feedback_goal.max()
    t, fb = s.t_feedback[last], s.feedback[last]
    for r in rows:
        at = np.flatnonzero(fb[:, 0] == r['leg'])
        r['feedback_eta_s'] = float(fb[at[0], 4]) if len(at) else None
        reached = r['reached_time_s']
        r['feedback_time_to_reach_s'] = (None if not len(at) or reached is None
                                         else float(reached - t[at[0]]))
    period = np.diff(s.t_feedback)
    return {'feedback_messages': len(s.t_feedback),
            'feedback_period_s': float(np.median(period)) if len(period) else None,
            'goals': len(np.unique(s.feedback_goal)),
            'goal_status': list(s.goal_status.values())}


def navigation_metrics(s: MissionSeries) -> dict[str, Any]:
    """With the navigator's topics in the bag: the metrics of the headless loop
    (:func:`glider_ros.model.navigation.navigation_metrics`: the source the bag's
    ``custom_data`` ``navigation`` names, DR error at each surfacing, the current
    estimates, the true current over each dive and the estimates' errors) and the
    bag's ``gps_fixes``, ``nav_error_max_m`` (horizontal estimate − truth at the estimate's
    samples and, before each fix that made a current estimate, of the dead reckoning it
    corrected: :func:`dead_reckoning_errors`, also ``nav_error_before_fix_m``),
    ``nav_error_end_m`` and ``nav_sigma_max_m``."""
    if not len(s.t_nav):
        return {}
    truth = (s.t_current, s.current_ne) if len(s.t_current) > 1 else (None, None)
    estimates = [CurrentEstimate(t, n, e, dive, (r_n, r_e))
                 for t, n, e, dive, r_n, r_e in s.estimates.tolist()]
    out = model_navigation_metrics(s.custom_data.get('navigation'), estimates, *truth)
    out['gps_fixes'] = len(s.t_fix)
    true_ne = np.column_stack([np.interp(s.t_nav, s.t, s.pos_ned[:, i]) for i in range(2)])
    err = np.hypot(*(s.nav_pos_ned[:, 0:2] - true_ne).T)
    before = dead_reckoning_errors(s)
    out.update(nav_error_max_m=float(np.nanmax(np.concatenate([err, before]))),
               nav_error_end_m=float(err[-1]), nav_error_before_fix_m=before,
               nav_sigma_max_m=float(s.nav_sigma.max()))
    return out


def dead_reckoning_errors(s: MissionSeries) -> list[float]:
    """Per current estimate, the dead-reckoning error (m, horizontal, estimate − truth) the
    fix that made it corrected: the dead-reckoned position is the fix minus the estimate's
    residual, the truth the odometry at the fix's time. The navigator publishes its
    estimate after the fix of the same period, so this, the largest error of each dive, is
    in no nav/odom sample; ``dr_error_at_surfacing_m`` (|fix − dead reckoning|) adds the
    fix's own noise to it. NaN where the bag holds no such fix (or no datum)."""
    out = []
    for t, *_, r_n, r_e in s.estimates.tolist():
        k = np.flatnonzero(np.abs(s.t_fix - t) < 1e-6)
        if not k.size or not np.isfinite(s.fix_ne[k[0]]).all():
            out.append(math.nan)
            continue
        fix_n, fix_e = s.fix_ne[k[0]]
        true_n, true_e = (float(np.interp(t, s.t, s.pos_ned[:, i])) for i in range(2))
        out.append(math.hypot(fix_n - r_n - true_n, fix_e - r_e - true_e))
    return out


def energy_from_custom_data(custom: dict[str, str]) -> tuple[EnergyConfig, float, str]:
    """The energy figures and gravity (m/s²) a bag carries, and where they came from:
    ``bag``, or ``defaults`` (docs/MODEL.md "Energy") for a bag recorded without them."""
    if 'energy' not in custom:
        return EnergyConfig(), float(custom.get('gravity', 9.81)), 'defaults'
    try:
        section = json.loads(custom['energy'])
        cfg = section_to_dataclass(EnergyConfig, section, 'bag custom_data', 'energy')
        return cfg, float(custom.get('gravity', 9.81)), 'bag'
    except (ValueError, GliderConfigError) as exc:
        raise ValueError(f'bag custom_data energy: {exc}') from None


def bag_energy(s: MissionSeries, surface_depth: float,
               bounds: tuple[float, float] | None,
               via: Array | None = None) -> dict[str, Any] | None:
    """:func:`glider_ros.model.energy.energy_metrics` of a bag's series (internal state
    times, ballast and r_P; depth and position from odometry at those times; ``via``: the
    legs' ends of a waypoint mission), with ``energy_figures`` saying where the figures
    came from; None without internal state."""
    if len(s.t_internal) < 2:
        return None
    cfg, gravity, origin = energy_from_custom_data(s.custom_data)
    pos = np.column_stack([np.interp(s.t_internal, s.t, s.pos_ned[:, i]) for i in range(3)])
    d_min = bounds[0] if bounds is not None else 1.0
    out = energy_metrics(cfg, gravity, s.t_internal, pos, s.m_b, s.r_p, surface_depth, d_min,
                         () if via is None else via)
    out['energy_figures'] = origin
    if len(s.t_battery):  # what the simulator's battery said last
        out['state_of_charge_end'] = float(s.battery_fraction[np.argmax(s.t_battery)])
    return out


def _enum(cls: Any, value: int) -> Any:
    """``cls(value)``, or its NONE member for a number this version does not know."""
    try:
        return cls(value)
    except ValueError:
        return cls.NONE


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    slots = getattr(value, '__slots__', None)
    if slots:
        for name in slots:
            _flatten(f'{prefix}.{name}' if prefix else name, getattr(value, name), out)
    elif isinstance(value, (bytes, bytearray)):  # a uint8 array (a UUID): hex, as goal ids
        out[prefix] = value.hex()
    elif isinstance(value, (list, tuple)):
        for k, item in enumerate(value):
            _flatten(f'{prefix}[{k}]', item, out)
    else:
        out[prefix] = value


def write_csv(bag: str | os.PathLike[str], out_dir: Path,
              topic_names: Iterable[str] | None = None) -> list[Path]:
    """One CSV per topic (log/publish time in ns, then every field flattened; a uint8
    array such as a goal's UUID as hex), each renamed into place once complete;
    ``out_dir`` must not be a symbolic link."""
    if out_dir.is_symlink():
        raise ValueError(f'{out_dir} is a symbolic link: refusing to write through it')
    out_dir.mkdir(parents=True, exist_ok=True)
    writers: dict[str, csv.DictWriter[str]] = {}
    paths = []
    with contextlib.ExitStack() as files:
        for msg, decoded in reader.iter_decoded(bag, topic_names):
            row = {'log_time_ns': msg.log_time_ns, 'publish_time_ns': msg.publish_time_ns}
            _flatten('', decoded, row)
            if msg.topic not in writers:
                path = out_dir / (msg.topic.strip('/').replace('/', '__') + '.csv')
                stream = files.enter_context(atomic_open(path, 'w', newline='',
                                                         encoding='utf-8'))
                writer = csv.DictWriter(stream, fieldnames=list(row), extrasaction='ignore')
                writer.writeheader()
                writers[msg.topic] = writer
                paths.append(path)
            writers[msg.topic].writerow(row)
    return paths
