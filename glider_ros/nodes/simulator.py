"""Simulator node: integrates the glider model, owns ``/clock``, publishes the state.

One step is one control period (``timing.control_period``, RK4 with ``timing.substeps``), the
integration of :class:`glider_ros.model.simulate.ClosedLoop`, with the latest
``actuator_cmd`` held over it.  The node starts at the scenario's initial condition and waits
there (republishing it, time not advancing) until ``guidance_status`` reports a mission.

Modes (parameter ``lockstep``):

- real time: a wall timer steps every ``control_period / real_time_factor`` seconds with the
  latest command (zero-order hold);
- lockstep: after publishing the state at t_k the node waits for the command stamped t_k
  (the controller, in turn, waits for guidance's set-point stamped t_k when guidance is due),
  then integrates: the same sequence as the headless loop, as fast as the graph allows
  (``real_time_factor`` > 0 caps the pace, 0 = no cap).

With a ``ctd:`` section it publishes ``ctd`` (glider_msgs/Ctd) every ``ctd.period``: the
samples of :class:`glider_ros.model.ctd.CTD`, the headless loop's. Every ``battery_period``
of sim time it publishes ``battery`` (sensor_msgs/BatteryState): the account of
:class:`glider_ros.model.energy.EnergyMeter` over the periods integrated (pump, shifter,
hotel, calls; the ``energy:`` section), the one the headless loop keeps; also with every
state republished while no mission flies (a mission's last sample), the first sample below
the mission's battery limit (guidance acts on it at once, as headless) and the empty
battery's.

Pacing, the actuator lock and stall handling are the timing core's
(:class:`glider_ros.ros.timing.StepGate`; timeouts in docs/CONTRACT.md): with no command for
the period within ``command_timeout`` (wall s; in lockstep ``lockstep_timeout``, as sim time
stands still while the node waits; not counting time this node itself was not scheduled,
nor the ``stall_repair`` s after such a stall), the actuators lock
(``model.control.locked_command``): the pump stops (u4 = 0) and the shifter holds the
movable mass, and the node says so once; in lockstep it then steps at wall speed until
commands come back.  In real time it never integrates on a command more than
``command_max_age`` periods older than the sample: it waits for a fresh one, the achieved
factor drops, and it says once that it cannot keep the requested factor (and reports the
achieved factor at the mission's end).  A non-finite or diverging state stops the
integration, and so does a glider risen SURFACE_BREACH above the surface (the model has no
free surface; guidance ends a mission before that), an empty battery (the actuators stop
for good: the pump pumps no more, the shifter holds; the state of zero charge is published
first) and the time limit: the reason is then
published once on ``simulator_halted`` (``std_msgs/String``, latched), where a mission runner
reads it. The node flies every mission it is given, one after another: one begun with the
glider at the surface after another dives from there
(:meth:`glider_ros.model.simulate.ClosedLoop.mission_begins`).

With onboard navigation (``navigation:`` source estimate, or a surfacing policy) the node
also samples the scenario's sensors (:class:`glider_ros.model.sensors.Sensors`, seeded as
headless, sampled once per control period from the true state) and publishes them before
the state: ``gps/fix`` (sensor_msgs/NavSatFix, only when the receiver has a fix: at the
surface after its acquisition time), ``pressure`` (sensor_msgs/FluidPressure) and ``imu``
(sensor_msgs/Imu, attitude and compass heading); and it applies the surface phase
(:class:`glider_ros.model.surface.SurfacePhase`) from the mode of the guidance's
``setpoint``: in lockstep a command for a guidance period is integrated only once the
set-point of that period is in (or ``guidance_timeout`` wall s later, on the latest one).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable

from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import Vector3Stamped
from glider_msgs.msg import ActuatorCommand, Ctd, GlideSetpoint, GuidanceStatus, InternalState
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import BatteryState, FluidPressure, Imu, NavSatFix
from std_msgs.msg import String

from glider_ros.model.control import Command, locked_command
from glider_ros.model.description import MODEL_3D as X3
from glider_ros.model.guidance import MissionState
from glider_ros.model.params import GliderConfigError
from glider_ros.model.simulate import (
    MAX_RATE,
    MAX_SPEED,
    SURFACE_BREACH,
    battery_empty_halt,
    battery_meter,
    build_mission,
    diverged,
)
from glider_ros.ros import qos
from glider_ros.ros.clock_owner import CLAIM_TOPIC, ClockClaim, Verdict, clock_verdict
from glider_ros.ros.conversions import (
    battery_to_msg,
    command_from_cdr,
    ctd_to_msg,
    fix_to_msg,
    imu_to_msg,
    internal_state_cdr_from_state,
    mission_state_from_msg,
    ned_to_enu,
    ns_to_stamp,
    odometry_cdr,
    pressure_to_msg,
    setpoint_from_cdr,
    water_current_to_msg,
)
from glider_ros.ros.diagnostics import actuator_status
from glider_ros.ros.inputs import UNNAMED, publisher_nodes
from glider_ros.ros.markers import MarkerPublisher
from glider_ros.ros.node_params import GliderNode, NodeParam, TimerStats, run_node
from glider_ros.ros.tf import TfBroadcaster
from glider_ros.ros.timing import Action, Do, SimState, StepGate

PARAMS = (
    NodeParam('lockstep', False, 'wait each control period for the command stamped for it'),
    NodeParam('real_time_factor', 1.0, 'sim seconds per wall second [-]; 0 = as fast as '
              'the graph allows, lockstep only', 0.0, 1000.0),
    NodeParam('idle_period', 0.1, 'wall period of the state republished while waiting for a '
              'mission [s]', 0.01, 10.0),
    NodeParam('max_speed', MAX_SPEED, 'speed above which the state counts as diverged [m/s]',
              0.0, 1e3, low_open=True),
    NodeParam('max_rate', MAX_RATE, 'body rate above which the state counts as diverged [rad/s]',
              0.0, 1e3, low_open=True),
    NodeParam('battery_period', 1.0, 'sim time between battery samples [s] (rounded to '
              'control periods; 0 = every period)', 0.0, 3600.0),
    NodeParam('odom_frame', 'odom', 'world frame id of odom (ENU)'),
    NodeParam('base_frame', 'base_link', 'body frame id of odom (FLU)'),
)
_ACTIVE = (MissionState.TRANSIT, MissionState.SURFACING)
#: s wall the simulator looks for another /clock publisher before it publishes anything
#: (local discovery takes well under 0.5 s on an idle machine, up to about 1.2 s measured
#: at load 12 on 2 cores) ...
CLOCK_DISCOVERY = 1.0
#: ... and s wall after its start during which an older one found still stops it (exit 2;
#: the claims on /clock_owner say which is older, glider_ros.ros.clock_owner) ...
CLOCK_WATCH = 5.0
#: ... and s wall another /clock publisher may go without a claim before it counts as older
CLAIM_WAIT = 3.0


class SimulatorNode(GliderNode):
    """The glider simulator (module docstring)."""

    SIM_TIME_DEFAULT = False  # the source of /clock

    def __init__(self) -> None:
        super().__init__('simulator', PARAMS)
        self._started = self.created  # the look for another /clock counts from here
        self._claim = ClockClaim(self.get_fully_qualified_name(), time.time_ns())
        p = self.params
        rtf: float = p['real_time_factor']
        if rtf == 0.0 and not self.lockstep:  # a real-time graph has no "as fast as it can"
            raise GliderConfigError('parameter real_time_factor: 0.0 (as fast as the graph '
                                    'allows) needs lockstep:=true; in real time give a value '
                                    'in (0, 1000]')
        self.max_speed, self.max_rate = p['max_speed'], p['max_rate']
        self.odom_frame, self.base_frame = p['odom_frame'], p['base_frame']
        # the model is built while discovery looks for another /clock publisher (that wait
        # counts from the node's start: the build no longer adds to the graph's start-up)
        loop = build_mission(self.sc).loop
        self._check_clock(self._started + CLOCK_DISCOVERY)
        if loop.meter is None:  # the battery is published whether a limit is set or not
            loop.meter = battery_meter(self.sc)
        self.loop = loop
        self.x: tuple[float, ...] = loop.x
        self.u4 = 0.0
        self.gate = StepGate(self.period, self.lockstep, rtf, self.timeouts, p['idle_period'],
                             time.monotonic())
        self._clock = ClockMsg()
        self._clock_warned = False
        self._claims: dict[str, int] = {}
        self._clock_seen: dict[str, float] = {}  # other /clock publisher -> first seen (wall)
        self.pub_clock = self.create_publisher(ClockMsg, '/clock', qos.CLOCK)
        self.create_publisher(KeyValue, CLAIM_TOPIC, qos.CLAIM).publish(
            KeyValue(key=self._claim.node, value=str(self._claim.started_ns)))
        self.subscribe(KeyValue, CLAIM_TOPIC, self._on_claim, qos.CLAIM, one_source=False)
        self.pub_odom = self.create_publisher(Odometry, 'odom', qos.STATE)
        self.pub_internal = self.create_publisher(InternalState, 'internal_state', qos.STATE)
        # the true water velocity at the glider (moving water only), odom ENU
        self.pub_current = None if loop.current is None else self.create_publisher(
            Vector3Stamped, 'water_current', qos.STATE)
        self._current_msg = Vector3Stamped()
        self.pub_battery = self.create_publisher(BatteryState, 'battery', qos.STATE)
        self._battery_msg = BatteryState()
        self._battery_every = max(1, round(p['battery_period'] / self.period))
        self._battery_low = False  # a sample below the mission's limit was published
        self._battery_k = -1  # the latest sample whose battery was published
        # the synthetic CTD (a ctd: section only), a sample every ctd.period
        self.pub_ctd = None if loop.ctd is None else self.create_publisher(Ctd, 'ctd',
                                                                           qos.STATE)
        self._ctd_msg, self._ctd_k = Ctd(), -1
        self.pub_halted = self.create_publisher(String, 'simulator_halted', qos.STATUS)
        self.sensors = None if loop.onboard is None else loop.onboard.sensors
        self._sensed: list[tuple[object, object]] = []  # (publisher, message) of the sample
        self._sensed_k = -1
        if self.sensors is not None:
            assert self.sc.datum is not None  # GliderNode: NavigationConfig.check_graph
            self.pub_fix = self.create_publisher(NavSatFix, 'gps/fix', qos.STATE)
            self.pub_pressure = self.create_publisher(FluidPressure, 'pressure', qos.STATE)
            self.pub_imu = self.create_publisher(Imu, 'imu', qos.STATE)
        # surface phase (the mode of the set-point in effect: loop.setpoint): a lockstep
        # command that came before the set-point of its guidance period (k, u, u4, wall s)
        self._sp_k = -1
        self._held: tuple[int, tuple[float, float, float], float, float] | None = None
        self.tf = TfBroadcaster(self, self.base_frame)
        self.markers = MarkerPublisher(self, self.sc.guidance, self.model.planar, self.odom_frame,
                                       self.base_frame)
        self.diagnostics.add('actuators', lambda: actuator_status(
            self.gate.state == SimState.LOCKED, self.gate.state == SimState.HALTED,
            self.gate.active))
        # raw: read from their CDR bytes, not deserialized (conversions.*_cdr)
        self.subscribe(ActuatorCommand, 'actuator_cmd', self._on_command, qos.COMMAND, raw=True)
        self.subscribe(GuidanceStatus, 'guidance_status', self._on_status, qos.STATUS)
        if loop.surface is not None:
            self.subscribe(GlideSetpoint, 'setpoint', self._on_setpoint, qos.SETPOINT, raw=True)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if rtf > 0.0:
            self.stats = TimerStats('step timer')
            self.create_timer(self.gate.tick_period, self._on_tick, clock=steady)
        self.create_timer(self.timeouts.watch_period, self._on_watch, clock=steady)
        mode = 'lockstep' if self.lockstep else 'real time'
        pace = f'x{rtf:g}' if rtf > 0.0 else 'uncapped'
        self.get_logger().info(  # before the first state: whoever sees that, sees this
            f'simulator up: scenario {self.sc.name} ({self.sc.info.model}), {mode}, {pace}, '
            f'step {self.period:g} s x {self.sc.timing.substeps} RK4 substeps; waiting for a '
            'mission')
        self.publish_state()

    # ------------------------------------------------------------------ one clock

    def _other_clocks(self) -> list[str]:
        me = self.get_fully_qualified_name()
        return [n for n in publisher_nodes(self, '/clock') if n != me] or (
            ['another node'] if self.count_publishers('/clock') > 1 else [])

    def _clock_refusal(self, others: list[str]) -> str:
        domain = self.context.get_domain_id()
        return (f'refusing to start: /clock is already published on ROS_DOMAIN_ID {domain} '
                f'by {", ".join(others)}; one simulator per domain: run a second glider with '
                'its own ROS_DOMAIN_ID')

    def _check_clock(self, until: float) -> None:
        """Refuse to start while another node publishes /clock (looked for until ``until``)."""
        while True:
            others = self._other_clocks()
            if UNNAMED in others and time.monotonic() < until + CLOCK_DISCOVERY:
                time.sleep(0.02)  # its name follows its endpoint
                continue
            if others:
                raise GliderConfigError(self._clock_refusal(others).removeprefix(
                    'refusing to start: '))
            if time.monotonic() >= until:
                return
            time.sleep(0.02)

    def _on_claim(self, msg: KeyValue) -> None:
        if msg.key != self._claim.node:
            self._claims[msg.key] = int(msg.value)  # a malformed value is refused (inputs)

    def _watch_clock(self, now: float) -> None:
        if self.count_publishers('/clock') <= 1:
            self._clock_seen = {}
            return
        others = [n for n in self._other_clocks() if n != 'another node']
        named = [n for n in others if n != UNNAMED]
        self._clock_seen = {n: self._clock_seen.get(n, now) for n in named}
        seen_for = {n: now - t for n, t in self._clock_seen.items()}
        verdict, names = clock_verdict(self._claim, others, self._claims, seen_for,
                                       now - self._started, watch=CLOCK_WATCH,
                                       claim_wait=CLAIM_WAIT)
        if verdict == Verdict.REFUSE:
            self.exit_reason = self._clock_refusal(names)
        elif verdict == Verdict.WARN and not self._clock_warned:
            self._clock_warned = True
            self.get_logger().error(
                f'another /clock publisher appeared ({", ".join(names)}): both graphs now '
                'see two clocks; stop it or give it its own ROS_DOMAIN_ID')

    # ------------------------------------------------------------------ publishing

    def t_ns(self) -> int:
        """Sim time of the current sample (ns)."""
        return self.gate.k * self.period_ns

    def _sense(self, stamp: object, x3: tuple[float, ...]) -> None:
        """Sample the sensors once for the current sample (the headless order: GPS fix,
        pressure, attitude); a republished sample republishes the same messages."""
        k = self.gate.k
        if k != self._sensed_k:
            self._sensed_k = k
            sensors, cfg, frame = self.sensors, self.sc.sensors, self.base_frame
            afloat = self.loop.surface is not None and self.loop.surface.afloat
            s = sensors.sample(k, k * self.period, x3[X3.position], x3[X3.quaternion], afloat)
            noise = cfg.noise
            out: list[tuple[object, object]] = []
            if s.fix is not None:
                var = cfg.gps_noise ** 2 if noise else 0.0
                out.append((self.pub_fix, fix_to_msg(s.fix.north, s.fix.east, self.sc.datum,
                                                     stamp, frame, var)))
            if s.pressure is not None:
                var = cfg.pressure_noise ** 2 if noise else 0.0
                out.append((self.pub_pressure, pressure_to_msg(s.pressure, stamp, frame, var)))
            if s.attitude is not None:
                att_var = math.radians(cfg.attitude_noise_deg) ** 2 if noise else 0.0
                psi_var = math.radians(cfg.heading_noise_deg) ** 2 if noise else 0.0
                out.append((self.pub_imu, imu_to_msg(s.attitude, stamp, frame, att_var,
                                                     psi_var)))
            self._sensed = out
        for pub, msg in self._sensed:
            pub.publish(msg)

    def publish_state(self) -> None:
        """Publish /clock, the sensors (onboard navigation), odom, internal_state, /tf,
        markers and battery of the current sample t_k.

        What the next step waits for goes first: in lockstep /clock (read by the recorder
        only: the other nodes run on the stamps) follows internal_state, so the controller
        (and 2D guidance) start on the sample one publish sooner; in real time /clock leads,
        as the nodes' timers run on it.
        """
        t_ns = self.t_ns()
        stamp = ns_to_stamp(t_ns)
        x3 = self.model.to_3d(self.x)
        self._clock.clock = stamp
        if not self.lockstep:
            self.pub_clock.publish(self._clock)
        if self.sensors is not None:
            self._sense(stamp, x3)
        # packed as bytes (conversions.*_cdr: a fifth of building and converting messages)
        odom, tf = odometry_cdr(x3, t_ns, self.odom_frame, self.base_frame)
        self.pub_odom.publish(odom)
        self.pub_internal.publish(internal_state_cdr_from_state(x3, self.sc.vehicle, self.u4,
                                                                t_ns))
        if self.lockstep:
            self.pub_clock.publish(self._clock)
        self.tf.publish(tf)
        self.markers.on_state(t_ns, ned_to_enu(x3[X3.position]))
        k, ctd = self.gate.k, self.loop.ctd
        if self._battery_due(k):
            self._publish_battery()
        if self.pub_ctd is not None and ctd is not None and k % self.loop.ctd_every == 0 \
                and k != self._ctd_k:  # once per sample (a republished state is not one)
            self._ctd_k = k
            north, east, down = x3[X3.position]
            smp = ctd.sample(k * self.period, down, north, east)
            self._ctd_msg = ctd_to_msg(smp, stamp, self.base_frame, self._ctd_msg)
        if self.pub_ctd is not None and self._ctd_k == k:  # republished with its state
            self.pub_ctd.publish(self._ctd_msg)
        if self.pub_current is not None and self.loop.current is not None:
            v = self.loop.current.velocity(self.t_ns() * 1e-9, *x3[X3.position])
            self.pub_current.publish(water_current_to_msg(v, stamp, self.odom_frame,
                                                          self._current_msg))

    def _publish_battery(self) -> None:
        """Publish the battery's account at the current sample."""
        assert self.loop.meter is not None
        self._battery_k = self.gate.k
        self.pub_battery.publish(battery_to_msg(self.loop.meter, ns_to_stamp(self.t_ns()),
                                                self.base_frame, self._battery_msg))

    def _battery_due(self, k: int) -> bool:
        """Whether sample ``k`` carries a battery sample (module docstring)."""
        meter = self.loop.meter
        assert meter is not None
        low = meter.below_limit and not self._battery_low
        self._battery_low = meter.below_limit
        return (k % self._battery_every == 0 or low or meter.empty
                or not self.gate.active)

    # ------------------------------------------------------------------ stepping

    def step(self, u: tuple[float, float, float], u4: float) -> None:
        """Integrate one control period with (u, u4) held (or the surface phase's state
        while afloat, :meth:`ClosedLoop.advance`), then publish the new sample."""
        loop = self.loop
        loop.k = self.gate.k  # the sample's time (a current that varies with time)
        x = loop.advance(self.x, Command(u, u4, u, u))
        self.u4 = u4
        t_next = (self.gate.k + 1) * self.period
        why = self._diverged(x)
        if why:
            self.halt(f'state {why} at t = {t_next:.1f} s: integration stopped, no more '
                      'state is published', error=True)
            return
        self.loop.account(self.x, x)
        self.x = x
        self.gate.stepped(time.monotonic())
        self.publish_state()
        assert self.loop.meter is not None
        if self.loop.meter.empty:
            self.halt(f'{battery_empty_halt(t_next)}: integration stopped')
            return
        z = self.model.depth(x)
        if z < -SURFACE_BREACH:
            self.halt(f'glider at the surface (depth {z:.1f} m) at t = {t_next:.1f} s with no '
                      'mission end from guidance: integration stopped, holding here')
            return
        if t_next + self.period > self.sc.info.time_limit + 1e-9:
            self.halt(f'time limit {self.sc.info.time_limit:g} s reached: integration stopped')

    def halt(self, reason: str, error: bool = False) -> None:
        """Stop integrating for good; say why (log and ``simulator_halted``)."""
        self.gate.halt()
        log = self.get_logger()
        (log.error if error else log.warning)(reason)
        self.pub_halted.publish(String(data=reason))

    def _diverged(self, x: tuple[float, ...]) -> str:
        return diverged(x, self.model, self.max_speed, self.max_rate)

    def _do(self, actions: Iterable[Action]) -> None:
        """Perform the gate's actions in order, then log what it had to say."""
        for action in actions:
            if action.do == Do.STEP:
                self.step(*action.command)
            elif action.do == Do.STEP_LOCKED:
                cmd = locked_command(self.x, self.sc.vehicle, self.sc.info.model, self.period)
                self.step(cmd.u, cmd.u4)
            else:
                self.publish_state()
        log = self.get_logger()
        for notice in self.gate.notices:  # one call site per level (rclpy's logger wants it)
            if notice.level == 'error':
                log.error(notice.text)
            elif notice.level == 'debug':
                log.debug(notice.text)
            elif notice.level == 'warning':
                log.warning(notice.text)
            else:
                log.info(notice.text)
        self.gate.notices.clear()

    # ------------------------------------------------------------------ callbacks

    def _on_command(self, data: bytes) -> None:
        t_ns, u, u4 = command_from_cdr(data)
        k = round(t_ns / self.period_ns)
        now = time.monotonic()
        if (self.loop.surface is not None and self.lockstep and k % self.every == 0
                and self._sp_k < k and self.gate.active):
            self._held = (k, u, u4, now)  # its set-point is due first (module docstring)
            return
        self._do(self.gate.command(k, (u, u4), now))

    def _release(self) -> None:
        """Hand a held command to the gate."""
        if self._held is not None:
            k, u, u4, _ = self._held
            self._held = None
            self._do(self.gate.command(k, (u, u4), time.monotonic()))

    def _on_setpoint(self, data: bytes) -> None:
        t_ns, sp = setpoint_from_cdr(data)
        k = round(t_ns / self.period_ns)
        if k >= self._sp_k:
            self._sp_k, self.loop.setpoint = k, sp
        if self._held is not None and self._held[0] <= self._sp_k:
            self._release()

    def _on_status(self, msg: GuidanceStatus) -> None:
        self.markers.on_status(msg)
        state = mission_state_from_msg(msg.mission_state)
        end = 'complete' if state == MissionState.COMPLETE else 'ended'
        idle = not self.gate.active
        self._do(self.gate.mission(state in _ACTIVE, time.monotonic(), end))
        if not idle and not self.gate.active and self._battery_k != self.gate.k:
            self._publish_battery()  # the mission's last sample
        if idle and self.gate.active:  # surfaced at the last one's end: it dives from there
            self.loop.mission_begins(self.gate.k, self.x)

    def _on_tick(self) -> None:
        if self.stats is not None:
            self.stats.tick()
        self._do(self.gate.tick(time.monotonic()))

    def _on_watch(self) -> None:
        now = time.monotonic()
        self._watch_clock(now)
        if self._held is not None and now - self._held[3] > self.timeouts.guidance_timeout:
            self._release()  # guidance lost: the latest set-point's mode
        self._do(self.gate.watch(now))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``glider-simulator`` / ``ros2 run glider_ros simulator``."""
    return run_node(SimulatorNode, 'glider-simulator', args)


if __name__ == '__main__':
    raise SystemExit(main())
