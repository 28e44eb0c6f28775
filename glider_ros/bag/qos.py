"""rclpy QoS profiles <-> rosbag2 v9 QoS mappings, and the recorder's QoS choice."""

from __future__ import annotations

from collections.abc import Sequence

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from glider_ros.bag.metadata import QosDict

_NS = 1_000_000_000


def _duration(d: Duration) -> dict[str, int]:
    sec, nsec = divmod(d.nanoseconds, _NS)
    return {'sec': sec, 'nsec': nsec}


def _from_duration(d: dict[str, int]) -> Duration:
    return Duration(nanoseconds=int(d['sec']) * _NS + int(d['nsec']))


def qos_to_dict(qos: QoSProfile) -> QosDict:
    """An rclpy profile as rosbag2 v9 writes it (lower-case enum names, ``{sec, nsec}``)."""
    return {
        'history': qos.history.name.lower(),
        'depth': int(qos.depth),
        'reliability': qos.reliability.name.lower(),
        'durability': qos.durability.name.lower(),
        'deadline': _duration(qos.deadline),
        'lifespan': _duration(qos.lifespan),
        'liveliness': qos.liveliness.name.lower(),
        'liveliness_lease_duration': _duration(qos.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions),
    }


def dict_to_qos(data: QosDict, min_depth: int = 1) -> QoSProfile:
    """A rosbag2 v9 mapping as an rclpy profile to publish with.

    History ``unknown``/``system_default`` (what DDS reports for remote endpoints) becomes
    keep-last; the depth is at least ``min_depth``.
    """
    history = HistoryPolicy[data.get('history', 'keep_last').upper()]
    if history not in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL):
        history = HistoryPolicy.KEEP_LAST
    reliability = ReliabilityPolicy[data.get('reliability', 'reliable').upper()]
    if reliability == ReliabilityPolicy.UNKNOWN:
        reliability = ReliabilityPolicy.RELIABLE
    durability = DurabilityPolicy[data.get('durability', 'volatile').upper()]
    if durability == DurabilityPolicy.UNKNOWN:
        durability = DurabilityPolicy.VOLATILE
    liveliness = LivelinessPolicy[data.get('liveliness', 'automatic').upper()]
    if liveliness == LivelinessPolicy.UNKNOWN:
        liveliness = LivelinessPolicy.AUTOMATIC
    zero = {'sec': 0, 'nsec': 0}
    return QoSProfile(
        history=history, depth=max(min_depth, int(data.get('depth', 0))),
        reliability=reliability, durability=durability, liveliness=liveliness,
        deadline=_from_duration(data.get('deadline', zero)),
        lifespan=_from_duration(data.get('lifespan', zero)),
        liveliness_lease_duration=_from_duration(data.get('liveliness_lease_duration', zero)),
        avoid_ros_namespace_conventions=bool(data.get('avoid_ros_namespace_conventions')))


def subscription_qos(offered: Sequence[QoSProfile], depth: int) -> QoSProfile:
    """QoS for recording a topic from the publishers' offered profiles (as rosbag2 does).

    Reliable only if every publisher is reliable, transient-local only if every publisher
    is; keep-last ``depth`` (the DDS reader queue, bounded).
    """
    reliable = bool(offered) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
