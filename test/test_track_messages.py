"""The mission track from what a watch received (glider_ros.ros.track.track_from_messages)."""

from __future__ import annotations

import numpy as np
from glider_msgs.msg import GuidanceStatus, InternalState
from nav_msgs.msg import Odometry

from glider_ros.model.guidance import MissionState
from glider_ros.ros.conversions import ns_to_stamp
from glider_ros.ros.track import track_from_messages

PERIOD_NS = 100_000_000


def _status(k: int, target_enu: tuple[float, float, float] | None,
            state: MissionState = MissionState.TRANSIT) -> GuidanceStatus:
    msg = GuidanceStatus()
    msg.header.stamp = ns_to_stamp(k * PERIOD_NS)
    msg.mission_state = int(state)
    if target_enu is not None:
        msg.target.header.frame_id = 'odom'
        msg.target.point.x, msg.target.point.y, msg.target.point.z = target_enu
    return msg


def test_target_of_each_sample_is_the_latest_status_that_carries_one() -> None:
    """Row k's target: the latest status at or before t_k with a target (a status without
    one keeps the previous; of two with one stamp, the later received), NaN before any;
    a status every period as 2D guidance sends them."""
    n = 400
    odom, internal = [], []
    for k in range(n):
        o, i = Odometry(), InternalState()
        o.header.stamp = i.header.stamp = ns_to_stamp(k * PERIOD_NS)
        o.pose.pose.orientation.w = 1.0
        i.header.frame_id = 'base_link_frd'
        odom.append(o)
        internal.append(i)
    statuses = [_status(k, None, MissionState.IDLE) for k in range(5)]
    statuses += [_status(k, (10.0, 20.0, -5.0)) for k in range(5, 200)]
    statuses += [_status(k, None) for k in range(200, 250)]  # no target: the last one holds
    statuses += [_status(250, (30.0, 40.0, -7.0)), _status(250, (1.0, 2.0, -3.0))]
    statuses += [_status(k, (1.0, 2.0, -3.0)) for k in range(251, n)]
    statuses = statuses[250:] + statuses[:250]  # the order received does not matter
    track = track_from_messages('3d', odom, internal, [], statuses)
    assert track.target_ned.shape == (n, 3)
    assert np.isnan(track.target_ned[:5]).all()
    np.testing.assert_array_equal(track.target_ned[5:250], [[20.0, 10.0, 5.0]] * 245)
    np.testing.assert_array_equal(track.target_ned[250:], [[2.0, 1.0, 3.0]] * (n - 250))
