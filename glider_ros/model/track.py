"""One mission track: the time series every mission tool computes its metrics from.

Built by the headless loop (:func:`track_from_result`), from a bag
(``glider_ros.bag.analysis.series_track``) and by the mission runner's live watch
(``glider_ros.ros.track.track_from_messages``); :func:`glider_ros.model.metrics.mission_metrics`
is the one metrics function over it. One row per state sample (control period), SI units,
thesis frames (NED position, Euler angles of NED←FRD, thesis eq. 2.11).

The events of a track recorded through the graph come from its mode and mission-state series
and the event kinds its guidance statuses report, by :func:`events_from_series` (the headless
loop has the guidance's own events; they fall on the same samples).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from glider_ros.model.dynamics import (
    X2_M_B,
    X2_POSITION,
    X2_R_P,
    X2_THETA,
    X3_M_B,
    X3_POSITION,
    X3_QUATERNION,
    X3_R_P,
)
from glider_ros.model.guidance import GlideMode, GuidanceEvent, MissionState
from glider_ros.model.outcome import Outcome, OutcomeReason

if TYPE_CHECKING:
    from glider_ros.model.simulate import MissionResult

__all__ = ["REPORTED_KINDS", "MissionTrack", "euler_from_quaternions", "events_from_series",
           "positions_ned", "track_from_result"]

Array = NDArray[np.float64]


@dataclass
class MissionTrack:
    """Time series of one mission (N samples).

    Attributes
    ----------
    model : {'3d', 'planar'}
    t : (N,) s, sim time of each sample
    pos_ned : (N, 3) m
    euler : (N, 3) rad, ψ θ φ (planar: ψ = φ = 0)
    mode : (N,) GlideMode in effect at the sample (set-point of that sample or earlier)
    mission_state : (N,) MissionState after the guidance saw the sample
    target_ned : (N, 3) m, the target in effect (NaN before any)
    r_p : (N, 3) m, body FRD movable-mass position (NaN where not recorded)
    m_b : (N,) kg, ballast (NaN where not recorded)
    xi_d : (N,) rad, glide path angle of the set-point in effect (NaN before any)
    events : guidance events (t s, kind, data)
    outcome, outcome_reason : how it ended (:mod:`glider_ros.model.outcome`)
    miss_distance : m, the guidance's closest sampled approach of a reached or missed pass
    target_moves : the target drifts with the water (``current.target_drifts``): distances
        are to where it is at each sample, not to its last position
    """

    model: str
    t: Array
    pos_ned: Array
    euler: Array
    mode: NDArray[np.int64]
    mission_state: NDArray[np.int64]
    target_ned: Array
    r_p: Array
    m_b: Array
    xi_d: Array
    events: list[GuidanceEvent] = field(default_factory=list)
    outcome: Outcome = Outcome.NONE
    outcome_reason: OutcomeReason = OutcomeReason.NONE
    miss_distance: float = math.nan
    target_moves: bool = False

    @property
    def target(self) -> Array | None:
        """The last target in effect (NED, m), or None (a glide schedule)."""
        ok = np.nonzero(np.isfinite(self.target_ned[:, 0]))[0]
        return self.target_ned[ok[-1]].copy() if ok.size else None

    @property
    def complete(self) -> bool:
        """The guidance ended the mission (COMPLETE)."""
        return bool(np.any(self.mission_state == MissionState.COMPLETE))


def euler_from_quaternions(q: Array) -> Array:
    """(N, 3) ψ, θ, φ (rad, thesis eq. 2.11) of (N, 4) unit quaternions body→NED, scalar
    first."""
    q0, q1, q2, q3 = q.T
    theta = np.arcsin(np.clip(2.0 * (q0 * q2 - q1 * q3), -1.0, 1.0))
    phi = np.arctan2(2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    psi = np.arctan2(2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    return np.column_stack([psi, theta, phi])


def positions_ned(model: str, x: Array) -> Array:
    """(N, 3) positions NED (m) of the (N, 20) X3 or (N, 11) planar X2 states ``x`` (the
    planar track in the north-down plane)."""
    if model == "planar":
        north, down = x[:, X2_POSITION].T
        return np.column_stack([north, np.zeros(len(x)), down])
    return x[:, X3_POSITION].copy()


def track_from_result(res: MissionResult) -> MissionTrack:
    """The track of a headless :class:`~glider_ros.model.simulate.MissionResult`."""
    x, n = res.x, len(res.t)
    pos = positions_ned(res.model, x)
    if res.model == "planar":
        euler = np.column_stack([np.zeros(n), x[:, X2_THETA], np.zeros(n)])
        r_p1, r_p3 = x[:, X2_R_P].T
        r_p = np.column_stack([r_p1, np.zeros(n), r_p3])
        m_b = x[:, X2_M_B]
    else:
        euler = euler_from_quaternions(x[:, X3_QUATERNION])
        r_p, m_b = x[:, X3_R_P].copy(), x[:, X3_M_B].copy()
    target = np.full((n, 3), np.nan)
    if res.target_series is not None:
        target[:] = res.target_series
    elif res.target_ned is not None:
        target[:] = res.target_ned
    state = res.mission_state
    if state is None:  # a loop that records no state (model.fast): COMPLETE at the surfacing
        state = np.full(n, int(MissionState.TRANSIT), dtype=np.int64)
        surf = [e.t for e in res.events if e.kind == "surfaced"]
        if surf:
            state[res.t >= surf[0] - 1e-9] = MissionState.COMPLETE
    xi_d = np.full(n, np.nan) if res.xi_d is None else res.xi_d
    return MissionTrack(
        model=res.model, t=res.t.copy(), pos_ned=pos, euler=euler, mode=res.mode.copy(),
        mission_state=state.copy(), target_ned=target, r_p=r_p, m_b=m_b,
        xi_d=xi_d.copy(), events=list(res.events), outcome=res.outcome,
        outcome_reason=res.outcome_reason, miss_distance=res.miss_distance,
        target_moves=res.target_moves)


#: the events a status reports that the metrics read and the series cannot always show
REPORTED_KINDS = ("turn_complete", "dive")


def events_from_series(model: str, t: Array, mode: NDArray[np.int64],
                       mission_state: NDArray[np.int64], xi_d: Array, outcome: Outcome,
                       schedule: bool,
                       reported: Sequence[GuidanceEvent] | None = None) -> list[GuidanceEvent]:
    """The guidance events the metrics read, from a track's series: the end of the transit
    (``cylinder_entered`` in 3D, ``target_reached`` / ``target_missed`` / ``unreachable`` by the
    outcome in 2D) at the first SURFACING sample, ``surfaced`` at the first COMPLETE one,
    for a glide schedule a ``switch`` at each change of ξ_d; ``turn_complete`` and ``dive``
    (the end of a surfacing for a fix) as the guidance ``reported`` them in its statuses
    (GuidanceStatus ``events``: stamp, kind), or for statuses without them (an older bag,
    ``reported`` None) from the modes: a TURN that gives way to the DOWN glide (a turn that
    ends on an up leg, after a d_max boundary, is not seen) and a SURFACE that gives way to
    DOWN or TURN in transit."""
    events: list[GuidanceEvent] = []
    surfacing = np.nonzero(mission_state == MissionState.SURFACING)[0]
    complete = np.nonzero(mission_state == MissionState.COMPLETE)[0]
    first_end = surfacing[0] if surfacing.size else (complete[0] if complete.size else None)
    if first_end is not None and not schedule:
        if outcome == Outcome.UNREACHABLE:
            kind = "unreachable"
        elif model == "3d":
            kind = "cylinder_entered"
        else:
            kind = "target_missed" if outcome == Outcome.MISSED else "target_reached"
        events.append(GuidanceEvent(float(t[first_end]), kind))
    if reported is not None:
        events += [e for e in reported if e.kind in REPORTED_KINDS]
    else:  # a mode change at sample i: the guidance's step at t[i] chose it
        for i in 1 + np.nonzero(mode[1:] != mode[:-1])[0]:
            before, after = mode[i - 1], mode[i]
            if before == GlideMode.TURN and after == GlideMode.DOWN:
                events.append(GuidanceEvent(float(t[i]), "turn_complete"))
            elif (before == GlideMode.SURFACE and after in (GlideMode.DOWN, GlideMode.TURN)
                  and mission_state[i] == MissionState.TRANSIT):
                events.append(GuidanceEvent(float(t[i]), "dive"))
    if schedule:
        known = np.isfinite(xi_d)
        change = np.nonzero(known & np.concatenate(([True], xi_d[1:] != xi_d[:-1])))[0]
        events += [GuidanceEvent(float(t[i]), "switch", {"xi_deg": math.degrees(xi_d[i])})
                   for i in change]
    if complete.size:
        events.append(GuidanceEvent(float(t[complete[0]]), "surfaced"))
    return sorted(events, key=lambda e: e.t)
