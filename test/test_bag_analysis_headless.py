"""The bag analysis of a headless mission written as the node graph would publish it gives
the headless metrics (frames, closest approach, surfacing, depth overshoot) within the
issue's 0.05 m, with the depth bounds and model taken from the bag's custom_data and the
target from the guidance status."""

from __future__ import annotations

from pathlib import Path

import pytest
from builtin_interfaces.msg import Time
from glider_msgs.msg import GlideSetpoint, GuidanceStatus
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from glider_ros.bag.analysis import load_series, mission_metrics
from glider_ros.bag.qos import qos_to_dict
from glider_ros.bag.writer import BagWriter
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission
from glider_ros.ros.conversions import (
    internal_state_from_state,
    ned_to_enu,
    odometry_from_state,
    planar_to_3d,
)

NS = 1_000_000_000
STATE_TRANSIT, STATE_COMPLETE = 1, 3


def _stamp(t: float) -> Time:
    ns = round(t * NS)
    return Time(sec=ns // NS, nanosec=ns % NS)


@pytest.mark.parametrize('scenario', ['target_700_100_2d', 'aligned_3d'])
def test_bag_metrics_match_headless(tmp_path: Path, scenario: str) -> None:
    sc = load_scenario(scenario)
    res = build_mission(sc).run()
    surfaced = [e.t for e in res.events if e.kind == 'surfaced']
    assert res.complete and surfaced
    bag = tmp_path / scenario
    qos = [qos_to_dict(QoSProfile(depth=10))]
    g = sc.guidance
    every = round(sc.timing.guidance_period / sc.timing.control_period)
    custom = {'d_min': str(g.d_min), 'd_max': str(g.d_max),
              'surface_depth': str(g.surface_depth), 'model': res.model, 'scenario': scenario}
    with BagWriter(bag, custom_data=custom) as w:
        odom = w.add_topic('/glider/odom', 'nav_msgs/msg/Odometry', qos)
        internal = w.add_topic('/glider/internal_state', 'glider_msgs/msg/InternalState', qos)
        setpoint = w.add_topic('/glider/setpoint', 'glider_msgs/msg/GlideSetpoint', qos)
        status = w.add_topic('/glider/guidance_status', 'glider_msgs/msg/GuidanceStatus', qos)
        for k, t in enumerate(res.t):
            x3 = planar_to_3d(res.x[k]) if res.model == 'planar' else res.x[k]
            stamp, log = _stamp(float(t)), 1_700_000_000 * NS + k * 1000
            w.write(odom, serialize_message(odometry_from_state(
                x3, stamp, 'odom', 'base_link')), log)
            w.write(internal, serialize_message(internal_state_from_state(
                x3, sc.vehicle, float(res.u4[k]), stamp)), log + 1)
            if k % every:
                continue  # set-points and status come at the guidance rate
            w.write(setpoint, serialize_message(GlideSetpoint(
                header=Header(stamp=stamp), mode=int(res.mode[k]))),
                log + 2)
            st = GuidanceStatus(mode=int(res.mode[k]), mission_state=(
                STATE_COMPLETE if t >= surfaced[0] else STATE_TRANSIT))
            st.header.stamp = stamp
            st.target.header.frame_id = 'odom'
            st.target.point.x, st.target.point.y, st.target.point.z = ned_to_enu(res.target_ned)
            w.write(status, serialize_message(st), log + 3)
    ours = mission_metrics(load_series(bag))  # bounds, surface depth, model: custom_data
    ref = res.metrics
    assert ours['scenario'] == scenario
    for key in ('closest_approach_m', 'surfacing_distance_m', 'max_depth_m',
                'depth_overshoot_m', 'depth_overshoot_top_m', 'depth_overshoot_bottom_m'):
        assert ours[key] == pytest.approx(ref[key], abs=0.05), key
    for key in ('closest_approach_point_ned', 'surfacing_point_ned'):
        assert ours[key] == pytest.approx(ref[key], abs=0.05), key
    assert ours['mission_time_s'] == pytest.approx(ref['mission_time_s'], abs=1e-6)
    assert ours['dives'] >= 1
    assert ours['ballast_pumped_kg'] > 0.0 and ours['mass_travel_m'] > 0.0
