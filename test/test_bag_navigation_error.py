"""The navigation error of a bag's analysis against the dead-reckoning error its fixes found:
the navigator publishes its estimate after the fix of the same period, so the dead-reckoned
position each fix corrects, the largest error of the dive, is in no nav/odom sample;
``nav_error_max_m`` was the largest error of the samples alone, smaller than
``dr_error_at_surfacing_m`` (which is |fix − dead reckoning|, the fix's noise included)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from glider_msgs.msg import CurrentEstimate as NavCurrent
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message

from glider_ros.bag.analysis import load_series, navigation_metrics
from glider_ros.bag.qos import qos_to_dict
from glider_ros.bag.writer import BagWriter
from glider_ros.model.geo import Datum
from glider_ros.model.navigation import CurrentEstimate, NavEstimate
from glider_ros.model.sensors import AttitudeSample
from glider_ros.ros.conversions import (
    current_estimate_to_msg,
    fix_to_msg,
    nav_odometry_to_msg,
    ns_to_stamp,
)

NS = 1_000_000_000
T0 = 1_700_000_000 * NS
DATUM = Datum(44.0, 9.0, 0.0)
SPEED, DRIFT, T_FIX = 0.5, 0.3, 60  # m/s north; m/s of dead-reckoning error; s
NOISE = (1.0, 0.5)  # m, the fix's error (north, east)


def _bag(path: Path) -> Path:
    """Truth north at 0.5 m/s; the dead reckoning falls behind at 0.3 m/s; the fix at 60 s
    (its own error NOISE) resets it; one estimate from it."""
    qos = [qos_to_dict(QoSProfile(depth=10))]
    custom = {'datum_latitude_deg': repr(DATUM.latitude_deg),
              'datum_longitude_deg': repr(DATUM.longitude_deg), 'datum_height': '0.0',
              'navigation': 'estimate'}
    att = AttitudeSample(0.0, 0.0, 0.0)
    fix = (SPEED * T_FIX + NOISE[0], NOISE[1])
    dr = SPEED * T_FIX - DRIFT * T_FIX  # the dead reckoning the fix replaces
    with BagWriter(path, custom_data=custom) as w:
        odom = w.add_topic('/glider/odom', 'nav_msgs/msg/Odometry', qos)
        nav = w.add_topic('/glider/nav/odom', 'nav_msgs/msg/Odometry', qos)
        cur = w.add_topic('/glider/nav/current', 'glider_msgs/msg/CurrentEstimate', qos)
        gps = w.add_topic('/glider/gps/fix', 'sensor_msgs/msg/NavSatFix', qos)
        for t in range(101):
            stamp, log = ns_to_stamp(t * NS), T0 + t * NS  # sim time, as the nodes stamp
            truth = Odometry()
            truth.header.stamp = stamp
            truth.pose.pose.position.y = SPEED * t  # ENU y = north
            truth.pose.pose.orientation.w = 1.0
            w.write(odom, serialize_message(truth), log)
            if t < T_FIX:
                north = SPEED * t - DRIFT * t
            else:  # from the fix on
                north = fix[0] + (SPEED - DRIFT) * (t - T_FIX)
            east = 0.0 if t < T_FIX else fix[1]
            est = NavEstimate(float(t), north, east, 10.0, att, 1.0, (0.0, 0.0))
            if t == T_FIX:
                w.write(gps, serialize_message(fix_to_msg(*fix, DATUM, stamp, 'gps', 4.0)),
                        log + 1)
                made = CurrentEstimate(float(t), 0.0, 0.0, float(T_FIX),
                                       (fix[0] - dr, fix[1]))
                w.write(cur, serialize_message(current_estimate_to_msg(
                    est, 1, made, float(t), stamp, 'odom', NavCurrent())), log + 2)
            w.write(nav, serialize_message(nav_odometry_to_msg(
                est, stamp, 'odom', 'base_link', 0.0, 0.0, 0.0)), log + 3)
    return path


def test_nav_error_max_holds_the_dead_reckoning_a_fix_corrected(tmp_path: Path) -> None:
    m = navigation_metrics(load_series(_bag(tmp_path / 'bag')))
    true_dr = DRIFT * T_FIX  # 18 m behind when the fix came
    [reported] = m['dr_error_at_surfacing_m']  # |fix − dead reckoning|: with the fix's noise
    assert reported == pytest.approx(math.hypot(true_dr + NOISE[0], NOISE[1]), abs=1e-6)
    # the samples alone: at most 17.7 m (t = 59 s), less than the error the fix found
    assert m['nav_error_max_m'] == pytest.approx(true_dr, abs=1e-3)
    assert m['nav_error_before_fix_m'] == [pytest.approx(true_dr, abs=1e-3)]
    assert m['gps_fixes'] == 1
