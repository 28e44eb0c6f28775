"""The mission track from the graph's messages (the mission runner's live watch), and the
outcome read from a guidance status.

:func:`track_from_samples` turns what a watch received (poses and masses read from the
odometry and internal state, set-points, guidance status; :func:`track_from_messages` from
the decoded messages) into the :class:`~glider_ros.model.track.MissionTrack` that
:func:`glider_ros.model.metrics.mission_metrics` reads, as the bag analysis and the headless
loop do; :func:`outcome_of_status` and :func:`mission_outcome` give the mission's outcome
(:mod:`glider_ros.model.outcome`), whose :func:`~glider_ros.model.outcome.exit_status` is the
runner's exit status.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from glider_msgs.msg import GlideSetpoint, GuidanceStatus, InternalState
from nav_msgs.msg import Odometry

from glider_ros.model.dynamics import X3_POSE, X3_POSITION, X3_QUATERNION
from glider_ros.model.guidance import GlideMode, GuidanceEvent, MissionState
from glider_ros.model.outcome import Outcome, OutcomeReason, final_outcome
from glider_ros.model.track import MissionTrack, euler_from_quaternions, events_from_series
from glider_ros.ros.conversions import enu_to_ned, pose_twist_from_odometry, stamp_to_ns

__all__ = ["mission_outcome", "outcome_of_status", "track_from_messages", "track_from_samples"]


def outcome_of_status(msg: GuidanceStatus) -> tuple[Outcome, OutcomeReason, float]:
    """(outcome, reason, miss distance m) a status reports; a number this version does not
    know reads as NONE."""
    try:
        outcome = Outcome(msg.outcome)
    except ValueError:
        outcome = Outcome.NONE
    try:
        reason = OutcomeReason(msg.outcome_reason)
    except ValueError:
        reason = OutcomeReason.NONE
    return outcome, reason, float(msg.miss_distance)


def mission_outcome(last_status: GuidanceStatus | None, stop: OutcomeReason | None
                    ) -> tuple[Outcome, OutcomeReason]:
    """The mission's outcome from the last guidance status and why the run stopped (None: the
    guidance reported COMPLETE), by :func:`glider_ros.model.outcome.final_outcome`."""
    if last_status is None:
        return final_outcome(False, Outcome.NONE, OutcomeReason.NONE, stop)
    outcome, reason, _ = outcome_of_status(last_status)
    # a run stopped for another reason did not complete, whatever a status said last
    complete = stop is None and last_status.mission_state == MissionState.COMPLETE
    return final_outcome(complete, outcome, reason, stop)


def _latest(t: np.ndarray, stamps: list[int], values: list[float], before: float) -> np.ndarray:
    order = np.argsort(np.asarray(stamps, dtype=np.int64), kind="stable")
    st = np.asarray(stamps, dtype=np.int64)[order]
    vals = np.append(np.asarray(values, dtype=float)[order], before)
    k = np.searchsorted(st, t, side="right") - 1
    return np.where(k >= 0, vals[k], before)


def track_from_messages(model: str, odometry: Sequence[Odometry],
                        internal: Sequence[InternalState], setpoints: Sequence[GlideSetpoint],
                        statuses: Sequence[GuidanceStatus],
                        stop: OutcomeReason | None = None,
                        t_end_ns: int | None = None) -> MissionTrack:
    """:func:`track_from_samples` of decoded odometry and internal state messages (a
    non-finite odometry raises ConversionError)."""
    poses = {stamp_to_ns(m.header.stamp): pose_twist_from_odometry(m) for m in odometry}
    masses = {stamp_to_ns(m.header.stamp): ((m.r_p.x, m.r_p.y, m.r_p.z), m.m_b)
              for m in internal}
    modes = [(stamp_to_ns(m.header.stamp), m.mode, m.xi_d) for m in setpoints]
    return track_from_samples(model, poses, masses, modes, statuses, stop, t_end_ns)


def track_from_samples(model: str, poses: Mapping[int, Sequence[float]],
                       masses: Mapping[int, tuple[Sequence[float], float]],
                       setpoints: Sequence[tuple[int, int, float]],
                       statuses: Sequence[GuidanceStatus],
                       stop: OutcomeReason | None = None,
                       t_end_ns: int | None = None) -> MissionTrack:
    """The track of the samples received (one row per odometry stamp up to ``t_end_ns``).

    ``poses``: stamp (ns) -> the first 13 elements of X3 (position NED m, quaternion, rates,
    velocity); ``masses``: stamp -> (r_P m, m_b kg) of the internal state of that stamp (NaN
    where missing); ``setpoints``: (stamp ns, mode, ξ_d rad) of each set-point. Mode and ξ_d
    of the latest set-point, mission state and target of the
    latest status, the events by :func:`~glider_ros.model.track.events_from_series` (with the
    kinds the statuses report), the outcome by :func:`mission_outcome` with ``stop`` (why the
    run stopped; None: it completed)."""
    stamps = sorted(t for t in poses if t_end_ns is None or t <= t_end_ns)
    n = len(stamps)
    t_ns = np.asarray(stamps, dtype=np.int64)
    x3 = np.asarray([poses[s][X3_POSE] for s in stamps], dtype=float).reshape(n, X3_POSE.stop)
    r_p, m_b = np.full((n, 3), np.nan), np.full(n, np.nan)
    for i, s in enumerate(stamps):
        inner = masses.get(s)
        if inner is not None:
            r_p[i], m_b[i] = inner
    sp_ns = [sp[0] for sp in setpoints]
    mode = _latest(t_ns, sp_ns, [sp[1] for sp in setpoints], GlideMode.HOLD).astype(np.int64)
    xi_d = _latest(t_ns, sp_ns, [sp[2] for sp in setpoints], math.nan)
    st_ns = [stamp_to_ns(m.header.stamp) for m in statuses]
    state = _latest(t_ns, st_ns, [m.mission_state for m in statuses],
                    MissionState.IDLE).astype(np.int64)
    # the target of the latest status that carries one (one search, not a pass per status:
    # 2D guidance reports every period)
    aimed = [m for m in statuses if m.target.header.frame_id]
    aimed_ns = [stamp_to_ns(m.header.stamp) for m in aimed]
    aimed_ned = [enu_to_ned((m.target.point.x, m.target.point.y, m.target.point.z))
                 for m in aimed]
    target = np.column_stack([_latest(t_ns, aimed_ns, [p[i] for p in aimed_ned], math.nan)
                              for i in range(3)]).reshape(n, 3)
    last = max(statuses, key=lambda m: stamp_to_ns(m.header.stamp)) if statuses else None
    outcome, reason = mission_outcome(last, stop)
    miss = float(last.miss_distance) if last is not None else math.nan
    t = t_ns * 1e-9
    if model == "planar":
        euler = euler_from_quaternions(x3[:, X3_QUATERNION]) * (0.0, 1.0, 0.0)
        pos = x3[:, X3_POSITION] * (1.0, 0.0, 1.0)
    else:
        euler, pos = euler_from_quaternions(x3[:, X3_QUATERNION]), x3[:, X3_POSITION]
    schedule = not np.isfinite(target[:, 0]).any()
    reported = [GuidanceEvent(stamp_to_ns(m.header.stamp) * 1e-9, kind)
                for m in statuses for kind in m.events]
    events = events_from_series(model, t, mode, state, xi_d, outcome, schedule, reported)
    return MissionTrack(model=model, t=t, pos_ned=pos, euler=euler, mode=mode,
                        mission_state=state, target_ned=target, r_p=r_p, m_b=m_b, xi_d=xi_d,
                        events=events, outcome=outcome, outcome_reason=reason,
                        miss_distance=miss)
