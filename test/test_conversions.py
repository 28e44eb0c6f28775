"""glider_ros.ros.conversions: frames, round trips, refusals (no ROS graph)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, TransformStamped
from glider_msgs.msg import GlideSetpoint
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import NavSatStatus
from tf2_msgs.msg import TFMessage

from glider_ros.model.dynamics import planar_from_state3d, state3d_from_planar
from glider_ros.model.frames import quat_from_euler, rotation_matrix
from glider_ros.model.geo import DatumConfig
from glider_ros.model.guidance import GlideMode, Setpoint
from glider_ros.model.navigation import CurrentEstimate, NavEstimate
from glider_ros.model.params import load_vehicle
from glider_ros.model.scenario import config_dir
from glider_ros.model.sensors import AttitudeSample
from glider_ros.ros import conversions as c

RNG = np.random.default_rng(7)
VEH = load_vehicle(config_dir() / 'slocum_3d.yaml')
STAMP = c.ns_to_stamp(1_234_567_890_123)


def _random_state() -> list[float]:
    q = RNG.normal(size=4)
    q /= np.linalg.norm(q)
    return [*RNG.normal(scale=100.0, size=3), *q, *RNG.normal(scale=0.1, size=3),
            *RNG.normal(scale=0.5, size=3), *RNG.normal(scale=0.05, size=3),
            *RNG.normal(scale=3.0, size=3), float(RNG.uniform(0.5, 2.0))]


def _flu_to_enu_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return rotation_matrix((w, x, y, z))  # same Hamilton convention, scalar first


def test_stamp_round_trip() -> None:
    assert c.stamp_to_ns(STAMP) == 1_234_567_890_123
    assert (STAMP.sec, STAMP.nanosec) == (1234, 567_890_123)


def test_odometry_from_the_serialized_message() -> None:
    """The stamp and the 13 elements of X3 read from the CDR bytes are the deserialized
    message's, whatever the frame names' lengths (the alignment after them); what cannot be
    a (little-endian) Odometry is refused, and a non-finite one when asked."""
    rng = np.random.default_rng(3)
    for n, t_ns in enumerate((0, 100_000_000, 2_458_123_456_789, 2**31 * 1_000_000_000 - 1)):
        x3 = rng.normal(size=14)
        x3[3:7] /= np.linalg.norm(x3[3:7])
        odom = c.odometry_from_state(x3, c.ns_to_stamp(t_ns), 'o' * n, 'b' * (2 * n + 1))
        odom.pose.covariance[:] = rng.normal(size=36)
        odom.twist.covariance[:] = rng.normal(size=36)
        data = serialize_message(odom)
        stamp, pose_twist = c.odometry_pose_twist_cdr(data)
        assert stamp == t_ns
        assert pose_twist == c.pose_twist_from_odometry(deserialize_message(data, Odometry))
    big_endian = b'\x00\x00' + data[2:]
    for bad in (b'', b'\x00\x01\x00\x00', big_endian, data[:40]):
        with pytest.raises(c.ConversionError):
            c.odometry_pose_twist_cdr(bad)
    odom.pose.pose.orientation.w = math.inf
    data = serialize_message(odom)
    assert c.odometry_pose_twist_cdr(data)[1][6] == math.inf  # q3 = (w - z) / sqrt 2
    with pytest.raises(c.ConversionError, match='odometry is not finite'):
        c.odometry_pose_twist_cdr(data, finite=True)


def _cdr_bad(data: bytes) -> list[bytes]:
    """What cannot be the message of ``data``: empty, big-endian, cut short."""
    return [b'', b'\x00\x01\x00\x00', b'\x00\x00' + data[2:], data[:len(data) // 2]]


def _internal(x3: Sequence[float], frame: str = c.BODY_FRD_FRAME) -> c.InternalSample:
    msg = c.internal_state_from_state(x3, VEH, 0.01, STAMP)
    msg.header.frame_id = frame
    stamp, sample = c.internal_state_cdr(serialize_message(msg))
    assert stamp == c.stamp_to_ns(STAMP)
    return sample


def test_internal_state_command_setpoint_from_the_serialized_message() -> None:
    """The controller's internal_state and set-point and the simulator's command read from
    their CDR bytes are the messages' fields; what cannot be one is refused."""
    x3 = _random_state()
    msg = c.internal_state_from_state(x3, VEH, 0.01, STAMP)
    sample = _internal(x3)
    assert sample == (msg.header.frame_id, (msg.r_p.x, msg.r_p.y, msg.r_p.z),
                      (msg.r_p_dot.x, msg.r_p_dot.y, msg.r_p_dot.z), msg.m_b)
    sp = Setpoint(GlideMode.TURN, -0.52, (0.01, 0.002, 0.04), 0.4, 1.2, True, 0.02)
    cmd = c.command_to_msg((0.1, -0.2, 0.3), -0.004, STAMP)
    for data, read in [(serialize_message(msg), c.internal_state_cdr),
                       (serialize_message(c.setpoint_to_msg(sp, STAMP)), c.setpoint_from_cdr),
                       (serialize_message(cmd), c.command_from_cdr)]:
        for bad in _cdr_bad(data):
            with pytest.raises(c.ConversionError, match='not a serialized'):
                read(bad)


def test_heading_north_is_enu_yaw_90() -> None:
    """Level, facing north (NED identity) = REP-103 yaw +90 deg about ENU z."""
    x, y, z, w = c.quat_ned_frd_to_enu_flu((1.0, 0.0, 0.0, 0.0))
    assert (x, y) == (0.0, 0.0)
    assert math.isclose(2.0 * math.atan2(z, w), math.pi / 2, abs_tol=1e-15)


@pytest.mark.parametrize('euler', [(0.3, -0.4, 0.2), (2.9, 0.6, -1.0), (-1.2, -1.4, 3.0)])
def test_quaternion_is_the_frame_change(euler: tuple[float, float, float]) -> None:
    """R_enu_flu = T R_ned_frd S with T: NED->ENU, S: FLU->FRD."""
    q = quat_from_euler(*euler)
    t = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    s = np.diag([1.0, -1.0, -1.0])
    expected = t @ rotation_matrix(q) @ s
    got = _flu_to_enu_matrix(*c.quat_ned_frd_to_enu_flu(q))
    np.testing.assert_allclose(got, expected, atol=1e-15)


def test_odometry_frames_and_vectors() -> None:
    x3 = _random_state()
    odom = c.odometry_from_state(x3, STAMP, 'world', 'hull')
    assert (odom.header.frame_id, odom.child_frame_id) == ('world', 'hull')
    p = odom.pose.pose.position
    assert (p.x, p.y, p.z) == (x3[1], x3[0], -x3[2])
    lin = odom.twist.twist.linear
    assert (lin.x, lin.y, lin.z) == (x3[10], -x3[11], -x3[12])
    # world velocity from the message equals R v of the model, in ENU
    o = odom.pose.pose.orientation
    v_enu = _flu_to_enu_matrix(o.x, o.y, o.z, o.w) @ [lin.x, lin.y, lin.z]
    v_ned = rotation_matrix(x3[3:7]) @ x3[10:13]
    np.testing.assert_allclose(v_enu, c.ned_to_enu(v_ned), atol=1e-14)


@pytest.mark.parametrize('seed', range(5))
def test_state_round_trip(seed: int) -> None:
    del seed
    x3 = _random_state()
    odom = c.odometry_from_state(x3, STAMP, 'odom', 'base_link')
    internal = c.internal_state_from_state(x3, VEH, 0.01, STAMP)
    assert internal.header.frame_id == 'base_link_frd'
    assert math.isclose(internal.m_0, VEH.m_h + VEH.m_bar + x3[19] - VEH.m, abs_tol=1e-15)
    back = c.state_from_messages(odom, _internal(x3), VEH)
    np.testing.assert_allclose(back, x3, rtol=1e-14, atol=1e-15)


def test_planar_round_trip() -> None:
    x2 = (12.0, 34.0, -0.5, 0.01, 0.3, 0.02, 0.02, 0.04, 0.7, 0.05, 1.3)
    x3 = state3d_from_planar(x2)
    odom = c.odometry_from_state(x3, STAMP, 'odom', 'base_link')
    back = planar_from_state3d(c.state_from_messages(odom, _internal(x3), VEH))
    np.testing.assert_allclose(back, x2, rtol=1e-14, atol=1e-15)


def test_command_round_trip() -> None:
    msg = c.command_to_msg((0.1, -0.2, 0.3), -0.004, STAMP)
    assert c.command_from_cdr(serialize_message(msg)) == (c.stamp_to_ns(STAMP),
                                                          (0.1, -0.2, 0.3), -0.004)
    planar = c.command_to_msg((0.1, 0.3), 0.0, STAMP)
    assert (planar.u.x, planar.u.y, planar.u.z) == (0.1, 0.0, 0.3)
    with pytest.raises(c.ConversionError, match='not finite'):
        c.command_to_msg((math.nan, 0.0, 0.0), 0.0, STAMP)


def test_setpoint_round_trip() -> None:
    sp = Setpoint(GlideMode.TURN, -0.52, (0.01, 0.002, 0.04), 0.4, 1.2, True, 0.02)
    for held in (sp, Setpoint(GlideMode.UP, 0.4, (0.02, 0.0, 0.03), 0.2)):
        assert c.setpoint_from_cdr(serialize_message(c.setpoint_to_msg(held, STAMP))) == (
            c.stamp_to_ns(STAMP), held)
    bad = c.setpoint_to_msg(sp, STAMP)
    bad.mode = 9
    with pytest.raises(c.ConversionError, match='mode 9'):
        c.setpoint_from_cdr(serialize_message(bad))
    inf = GlideSetpoint(mode=1, xi_d=math.inf)
    inf.header.frame_id = c.BODY_FRD_FRAME
    with pytest.raises(c.ConversionError, match='not finite'):
        c.setpoint_from_cdr(serialize_message(inf))
    bad = c.setpoint_to_msg(sp, STAMP)
    bad.header.frame_id = 'base_link'
    with pytest.raises(c.ConversionError, match="set-point in frame 'base_link', expected"):
        c.setpoint_from_cdr(serialize_message(bad))


@pytest.mark.parametrize('u, u4', [((math.nan, 0.0, 0.0), 0.0), ((0.0, 0.0, 0.0), math.inf),
                                   ((0.0, -math.inf, 0.0), 0.0)])
def test_command_refused_not_finite(u: tuple[float, float, float], u4: float) -> None:
    msg = c.command_to_msg((0.0, 0.0, 0.0), 0.0, STAMP)
    msg.u.x, msg.u.y, msg.u.z = u
    msg.u4 = u4
    with pytest.raises(c.ConversionError, match='actuator command is not finite'):
        c.command_from_cdr(serialize_message(msg))


def test_command_and_internal_state_frames() -> None:
    msg = c.command_to_msg((0.1, 0.0, 0.0), 0.0, STAMP)
    msg.header.frame_id = ''
    with pytest.raises(c.ConversionError, match="actuator command in frame ''"):
        c.command_from_cdr(serialize_message(msg))
    x3 = state3d_from_planar((12.0, 34.0, -0.5, 0.01, 0.3, 0.02, 0.02, 0.04, 0.7, 0.05, 1.3))
    odom = c.odometry_from_state(x3, STAMP, 'odom', 'base_link')
    with pytest.raises(c.ConversionError, match="internal state in frame 'base_link'"):
        c.state_from_messages(odom, _internal(x3, 'base_link'), VEH)


def _target(frame: str, x: float, y: float, z: float) -> PointStamped:
    msg = PointStamped()
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = x, y, z
    return msg


def test_targets() -> None:
    assert c.target_to_ned(_target('odom_ned', 500.0, 60.0, 0.0)) == (500.0, 60.0, 0.0)
    assert c.target_to_ned(_target('odom', 60.0, 500.0, -100.0)) == (500.0, 60.0, 100.0)
    back = c.target_point_enu((500.0, 60.0, 100.0), STAMP)
    assert (back.point.x, back.point.y, back.point.z) == (60.0, 500.0, -100.0)
    with pytest.raises(c.ConversionError, match="frame 'map' is not accepted"):
        c.target_to_ned(_target('map', 1.0, 2.0, 3.0))
    with pytest.raises(c.ConversionError, match='not finite'):
        c.target_to_ned(_target('odom', math.nan, 2.0, 3.0))


def test_geodetic_targets() -> None:
    """A target in latitude/longitude (frame wgs84) about the scenario's datum: pymap3d's
    local NED, round trip to the millimetre; refused without a datum or out of range."""
    from glider_ros.model.geo import DatumConfig, ned_to_geodetic

    datum = DatumConfig(43.0, 7.5)
    lat, lon, _ = ned_to_geodetic(datum, 500.0, 60.0, 0.0)
    n, e, d = c.target_to_ned(_target('wgs84', lat, lon, 0.0), datum=datum)
    assert (n, e, d) == pytest.approx((500.0, 60.0, 0.0), abs=1e-3)
    # 0.001 deg of latitude is about 111 m at 43 N
    n2, e2, _ = c.target_to_ned(_target('wgs84', 43.001, 7.5, 5.0), datum=datum)
    assert n2 == pytest.approx(111.1, abs=0.2) and abs(e2) < 1e-6
    with pytest.raises(c.ConversionError, match='needs the scenario'):
        c.target_to_ned(_target('wgs84', lat, lon, 0.0))
    with pytest.raises(c.ConversionError, match='out of range'):
        c.target_to_ned(_target('wgs84', 95.0, lon, 0.0), datum=datum)


def test_non_finite_state_refused() -> None:
    x3 = _random_state()
    x3[11] = math.inf
    with pytest.raises(c.ConversionError, match='state is not finite'):
        c.odometry_from_state(x3, STAMP, 'odom', 'base_link')


# ---------------------------------------------------------------- sensors and navigation

DATUM = DatumConfig(latitude_deg=36.8, longitude_deg=-122.0)


def test_sensor_messages_round_trip() -> None:
    p = c.pressure_from_msg(c.pressure_to_msg(1.5e6, STAMP, 'base_link', 1e4))
    assert p == 1.5e6
    att = AttitudeSample(0.1, -0.4, 2.5)
    back = c.imu_from_msg(c.imu_to_msg(att, STAMP, 'base_link', 1e-5, 3e-4))
    np.testing.assert_allclose(back, att, atol=1e-14)
    msg = c.imu_to_msg(att, STAMP, 'base_link', 1e-5, 3e-4)
    assert msg.angular_velocity_covariance[0] == -1.0  # not provided
    assert msg.orientation_covariance[8] == 3e-4
    fix = c.fix_to_msg(1234.5, -678.9, DATUM, STAMP, 'base_link', 9.0)
    assert fix.status.status == NavSatStatus.STATUS_FIX
    assert fix.latitude > DATUM.latitude_deg and fix.longitude < DATUM.longitude_deg
    np.testing.assert_allclose(c.fix_from_msg(fix, DATUM), (1234.5, -678.9), atol=1e-6)


@pytest.mark.parametrize('change', ['no_fix', 'nan_lat', 'inf_lon', 'lat_range'])
def test_bad_fix_refused(change: str) -> None:
    fix = c.fix_to_msg(10.0, 20.0, DATUM, STAMP, 'base_link', 9.0)
    if change == 'no_fix':
        fix.status.status = NavSatStatus.STATUS_NO_FIX
    elif change == 'nan_lat':
        fix.latitude = math.nan
    elif change == 'inf_lon':
        fix.longitude = math.inf
    else:
        fix.latitude = 91.0
    with pytest.raises(c.ConversionError):
        c.fix_from_msg(fix, DATUM)


def test_bad_pressure_and_imu_refused() -> None:
    msg = c.pressure_to_msg(1.5e6, STAMP, 'base_link', 0.0)
    for bad in (math.nan, -1.0, 0.0):
        msg.fluid_pressure = bad
        with pytest.raises(c.ConversionError):
            c.pressure_from_msg(msg)
    imu = c.imu_to_msg(AttitudeSample(0.0, 0.0, 0.0), STAMP, 'base_link', 0.0, 0.0)
    imu.orientation.w = 2.0
    with pytest.raises(c.ConversionError, match='unit'):
        c.imu_from_msg(imu)
    imu.orientation.w = math.nan
    with pytest.raises(c.ConversionError):
        c.imu_from_msg(imu)


def test_navigation_estimate_messages() -> None:
    att = AttitudeSample(0.05, -0.3, 1.0)
    est = NavEstimate(12.3, 100.0, 50.0, 30.0, att, 4.0, (0.01, 0.1))
    odom = c.nav_odometry_to_msg(est, STAMP, 'odom', 'base_link', 1e-4, 2e-5, 3e-4)
    x = c.pose_twist_from_odometry(odom)
    np.testing.assert_allclose(x[0:3], (100.0, 50.0, 30.0))
    np.testing.assert_allclose(x[3:7], est.state3d([0.0] * 20)[3:7], atol=1e-15)
    assert odom.pose.covariance[0] == odom.pose.covariance[7] == 16.0  # sigma^2, m^2
    assert odom.pose.covariance[14] == 1e-4
    latest = CurrentEstimate(1000.0, 0.01, 0.1, 900.0, (9.0, 90.0))
    cur = c.current_estimate_to_msg(est, 1, latest, 1000.0, STAMP, 'odom')
    assert (cur.velocity.x, cur.velocity.y) == (0.1, 0.01)  # ENU
    assert (cur.residual.x, cur.residual.y) == (90.0, 9.0)
    current, n, fix_ns, sigma = c.current_estimate_from_msg(cur)
    assert current == (0.01, 0.1) and n == 1 and fix_ns == 1_000_000_000_000 and sigma == 4.0
    cur.position_sigma = -1.0
    with pytest.raises(c.ConversionError):
        c.current_estimate_from_msg(cur)


@pytest.mark.parametrize('n', range(4))
def test_packed_messages_are_the_messages(n: int) -> None:
    """odom and its /tf, internal_state, actuator_cmd and setpoint packed as CDR bytes
    (conversions.*_cdr, the nodes' publishing path) deserialize to the messages the *_msg /
    *_from_state conversions build, whatever the frame names' lengths (the alignment after
    them), with the same length (only padding bytes may differ: Fast CDR leaves them
    unset)."""
    rng = np.random.default_rng(n)
    x3 = list(rng.normal(size=20))
    q = np.asarray(x3[3:7])
    x3[3:7] = list(q / np.linalg.norm(q))
    t_ns = int(rng.integers(0, 2**42))
    stamp = c.ns_to_stamp(t_ns)
    frame, child = 'o' * n, 'b' * (2 * n + 1)

    def same(data: bytes, msg: object) -> None:
        assert deserialize_message(data, type(msg)) == msg
        assert len(data) == len(serialize_message(msg))

    odom_cdr, tf_cdr = c.odometry_cdr(x3, t_ns, frame, child)
    odom = c.odometry_from_state(x3, stamp, frame, child)
    same(odom_cdr, odom)
    tf = TransformStamped()
    tf.header, tf.child_frame_id = odom.header, child
    p, o = odom.pose.pose.position, odom.pose.pose.orientation
    tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = (
        p.x, p.y, p.z)
    r = tf.transform.rotation
    r.x, r.y, r.z, r.w = o.x, o.y, o.z, o.w
    same(tf_cdr, TFMessage(transforms=[tf]))
    same(c.internal_state_cdr_from_state(x3, VEH, 0.01, t_ns),
         c.internal_state_from_state(x3, VEH, 0.01, stamp))
    same(c.command_cdr(x3[:3], x3[3], t_ns), c.command_to_msg(x3[:3], x3[3], stamp))
    same(c.command_cdr(x3[:2], x3[3], t_ns), c.command_to_msg(x3[:2], x3[3], stamp))
    sp = Setpoint(GlideMode.TURN, x3[0], (x3[1], x3[2], x3[4]), x3[5], x3[6], n % 2 == 0,
                  x3[7])
    same(c.setpoint_cdr(sp, t_ns), c.setpoint_to_msg(sp, stamp))
    bad = list(x3)
    bad[0] = math.nan
    for pack in (lambda: c.odometry_cdr(bad, t_ns, frame, child),
                 lambda: c.command_cdr((math.inf, 0.0, 0.0), 0.0, t_ns),
                 lambda: c.setpoint_cdr(dataclasses.replace(sp, xi_d=math.nan), t_ns)):
        with pytest.raises(c.ConversionError, match='not finite'):
            pack()
    bad = list(x3)
    bad[19] = math.inf
    with pytest.raises(c.ConversionError, match='internal state is not finite'):
        c.internal_state_cdr_from_state(bad, VEH, 0.0, t_ns)
