"""A bag of a headless mission: the topics the analysis and the exports read (odom,
internal_state, setpoint, guidance_status with the outcome, the target and the kinds of the
events of the steps it reports, at the graph's rate: :mod:`glider_ros.ros.status_rate`,
water_current, ctd) with the custom_data the mission runner writes,
through :class:`~glider_ros.bag.writer.BagWriter`, so that the exports and the analysis can
be tested and timed on a long mission without flying it through the graph."""

from __future__ import annotations

import math
from pathlib import Path

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from glider_msgs.msg import Ctd, GlideSetpoint, GuidanceStatus
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from glider_ros.bag.mission_info import energy_custom_data
from glider_ros.bag.qos import qos_to_dict
from glider_ros.bag.writer import BagWriter
from glider_ros.model.ctd import CTDSample
from glider_ros.model.description import describe
from glider_ros.model.scenario import Scenario
from glider_ros.model.simulate import MissionResult
from glider_ros.ros.conversions import (
    ctd_to_msg,
    internal_state_from_state,
    ned_to_enu,
    odometry_from_state,
    water_current_to_msg,
)
from glider_ros.ros.status_rate import STATUS_PERIOD, StatusRate

__all__ = ["write_headless_bag"]

NS = 1_000_000_000
EPOCH_NS = 1_780_000_000 * NS  # the wall time the "recording" starts at


def _stamp(t: float) -> Time:
    ns = round(t * NS)
    return Time(sec=ns // NS, nanosec=ns % NS)


def write_headless_bag(path: Path, sc: Scenario, res: MissionResult,
                       ctd: list[CTDSample] | None = None, *, datum: bool = True) -> Path:
    """Write ``res`` (and its CTD samples) as a bag at ``path``; ``datum=False`` leaves the
    datum out of the custom_data (a bag the exports must refuse)."""
    g = sc.guidance
    custom = {'scenario': sc.name, 'model': res.model, 'd_min': repr(g.d_min),
              'd_max': repr(g.d_max), 'surface_depth': repr(g.surface_depth),
              **energy_custom_data(sc.energy, sc.vehicle.g)}
    if sc.current is not None and sc.current.target_drifts:  # as the mission runner says it
        custom['target_drifts'] = 'true'
    if datum and sc.datum is not None:
        custom.update(datum_latitude_deg=repr(sc.datum.latitude_deg),
                      datum_longitude_deg=repr(sc.datum.longitude_deg),
                      datum_height=repr(sc.datum.height))
    qos = [qos_to_dict(QoSProfile(depth=10))]
    every = sc.timing.guidance_every
    rate = StatusRate(round(STATUS_PERIOD * NS))
    with BagWriter(path, custom_data=custom) as w:
        odom = w.add_topic('/glider/odom', 'nav_msgs/msg/Odometry', qos)
        internal = w.add_topic('/glider/internal_state', 'glider_msgs/msg/InternalState', qos)
        setpoint = w.add_topic('/glider/setpoint', 'glider_msgs/msg/GlideSetpoint', qos)
        status = w.add_topic('/glider/guidance_status', 'glider_msgs/msg/GuidanceStatus', qos)
        water = None if res.current_ne is None else w.add_topic(
            '/glider/water_current', 'geometry_msgs/msg/Vector3Stamped', qos)
        ctd_topic = None if ctd is None else w.add_topic('/glider/ctd', 'glider_msgs/msg/Ctd',
                                                         qos)
        events: dict[int, list[str]] = {}  # the kinds of each guidance step's events
        for e in res.events:
            events.setdefault(round(e.t * NS), []).append(e.kind)
        samples = iter(ctd or [])
        nxt = next(samples, None)
        model = describe(res.model)
        for k, t in enumerate(res.t):
            x3 = model.to_3d(res.x[k])
            stamp, log = _stamp(float(t)), EPOCH_NS + round(float(t) * NS)
            w.write(odom, serialize_message(odometry_from_state(x3, stamp, 'odom',
                                                                'base_link')), log)
            w.write(internal, serialize_message(internal_state_from_state(
                x3, sc.vehicle, float(res.u4[k]), stamp)), log)
            if water is not None and res.current_ne is not None:
                w.write(water, serialize_message(water_current_to_msg(
                    res.current_ne[k], stamp, 'odom', Vector3Stamped())), log)
            while ctd_topic is not None and nxt is not None and nxt.t <= t + 1e-9:
                w.write(ctd_topic, serialize_message(ctd_to_msg(nxt, _stamp(nxt.t),
                                                                'base_link', Ctd())), log)
                nxt = next(samples, None)
            if k % every:
                continue
            w.write(setpoint, serialize_message(GlideSetpoint(
                header=Header(stamp=stamp), mode=int(res.mode[k]), xi_d=float(res.xi_d[k]))),
                log)
            st = GuidanceStatus(mode=int(res.mode[k]), mission_state=int(res.mission_state[k]),
                                events=events.get(round(float(t) * NS), []))
            if st.mission_state >= GuidanceStatus.STATE_SURFACING:  # decided: transit's end
                st.outcome, st.outcome_reason = int(res.outcome), int(res.outcome_reason)
                st.miss_distance = res.miss_distance
            st.header.stamp = stamp
            target = res.target_ned if res.target_series is None else res.target_series[k]
            aimed = None
            if target is not None and math.isfinite(target[0]):
                aimed = ned_to_enu(tuple(float(v) for v in target))
                st.target.header.frame_id = 'odom'
                st.target.point.x, st.target.point.y, st.target.point.z = aimed
            key = (st.mission_state, st.mode, st.outcome, st.outcome_reason, aimed)
            if rate.due(round(float(t) * NS), key, st.events):
                w.write(status, serialize_message(st), log)
    return path
