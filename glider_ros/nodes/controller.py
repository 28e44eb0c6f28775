"""Controller node: the feedback-linearizing mass/ballast controller of the model.

Builds the state X3 (or X2) from ``odom`` + ``internal_state``, calls
:meth:`glider_ros.model.control.Controller.command` with the current ``setpoint`` and
publishes ``actuator_cmd`` stamped with the state's time (the start of the period it is for).

- real time: a timer on sim time every ``timing.control_period`` uses the latest state;
- lockstep: each state sample t_k (odom and internal_state with the same stamp) is answered
  once, after guidance's set-point stamped t_k when guidance is due at t_k
  (k % guidance_every == 0), so the command is the headless loop's.

Inputs older than ``stale_timeout`` on wall time (sim time stops when the graph stalls) are
reported once, and again when they are fresh.

Flying the navigator's estimate (``navigation.source: estimate``) a sample is also the
``nav/odom`` of its stamp: the state is the estimated position and attitude with the rest
of X3 (rates, velocity, r_P, P_P, m_b) as measured, the headless loop's
(:meth:`glider_ros.model.navigation.NavEstimate.state3d`); a ``nav/odom`` lagging the state
by more than ``navigation.lost_after`` s of sim time is held, its position only (the
attitude then from ``odom``; the guidance surfaces).

Guidance lost, during a mission (last set-point not HOLD): in lockstep, a sample has waited
``guidance_timeout`` wall seconds for its due set-point; in real time, no set-point for that
long while sim time went on by more than two guidance periods.  The controller says so once
and flies :meth:`~glider_ros.model.guidance._GuidanceBase.abort_setpoint` (the up
glide to the surface, where the simulator stops); in lockstep it no longer waits for the
set-point.  A set-point arriving again is followed again.
"""

from __future__ import annotations

import time

from glider_msgs.msg import ActuatorCommand, GlideSetpoint, InternalState
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType

from glider_ros.model.dynamics import X3_POSE, X3_POSITION
from glider_ros.model.guidance import GlideMode, Setpoint
from glider_ros.model.simulate import build_mission
from glider_ros.ros import qos
from glider_ros.ros.conversions import (
    ConversionError,
    InternalSample,
    command_cdr,
    internal_state_cdr,
    odometry_pose_twist_cdr,
    pose_twist_from_odometry,
    setpoint_from_cdr,
    stamp_to_ns,
    state_from_messages,
)
from glider_ros.ros.diagnostics import setpoint_status, setpoint_text
from glider_ros.ros.node_params import GliderNode, NodeParam, TimerStats, run_node
from glider_ros.ros.timing import InputWatch, SamplePairing

PARAMS = (
    NodeParam('lockstep', False, 'answer each state sample, waiting for the due set-point'),
)


class ControllerNode(GliderNode):
    """The glider controller (module docstring)."""

    def __init__(self) -> None:
        super().__init__('controller', PARAMS)
        loop = build_mission(self.sc).loop
        self.controller = loop.controller
        self.setpoint: Setpoint = loop.setpoint
        self._abort = loop.guidance.abort_setpoint()
        self.on_estimate = self.sc.navigation.estimate
        self.pairing = SamplePairing(self.period, self.every, self.lockstep, self.timeouts,
                                     nav=self.on_estimate,
                                     nav_hold=self.sc.navigation.lost_after)
        inputs = ('odom', 'internal_state') + (('nav/odom',) if self.on_estimate else ())
        self.inputs = InputWatch(inputs, self.timeouts.stale_timeout)
        self._odom: list[float] | None = None  # odom's 13 elements of X3 (taken raw)
        self._internal: InternalSample | None = None
        self._nav: Odometry | None = None
        # latest complete sample: odom, internal_state and (on the estimate) nav/odom
        self._sample: tuple[list[float], InternalSample, Odometry | None] | None = None
        self.pub = self.create_publisher(ActuatorCommand, 'actuator_cmd', qos.COMMAND)
        # raw: read from their CDR bytes, not deserialized (conversions.*_cdr)
        self.subscribe(Odometry, 'odom', self._on_odom, qos.STATE, raw=True)
        self.subscribe(InternalState, 'internal_state', self._on_internal, qos.STATE, raw=True)
        self.subscribe(GlideSetpoint, 'setpoint', self._on_setpoint, qos.SETPOINT, raw=True)
        if self.on_estimate:
            self.subscribe(Odometry, 'nav/odom', self._on_nav, qos.STATE)
        if not self.lockstep:
            self.stats = TimerStats('control timer')
            self.create_timer(self.period, self._on_timer)
        self.create_timer(0.25, self._on_watch, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.diagnostics.add('setpoint', lambda: setpoint_status(
            self.setpoint.mode.name.lower(), self.pairing.guidance_lost))
        self.get_logger().info(
            f'controller up: {self.sc.info.model} model, '
            f'{"lockstep" if self.lockstep else "timer on sim time"}, period '
            f'{self.sc.timing.control_period:g} s')

    def _on_odom(self, data: bytes) -> None:
        t_ns, pose_twist = odometry_pose_twist_cdr(data)
        now = time.monotonic()
        self.inputs.seen('odom', now)
        self._odom = pose_twist
        answer = self.pairing.odom(t_ns, now)
        self._keep(t_ns)
        self._answer(answer)

    def _on_internal(self, data: bytes) -> None:
        t_ns, self._internal = internal_state_cdr(data)
        now = time.monotonic()
        self.inputs.seen('internal_state', now)
        answer = self.pairing.internal(t_ns, now)
        self._keep(t_ns)
        self._answer(answer)

    def _on_nav(self, msg: Odometry) -> None:
        pose_twist_from_odometry(msg)  # refuses a non-finite estimate before it is kept
        now = time.monotonic()
        self.inputs.seen('nav/odom', now)
        self._nav = msg
        t_ns = stamp_to_ns(msg.header.stamp)
        answer = self.pairing.nav(t_ns, now)
        self._keep(t_ns)
        self._answer(answer)

    def _keep(self, t_ns: int) -> None:
        """Keep the sample once all its parts (of stamp ``t_ns``) are in."""
        if self.pairing.sample_ns == t_ns and self._odom is not None and (
                self._internal is not None) and (self._nav is not None or not self.on_estimate):
            self._sample = (self._odom, self._internal, self._nav)

    def _on_setpoint(self, data: bytes) -> None:
        stamp, setpoint = setpoint_from_cdr(data)  # a ConversionError refuses it (inputs.py)
        if setpoint != self.setpoint:
            self.get_logger().debug(f'set-point at t = {stamp / 1e9:.1f} s: '
                                    f'{setpoint_text(setpoint)}')
        self.setpoint = setpoint
        back, t_ns = self.pairing.setpoint(stamp, time.monotonic())
        if back:
            self.get_logger().info('guidance back: following its set-points again')
            self.diagnostics.publish()
        self._answer(t_ns)

    def _answer(self, t_ns: int | None) -> None:
        if t_ns is not None:
            self.command(t_ns)

    def _on_timer(self) -> None:
        if self.stats is not None:
            self.stats.tick()
        self._answer(self.pairing.tick())

    def command(self, t_ns: int) -> None:
        """Compute and publish the command for the latest sample, stamped ``t_ns``."""
        assert self._sample is not None
        odom, internal, nav = self._sample
        try:
            x = state_from_messages(odom, internal, self.sc.vehicle)
            if nav is not None:  # the estimated pose, the rest as measured
                held = self.pairing.nav_held  # a stale attitude would upset the control
                part = X3_POSITION if held else X3_POSE
                x[part] = pose_twist_from_odometry(nav)[part]
        except ConversionError as exc:
            self.refusals.refuse('odom + internal_state', f'{exc}; no command')
            return
        cmd = self.controller.command(self.model.from_3d(x), self.setpoint)
        try:
            self.pub.publish(command_cdr(cmd.u, cmd.u4, t_ns))  # packed (conversions)
        except ConversionError as exc:
            self.refusals.refuse('actuator_cmd (own output)', str(exc))

    def _on_watch(self) -> None:
        """Report inputs that stopped (or came back), on wall time; detect a lost guidance."""
        now = time.monotonic()
        why = self.pairing.watch(now, self.setpoint.mode == GlideMode.HOLD)
        if why is not None:
            self.setpoint = self._abort
            self.get_logger().error(f'guidance lost: {why}; flying the up glide to the surface')
            self.diagnostics.publish()  # at once: the mission's outcome must not wait 1 s for it
            self._answer(self.pairing.answer() if self.lockstep else None)
        for topic, stale, age in self.inputs.watch(now):
            if stale:
                self.get_logger().warning(f'input {topic} stale: nothing for {age:.1f} s')
            else:
                self.get_logger().info(f'input {topic} fresh again')


def main(args: list[str] | None = None) -> int:
    """Entry point of ``glider-controller`` / ``ros2 run glider_ros controller``."""
    return run_node(ControllerNode, 'glider-controller', args)


if __name__ == '__main__':
    raise SystemExit(main())
