"""The simulator's marker topics (glider_ros.ros.markers): what is redrawn when."""

from __future__ import annotations

import rclpy
from glider_msgs.msg import GuidanceStatus
from rclpy.context import Context

from glider_ros.model.scenario import load_scenario
from glider_ros.ros.conversions import ns_to_stamp
from glider_ros.ros.markers import PATH_STEP, MarkerPublisher


def _status(t_s: float, north: float) -> GuidanceStatus:
    msg = GuidanceStatus()
    msg.header.stamp = ns_to_stamp(round(t_s * 1e9))
    msg.target.header.frame_id = 'odom'
    msg.target.point.x, msg.target.point.y = 0.0, north
    return msg


def test_a_drifting_target_is_redrawn_once_per_path_step(ros_env: dict[str, str]) -> None:
    """A target moving every status (drifting_target_3d) redrew the mission each second of
    sim time: 2452 latched arrays a mission, more than a starved recorder's history held (515
    lost at load 10, composed). Now at most once per PATH_STEP; a target set or re-planned
    (a status with an event) at once."""
    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        node = rclpy.create_node('markers_test', context=context)
        sc = load_scenario('aligned_3d')
        markers = MarkerPublisher(node, sc.guidance, False, 'odom', 'base_link')
        drawn: list[float] = []
        publish = markers._pub_mission.publish
        markers._pub_mission.publish = lambda msg: (drawn.append(len(drawn)), publish(msg))
        markers.on_state(0, (0.0, 0.0, 0.0))
        assert len(drawn) == 1  # the band at the first state
        for k in range(100):  # 100 s of statuses, the target 0.3 m further each
            markers.on_status(_status(float(k), 1000.0 + 0.3 * k))
        assert len(drawn) == 1 + 100 / PATH_STEP
        for k in range(100, 103):  # steady: nothing to redraw
            markers.on_status(_status(float(k), 1000.0 + 0.3 * 99))
        before = len(drawn)
        moved = _status(103.0, 2000.0)
        moved.events = ['target_set']  # re-planned: drawn at once
        markers.on_status(moved)
        assert len(drawn) == before + 1
        markers.on_status(_status(104.0, 2000.3))  # drifting on: not before the step
        assert len(drawn) == before + 1
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
