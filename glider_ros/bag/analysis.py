"""Mission time series and metrics from a bag alone (no ROS graph, no rclpy).

Odometry is ENU/FLU (REP-103/105) and is turned back into the thesis frames here: NED
position (x = ENU y, y = ENU x, z = depth = −ENU z) and Euler angles of the NED←FRD
attitude (thesis eq. 2.11). Metric names and definitions follow
``glider_ros.model.metrics`` (the headless runner's; ``mission_time_s`` is the interpolated
crossing of the surface depth after the guidance reported COMPLETE), plus ``dives``,
``ballast_pumped_kg`` (∫|ṁ_b| dt) and ``mass_travel_m`` (path length of r_P).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glider_ros.bag import reader
from glider_ros.model.frames import euler_from_rotation

ODOMETRY = 'nav_msgs/msg/Odometry'
INTERNAL_STATE = 'glider_msgs/msg/InternalState'
SETPOINT = 'glider_msgs/msg/GlideSetpoint'
STATUS = 'glider_msgs/msg/GuidanceStatus'
MODE_NAMES = {0: 'HOLD', 1: 'UP', 2: 'DOWN', 3: 'SPIRAL_UP', 4: 'TURN', 5: 'SURFACE'}
STATE_COMPLETE = 3
_DIVE_MODES = (2, 4)  # DOWN, and TURN (the line-of-sight turn is flown gliding down)
# ENU->NED (swap x, y; negate z) and FLU->FRD (negate y, z): R_ned_frd = P R_enu_flu F
_P = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_F = np.diag([1.0, -1.0, -1.0])

Array = NDArray[np.float64]


@dataclass
class MissionSeries:
    """Time series of one mission, times in s from the first odometry sample."""

    t: Array                      # odometry times
    pos_ned: Array                # (N, 3) m
    euler: Array                  # (N, 3) ψ, θ, φ in rad
    t_internal: Array = field(default_factory=lambda: np.zeros(0))
    r_p: Array = field(default_factory=lambda: np.zeros((0, 3)))   # m, body FRD
    m_b: Array = field(default_factory=lambda: np.zeros(0))        # kg
    m_b_dot: Array = field(default_factory=lambda: np.zeros(0))    # kg/s
    t_mode: Array = field(default_factory=lambda: np.zeros(0))
    mode: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    t_complete: float | None = None
    target_ned: Array | None = None
    custom_data: dict[str, str] = field(default_factory=dict)


def _stamp(msg: Any) -> int:
    """Header stamp in ns."""
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def target_to_ned(point: Any, frame_id: str) -> Array:
    """A target point in ``odom`` (ENU) or ``odom_ned`` (NED) as NED (m)."""
    p = np.array([point.x, point.y, point.z], dtype=float)
    return p if frame_id.endswith('_ned') else _P @ p


def _topics_of_type(topics: dict[str, reader.TopicRecord], type_name: str) -> list[str]:
    names = [n for n, t in topics.items() if t.type == type_name]
    return sorted(names, key=lambda n: (not n.endswith('/odom'), n))[:1]


def load_series(bag: str | os.PathLike[str]) -> MissionSeries:
    """Read odometry, internal state, setpoints and guidance status from a bag."""
    topics = reader.topics(bag)
    chosen = {kind: _topics_of_type(topics, kind)
              for kind in (ODOMETRY, INTERNAL_STATE, SETPOINT, STATUS)}
    if not chosen[ODOMETRY]:
        raise ValueError(f'{bag}: no {ODOMETRY} topic')
    kind_of = {name: kind for kind, names in chosen.items() for name in names}
    odom_t, pos, rot, int_t, r_p, m_b, m_b_dot, mode_t, mode = ([] for _ in range(9))
    t_complete_ns: tuple[int, int] | None = None
    target = None
    for msg, d in reader.iter_decoded(bag, kind_of):
        kind = kind_of[msg.topic]
        if kind == ODOMETRY:
            p, q = d.pose.pose.position, d.pose.pose.orientation
            odom_t.append((_stamp(d), msg.log_time_ns))
            pos.append((p.y, p.x, -p.z))
            rot.append((q.x, q.y, q.z, q.w))
        elif kind == INTERNAL_STATE:
            int_t.append((_stamp(d), msg.log_time_ns))
            r_p.append((d.r_p.x, d.r_p.y, d.r_p.z))
            m_b.append(d.m_b)
            m_b_dot.append(d.m_b_dot)
        elif kind == SETPOINT:
            mode_t.append((_stamp(d), msg.log_time_ns))
            mode.append(int(d.mode))
        else:
            if d.target.header.frame_id:
                target = target_to_ned(d.target.point, d.target.header.frame_id)
            if int(d.mission_state) == STATE_COMPLETE and t_complete_ns is None:
                t_complete_ns = (_stamp(d), msg.log_time_ns)
    # times: header stamps (sim time), or receive times if the odometry is not stamped
    col = 0 if any(stamp for stamp, _ in odom_t) else 1
    order = np.argsort(np.asarray([t[col] for t in odom_t]), kind='stable')
    t0 = odom_t[order[0]][col]

    def rel(ts: list[tuple[int, int]]) -> Array:
        return (np.asarray([t[col] for t in ts], dtype=np.int64).reshape(-1) - t0) * 1e-9

    euler = np.array([euler_from_rotation(_P @ _rotation(*q) @ _F) for q in rot])
    return MissionSeries(
        t=rel(odom_t)[order], pos_ned=np.asarray(pos, dtype=float)[order],
        euler=euler[order], t_internal=rel(int_t), r_p=np.asarray(r_p, dtype=float).reshape(-1, 3),
        m_b=np.asarray(m_b, dtype=float), m_b_dot=np.asarray(m_b_dot, dtype=float),
        t_mode=rel(mode_t), mode=np.asarray(mode, dtype=np.int64),
        t_complete=None if t_complete_ns is None else (t_complete_ns[col] - t0) * 1e-9,
        target_ned=target, custom_data=reader.summary(bag).custom_data)


def _rotation(x: float, y: float, z: float, w: float) -> Array:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def is_planar(s: MissionSeries) -> bool:
    """A vertical-plane run: ``custom_data`` model ``planar``, else y and roll stay zero."""
    model = s.custom_data.get('model')
    if model:
        return model == 'planar'
    return bool(np.all(np.abs(s.pos_ned[:, 1]) < 1e-9) and np.all(np.abs(s.euler[:, 2]) < 1e-9))


def closest_approach(pos: Array, tgt: Array, t: Array, horizontal: bool
                     ) -> tuple[float, list[float], float]:
    """Smallest distance to ``tgt`` along the path, refined on the segments around the best
    sample (as glider_ros.model.metrics); ``horizontal`` ignores depth."""
    d = pos - tgt
    if horizontal:
        d[:, 2] = 0.0
    dist = np.linalg.norm(d, axis=1)
    i = int(np.argmin(dist))
    best = (float(dist[i]), pos[i].tolist(), float(t[i]))
    for j in (i - 1, i):
        if j < 0 or j + 1 >= len(pos):
            continue
        a, ab = d[j], d[j + 1] - d[j]
        den = float(ab @ ab)
        s = 0.0 if den == 0.0 else min(1.0, max(0.0, -float(a @ ab) / den))
        dd = float(np.linalg.norm(a + s * ab))
        if dd < best[0]:
            best = (dd, (pos[j] + s * (pos[j + 1] - pos[j])).tolist(),
                    float(t[j] + s * (t[j + 1] - t[j])))
    return best


def count_dives(t_mode: Array, mode: NDArray[np.int64]) -> int:
    """Number of downward legs: maximal runs of setpoints in DOWN or TURN."""
    diving = np.isin(mode, _DIVE_MODES).astype(np.int8)
    return int(np.count_nonzero(np.diff(np.concatenate(([0], diving))) == 1))


def mission_metrics(s: MissionSeries, surface_depth: float = 0.0) -> dict[str, Any]:
    """The metrics of the module docstring."""
    pos, t, z = s.pos_ned, s.t, s.pos_ned[:, 2]
    m: dict[str, Any] = {
        'complete': s.t_complete is not None,
        'sim_time_s': float(t[-1] - t[0]),
        'max_depth_m': float(z.max()),
        'mission_time_s': s.t_complete,
        'dives': count_dives(s.t_mode, s.mode),
        'ballast_pumped_kg': float(np.trapezoid(np.abs(s.m_b_dot), s.t_internal))
        if len(s.t_internal) > 1 else 0.0,
        'mass_travel_m': float(np.linalg.norm(np.diff(s.r_p, axis=0), axis=1).sum()),
    }
    if s.target_ned is not None:
        d, p, tc = closest_approach(pos, s.target_ned, t, horizontal=not is_planar(s))
        m['closest_approach_m'] = d
        m['closest_approach_point_ned'] = p
        m['closest_approach_time_s'] = tc
        m['surfacing_point_ned'] = None
        m['surfacing_distance_m'] = None
        if s.t_complete is not None:
            i = min(int(np.searchsorted(t, s.t_complete)), len(t) - 1)
            j = max(i - 1, 0)
            dz = z[i] - z[j]
            frac = 1.0 if dz == 0.0 else min(1.0, max(0.0, (surface_depth - z[j]) / dz))
            ps = pos[j] + frac * (pos[i] - pos[j])
            m['mission_time_s'] = float(t[j] + frac * (t[i] - t[j]) - t[0])
            m['surfacing_point_ned'] = ps.tolist()
            m['surfacing_distance_m'] = float(
                math.hypot(ps[0] - s.target_ned[0], ps[1] - s.target_ned[1]))
    return m


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    slots = getattr(value, '__slots__', None)
    if slots:
        for name in slots:
            _flatten(f'{prefix}.{name}' if prefix else name, getattr(value, name), out)
    elif isinstance(value, (list, tuple)):
        for k, item in enumerate(value):
            _flatten(f'{prefix}[{k}]', item, out)
    else:
        out[prefix] = value


def write_csv(bag: str | os.PathLike[str], out_dir: Path,
              topic_names: Iterable[str] | None = None) -> list[Path]:
    """One CSV per topic (log/publish time in ns, then every field flattened)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, tuple[Any, csv.DictWriter[str]]] = {}
    paths = []
    try:
        for msg, decoded in reader.iter_decoded(bag, topic_names):
            row = {'log_time_ns': msg.log_time_ns, 'publish_time_ns': msg.publish_time_ns}
            _flatten('', decoded, row)
            if msg.topic not in files:
                path = out_dir / (msg.topic.strip('/').replace('/', '__') + '.csv')
                stream = open(path, 'w', newline='', encoding='utf-8')
                writer = csv.DictWriter(stream, fieldnames=list(row), extrasaction='ignore')
                writer.writeheader()
                files[msg.topic] = (stream, writer)
                paths.append(path)
            files[msg.topic][1].writerow(row)
    finally:
        for stream, _ in files.values():
            stream.close()
    return paths
