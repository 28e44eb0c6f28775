"""The mission runner's live watch of the graph: its own rclpy node on the mission's topics.

It takes the samples (raw, so that it keeps up with lockstep), the set-points and the
guidance status, and decides nothing on data it cannot trust: a status from any node but the
graph's own guidance, or with a state or mode outside the enums, is refused (counted, said
once), and a second publisher on a topic the watch reads is reported by :meth:`foreign`
(``glider-mission`` then stops: the graph's data are mixed).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from glider_msgs.action import FollowWaypoints
from glider_msgs.msg import CurrentEstimate as NavCurrent
from glider_msgs.msg import GlideSetpoint, GuidanceStatus, InternalState
from glider_msgs.srv import SetTarget
from nav_msgs.msg import Odometry
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import String

from glider_ros.model.guidance import GlideMode, MissionState
from glider_ros.model.navigation import CurrentEstimate
from glider_ros.model.outcome import OutcomeReason
from glider_ros.model.scenario import Scenario
from glider_ros.model.track import MissionTrack
from glider_ros.ros import diagnostics, qos
from glider_ros.ros.conversions import (
    ConversionError,
    internal_state_cdr,
    made_estimate_from_msg,
    odometry_pose_twist_cdr,
    setpoint_from_cdr,
    stamp_to_ns,
)
from glider_ros.ros.graph import missing
from glider_ros.ros.inputs import foreign_publishers, publisher_nodes
from glider_ros.ros.track import track_from_samples

#: the node that must be the only publisher of each topic the watch reads
OWNERS = {'odom': 'simulator', 'internal_state': 'simulator', 'simulator_halted': 'simulator',
          'guidance_status': 'guidance', 'setpoint': 'guidance'}
#: topics the recorder must have subscribed before the target is sent
#: ... and with onboard navigation
NAV_TOPICS = ('pressure', 'imu', 'gps/fix', 'nav/odom', 'nav/current')
RECORDED_TOPICS = ('/clock', 'odom', 'internal_state', 'actuator_cmd', 'setpoint',
                   'guidance_status', '/tf', '/tf_static', 'glider_markers', 'mission_markers',
                   'battery')


#: the guidance's status message of a new target or goal during a mission (the runner sends
#: its own before the mission: "mission started at ...")
REPLANNED = 're-planned '


def outside_change(message: str) -> str | None:
    """The summary's note for a guidance status ``message`` that says a target (``re-planned
    at t = 812.5 s to (300, 40, 0) m NED``) or goal (``...: 3 waypoints``) re-planned the
    mission in flight: the runner sends one target or goal before the mission, so any such
    re-plan came from outside; None for any other message."""
    if not message.startswith(REPLANNED):
        return None
    what = message.removeprefix(REPLANNED)
    kind = 'mission' if what.endswith(' waypoints') else 'target'
    return f'{kind} changed from outside {what}'


class MissionWatch(Node):
    """Waits for the graph, sends the target, keeps the samples and the mission status.

    Parameters
    ----------
    sc : Scenario
        The scenario flown (target, timing, guidance limits).
    namespace : str
        Namespace of the graph's nodes.
    recorder : str, optional
        Node name of the graph's own recorder (in ``namespace``), whose subscriptions
        readiness waits for.
    **node
        Further ``rclpy.node.Node`` arguments (``context``).
    """

    def __init__(self, sc: Scenario, namespace: str, recorder: str | None = None,
                 **node: Any) -> None:
        super().__init__('mission_runner', namespace=namespace, **node)
        self.sc = sc
        self.recorder = recorder
        #: the simulator's topics republished with its idle sample (publish_state)
        self._heard = ('odom', 'internal_state', 'battery',
                       *(('pressure', 'imu') if sc.navigation.onboard else ()),
                       *(('water_current',) if sc.current is not None else ()),
                       *(('ctd',) if sc.ctd is not None else ()))
        self.period_ns = round(sc.timing.control_period * 1e9)
        # serialized samples (raw subscriptions: the runner must keep up with lockstep)
        self._raw_odom: list[bytes] = []
        self._raw_internal: list[bytes] = []
        # the latest odom sample: its bytes and (stamp ns, first 13 elements of X3)
        self._latest_raw: bytes | None = None
        self._latest_read: tuple[int, list[float]] | None = None  # of _latest_raw (None: bad)
        self._latest_pose: tuple[int, list[float]] | None = None  # the latest good one
        self._poses: dict[int, list[float]] = {}  # stamp ns -> X3[:13] of each odom sample
        #: stamp ns -> (r_P m, m_b kg) of each internal_state sample
        self._masses: dict[int, tuple[tuple[float, float, float], float]] = {}
        self._raw_setpoints: list[bytes] = []
        self._setpoints: list[tuple[int, int, float]] = []  # (stamp ns, mode, ξ_d rad)
        self._statuses: list[GuidanceStatus] = []
        self.status: GuidanceStatus | None = None
        #: the re-plans the runner did not ask for (a set_target or goal from outside), as
        #: the summary's notes say them (:func:`outside_change`)
        self.outside: list[str] = []
        self.halted: str | None = None  # the simulator's reason once it stopped integrating
        #: the controller's word while it flies without guidance (its /diagnostics), or None
        self.guidance_lost: str | None = None
        #: messages the recorder wrote per topic (its latest /diagnostics report)
        self.recorder_counts: dict[str, int] = {}
        self.refused: dict[str, int] = {}  # why -> messages refused
        self._complete_ns: int | None = None
        self._state = MissionState.IDLE
        self._mode = GlideMode.HOLD
        self.client = self.create_client(SetTarget, 'set_target')
        self.action = ActionClient(self, FollowWaypoints, 'follow_waypoints',
                                   feedback_sub_qos_profile=qos.FEEDBACK)
        self.feedback: FollowWaypoints.Feedback | None = None  # latest of the goal in flight
        self.feedback_count = 0
        self.waypoint_names: list[str] = []
        self.create_subscription(Odometry, 'odom', self._raw_odom.append, qos.STATE, raw=True)
        self.create_subscription(InternalState, 'internal_state', self._raw_internal.append,
                                 qos.STATE, raw=True)
        self._status_topic = self.resolve_topic_name('guidance_status')
        self.create_subscription(GuidanceStatus, 'guidance_status', self._on_status,
                                 qos.STATUS)
        self.create_subscription(GlideSetpoint, 'setpoint', self._raw_setpoints.append,
                                 qos.SETPOINT, raw=True)
        self.create_subscription(String, 'simulator_halted', self._on_halted, qos.STATUS)
        #: the navigator's depth-averaged current estimates, one per surfacing (in order)
        self.current_estimates: list[CurrentEstimate] = []
        if sc.navigation.onboard:
            self.create_subscription(NavCurrent, 'nav/current', self._on_nav_current,
                                     qos.STATE)
        self.create_subscription(DiagnosticArray, diagnostics.TOPIC, self._on_diagnostics,
                                 qos.DIAGNOSTICS)

    # ---------------------------------------------------------------- trust

    def foreign(self) -> dict[str, list[str]]:
        """Topics the watch reads whose publishers are not exactly the graph's own node
        (topic -> every publishing node's full name)."""
        ns = self.get_namespace().rstrip('/')
        out = {}
        for topic, owner in OWNERS.items():
            names = publisher_nodes(self, topic)
            if len(names) > 1 or foreign_publishers(self, topic, {f'{ns}/{owner}'}):
                out[topic] = names
        return out

    def _refuse(self, why: str) -> None:
        if why not in self.refused:
            self.get_logger().error(f'refused: {why} (further ones counted in the summary)')
        self.refused[why] = self.refused.get(why, 0) + 1

    # ---------------------------------------------------------------- callbacks

    def _on_nav_current(self, msg: NavCurrent) -> None:
        try:
            made = made_estimate_from_msg(msg)
        except ConversionError as exc:
            self._refuse(f'nav/current: {exc}')
            return
        if made is not None and msg.estimates > len(self.current_estimates):
            self.current_estimates.append(made)

    def _on_halted(self, msg: String) -> None:
        self.halted = msg.data or 'integration stopped'

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        hardware = self.get_namespace().strip('/') or 'glider'
        for status in msg.status:
            if status.name == 'controller: setpoint' and status.hardware_id == hardware:
                lost = any(kv.key == 'guidance_lost' and kv.value == 'true'
                           for kv in status.values)
                self.guidance_lost = status.message if lost else None
            elif self.recorder is not None and status.name == f'{self.recorder}: bag':
                self.recorder_counts = {kv.key[:-len(' messages')]: int(kv.value)
                                        for kv in status.values
                                        if kv.key.endswith(' messages') and kv.value.isdigit()}

    def _on_status(self, msg: GuidanceStatus) -> None:
        # a sample arrives only from a writer already discovered: with one publisher, it is
        # the graph's own guidance (checked by foreign() before the target is sent)
        if self.count_publishers(self._status_topic) != 1:
            self._refuse('guidance_status while another node publishes it')
            return
        try:
            state, mode = MissionState(msg.mission_state), GlideMode(msg.mode)
        except ValueError:
            self._refuse(f'guidance_status with mission_state {msg.mission_state} / mode '
                         f'{msg.mode} outside the enums')
            return
        if msg.message != (self.status.message if self.status is not None else None):
            note = outside_change(msg.message)
            if note is not None:
                self.outside.append(note)
        self.status = msg
        self._statuses.append(msg)
        if state == MissionState.COMPLETE and self._state != MissionState.COMPLETE:
            self._complete_ns = stamp_to_ns(msg.header.stamp)
        self._state, self._mode = state, mode

    # ---------------------------------------------------------------- graph

    def missing(self) -> list[str]:
        """What the graph still lacks before the target can be sent (empty: up), including a
        first sample of the glider's state."""
        onboard = self.sc.navigation.onboard
        lacking = missing(self, self.get_namespace(), recorder=self.recorder,
                          recorded=RECORDED_TOPICS + (NAV_TOPICS if onboard else ())
                          + (('ctd',) if self.sc.ctd is not None else ()),
                          navigator=onboard)
        if self.recorder is not None:
            # matched, not only discovered: the simulator republishes its idle sample, so a
            # topic the recorder has written nothing of yet would lose the mission's start
            for topic in self._heard:
                if self.recorder_counts.get(self.resolve_topic_name(topic), 0) < 1:
                    lacking.append(f'the recorder writing {topic}')
        if self._latest() is None:
            lacking.append('a first odom sample')
        if self.status is None:
            lacking.append('a first guidance_status')
        return lacking

    def send_target(self) -> Future:
        """Call set_target with the scenario's target (NED; a schedule sends the origin)."""
        req = SetTarget.Request()
        req.target.header.frame_id = 'odom_ned'
        p = self.sc.target.position_ned if self.sc.target is not None else (0.0, 0.0, 0.0)
        req.target.point.x, req.target.point.y, req.target.point.z = (float(c) for c in p)
        return self.client.call_async(req)

    def send_goal(self, goal: FollowWaypoints.Goal) -> Future:
        """Send a waypoint mission to the guidance's follow_waypoints action (the future of
        its goal handle); its feedback is kept in :attr:`feedback`."""
        self.waypoint_names = list(goal.names)
        return self.action.send_goal_async(goal, feedback_callback=self._on_feedback)

    def _on_feedback(self, msg: FollowWaypoints.Impl.FeedbackMessage) -> None:
        self.feedback = msg.feedback
        self.feedback_count += 1

    # ---------------------------------------------------------------- samples

    def _read_odom(self, data: bytes) -> tuple[int, list[float]] | None:
        """(stamp ns, X3[:13]) of a serialized odom sample, read from its CDR bytes; None
        (refused, counted) if it is not one or not finite."""
        try:
            return odometry_pose_twist_cdr(data, finite=True)
        except ConversionError as exc:
            self._refuse(f'odom: {exc}')
            return None

    def _latest(self) -> tuple[int, list[float]] | None:
        """(stamp ns, X3[:13]) of the latest odom sample received, read once (the flight
        loop asks several times between two samples)."""
        if self._raw_odom and self._raw_odom[-1] is not self._latest_raw:
            self._latest_raw = self._raw_odom[-1]
            self._latest_read = self._read_odom(self._latest_raw)
            self._latest_pose = self._latest_read or self._latest_pose
        return self._latest_pose

    def decode(self) -> None:
        """Read the samples and set-points received so far (from their CDR bytes:
        deserializing them costs the flight's CPU); the flight loop calls it
        as it goes, so that the track is ready when the mission ends."""
        self._latest()
        for data in self._raw_odom:
            sample = self._latest_read if data is self._latest_raw else self._read_odom(data)
            if sample is not None:
                self._poses[sample[0]] = sample[1]
                self._latest_pose = sample  # in arrival order: the latest good one
        for data in self._raw_internal:
            try:
                stamp, internal = internal_state_cdr(data)
            except ConversionError as exc:
                self._refuse(f'internal_state: {exc}')
                continue
            self._masses[stamp] = (internal.r_p, internal.m_b)
        for data in self._raw_setpoints:
            try:
                stamp, sp = setpoint_from_cdr(data)
                self._setpoints.append((stamp, int(sp.mode), sp.xi_d))
            except ConversionError as exc:
                self._refuse(f'setpoint: {exc}')
        self._raw_odom.clear()
        self._raw_internal.clear()
        self._raw_setpoints.clear()

    @property
    def t_last(self) -> float:
        """Sim time of the latest sample (s)."""
        latest = self._latest()
        return 0.0 if latest is None else latest[0] * 1e-9

    @property
    def mission_state(self) -> MissionState:
        return self._state

    def finished(self) -> bool:
        """COMPLETE reported and its sample received."""
        if self._complete_ns is None:
            return False
        latest = self._latest()
        return latest is not None and latest[0] >= self._complete_ns

    def drain(self, spin: Any, timeout: float = 2.0) -> None:
        """Take what is still queued (the last samples) for up to ``timeout`` s
        (``spin(timeout_s)`` is an executor's spin_once)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            spin(0.02)
            if self._complete_ns is None or self.finished():
                break

    def progress_line(self, wall: float) -> str:
        """Sim time, depth, distance, mode, real-time factor."""
        st = self.status
        dist = st.distance_to_target if st is not None else math.nan
        latest = self._latest()
        t = 0.0 if latest is None else latest[0] * 1e-9
        z = math.nan if latest is None else latest[1][2]  # X3: NED, down
        rtf = t / wall if wall > 0 else 0.0
        fb = self.feedback
        # legs 0-based, as the feedback, the events and the waypoint table count them; no
        # leg nor ETA once the mission is complete
        leg = '' if fb is None or self._state == MissionState.COMPLETE else (
            f'leg {fb.leg} {fb.waypoint_name or fb.waypoint_index} ETA {fb.eta:6.0f} s  ')
        # a glide schedule has no target: no distance to show
        distance = f'distance {dist:7.1f} m  ' if math.isfinite(dist) else ''
        return (f't {t:7.1f} s  depth {z:6.1f} m  {leg}{distance}'
                f'{self._mode.name:<9} {self._state.name:<10} {rtf:5.0f}x')

    def expected_samples(self) -> int:
        """Samples from the mission start to its end (or the last one received)."""
        self.decode()
        if not self._poses:
            return 0
        start = min(self._poses)
        end = self._complete_ns if self._complete_ns is not None else max(self._poses)
        return (end - start) // self.period_ns + 1

    def track(self, stop: OutcomeReason | None) -> MissionTrack:
        """The samples t_start .. t_complete as the mission track (``stop``: why the run
        stopped, None if the guidance completed it)."""
        self.decode()
        end = self._complete_ns if self._complete_ns is not None else max(self._poses,
                                                                           default=0)
        track = track_from_samples(self.sc.info.model, self._poses, self._masses,
                                   self._setpoints, self._statuses, stop, end)
        cur = self.sc.current
        return dataclasses.replace(track, target_moves=cur is not None and cur.target_drifts)
