"""Message <-> model conversions: the only place where NED/FRD meets ENU/FLU.

The model (``glider_ros.model``) works in the thesis frames: inertial NED, body FRD, unit
quaternion body->inertial scalar first (docs/CONTRACT.md).  On topics, ``odom`` follows
REP-103/105: pose in the world frame ``odom`` (ENU), child frame ``base_link`` (FLU), twist in
the child frame.  ``glider_msgs`` internal state, command and set-point stay in body FRD.

Every function here is pure (no node, no graph) and refuses non-finite numbers with
:class:`ConversionError`.  Scalar float code on purpose: these run on every control period.
"""

from __future__ import annotations

import contextlib
import functools
import math
import struct
from collections.abc import Iterator, Sequence
from typing import NamedTuple

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, Vector3Stamped
from glider_msgs.msg import ActuatorCommand, Ctd, GlideSetpoint, InternalState
from glider_msgs.msg import CurrentEstimate as NavCurrent
from nav_msgs.msg import Odometry
from sensor_msgs.msg import BatteryState, FluidPressure, Imu, NavSatFix, NavSatStatus

from glider_ros.bag.reader import CdrReader
from glider_ros.model.ctd import CTDSample
from glider_ros.model.description import MODEL_3D as X3
from glider_ros.model.dynamics import momentum_from_rate, r_p_dot3d
from glider_ros.model.energy import EnergyConfig, EnergyMeter
from glider_ros.model.frames import euler_from_quat, quat_from_euler
from glider_ros.model.geo import Datum, geodetic_to_ned, ned_to_geodetic
from glider_ros.model.guidance import GlideMode, MissionState, Setpoint
from glider_ros.model.navigation import CurrentEstimate, NavEstimate
from glider_ros.model.params import Vehicle
from glider_ros.model.sensors import AttitudeSample
from glider_ros.ros.cdr import CdrLayout

#: frame ids accepted for a target point
TARGET_FRAME_ENU = 'odom'
TARGET_FRAME_NED = 'odom_ned'
TARGET_FRAME_GEO = 'wgs84'  # x latitude deg, y longitude deg, z depth m (needs the datum)
#: frame id of the glider_msgs body-frame messages
BODY_FRD_FRAME = 'base_link_frd'
#: rotation base_link (FLU) <- base_link_frd (FRD), ROS order (x, y, z, w): a half turn about x
FRD_IN_FLU = (1.0, 0.0, 0.0, 0.0)

_S = math.sqrt(0.5)  # cos(45 deg): the ENU<-NED and FRD<-FLU rotations are 180 deg turns


class ConversionError(ValueError):
    """A message or value cannot be converted (non-finite, wrong frame, wrong size)."""


def _finite(values: Sequence[float], what: str) -> None:
    for value in values:
        if not math.isfinite(value):
            raise ConversionError(f'{what} is not finite: {tuple(values)}')


def _frame(frame_id: str, expected: str, what: str) -> None:
    if frame_id != expected:
        raise ConversionError(f"{what} in frame '{frame_id}', expected '{expected}'")


# ---------------------------------------------------------------- time stamps

def ns_to_stamp(t_ns: int) -> Time:
    """Integer nanoseconds -> builtin_interfaces/Time."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def stamp_to_ns(stamp: Time) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@contextlib.contextmanager
def _cdr(what: str) -> Iterator[None]:
    """Reading a serialized ``what``: what cannot be one raises ConversionError."""
    try:
        yield
    except (ValueError, struct.error, UnicodeDecodeError, IndexError) as exc:
        if isinstance(exc, ConversionError):
            raise
        raise ConversionError(f'not a serialized {what}: {exc}') from None


def odometry_pose_twist_cdr(data: bytes, finite: bool = False) -> tuple[int, list[float]]:
    """Stamp (ns) and the first 13 elements of X3 (:func:`pose_twist_from_odometry`; checked
    finite only with ``finite``) of a serialized nav_msgs/Odometry, read from its CDR bytes:
    a fifth of the cost of deserializing it (its two 36-element covariances are passed
    over).  ConversionError if ``data`` cannot be one (or, with ``finite``, is not finite)."""
    with _cdr('nav_msgs/Odometry'):
        c = CdrReader(data)
        stamp, _ = c.header()
        c.string()  # child_frame_id
        px, py, pz, qx, qy, qz, qw = c.float64s(7)
        c.skip_float64s(36)
        vx, vy, vz, wx, wy, wz = c.float64s(6)
    out = _pose_twist((px, py, pz), (qx, qy, qz, qw), (wx, wy, wz), (vx, vy, vz))
    if finite:
        _finite(out, 'odometry')
    return stamp, out


# ---------------------------------------------------------------- frames

def ned_to_enu(p: Sequence[float]) -> tuple[float, float, float]:
    """Point or vector NED -> ENU (m): (north, east, down) -> (east, north, up)."""
    return (p[1], p[0], -p[2])


def enu_to_ned(p: Sequence[float]) -> tuple[float, float, float]:
    """Point or vector ENU -> NED (m); the map is its own inverse."""
    return (p[1], p[0], -p[2])


def frd_to_flu(v: Sequence[float]) -> tuple[float, float, float]:
    """Body vector FRD -> FLU (forward, right, down) -> (forward, left, up)."""
    return (v[0], -v[1], -v[2])


def flu_to_frd(v: Sequence[float]) -> tuple[float, float, float]:
    """Body vector FLU -> FRD; the map is its own inverse."""
    return (v[0], -v[1], -v[2])


def quat_ned_frd_to_enu_flu(q: Sequence[float]) -> tuple[float, float, float, float]:
    """Attitude NED<-FRD (q0, q1, q2, q3 scalar first) -> ENU<-FLU (x, y, z, w) for ROS.

    q_enu_flu = q_enu_ned * q_ned_frd * q_frd_flu, with q_enu_ned a half turn about
    (1, 1, 0)/sqrt(2) and q_frd_flu a half turn about x.
    """
    a, b, c, d = q
    return (_S * (b + c), _S * (b - c), _S * (a - d), _S * (a + d))


def quat_enu_flu_to_ned_frd(x: float, y: float, z: float,
                            w: float) -> tuple[float, float, float, float]:
    """Attitude ENU<-FLU (ROS x, y, z, w) -> NED<-FRD (q0, q1, q2, q3 scalar first)."""
    return (_S * (w + z), _S * (x + y), _S * (x - y), _S * (w - z))


# ---------------------------------------------------------------- state vectors

def odometry_from_state(x3: Sequence[float], stamp: Time, frame_id: str,
                        child_frame_id: str, msg: Odometry | None = None) -> Odometry:
    """3D state X3 (NED/FRD) -> nav_msgs/Odometry (pose ENU, twist FLU in the child frame).

    Covariances stay zero (the simulator knows its state exactly).  Pass ``msg`` to reuse one.
    """
    out = Odometry() if msg is None else msg
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.child_frame_id = child_frame_id
    pos, ori = out.pose.pose.position, out.pose.pose.orientation
    lin, ang = out.twist.twist.linear, out.twist.twist.angular
    (pos.x, pos.y, pos.z, ori.x, ori.y, ori.z, ori.w, lin.x, lin.y, lin.z, ang.x, ang.y,
     ang.z) = _odometry_numbers(x3)
    return out


def _odometry_numbers(x3: Sequence[float]) -> tuple[float, ...]:
    """Position (ENU), orientation (ENU<-FLU), linear and angular velocity (FLU) of X3, the
    order of nav_msgs/Odometry; refuses a non-finite state."""
    _finite(x3[:X3.velocity.stop], 'state')
    north, east, down = x3[X3.position]
    w1, w2, w3 = x3[X3.rates]
    v1, v2, v3 = x3[X3.velocity]
    return (east, north, -down, *quat_ned_frd_to_enu_flu(x3[X3.quaternion]), v1, -v2, -v3,
            w1, -w2, -w3)


@functools.cache
def _odometry_layout(frame_id: str, child_frame_id: str) -> CdrLayout:
    return (CdrLayout().header(frame_id).string(child_frame_id).float64s(7).zeros64(36)
            .float64s(6).zeros64(36))


@functools.cache
def _tf_layout(frame_id: str, child_frame_id: str) -> CdrLayout:
    # tf2_msgs/TFMessage of one geometry_msgs/TransformStamped
    return CdrLayout().length(1).header(frame_id).string(child_frame_id).float64s(7)


def odometry_cdr(x3: Sequence[float], t_ns: int, frame_id: str, child_frame_id: str
                 ) -> tuple[bytes, bytes]:
    """3D state X3 at ``t_ns`` -> the serialized nav_msgs/Odometry of
    :func:`odometry_from_state` and the tf2_msgs/TFMessage of its pose (``frame_id ->
    child_frame_id``, as ``glider_ros.ros.tf.transform_from_odometry``), packed at once
    (:mod:`glider_ros.ros.cdr`)."""
    numbers = _odometry_numbers(x3)
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return (_odometry_layout(frame_id, child_frame_id).pack((sec, nanosec, *numbers)),
            _tf_layout(frame_id, child_frame_id).pack((sec, nanosec, *numbers[:7])))


def pose_twist_from_odometry(msg: Odometry) -> list[float]:
    """nav_msgs/Odometry -> the first 13 elements of X3 (position, q, Omega, v in NED/FRD)."""
    pos = msg.pose.pose.position
    ori = msg.pose.pose.orientation
    ang = msg.twist.twist.angular
    lin = msg.twist.twist.linear
    out = _pose_twist((pos.x, pos.y, pos.z), (ori.x, ori.y, ori.z, ori.w),
                      (ang.x, ang.y, ang.z), (lin.x, lin.y, lin.z))
    _finite(out, 'odometry')
    return out


def _pose_twist(p: Sequence[float], q: Sequence[float], w: Sequence[float],
                v: Sequence[float]) -> list[float]:
    """Odometry's position (ENU), orientation (ENU/FLU), angular and linear velocity (FLU)
    -> the first 13 elements of X3 (NED/FRD)."""
    return [p[1], p[0], -p[2], *quat_enu_flu_to_ned_frd(*q), w[0], -w[1], -w[2],
            v[0], -v[1], -v[2]]


def internal_state_from_state(x3: Sequence[float], veh: Vehicle, m_b_dot: float, stamp: Time,
                              msg: InternalState | None = None) -> InternalState:
    """3D state X3 -> glider_msgs/InternalState (body FRD).

    r_P_dot from P_P (thesis eq. 2.7), m_0 = m_h + m_w + m-bar + m_b - m (thesis eq. 2.2);
    ``m_b_dot`` is the applied ballast rate (kg/s).
    """
    out = InternalState() if msg is None else msg
    out.header.stamp = stamp
    out.header.frame_id = BODY_FRD_FRAME
    rp, rd = out.r_p, out.r_p_dot
    rp.x, rp.y, rp.z, rd.x, rd.y, rd.z, out.m_b, out.m_b_dot, out.m_0 = _internal_numbers(
        x3, veh, m_b_dot)
    return out


def _internal_numbers(x3: Sequence[float], veh: Vehicle, m_b_dot: float) -> tuple[float, ...]:
    """r_P, r_P_dot, m_b, m_b_dot, m_0 of X3 (glider_msgs/InternalState's order); refuses a
    non-finite state."""
    _finite(x3[X3.rates.start:], 'internal state')
    m_b = x3[X3.m_b]
    return (*x3[X3.r_p], *r_p_dot3d(x3, veh), m_b, float(m_b_dot), veh.excess_mass(m_b))


_INTERNAL_LAYOUT = CdrLayout().header(BODY_FRD_FRAME).float64s(9)


def internal_state_cdr_from_state(x3: Sequence[float], veh: Vehicle, m_b_dot: float,
                                  t_ns: int) -> bytes:
    """The serialized glider_msgs/InternalState of :func:`internal_state_from_state`, packed
    at once (:mod:`glider_ros.ros.cdr`)."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return _INTERNAL_LAYOUT.pack((sec, nanosec, *_internal_numbers(x3, veh, m_b_dot)))


class InternalSample(NamedTuple):
    """What the controller reads of a glider_msgs/InternalState (body FRD, not checked)."""

    frame_id: str
    r_p: tuple[float, float, float]      # m
    r_p_dot: tuple[float, float, float]  # m/s
    m_b: float                           # kg


def internal_state_cdr(data: bytes) -> tuple[int, InternalSample]:
    """Stamp (ns) and :class:`InternalSample` of a serialized glider_msgs/InternalState, read
    from its CDR bytes (deserializing it costs ten times as much); ConversionError if
    ``data`` cannot be one."""
    with _cdr('glider_msgs/InternalState'):
        c = CdrReader(data)
        stamp, frame = c.header()
        r_p, r_p_dot, (m_b,) = c.float64s(3), c.float64s(3), c.float64s(1)
    return stamp, InternalSample(frame, r_p, r_p_dot, m_b)


def state_from_messages(odom: Odometry | list[float], internal: InternalSample,
                        veh: Vehicle) -> list[float]:
    """nav_msgs/Odometry (or its 13 elements, :func:`odometry_pose_twist_cdr`) +
    glider_msgs/InternalState (:func:`internal_state_cdr`) -> 3D state X3 (NED/FRD).

    P_P = m-bar (v + Omega x r_P + r_P_dot) (thesis eq. 2.7).
    """
    _frame(internal.frame_id, BODY_FRD_FRAME, 'internal state')
    if isinstance(odom, Odometry):
        x3 = pose_twist_from_odometry(odom)
    else:
        x3 = list(odom)
        _finite(x3, 'odometry')
    r_p = internal.r_p
    tail = [*r_p, *momentum_from_rate(x3[X3.velocity], x3[X3.rates], r_p, internal.r_p_dot,
                                      veh.m_bar),
            internal.m_b]
    _finite(tail, 'internal state')
    x3.extend(tail)
    return x3


# ---------------------------------------------------------------- command, set-point

def command_to_msg(u: Sequence[float], u4: float, stamp: Time,
                   msg: ActuatorCommand | None = None) -> ActuatorCommand:
    """Control (u in N body FRD, u4 in kg/s) -> glider_msgs/ActuatorCommand.

    ``u`` may have 2 elements (planar: u1, u3) or 3.
    """
    out = ActuatorCommand() if msg is None else msg
    out.header.stamp = stamp
    out.header.frame_id = BODY_FRD_FRAME
    out.u.x, out.u.y, out.u.z, out.u4 = _command_numbers(u, u4)
    return out


def _command_numbers(u: Sequence[float], u4: float) -> tuple[float, float, float, float]:
    u3d = (u[0], 0.0, u[1]) if len(u) == 2 else (u[0], u[1], u[2])
    _finite((*u3d, u4), 'actuator command')
    return float(u3d[0]), float(u3d[1]), float(u3d[2]), float(u4)


_COMMAND_LAYOUT = CdrLayout().header(BODY_FRD_FRAME).float64s(4)


def command_cdr(u: Sequence[float], u4: float, t_ns: int) -> bytes:
    """The serialized glider_msgs/ActuatorCommand of :func:`command_to_msg`, packed at once
    (:mod:`glider_ros.ros.cdr`)."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return _COMMAND_LAYOUT.pack((sec, nanosec, *_command_numbers(u, u4)))


def command_from_cdr(data: bytes) -> tuple[int, tuple[float, float, float], float]:
    """Serialized glider_msgs/ActuatorCommand -> (stamp ns, (u1, u2, u3) N body FRD, u4
    kg/s), read from its CDR bytes.

    Refuses what cannot be one, a non-finite value or a frame id other than
    ``base_link_frd``.
    """
    with _cdr('glider_msgs/ActuatorCommand'):
        c = CdrReader(data)
        stamp, frame = c.header()
        u, (u4,) = c.float64s(3), c.float64s(1)
    _frame(frame, BODY_FRD_FRAME, 'actuator command')
    _finite((*u, u4), 'actuator command')
    return stamp, u, u4


def setpoint_to_msg(sp: Setpoint, stamp: Time,
                    msg: GlideSetpoint | None = None) -> GlideSetpoint:
    """Model Setpoint -> glider_msgs/GlideSetpoint (angles rad, r_Pd m body FRD, m_bd kg)."""
    out = GlideSetpoint() if msg is None else msg
    out.header.stamp = stamp
    out.header.frame_id = BODY_FRD_FRAME
    r = out.r_p_d
    (out.mode, out.xi_d, r.x, r.y, r.z, out.m_b_d, out.psi_d, hold,
     out.heading_gain) = _setpoint_numbers(sp)
    out.hold_heading = bool(hold)
    return out


def _setpoint_numbers(sp: Setpoint) -> tuple[int | float, ...]:
    """mode, ξ_d, r_Pd, m_bd, ψ_d, hold_heading (0/1), K: glider_msgs/GlideSetpoint's order;
    refuses a non-finite set-point."""
    _finite((sp.xi_d, *sp.r_p_d, sp.m_b_d, sp.psi_d, sp.heading_gain), 'set-point')
    return (int(sp.mode), float(sp.xi_d), *(float(v) for v in sp.r_p_d), float(sp.m_b_d),
            float(sp.psi_d), int(bool(sp.hold_heading)), float(sp.heading_gain))


_SETPOINT_LAYOUT = (CdrLayout().header(BODY_FRD_FRAME).uint8().float64s(6).uint8()
                    .float64s(1))


def setpoint_cdr(sp: Setpoint, t_ns: int) -> bytes:
    """The serialized glider_msgs/GlideSetpoint of :func:`setpoint_to_msg`, packed at once
    (:mod:`glider_ros.ros.cdr`)."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return _SETPOINT_LAYOUT.pack((sec, nanosec, *_setpoint_numbers(sp)))


def setpoint_from_cdr(data: bytes) -> tuple[int, Setpoint]:
    """Serialized glider_msgs/GlideSetpoint -> (stamp ns, model Setpoint), read from its CDR
    bytes.

    Refuses what cannot be one, an unknown mode, a non-finite value or a frame id other than
    ``base_link_frd``.
    """
    with _cdr('glider_msgs/GlideSetpoint'):
        c = CdrReader(data)
        stamp, frame = c.header()
        number = c.uint8()
        xi_d, r1, r2, r3, m_b_d, psi_d = c.float64s(6)
        hold, (gain,) = c.uint8(), c.float64s(1)
    _frame(frame, BODY_FRD_FRAME, 'set-point')
    try:
        mode = GlideMode(number)
    except ValueError:
        raise ConversionError(f'set-point mode {number} is not a GlideMode') from None
    _finite((xi_d, r1, r2, r3, m_b_d, psi_d, gain), 'set-point')
    return stamp, Setpoint(mode=mode, xi_d=xi_d, r_p_d=(r1, r2, r3), m_b_d=m_b_d, psi_d=psi_d,
                           hold_heading=bool(hold), heading_gain=gain)


def mission_state_from_msg(state: int) -> MissionState:
    """GuidanceStatus.mission_state -> model MissionState; refuses an unknown value."""
    try:
        return MissionState(state)
    except ValueError:
        raise ConversionError(f'mission state {state} is not a MissionState') from None


# ---------------------------------------------------------------- targets

def target_to_ned(msg: PointStamped, enu_frame: str = TARGET_FRAME_ENU,
                  ned_frame: str = TARGET_FRAME_NED,
                  datum: Datum | None = None) -> tuple[float, float, float]:
    """Target point in ``odom`` (ENU), ``odom_ned`` (NED) or ``wgs84`` -> NED (m).

    ``wgs84``: point.x = latitude (deg, north +), point.y = longitude (deg, east +),
    point.z = depth (m, down +), converted about the scenario's ``datum`` (pymap3d).

    Raises
    ------
    ConversionError
        Non-finite coordinates, a geodetic target without a datum, a latitude or longitude
        out of range, or any other frame id (the message says which and why).
    """
    p = (msg.point.x, msg.point.y, msg.point.z)
    if not all(math.isfinite(v) for v in p):
        raise ConversionError(f'target {p} is not finite')
    frame = msg.header.frame_id
    if frame == ned_frame:
        return p
    if frame == enu_frame:
        return enu_to_ned(p)
    if frame == TARGET_FRAME_GEO:
        if datum is None:
            raise ConversionError(f"target frame '{TARGET_FRAME_GEO}' needs the scenario's "
                                  "datum section (the odom origin's latitude, longitude)")
        lat, lon, depth = p
        if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 360.0):
            raise ConversionError(f'target latitude {lat:g} / longitude {lon:g} deg is out '
                                  'of range (x = latitude, y = longitude, z = depth)')
        n, e, _ = geodetic_to_ned(datum, lat, lon, datum.height)
        return (n, e, depth)
    raise ConversionError(
        f"target frame '{frame}' is not accepted: use '{enu_frame}' (ENU), '{ned_frame}' "
        f"(NED) or '{TARGET_FRAME_GEO}' (latitude, longitude deg, depth m)")


def water_current_to_msg(v_ne: Sequence[float], stamp: Time, frame_id: str,
                         out: Vector3Stamped | None = None) -> Vector3Stamped:
    """Water velocity (north, east) m/s -> geometry_msgs/Vector3Stamped in the ENU world
    frame (x east, y north, z up = 0)."""
    _finite(v_ne, 'water current')
    out = out if out is not None else Vector3Stamped()
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.vector.x, out.vector.y, out.vector.z = float(v_ne[1]), float(v_ne[0]), 0.0
    return out


def water_current_from_msg(msg: Vector3Stamped) -> tuple[float, float]:
    """geometry_msgs/Vector3Stamped (ENU) -> water velocity (north, east) m/s."""
    v = (msg.vector.x, msg.vector.y, msg.vector.z)
    _finite(v, 'water current')
    return (v[1], v[0])


def target_point_enu(p_ned: Sequence[float], stamp: Time, frame_id: str = TARGET_FRAME_ENU,
                     msg: PointStamped | None = None) -> PointStamped:
    """Target in NED (m) -> geometry_msgs/PointStamped in the ENU world frame.  Pass ``msg``
    to reuse one."""
    out = PointStamped() if msg is None else msg
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.point.x, out.point.y, out.point.z = ned_to_enu(p_ned)
    return out


# ---------------------------------------------------------------- sensors and navigation

#: sensor_msgs/NavSatFix status of a fix the navigator takes (STATUS_FIX and better)
_FIX_OK = 0


def attitude_to_quat_ros(att: AttitudeSample) -> tuple[float, float, float, float]:
    """Attitude (roll, pitch, heading NED yaw; rad) -> ENU<-FLU quaternion (x, y, z, w)."""
    return quat_ned_frd_to_enu_flu(quat_from_euler(att.heading, att.pitch, att.roll))


def attitude_from_quat_ros(x: float, y: float, z: float, w: float) -> AttitudeSample:
    """ENU<-FLU quaternion (x, y, z, w) -> attitude (roll, pitch, heading NED yaw; rad)."""
    psi, theta, phi = euler_from_quat(quat_enu_flu_to_ned_frd(x, y, z, w))
    return AttitudeSample(phi, theta, psi)


def pressure_to_msg(p: float, stamp: Time, frame_id: str, variance: float,
                    out: FluidPressure | None = None) -> FluidPressure:
    """Absolute pressure (Pa) -> sensor_msgs/FluidPressure (``variance`` Pa², 0: unknown)."""
    _finite((p, variance), 'pressure')
    out = out if out is not None else FluidPressure()
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.fluid_pressure = float(p)
    out.variance = float(variance)
    return out


def pressure_from_msg(msg: FluidPressure) -> float:
    """sensor_msgs/FluidPressure -> absolute pressure (Pa); refuses a non-finite or
    non-positive one."""
    _finite((msg.fluid_pressure,), 'pressure')
    if msg.fluid_pressure <= 0.0:
        raise ConversionError(f'pressure {msg.fluid_pressure} Pa is not positive')
    return msg.fluid_pressure


def imu_to_msg(att: AttitudeSample, stamp: Time, frame_id: str, attitude_var: float,
               heading_var: float, out: Imu | None = None) -> Imu:
    """Measured attitude -> sensor_msgs/Imu: orientation ENU<-FLU with its covariance
    (roll, pitch ``attitude_var``, yaw ``heading_var``, rad²); angular velocity and linear
    acceleration not provided (covariance element 0 = -1, as the message defines)."""
    _finite((*att, attitude_var, heading_var), 'attitude')
    out = out if out is not None else Imu()
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    o = out.orientation
    o.x, o.y, o.z, o.w = attitude_to_quat_ros(att)
    cov = [0.0] * 9
    cov[0], cov[4], cov[8] = float(attitude_var), float(attitude_var), float(heading_var)
    out.orientation_covariance = cov
    out.angular_velocity_covariance = [-1.0] + [0.0] * 8
    out.linear_acceleration_covariance = [-1.0] + [0.0] * 8
    return out


def imu_from_msg(msg: Imu) -> AttitudeSample:
    """sensor_msgs/Imu -> measured attitude (rad); refuses a non-finite or non-unit
    orientation."""
    o = msg.orientation
    q = (o.x, o.y, o.z, o.w)
    _finite(q, 'imu orientation')
    norm = math.sqrt(sum(c * c for c in q))
    if abs(norm - 1.0) > 1e-6:
        raise ConversionError(f'imu orientation is not a unit quaternion (norm {norm:.6g})')
    return attitude_from_quat_ros(*q)


def fix_to_msg(north: float, east: float, datum: Datum, stamp: Time, frame_id: str,
               variance: float, out: NavSatFix | None = None) -> NavSatFix:
    """GPS fix (m NED about the odom origin) -> sensor_msgs/NavSatFix in WGS84 about
    ``datum`` (pymap3d), status FIX, horizontal covariance ``variance`` m² (diagonal
    known; altitude not measured: variance 0 on the vertical)."""
    _finite((north, east, variance), 'gps fix')
    lat, lon, alt = ned_to_geodetic(datum, north, east, 0.0)
    out = out if out is not None else NavSatFix()
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.status.status = NavSatStatus.STATUS_FIX
    out.status.service = NavSatStatus.SERVICE_GPS
    out.latitude, out.longitude, out.altitude = lat, lon, alt
    out.position_covariance = [float(variance), 0.0, 0.0, 0.0, float(variance), 0.0,
                               0.0, 0.0, 0.0]
    out.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return out


def fix_from_msg(msg: NavSatFix, datum: Datum) -> tuple[float, float]:
    """sensor_msgs/NavSatFix -> (north, east) m about ``datum``; refuses a message
    without a fix (status NO_FIX) or with non-finite or out-of-range coordinates."""
    if msg.status.status < _FIX_OK:
        raise ConversionError(f'gps fix status {msg.status.status} (no fix)')
    p = (msg.latitude, msg.longitude, msg.altitude)
    _finite(p, 'gps fix')
    if not (-90.0 <= msg.latitude <= 90.0 and -180.0 <= msg.longitude <= 360.0):
        raise ConversionError(f'gps fix latitude {msg.latitude:g} / longitude '
                              f'{msg.longitude:g} deg out of range')
    n, e, _ = geodetic_to_ned(datum, msg.latitude, msg.longitude, msg.altitude)
    return n, e


def nav_odometry_to_msg(est: NavEstimate, stamp: Time, frame_id: str, child_frame_id: str,
                        depth_var: float, attitude_var: float, heading_var: float,
                        out: Odometry | None = None) -> Odometry:
    """The navigator's estimate -> nav_msgs/Odometry: pose in ``frame_id`` (ENU) with its
    covariance (x, y: σ², growing under water; z: ``depth_var``; roll, pitch, yaw: the
    attitude sensors', all m² / rad²); the twist is not estimated (zero, covariance
    zero)."""
    _finite((est.north, est.east, est.depth, *est.attitude, est.sigma), 'navigation estimate')
    out = out if out is not None else Odometry()
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.child_frame_id = child_frame_id
    pos = out.pose.pose.position
    pos.x, pos.y, pos.z = est.east, est.north, -est.depth
    o = out.pose.pose.orientation
    o.x, o.y, o.z, o.w = attitude_to_quat_ros(est.attitude)
    cov = [0.0] * 36
    cov[0] = cov[7] = est.sigma * est.sigma
    cov[14], cov[21], cov[28], cov[35] = depth_var, attitude_var, attitude_var, heading_var
    out.pose.covariance = cov
    return out


def current_estimate_to_msg(est: NavEstimate, estimates: int, latest: CurrentEstimate | None,
                            last_fix_time: float, stamp: Time, frame_id: str,
                            out: NavCurrent | None = None) -> NavCurrent:
    """The navigator's current estimate and briefing -> glider_msgs/CurrentEstimate (ENU)."""
    _finite((*est.current, est.sigma, last_fix_time), 'current estimate')
    out = out if out is not None else NavCurrent()
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.velocity.x, out.velocity.y, out.velocity.z = est.current[1], est.current[0], 0.0
    out.estimates = int(estimates)
    if latest is not None:
        out.estimate_stamp = ns_to_stamp(round(latest.t * 1e9))
        out.dive_time = float(latest.dive_time)
        out.residual.x, out.residual.y = latest.residual[1], latest.residual[0]
    out.last_fix_stamp = ns_to_stamp(round(last_fix_time * 1e9))
    out.position_sigma = float(est.sigma)
    return out


def current_estimate_from_msg(msg: NavCurrent) -> tuple[tuple[float, float], int, int, float]:
    """glider_msgs/CurrentEstimate -> (current (north, east) m/s, estimates, last fix stamp
    ns, σ m); refuses non-finite values and a negative σ."""
    v = (msg.velocity.x, msg.velocity.y, msg.velocity.z)
    _finite((*v, msg.position_sigma), 'current estimate')
    if msg.position_sigma < 0.0:
        raise ConversionError(f'current estimate: position sigma {msg.position_sigma} < 0')
    return (v[1], v[0]), msg.estimates, stamp_to_ns(msg.last_fix_stamp), msg.position_sigma


def made_estimate_from_msg(msg: NavCurrent) -> CurrentEstimate | None:
    """The latest depth-averaged current estimate a glider_msgs/CurrentEstimate carries
    (its time, current north, east m/s, dive time s, residual N, E m), None before the
    first (``estimates`` 0); refuses non-finite values."""
    if msg.estimates == 0:
        return None
    v, r = msg.velocity, msg.residual
    _finite((v.x, v.y, msg.dive_time, r.x, r.y), 'current estimate')
    return CurrentEstimate(stamp_to_ns(msg.estimate_stamp) * 1e-9, v.y, v.x, msg.dive_time,
                           (r.y, r.x))


def battery_to_msg(meter: EnergyMeter, stamp: Time, frame_id: str,
                   msg: BatteryState | None = None) -> BatteryState:
    """The battery of an :class:`~glider_ros.model.energy.EnergyMeter` as
    sensor_msgs/BatteryState: ``percentage`` the state of charge (0-1), ``charge`` and
    ``capacity`` in Ah at the nominal ``energy.battery_voltage``, ``current`` the mean of the
    last control period (negative: discharging, so ``voltage * current`` is minus the power
    drawn, W); temperature not measured (NaN)."""
    cfg: EnergyConfig = meter.cfg
    volts = cfg.battery_voltage
    out = BatteryState() if msg is None else msg
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.voltage = volts
    out.temperature = math.nan
    out.current = -meter.power / volts
    out.charge = meter.remaining / volts / 3600.0
    out.capacity = out.design_capacity = cfg.battery_capacity / volts / 3600.0
    out.percentage = meter.fraction
    out.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    out.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_GOOD
    out.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_UNKNOWN  # primary Li
    out.present = True
    out.location = 'hull'
    out.serial_number = 'simulated'
    return out


def battery_fraction_from_msg(msg: BatteryState) -> float:
    """State of charge (0-1) of a sensor_msgs/BatteryState; refused (ConversionError) when
    not finite or outside [0, 1]."""
    _finite((msg.percentage,), 'battery percentage')
    if not 0.0 <= msg.percentage <= 1.0:
        raise ConversionError(f'battery percentage {msg.percentage:g} is outside [0, 1]')
    return float(msg.percentage)


def ctd_to_msg(smp: CTDSample, stamp: Time, frame_id: str,
               out: Ctd | None = None) -> Ctd:
    """A synthetic CTD sample -> glider_msgs/Ctd (dbar, degC, S/m, PSU, kg/m^3)."""
    _finite((smp.pressure, smp.temperature, smp.conductivity, smp.salinity, smp.density),
            'ctd sample')
    out = Ctd() if out is None else out
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    out.pressure, out.temperature = smp.pressure, smp.temperature
    out.conductivity, out.salinity, out.density = smp.conductivity, smp.salinity, smp.density
    return out
