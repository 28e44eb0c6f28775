"""The bag analysis of a waypoint mission (written as the graph publishes it, from a headless
run): the per-waypoint figures from the bag alone (legs in custom_data ``waypoints``, or in
the guidance's ``mission_legs`` messages for a bag any recorder made, the active waypoint
from the guidance status) equal the headless ones, and waypoints.png is drawn; a bag whose
waypoints entry is not a list of legs is refused by glider-analyze in one line."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from builtin_interfaces.msg import Time
from glider_msgs.msg import GlideSetpoint, GuidanceStatus
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from std_msgs.msg import Header, String

from glider_ros.bag.analysis import depth_bounds, load_series, mission_metrics
from glider_ros.bag.mission_info import info_to_text, scenario_custom_data
from glider_ros.bag.plots import figures, plot_all
from glider_ros.bag.qos import qos_to_dict
from glider_ros.bag.writer import BagWriter
from glider_ros.cli.mission import recorder_custom_data
from glider_ros.model.mission import Leg, MissionPlan, apply_mission, load_mission
from glider_ros.model.scenario import Scenario, load_scenario
from glider_ros.model.simulate import build_mission
from glider_ros.model.waypoint_metrics import legs_to_text
from glider_ros.ros import qos as ros_qos
from glider_ros.ros.conversions import internal_state_from_state, ned_to_enu, odometry_from_state
from glider_ros.ros.waypoints_action import plan_msgs

NS = 1_000_000_000
ANALYZE = [sys.executable, '-m', 'glider_ros.cli.analyze']
PLAN = """mission:
  name: two
  arrival_radius: 40.0
  waypoints:
    - {north: 420.0, east: 20.0, name: A}
    - {north: 420.0, east: 420.0, name: B}
  limits: {mission_time: 12000.0}
"""


def _stamp(t: float) -> Time:
    ns = round(t * NS)
    return Time(sec=ns // NS, nanosec=ns % NS)


@pytest.fixture(scope='module')
def flown(tmp_path_factory: pytest.TempPathFactory) -> tuple[MissionPlan, Scenario, Any]:
    """PLAN, its scenario and its headless run (once for the module's bags)."""
    f = tmp_path_factory.mktemp('plan') / 'two.yaml'
    f.write_text(PLAN)
    plan = load_mission(f)
    sc = apply_mission(load_scenario(plan.base), plan)
    return plan, sc, build_mission(sc, plan=plan).run()


def _write_bag(tmp_path: Path, flown: tuple[MissionPlan, Scenario, Any],
               waypoints: str | None, info: list[str] | None = None) -> tuple[Path, dict]:
    """The bag of the headless run of PLAN; ``waypoints`` the custom_data entry (None:
    none, the plans on mission_legs / mission_path instead, as the guidance publishes
    them: a first plan, a target that replaced it, the mission's plan). ``info``: no
    custom_data at all (a recorder of a hand-started graph) and these mission_info
    messages of the guidance instead."""
    plan, sc, res = flown
    bag = tmp_path / ('bag' if info is None else 'hand_bag')
    qos = [qos_to_dict(QoSProfile(depth=10))]
    every = round(sc.timing.guidance_period / sc.timing.control_period)
    # what glider-mission gives its recorder, with the waypoints entry under test
    custom = dict(kv.split('=', 1) for kv in recorder_custom_data(sc, plan))
    if waypoints is None:
        del custom['waypoints'], custom['mission']
    else:
        custom['waypoints'] = waypoints
    if info is not None:
        custom = {}
    with BagWriter(bag, custom_data=custom) as w:
        if info is not None:
            topic = w.add_topic('/glider/mission_info', 'std_msgs/msg/String',
                                [qos_to_dict(ros_qos.PLAN)])
            for k, text in enumerate(info):
                w.write(topic, serialize_message(String(data=text)), 1_500_000_000 * NS + k)
        if waypoints is None:
            latched = [qos_to_dict(ros_qos.PLAN)]
            path = w.add_topic('/glider/mission_path', 'nav_msgs/msg/Path', latched)
            legs = w.add_topic('/glider/mission_legs', 'std_msgs/msg/String', latched)
            start = tuple(sc.initial.position_ned[:2])
            other = [dataclasses.replace(leg, name='X', north=0.0)
                     for leg in plan.route()][:1]
            for k, plan_legs in enumerate((other, [], list(plan.route()))):
                for topic, msg in zip((path, legs), plan_msgs(plan_legs, start, 0.0, 'odom'),
                                      strict=True):
                    w.write(topic, serialize_message(msg), 1_600_000_000 * NS + k)
        odom = w.add_topic('/glider/odom', 'nav_msgs/msg/Odometry', qos)
        internal = w.add_topic('/glider/internal_state', 'glider_msgs/msg/InternalState', qos)
        setpoint = w.add_topic('/glider/setpoint', 'glider_msgs/msg/GlideSetpoint', qos)
        status = w.add_topic('/glider/guidance_status', 'glider_msgs/msg/GuidanceStatus', qos)
        for k, t in enumerate(res.t):
            stamp, log = _stamp(float(t)), 1_700_000_000 * NS + k * 1000
            w.write(odom, serialize_message(odometry_from_state(res.x[k], stamp, 'odom',
                                                                'base_link')), log)
            w.write(internal, serialize_message(internal_state_from_state(
                res.x[k], sc.vehicle, float(res.u4[k]), stamp)), log + 1)
            if k % every:
                continue
            w.write(setpoint, serialize_message(GlideSetpoint(
                header=Header(stamp=stamp), mode=int(res.mode[k]), xi_d=float(res.xi_d[k]))),
                log + 2)
            state = int(res.mission_state[k])
            st = GuidanceStatus(mode=int(res.mode[k]), mission_state=state)
            if state >= GuidanceStatus.STATE_SURFACING:
                st.outcome, st.outcome_reason = int(res.outcome), int(res.outcome_reason)
            st.header.stamp = stamp
            st.target.header.frame_id = 'odom'
            st.target.point.x, st.target.point.y, st.target.point.z = ned_to_enu(
                tuple(res.target_series[k]))
            w.write(status, serialize_message(st), log + 3)
    legs = legs_to_text(list(plan.route()))
    return bag, {'res': res, 'legs': legs}


def test_bag_waypoint_figures_match_headless(tmp_path: Path, flown: tuple) -> None:
    plan = flown[0]
    bag, run = _write_bag(tmp_path, flown, legs_to_text(list(plan.route())))
    ref = run['res'].metrics['waypoints']
    series = load_series(bag)
    ours = mission_metrics(series)['waypoints']
    assert [r['name'] for r in ours] == ['A', 'B'] and all(r['within_radius'] for r in ours)
    for a, b in zip(ours, ref, strict=True):
        assert a['closest_approach_m'] == pytest.approx(b['closest_approach_m'], abs=0.05)
        assert a['reached_time_s'] == pytest.approx(b['reached_time_s'], abs=1e-6)
        assert a['arrival_radius_m'] == b['arrival_radius_m'] == 40.0
    metrics = mission_metrics(series)
    assert (metrics['mission'], metrics['scenario']) == ('two', plan.base)
    # the titles name the mission, its base scenario second (they named aligned_3d alone)
    figs = figures(series, None, metrics)
    titles = [ax.get_title() for fig in figs.values() for ax in fig.axes if '(' in ax.get_title()]
    assert titles and all(t.endswith(f'(mission two over {plan.base})') for t in titles), titles
    report = {t.get_text() for ax in figs['report.png'].axes for t in ax.texts}
    assert any(text.startswith(f'mission two over {plan.base}, model 3D') for text in report)
    files = plot_all(series, tmp_path / 'out', metrics=metrics)
    assert tmp_path / 'out' / 'waypoints.png' in files
    assert (tmp_path / 'out' / 'waypoints.png').stat().st_size > 10_000


def test_bag_waypoints_from_the_guidance_plan_messages(tmp_path: Path, flown: tuple) -> None:
    """A bag any recorder made (nodes started by hand, the goal from glider-target): no
    custom_data waypoints, the plan in the messages; the last plan is the one flown. Before,
    such a bag gave no per-waypoint figures at all."""
    bag, run = _write_bag(tmp_path, flown, None)
    series = load_series(bag)
    assert 'waypoints' not in series.custom_data
    ours = mission_metrics(series)['waypoints']
    ref = run['res'].metrics['waypoints']
    assert [r['name'] for r in ours] == ['A', 'B'] and all(r['within_radius'] for r in ours)
    for a, b in zip(ours, ref, strict=True):
        assert a['closest_approach_m'] == pytest.approx(b['closest_approach_m'], abs=0.05)
        assert a['reached_time_s'] == pytest.approx(b['reached_time_s'], abs=1e-6)
        assert a['arrival_radius_m'] == 40.0


def test_hand_recorded_bag_analyses_as_the_runners(tmp_path: Path, flown: tuple) -> None:
    """A bag with no custom_data (any recorder of a hand-started graph) but the guidance's
    mission_info messages: the same series entries and metrics (depth bounds, overshoots,
    energy) as the bag glider-mission's recorder writes; the last message's band is the one
    flown. Before, such a bag had no depth bounds: no dive band in figures or metrics."""
    sc = flown[1]
    runner, _ = _write_bag(tmp_path, flown, None)
    first = info_to_text(scenario_custom_data(sc, (5.0, 50.0)))  # a band replaced since
    hand, _ = _write_bag(tmp_path, flown, None, [first, info_to_text(scenario_custom_data(sc))])
    ref, ours = load_series(runner), load_series(hand)
    assert ours.custom_data == ref.custom_data
    assert depth_bounds(ours) == (sc.guidance.d_min, sc.guidance.d_max) == (2.0, 100.0)
    metrics = mission_metrics(ours)
    assert metrics == mission_metrics(ref) and 'depth_overshoot_m' in metrics


def test_plan_messages_of_the_guidance() -> None:
    """mission_path: a pose per waypoint in odom ENU at the surface, heading along its leg;
    mission_legs: the legs as custom_data carries them; no legs: an empty path and []."""
    (a, b) = [Leg(0, 100.0, 0.0, 30.0, 'A', False), Leg(1, 100.0, 100.0, 20.0, 'B', True)]
    path, text = plan_msgs([a, b], (0.0, 0.0), 12.5, 'odom')
    assert path.header.frame_id == 'odom' and (path.header.stamp.sec,
                                               path.header.stamp.nanosec) == (12, 500_000_000)
    xy = [(p.pose.position.x, p.pose.position.y, p.pose.position.z) for p in path.poses]
    assert xy == [(0.0, 100.0, 0.0), (100.0, 100.0, 0.0)]
    yaw = [2 * math.atan2(p.pose.orientation.z, p.pose.orientation.w) for p in path.poses]
    assert yaw == pytest.approx([math.pi / 2, 0.0])  # north, then east (ENU yaw)
    assert text.data == legs_to_text([a, b])
    empty_path, empty = plan_msgs([], (0.0, 0.0), 0.0, 'odom')
    assert not empty_path.poses and empty.data == '[]'


def test_analyze_refuses_bad_waypoints_entry(tmp_path: Path, flown: tuple) -> None:
    bag, _ = _write_bag(tmp_path, flown, '{"not": "legs"}')
    out = subprocess.run([*ANALYZE, str(bag), '--out', str(tmp_path / 'o')],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 2 and out.stderr.count('\n') == 1, out.stderr
    assert 'custom_data waypoints: not a list of legs' in out.stderr
