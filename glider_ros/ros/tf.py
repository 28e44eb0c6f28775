"""tf broadcasting of the simulator: ``odom -> base_link`` on ``/tf``, ``base_link ->
base_link_frd`` on ``/tf_static``, so RViz and Foxglove's 3D panel place the glider.

The dynamic transform is the pose of the ``odom`` message itself (ENU/FLU, same stamp;
packed with it, :func:`glider_ros.ros.conversions.odometry_cdr`), so tf and odometry never
disagree; the static one is the half turn about x between the ROS body
frame (FLU) and the thesis body frame (FRD) of the glider_msgs messages.
"""

from __future__ import annotations

from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from tf2_msgs.msg import TFMessage

from glider_ros.ros import qos
from glider_ros.ros.conversions import BODY_FRD_FRAME, FRD_IN_FLU

TF_TOPIC = '/tf'
TF_STATIC_TOPIC = '/tf_static'


def body_frd_transform(base_frame: str) -> TransformStamped:
    """Static ``base_frame (FLU) -> base_link_frd (FRD)``: same origin, half turn about x."""
    tf = TransformStamped()
    tf.header.frame_id = base_frame
    tf.child_frame_id = BODY_FRD_FRAME
    rot = tf.transform.rotation
    rot.x, rot.y, rot.z, rot.w = FRD_IN_FLU
    return tf


class TfBroadcaster:
    """The simulator's two tf publishers; :meth:`publish` once per published ``odom``.

    The static transform is sent once at construction (transient local: late joiners get it).
    """

    def __init__(self, node: Node, base_frame: str) -> None:
        self._pub = node.create_publisher(TFMessage, TF_TOPIC, qos.TF)
        self._static = node.create_publisher(TFMessage, TF_STATIC_TOPIC, qos.TF_STATIC)
        self._static.publish(TFMessage(transforms=[body_frd_transform(base_frame)]))

    def publish(self, data: bytes) -> None:
        """Broadcast the serialized TFMessage of an ``odom`` sample's pose
        (:func:`~glider_ros.ros.conversions.odometry_cdr`)."""
        self._pub.publish(data)
