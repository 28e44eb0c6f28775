"""Guidance node: the model's mission guidance (2D sector-of-sight, 3D boundary/cylinder/LOS).

Takes a target on ``target`` (geometry_msgs/PointStamped) or the ``set_target`` service
(offered from the first ``odom`` on, once the glider's position is known), in frame ``odom``
(ENU) or ``odom_ned`` (NED): a one-waypoint mission. In 3D the ``follow_waypoints`` action
(glider_msgs/action/FollowWaypoints, docs/MISSIONS.md) takes a waypoint mission: a goal that
does not convert is rejected (the reason logged and in the status message) and the mission in
flight goes on untouched; an accepted goal, or a new target, preempts the goal in flight (its
result: aborted, cancelled); feedback every guidance period; a cancel flies the glider up to
the surface, then the result says cancelled.  A target that is not finite, in another
frame, or outside the operating area (horizontal distance from the ``odom`` origin above
``operating_radius``, or depth outside [0, guidance.d_max]) is refused (service:
``accepted=false`` and the reason; topic: one logged error) and the mission in flight goes on
untouched.  A new target during a mission re-plans from where the glider is.

Publishes what a bag needs besides its messages for the analysis (the dive band in effect,
surface depth, model, energy figures ...: :mod:`glider_ros.bag.mission_info`) on
``mission_info`` (std_msgs/String, JSON, latched) at its start and when a mission changes
the dive band, the waypoint plan of each accepted goal on ``mission_path`` (nav_msgs/Path)
and ``mission_legs`` (std_msgs/String), latched (docs/CONTRACT.md), and ``setpoint`` every
guidance period of a mission:
- real time: on a timer on sim time (``timing.guidance_period``) from the latest ``odom``;
- lockstep: on the ``odom`` sample t_k with k % guidance_every == 0, once per sample, so the
  controller (which waits for it) flies the headless sequence;
and ``guidance_status`` with the step's set-point when what it reports (mission state, mode,
outcome, target, message) changed or the step had events, else once per ``status_period``
s of sim time (:class:`glider_ros.ros.status_rate.StatusRate`; 2D guidance steps every
control period); its readers hold the latest status until the next.
The node also reports when the simulator steps without ``actuator_cmd`` during a mission (a
lost controller).

With onboard navigation (docs/MODEL.md "Navigation") the guidance flies the navigator's
``nav/odom`` instead of ``odom`` (``navigation.source: estimate``) and is briefed before each
step from ``nav/current`` (σ, the latest fix, the depth-averaged current:
:class:`glider_ros.model.navigation.Briefing`); in lockstep it steps on sample t_k once the
messages of t_k it flies on are in. Navigation lost: with no ``nav/odom`` for
``navigation.lost_after`` s of sim time (the simulator's ``odom`` goes on) during a mission,
the guidance says so once, holds the last estimate and glides up to the surface (outcome
aborted, reason navigation_lost; the mission completes there, even if the estimate comes
back), its depth from the simulator's ``pressure`` (the sensor, as the navigator has it).
The target is set from the simulator's ``odom`` (the known start), as the headless loop
sets it from the initial state.
With a mission limit on the battery (``energy.end_below`` > 0), a ``battery`` state of
charge below it ends the transit (outcome aborted, reason low_battery) and the glider
glides up to the surface, at the next guidance update.
"""

from __future__ import annotations

import itertools
import math
import time

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, Vector3Stamped
from glider_msgs.action import FollowWaypoints
from glider_msgs.msg import ActuatorCommand, GlideSetpoint, GuidanceStatus
from glider_msgs.msg import CurrentEstimate as NavCurrent
from glider_msgs.srv import SetTarget
from nav_msgs.msg import Odometry, Path
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.clock import Clock, ClockType
from rclpy.task import Future
from sensor_msgs.msg import BatteryState, FluidPressure
from std_msgs.msg import String

from glider_ros.bag.mission_info import MISSION_INFO_TOPIC, info_to_text, scenario_custom_data
from glider_ros.model.guidance import MissionState, Setpoint
from glider_ros.model.mission import Leg, route_problems
from glider_ros.model.outcome import Outcome, OutcomeReason
from glider_ros.model.scenario import OPERATING_RADIUS, target_problem
from glider_ros.model.sensors import depth_from_pressure
from glider_ros.model.simulate import build_glide_set, build_mission, water_speed
from glider_ros.model.waypoint_guidance import WaypointGuidance
from glider_ros.ros import qos
from glider_ros.ros.conversions import (
    ConversionError,
    battery_fraction_from_msg,
    current_estimate_from_msg,
    ns_to_stamp,
    odometry_pose_twist_cdr,
    pressure_from_msg,
    setpoint_cdr,
    stamp_to_ns,
    target_point_enu,
    target_to_ned,
    water_current_to_msg,
)
from glider_ros.ros.diagnostics import guidance_status, setpoint_text
from glider_ros.ros.node_params import GliderNode, NodeParam, TimerStats, run_node
from glider_ros.ros.status_rate import STATUS_PERIOD, StatusRate
from glider_ros.ros.timing import ControllerWatch
from glider_ros.ros.waypoints_action import feedback_msg, plan_from_goal, plan_msgs, result_msg

PARAMS = (
    NodeParam('lockstep', False, 'compute on each due odom sample instead of a timer'),
    NodeParam('operating_radius', OPERATING_RADIUS, 'targets farther than this from the odom '
              'origin (horizontal) are refused [m]', 1.0, 1e6),
    NodeParam('odom_frame', 'odom', 'world frame id (ENU) of targets and status'),
    NodeParam('ned_frame', 'odom_ned', 'world frame id (NED) accepted for targets'),
    NodeParam('status_period', STATUS_PERIOD, 'sim s between two guidance_status that '
              'report no change (0: one each guidance step) [s]', 0.0, 3600.0),
)
_ACTIVE = (MissionState.TRANSIT, MissionState.SURFACING)
WATCH_PERIOD = 0.25  # s wall, at most: controller watchdog
#: guidance_status message once the glider's position is known (targets are taken from then)
READY_MESSAGE = 'idle: glider position known, waiting for a target'
# the guidance reads position and attitude only; the rest of X3 is not on odom
_NOT_ON_ODOM = [math.nan] * 7
#: an odometry sample as the guidance keeps it: stamp (ns), the first 13 elements of X3
Pose = tuple[int, list[float]]


class GuidanceNode(GliderNode):
    """The glider guidance (module docstring)."""

    def __init__(self) -> None:
        super().__init__('guidance', PARAMS)
        p = self.params
        self.radius: float = p['operating_radius']
        self.odom_frame, self.ned_frame = p['odom_frame'], p['ned_frame']
        loop = build_mission(self.sc).loop
        self.guidance = loop.guidance
        nav = self.sc.navigation
        self.briefing = None if loop.onboard is None else loop.onboard.briefing
        self.on_estimate = nav.estimate
        self._odom: Pose | None = None  # the latest odom sample
        self._nav_odom: Pose | None = None  # the navigator's estimate (on the estimate)
        self._nav_current: NavCurrent | None = None  # its briefing (onboard navigation)
        self._pressure: FluidPressure | None = None  # the depth flown once navigation is lost
        self.lost_after = nav.lost_after
        self._nav_lost = 0.0  # s of sim time without nav/odom, once lost in this mission
        self._nav_back = False
        self._last_k = -1
        self._n_events = 0
        self._message = 'idle: waiting for a target'
        self._sp_cdr = b''  # the latest set-point, serialized (republished on a resend)
        self._status_msg = GuidanceStatus()
        self.status_rate = StatusRate(round(p['status_period'] * 1e9))
        self._sp: Setpoint | None = None  # the latest set-point (debug log of its changes)
        watch_period = min(WATCH_PERIOD, self.timeouts.controller_timeout / 4)
        self.controller_watch = ControllerWatch(self.timeouts, watch_period, time.monotonic())
        self.pub_info = self.create_publisher(String, MISSION_INFO_TOPIC, qos.PLAN)
        self._info: tuple[float, float] | None = None  # the dive band mission_info says
        self._publish_info()
        self.pub_sp = self.create_publisher(GlideSetpoint, 'setpoint', qos.SETPOINT)
        self.pub_status = self.create_publisher(GuidanceStatus, 'guidance_status', qos.STATUS)
        # the current estimate the guidance flies (moving water only), odom ENU
        flown = self.guidance.estimate is not None or (nav.estimate and nav.current_estimate)
        self.pub_estimate = None if not flown else self.create_publisher(
            Vector3Stamped, 'water_current_estimate', qos.STATE)
        self._estimate_msg = Vector3Stamped()
        # raw: read from their CDR bytes, not deserialized (conversions.odometry_pose_twist_cdr)
        self.subscribe(Odometry, 'odom', self._on_odom, qos.STATE, raw=True)
        if self.on_estimate:
            self.subscribe(Odometry, 'nav/odom', self._on_nav_odom, qos.STATE, raw=True)
            self.subscribe(FluidPressure, 'pressure', self._on_pressure, qos.STATE)
        if self.briefing is not None:
            self.subscribe(NavCurrent, 'nav/current', self._on_nav_current, qos.STATE)
        self.subscribe(PointStamped, 'target', self._on_target, qos.TARGET, one_source=False)
        if self.sc.energy.end_below > 0.0:  # the mission limit on the battery
            self.subscribe(BatteryState, 'battery', self._on_battery, qos.STATE)
        # raw: only that one arrived matters (controller watchdog), no deserialization
        self.subscribe(ActuatorCommand, 'actuator_cmd', self._on_command, qos.COMMAND, raw=True)
        # the waypoint action (3D): the goal in flight and the future its execution awaits
        self._goal: ServerGoalHandle | None = None
        self._goal_done: Future | None = None
        self._feedback = FollowWaypoints.Feedback()
        if isinstance(self.guidance, WaypointGuidance):
            glides = build_glide_set(self.sc.vehicle, self.sc.guidance, self.sc.info.model)
            self.water_speed = water_speed(glides)
            self.spiral_radius = glides.spiral.radius
            # the plan in flight, latched: recorded with the mission, shown by RViz/Foxglove
            self.pub_path = self.create_publisher(Path, 'mission_path', qos.PLAN)
            self.pub_legs = self.create_publisher(String, 'mission_legs', qos.PLAN)
            self._planned = False
            self.action = ActionServer(
                self, FollowWaypoints, 'follow_waypoints', self._execute,
                goal_callback=self._on_goal, handle_accepted_callback=self._on_accepted,
                cancel_callback=self._on_cancel, feedback_pub_qos_profile=qos.FEEDBACK)
        if not self.lockstep:
            self.stats = TimerStats('guidance timer')
            self.create_timer(self.sc.timing.guidance_period, self._on_timer)
        self.create_timer(watch_period, self._on_watch,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        g = self.guidance
        self.diagnostics.add('mission', lambda: guidance_status(
            g.mission_state.name.lower(), g.mode.name.lower(), g.distance_to_target,
            self.controller_watch.lost))
        self.publish_status()
        self.get_logger().info(
            f'guidance up: {self.sc.info.model} model, '
            f'{"lockstep" if self.lockstep else "timer on sim time"}, period '
            f'{self.sc.timing.guidance_period:g} s; waiting for a target')

    # ------------------------------------------------------------------ state

    def _k(self, msg: Pose | NavCurrent | FluidPressure) -> int:
        t_ns = msg[0] if isinstance(msg, tuple) else stamp_to_ns(msg.header.stamp)
        return round(t_ns / self.period_ns)

    def _state(self, pose: Pose | None = None) -> tuple[float, tuple[float, ...]]:
        """(t, state) of the latest odom sample (or of ``pose``), t = k * control_period as
        headless."""
        pose = self._odom if pose is None else pose
        assert pose is not None
        return self._k(pose) * self.period, self.model.from_3d(pose[1] + _NOT_ON_ODOM)

    def _watch_navigation(self, k: int) -> None:
        """Navigation lost (module docstring): the latest nav/odom lags sample k by more
        than ``navigation.lost_after`` s of sim time during a mission; said once."""
        if not self.on_estimate or self._nav_odom is None:
            return
        lag = (k - self._k(self._nav_odom)) * self.period
        if lag > self.lost_after and not self._nav_lost:
            self._nav_lost = lag
            self.get_logger().error(
                f'navigation lost: no nav/odom for {lag:.1f} s of sim time at t = '
                f'{k * self.period:.1f} s; holding the last estimate, gliding up to the surface')
        elif lag <= self.lost_after and self._nav_lost and not self._nav_back:
            self._nav_back = True  # the mission stays aborted: it ends at the surface
            self.get_logger().info('navigation back: nav/odom flowing again; the mission '
                                   'stays aborted')

    def _ready(self, k: int) -> bool:
        """Whether the messages of sample k that the guidance flies on are all in."""
        if self._nav_lost:
            return self._pressure is not None and self._k(self._pressure) == k
        pose = self._nav_odom if self.on_estimate else self._odom
        if pose is None or self._k(pose) != k:
            return False
        return self.briefing is None or (self._nav_current is not None
                                         and self._k(self._nav_current) == k)

    def _lockstep_step(self, k: int) -> None:
        """Lockstep: step on sample k (due, in a mission) once it is complete."""
        if (not self.lockstep or self.guidance.mission_state not in _ACTIVE
                or k % self.every != 0 or k == self._last_k or not self._ready(k)):
            return
        self._last_k = k
        self.update(k)

    def _on_nav_odom(self, data: bytes) -> None:
        # a non-finite estimate is refused before it is kept
        self._nav_odom = odometry_pose_twist_cdr(data, finite=True)
        self._lockstep_step(self._k(self._nav_odom))

    def _on_pressure(self, msg: FluidPressure) -> None:
        pressure_from_msg(msg)  # refuses a non-finite one before it is kept
        self._pressure = msg
        if self._nav_lost:
            self._lockstep_step(self._k(msg))

    def _on_nav_current(self, msg: NavCurrent) -> None:
        current_estimate_from_msg(msg)  # refuses a non-finite one before it is kept
        self._nav_current = msg
        self._lockstep_step(self._k(msg))

    def _on_odom(self, data: bytes) -> None:
        # a non-finite sample is refused before it is kept
        pose = odometry_pose_twist_cdr(data, finite=True)
        first = self._odom is None
        # a new sample: the simulator stepped (a republished one, as while it waits, is not)
        if not first and pose[0] != self._odom[0]:
            self.controller_watch.new_sample()
        self._odom = pose
        if first:
            # offered only now: a client waiting for the service (ros2 service call) would
            # otherwise call as soon as the node is up, before any odom, and be refused
            self.create_service(SetTarget, 'set_target', self._on_set_target)
            self._message = READY_MESSAGE
            self.publish_status()
        if self.guidance.mission_state not in _ACTIVE:
            return
        k = self._k(pose)
        self._watch_navigation(k)
        if not self.lockstep:
            return
        if k % self.every == 0 and k == self._last_k:
            # republished: the simulator still waits, the set-point may have been lost
            if self._sp_cdr:
                self.pub_sp.publish(self._sp_cdr)
        else:
            self._lockstep_step(k)

    def _on_battery(self, msg: BatteryState) -> None:
        fraction = battery_fraction_from_msg(msg)
        if fraction < self.sc.energy.end_below:
            k = round(stamp_to_ns(msg.header.stamp) / self.period_ns)
            self.guidance.battery_low(k * self.period, fraction)

    def _on_timer(self) -> None:
        if self.stats is not None:
            self.stats.tick()
        if self.guidance.mission_state in _ACTIVE and self._ready_now():
            self.update()

    def _ready_now(self) -> bool:
        """Real time: whether there is something to fly on."""
        pose = self._nav_odom if self.on_estimate else self._odom
        return pose is not None and (self.briefing is None or self._nav_current is not None)

    def _brief(self) -> None:
        """Brief the guidance from the latest nav/current (onboard navigation)."""
        if self.briefing is None or self._nav_current is None:
            return
        current, estimates, fix_ns, sigma = current_estimate_from_msg(self._nav_current)
        self.briefing.brief(self.guidance, sigma, round(fix_ns / self.period_ns) * self.period,
                            estimates, current)

    def update(self, k: int | None = None) -> None:
        """One guidance step at sample k (real time: the latest) from the state flown
        (odom, or nav/odom on the estimate); publish set-point and status."""
        pose = self._nav_odom if self.on_estimate else self._odom
        assert pose is not None and self._odom is not None
        if k is None:
            k = self._k(self._odom if self._nav_lost else pose)
        if self._nav_lost and self._pressure is None:
            return  # no depth to fly on yet
        t = k * self.period
        try:
            x = self._state(pose)[1]
            self._brief()
        except ConversionError as exc:
            self.refusals.refuse('nav/odom' if self.on_estimate else 'odom', str(exc))
            return
        if self._nav_lost:  # the last estimate held, at the depth the pressure gives
            assert self._pressure is not None
            x = list(x)
            x[self.model.depth_index] = depth_from_pressure(pressure_from_msg(self._pressure),
                                                            self.sc.sensors)
            self.guidance.navigation_lost(t, self._nav_lost)
        sp = self.guidance.update(t, x)
        if sp != self._sp:
            self._sp = sp
            self.get_logger().debug(f'set-point at t = {t:.1f} s: {setpoint_text(sp)}')
        stamp = ns_to_stamp(k * self.period_ns)
        self._sp_cdr = setpoint_cdr(sp, k * self.period_ns)  # packed (conversions)
        self.pub_sp.publish(self._sp_cdr)
        est = self.guidance.estimate
        if self.pub_estimate is not None and est is not None:
            v = est.velocity(t, *self.model.ned(x))
            self.pub_estimate.publish(water_current_to_msg(v, stamp, self.odom_frame,
                                                           self._estimate_msg))
        events = self.guidance.events[self._n_events:]
        for ev in events:
            if ev.kind == 'mode':
                data = f"{ev.data.get('mode')} (was {ev.data.get('previous')})"
            else:
                data = ', '.join(f'{k}={_fmt(v)}' for k, v in ev.data.items())
            self._message = f"t = {ev.t:.1f} s: {ev.kind.replace('_', ' ')} {data}".strip()
            self.get_logger().info(self._message)
        self._n_events = len(self.guidance.events)
        self.publish_status(stamp, [ev.kind for ev in events], step=True)
        if self._goal is not None:
            fb = feedback_msg(self.guidance, self.water_speed, self._feedback)
            fb.header.stamp, fb.header.frame_id = stamp, self.odom_frame
            self._goal.publish_feedback(fb)
            if self.guidance.mission_state == MissionState.COMPLETE:
                self._finish_goal(self._message)

    def publish_status(self, stamp: Time | None = None, events: list[str] | None = None,
                       step: bool = False) -> None:
        """Publish guidance_status (latched) for the sample stamped ``stamp`` (None: the
        latest odom; on the estimate the guidance may step on a sample before its odom),
        with the kinds of the ``events`` of that step; a ``step``'s only when due
        (:class:`~glider_ros.ros.status_rate.StatusRate`, module docstring)."""
        g = self.guidance
        if stamp is None:
            stamp = ns_to_stamp(self._odom[0] if self._odom is not None else 0)
        events = events or []
        target = None if g.target_ned is None else tuple(float(v) for v in g.target_ned)
        key = (int(g.mission_state), int(g.mode), int(g.outcome), int(g.outcome_reason),
               target, self._message)
        if not self.status_rate.due(stamp_to_ns(stamp), key, events, force=not step):
            return
        msg = self._status_msg  # reused: only its fields are set
        msg.header.stamp = stamp
        msg.header.frame_id = self.odom_frame
        msg.mission_state, msg.mode, msg.outcome, msg.outcome_reason = key[:4]
        msg.distance_to_target = float(g.distance_to_target)
        msg.miss_distance = float(g.miss_distance)
        msg.crab_angle = float(g.crab)
        if target is None:
            msg.target = PointStamped()
        else:
            target_point_enu(target, stamp, self.odom_frame, msg.target)
        msg.message = self._message
        msg.events = events
        self.pub_status.publish(msg)

    # ------------------------------------------------------------------ targets

    def set_target(self, msg: PointStamped) -> str:
        """Take a target or raise ConversionError with the reason; returns a description."""
        p = target_to_ned(msg, self.odom_frame, self.ned_frame, self.sc.datum)
        why = target_problem(p, self.sc.guidance.d_max, self.radius)
        if why:
            raise ConversionError(why)
        if self._odom is None:
            raise ConversionError('no odom received yet: the glider position is unknown')
        t, x = self._state()
        replan = self.guidance.mission_state in _ACTIVE
        self._nav_lost, self._nav_back = 0.0, False
        self._finish_goal('preempted by a new target', (Outcome.ABORTED,
                                                        OutcomeReason.CANCELLED))
        self.guidance.set_target(t, p, x)
        self._publish_info()
        if isinstance(self.guidance, WaypointGuidance) and self._planned:
            self._publish_plan(t, x, [])  # a target replaced the waypoint plan
        self._last_k = -1
        self.controller_watch.reset()
        self._message = (f'{"re-planned" if replan else "mission started"} at t = {t:.1f} s '
                         f'to {_fmt(p)} m NED')
        self.get_logger().info(self._message)
        self._n_events = len(self.guidance.events)
        self.publish_status()
        return self._message

    def _on_target(self, msg: PointStamped) -> None:
        try:
            self.set_target(msg)
        except ConversionError as exc:
            self.get_logger().error(f'target refused: {exc}')

    def _on_set_target(self, request: SetTarget.Request,
                       response: SetTarget.Response) -> SetTarget.Response:
        try:
            response.message = self.set_target(request.target)
            response.accepted = True
        except ConversionError as exc:
            response.accepted = False
            response.message = f'target refused: {exc}'
            self.get_logger().warning(response.message)
        return response

    # ------------------------------------------------------------------ the action

    def _plan(self, goal: FollowWaypoints.Goal) -> tuple:
        """(plan, band) of a goal, or ConversionError with the reason it is refused."""
        if self._odom is None:
            raise ConversionError('no odom received yet: the glider position is unknown')
        plan, band = plan_from_goal(goal, self.odom_frame, self.ned_frame, self.sc.datum,
                                    self.sc.guidance.cylinder_radius)
        if plan.surfacing.rule != 'never' and self.briefing is None:
            raise ConversionError(f'surfacing {plan.surfacing.rule}: this scenario has no '
                                  'onboard navigation (GPS fixes come with a navigation: '
                                  'source estimate or a surfacing policy)')
        _, x = self._state()
        legs = list(plan.route())[:len(plan.waypoints)]
        north, east, _ = self.model.ned(x)
        why, warnings = route_problems(legs, (north, east), self.radius, self.spiral_radius)
        if why:
            raise ConversionError(why)
        d_max = band[1] if band is not None else self.sc.guidance.d_max
        for leg in legs:
            why = target_problem((leg.north, leg.east, 0.0), d_max, self.radius)
            if why:
                raise ConversionError(why)
        return plan, band, warnings

    def _on_goal(self, goal: FollowWaypoints.Goal) -> GoalResponse:
        try:
            _, _, warnings = self._plan(goal)
        except ConversionError as exc:
            self._message = f'goal refused: {exc}'
            self.get_logger().warning(self._message)
            self.publish_status()
            return GoalResponse.REJECT
        for warning in warnings:
            self.get_logger().warning(f'goal: {warning}')
        return GoalResponse.ACCEPT

    def _on_accepted(self, handle: ServerGoalHandle) -> None:
        self._finish_goal('preempted by a newer goal', (Outcome.ABORTED,
                                                        OutcomeReason.CANCELLED))
        handle.execute()

    async def _execute(self, handle: ServerGoalHandle) -> FollowWaypoints.Result:
        """Fly the goal's mission until it completes, is cancelled or preempted."""
        try:
            plan, band, _ = self._plan(handle.request)
        except ConversionError as exc:  # the glider moved since the goal was checked
            handle.abort()
            return result_msg(self.guidance, f'goal refused: {exc}')
        t, x = self._state()
        replan = self.guidance.mission_state in _ACTIVE
        policy = plan.surfacing.navigation(self.sc.navigation).policy
        self.guidance.set_mission(t, plan.route(), x, band, policy if policy.active else None)
        self._publish_info()
        self._publish_plan(t, x, list(itertools.islice(plan.route(), len(plan.waypoints))))
        self._last_k = -1
        self.controller_watch.reset()
        self._message = (f'{"re-planned" if replan else "mission started"} at t = {t:.1f} s: '
                         f'{len(plan.waypoints)} waypoints')
        self.get_logger().info(self._message)
        self._n_events = len(self.guidance.events)
        self._goal, self._goal_done = handle, Future()
        self.publish_status()
        result, end = await self._goal_done
        getattr(handle, end)()
        return result

    def _publish_info(self) -> None:
        """Publish ``mission_info`` (latched) when the dive band in effect is not the one it
        last said (the first time: at the start)."""
        cfg = self.guidance.cfg
        band = (cfg.d_min, cfg.d_max)
        if band != self._info:
            self._info = band
            self.pub_info.publish(String(data=info_to_text(scenario_custom_data(self.sc,
                                                                                band))))

    def _publish_plan(self, t: float, x: tuple[float, ...], legs: list[Leg]) -> None:
        north, east, _ = self.model.ned(x)
        path, text = plan_msgs(legs, (north, east), t, self.odom_frame)
        self.pub_path.publish(path)
        self.pub_legs.publish(text)
        self._planned = bool(legs)

    def _finish_goal(self, message: str,
                     outcome: tuple[Outcome, OutcomeReason] | None = None) -> None:
        """End the goal in flight (if any) with its result: succeeded when the guidance
        completed it, canceled after a cancel, aborted when preempted or aborted."""
        handle, done = self._goal, self._goal_done
        if handle is None or done is None:
            return
        self._goal = self._goal_done = None
        result = result_msg(self.guidance, message, outcome)
        if handle.is_cancel_requested:
            end = 'canceled'
        elif outcome is not None or result.outcome == Outcome.ABORTED:
            end = 'abort'
        else:
            end = 'succeed'
        done.set_result((result, end))

    def _on_cancel(self, handle: ServerGoalHandle) -> CancelResponse:
        if self._goal is None or handle.goal_id.uuid.tobytes() != \
                self._goal.goal_id.uuid.tobytes():
            return CancelResponse.REJECT
        t = self._state()[0]
        self.guidance.cancel(t)
        self._message = f'cancelled at t = {t:.1f} s: climbing to the surface'
        self.get_logger().info(self._message)
        self.publish_status()
        return CancelResponse.ACCEPT

    # ------------------------------------------------------------------ watch

    def _on_command(self, _msg: bytes) -> None:
        self.controller_watch.command()

    def _on_watch(self) -> None:
        """Report a lost controller during a mission (timing.ControllerWatch)."""
        w = self.controller_watch
        change = w.watch(time.monotonic(), self.guidance.mission_state in _ACTIVE)
        if w.silent and not w.lost:
            self.get_logger().debug(f'no actuator_cmd for {w.silent:.2f} s while the '
                                    'simulator steps')
        if change is True:
            self.get_logger().error(
                f'controller lost: the simulator stepped {w.silent:.1f} s without '
                'actuator_cmd; it holds the actuators')
        elif change is False:
            self.get_logger().info('controller back: actuator_cmd flowing again')


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f'{v:.4g}'
    if isinstance(v, (tuple, list)):
        return '(' + ', '.join(_fmt(c) for c in v) + ')'
    return str(v)


def main(args: list[str] | None = None) -> int:
    """Entry point of ``glider-guidance`` / ``ros2 run glider_ros guidance``."""
    return run_node(GuidanceNode, 'glider-guidance', args)


if __name__ == '__main__':
    raise SystemExit(main())
