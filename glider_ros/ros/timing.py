"""The graph's timing core: pacing, actuator lock, stall and loss watchdogs, as pure logic.

No rclpy here (nor any message type): the nodes feed these objects the events they see with
the wall time (``time.monotonic()``, s) and the sample index or stamp, and act on what comes
back.  Every timeout is a field of :class:`Timeouts`, whose ordering rules
(:meth:`Timeouts.check`) every node enforces at start; docs/CONTRACT.md has the table.

- :class:`StallWatch`: the one "a late tick means this process was not scheduled" check
  (simulator step timer and watch, guidance watch);
- :class:`StepGate`: the simulator's state (:class:`SimState`) and what to do on a command,
  a step-timer tick or a watch tick (:class:`Action`);
- :class:`SamplePairing`: the controller's pairing of a state sample with the set-point due
  for it, and "guidance lost";
- :class:`ControllerWatch`: guidance's "controller lost" (the simulator steps, no command);
- :class:`InputWatch`: inputs that stopped (or came back).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Iterable, Iterator

from glider_ros.model.params import GliderConfigError

#: s wall: Fast DDS resends a sample its reader's transport dropped only on the writer's next
#: heartbeat (every 3 s), holding the later samples back until then
DDS_HEARTBEAT = 3.0
#: steps one late step-timer tick may take to get back on the paced schedule
MAX_CATCH_UP = 10


def _timeout(default: float, unit: str, doc: str, low: float, high: float) -> float:
    return dataclasses.field(default=default,
                             metadata={'unit': unit, 'doc': doc, 'low': low, 'high': high})


@dataclasses.dataclass(frozen=True)
class Timeouts:
    """Every timeout of the graph (docs/CONTRACT.md, "Timeouts"): wall time unless said.

    Every node declares them all as parameters (same defaults) and refuses a set that
    breaks an ordering rule (:meth:`check`).
    """

    command_timeout: float = _timeout(
        1.0, 's', 'real time: no actuator command for this long locks the actuators',
        0.01, 60.0)
    lockstep_timeout: float = _timeout(
        5.0, 's', 'lockstep (and real time for the first command of a mission): the '
        'simulator waits this long for the command of a period (sim time stands still), then '
        'locks the actuators', 0.01, 60.0)
    resend_after: float = _timeout(
        0.25, 's', 'lockstep (and real time before the first command): the simulator '
        'republishes a sample not answered by then', 0.01, 60.0)
    stall_repair: float = _timeout(
        3.5, 's', 'after a stall of the simulator, no lock for this long (a command dropped '
        'meanwhile comes back on the next DDS heartbeat)', 0.0, 60.0)
    guidance_timeout: float = _timeout(
        4.0, 's', 'controller: a sample waiting this long for its set-point (lockstep), or no '
        'set-point this long while sim time goes on (real time), is guidance lost', 0.1, 60.0)
    controller_timeout: float = _timeout(
        2.0, 's', 'guidance: the simulator stepping this long without actuator_cmd is a lost '
        'controller', 0.1, 60.0)
    stale_timeout: float = _timeout(
        1.0, 's', 'controller: an input silent this long is reported stale', 0.01, 60.0)
    watch_period: float = _timeout(
        0.1, 's', 'simulator watch tick (idle republishing, lockstep resend and lock)',
        0.01, 1.0)
    command_max_age: float = _timeout(
        2.0, 'periods', 'real time: how many control periods the latest command may be older '
        'than the sample it would be applied to; an older one makes the simulator wait for '
        'a fresh one (the achieved factor drops)', 1.0, 1000.0)

    def check(self) -> None:
        """Refuse (GliderConfigError, one line) a set that breaks an ordering rule."""
        rules = [
            (self.resend_after < self.lockstep_timeout, 'resend_after < lockstep_timeout',
             'a waiting sample must be republished before the actuators lock'),
            (DDS_HEARTBEAT < self.stall_repair, f'DDS heartbeat ({DDS_HEARTBEAT:g} s) < '
             'stall_repair', 'a command dropped during a stall comes back on the heartbeat'),
            (DDS_HEARTBEAT < self.guidance_timeout, f'DDS heartbeat ({DDS_HEARTBEAT:g} s) < '
             'guidance_timeout', 'a dropped set-point comes back on the heartbeat'),
            (self.guidance_timeout < self.lockstep_timeout,
             'guidance_timeout < lockstep_timeout',
             'a lost guidance is flown to the surface before the simulator locks'),
            (self.command_timeout <= self.controller_timeout,
             'command_timeout <= controller_timeout',
             'the simulator locks before guidance reports the controller lost'),
            (self.watch_period <= self.command_timeout / 2,
             'watch_period <= command_timeout / 2',
             'a watch tick later than command_timeout / 2 means a stall, not a slow watch'),
        ]
        for ok, rule, why in rules:
            if not ok:
                values = ', '.join(f'{f.name} {getattr(self, f.name):g}'
                                   for f in dataclasses.fields(self) if f.name in rule)
                raise GliderConfigError(f'timeouts: {rule} does not hold ({values}): {why}')


class StallWatch:
    """A periodic tick that notices when its own process was not scheduled.

    A tick later than its period by more than ``threshold`` means the process was stopped
    (a loaded machine, SIGSTOP): messages that arrived meanwhile may still be queued behind
    the tick, so the time lost must not count against whoever was due to send them.
    """

    def __init__(self, period: float, threshold: float, now: float) -> None:
        self.period = period
        self.threshold = threshold
        self._last = now
        self.last_late = 0.0  # s the latest tick was late (stall or not)

    def tick(self, now: float) -> float:
        """Record a tick; return how late it was (s) if that was a stall, else 0."""
        late = now - self._last - self.period
        self._last = now
        self.last_late = late
        return late if late > self.threshold else 0.0


class SimState(enum.Enum):
    """The simulator's state."""

    IDLE = 'idle'        # no mission: the initial (or final) sample, republished
    RUNNING = 'running'  # stepping on the controller's commands
    LOCKED = 'locked'    # stepping with the actuators locked (no command)
    HALTED = 'halted'    # diverged, surfaced or out of time: no more integration


class Do(enum.Enum):
    """What the simulator does for one action."""

    STEP = 'step'                # integrate one period with the command
    STEP_LOCKED = 'step_locked'  # integrate one period with the actuators locked
    REPUBLISH = 'republish'      # publish the current sample again


@dataclasses.dataclass(frozen=True)
class Action:
    """One thing to do; ``command`` is the payload given to :meth:`StepGate.command`."""

    do: Do
    command: object = None


@dataclasses.dataclass
class Notice:
    """A line the node logs (``level`` 'info', 'warning' or 'error')."""

    level: str
    text: str


class StepGate:
    """The simulator's pacing, actuator lock and stall handling (no ROS, no clock of its own).

    Parameters
    ----------
    period
        Control period (s of sim time).
    lockstep
        Wait each period for the command stamped for it (else zero-order hold).
    rtf
        Real-time factor (sim s per wall s) of the paced schedule; 0 = uncapped (lockstep).
    timeouts
        The graph's :class:`Timeouts`.
    idle_period
        Wall s between republished samples while idle or halted.
    now
        Wall time of construction (s).

    The node calls :meth:`mission`, :meth:`command`, :meth:`tick` (step timer, every
    ``period / rtf``) and :meth:`watch` (every ``timeouts.watch_period``), performs the
    returned actions in order, calls :meth:`stepped` after every integration it published
    and :meth:`halt` when integration stops; :attr:`notices` collects what to log.
    """

    def __init__(self, period: float, lockstep: bool, rtf: float, timeouts: Timeouts,
                 idle_period: float, now: float) -> None:
        self.period = period
        self.lockstep = lockstep
        self.rtf = rtf
        self.t = timeouts
        self.idle_period = idle_period
        self.state = SimState.IDLE
        self.k = 0  # index of the current sample t_k = k * period
        self.tick_period = period / rtf if rtf > 0.0 else math.inf
        self.notices: list[Notice] = []
        self._cmd: tuple[int, object] | None = None  # (sample index, payload)
        self._cmd_wall = 0.0  # wall time the latest command arrived
        self._wait_since = now  # wall time the current sample was published
        self._run_since = now  # wall time the paced schedule starts ...
        self._k_run = 0  # ... at this sample
        self._mission_wall = now  # wall time and sample of the mission start
        self._k_mission = 0
        self._repair_until = -math.inf  # no lock before this (after a stall of this node)
        self._last_idle = -math.inf
        self._held = False  # real time: waiting for a fresh command
        self._resent = -math.inf  # real time: wall time the waiting sample was last published
        self._slow_said = False
        threshold = timeouts.command_timeout / 2
        self._tick_stall = StallWatch(self.tick_period, threshold, now)
        self._watch_stall = StallWatch(timeouts.watch_period, threshold, now)

    # ------------------------------------------------------------------ node -> gate

    @property
    def active(self) -> bool:
        """A mission is being integrated (running or locked)."""
        return self.state in (SimState.RUNNING, SimState.LOCKED)

    def achieved_factor(self, now: float) -> float:
        """Sim s per wall s since the mission started (0 before any step)."""
        wall = now - self._mission_wall
        return (self.k - self._k_mission) * self.period / wall if wall > 0.0 else 0.0

    def mission(self, active: bool, now: float, end: str = 'ended') -> list[Action]:
        """Guidance reports a mission in flight (``active``) or none (``end``: how it ended,
        for the log)."""
        if active and self.state == SimState.IDLE:
            self.state = SimState.RUNNING
            self._cmd = None
            self._wait_since = self._run_since = self._mission_wall = now
            self._k_run = self._k_mission = self.k
            self._held = False
            self._resent = now
            self._say('info', f'mission started at t = {self._t():.1f} s')
            return [Action(Do.REPUBLISH)]
        if not active and self.active:
            self.state = SimState.IDLE
            pace = ''
            if self.rtf > 0.0:
                pace = (f' (achieved x{self.achieved_factor(now):.3g} of the requested '
                        f'x{self.rtf:g})')
            self._say('info', f'mission {end} at t = {self._t():.1f} s: holding here{pace}')
        return []

    def command(self, k: int, payload: object, now: float) -> list[Action]:
        """A command stamped for sample ``k`` arrived (converted and valid)."""
        if not self.lockstep:
            self._cmd, self._cmd_wall = (k, payload), now
            return []
        if k != self.k:
            return []  # for a past period (duplicate) or before the mission (idle)
        self._cmd, self._cmd_wall = (k, payload), now
        if self.active and self._behind(now):
            return [self._step_with(payload)]
        return []

    def stepped(self, now: float) -> None:
        """The node integrated one period and published sample k + 1."""
        self.k += 1
        self._wait_since = now

    def halt(self) -> None:
        """Integration stopped for good (diverged, surfaced, time limit)."""
        self.state = SimState.HALTED

    def tick(self, now: float) -> Iterator[Action]:
        """Step timer at ``period / rtf``: real time, or paced lockstep.

        Steps follow the wall time since the schedule started (a late tick catches up, at
        most MAX_CATCH_UP steps), so the achieved factor does not drift.  Lazy: the node
        performs each action (and calls :meth:`stepped`) before it takes the next.
        """
        late = self._tick_stall.tick(now)
        if late:
            # this node was not scheduled: that time does not count against the command
            self._cmd_wall += late
            self._repair_until = now + self.t.stall_repair
            self._say('debug', f'not scheduled for {late:.2f} s: no lock for the next '
                      f'{self.t.stall_repair:g} s (a dropped command waits for its resend)')
        elif self._tick_stall.last_late > self.tick_period:
            self._say('debug', f'step timer {self._tick_stall.last_late * 1e3:.0f} ms late at '
                      f't = {self._t():.1f} s: catching up')
        return self._tick_actions(now)

    def _tick_actions(self, now: float) -> Iterator[Action]:
        for _ in range(MAX_CATCH_UP):
            if not self.active or not self._behind(now):
                return
            k0 = self.k
            action = self._tick_one(now)
            if action is None:
                return
            yield action
            if self.k == k0 or not self.active:
                return  # the node did not step (halted): nothing more this tick

    def _tick_one(self, now: float) -> Action | None:
        cmd = self._cmd
        if self.lockstep:
            if cmd is None or cmd[0] != self.k:
                return None
            return self._step_with(cmd[1])
        if cmd is None:
            return self._first_command(now)
        # `now` of the tick, not re-read: stopped mid-loop, this node must not count its
        # own stall against the command
        if now - self._cmd_wall > self.t.command_timeout and now >= self._repair_until:
            self._lock(f'no actuator command for {self.t.command_timeout:g} s')
            self._resume(now)
            return Action(Do.STEP_LOCKED)
        age = self.k - cmd[0]
        if age > self.t.command_max_age:
            self._hold(now, age)
            return None
        self._resume(now)
        return self._step_with(cmd[1])

    def _first_command(self, now: float) -> Action | None:
        """Real time, no command yet in this mission: sim time waits at the start (the
        controller may still be matching its topics), the sample republished every
        ``resend_after``; after ``lockstep_timeout`` the actuators lock and it steps."""
        if self.state == SimState.RUNNING and now - self._run_since <= self.t.lockstep_timeout:
            self._held = True
            if now - self._resent >= self.t.resend_after:
                self._resent = now
                return Action(Do.REPUBLISH)
            return None
        self._lock(f'no actuator command within {self.t.lockstep_timeout:g} s of the '
                   'mission start')
        self._resume(now)
        return Action(Do.STEP_LOCKED)

    def _resume(self, now: float) -> None:
        """After a wait for a fresh command the schedule restarts here (one step due): the
        time waited is lost to the achieved factor, not caught up."""
        if self._held:
            self._held = False
            self._run_since, self._k_run = now - self.tick_period, self.k

    def _hold(self, now: float, age: int) -> None:
        self._held = True
        if not self._slow_said:
            self._slow_said = True
            self._say('warning', f'real time x{self.rtf:g} not kept: at t = {self._t():.1f} s '
                      f'the latest command is {age} periods old (more than command_max_age '
                      f'{self.t.command_max_age:g}); waiting for the controller (achieved '
                      f'x{self.achieved_factor(now):.3g} so far)')

    def watch(self, now: float) -> list[Action]:
        """Steady watch tick: idle republishing, lockstep resend and command timeout."""
        late = self._watch_stall.tick(now)
        if late:
            self._wait_since = now
            self._repair_until = now + self.t.stall_repair
            self._say('debug', f'watchdog {late:.2f} s late: not scheduled, the wait for the '
                      'command starts again')
        if not self.active:
            if now - self._last_idle >= self.idle_period:
                self._last_idle = now
                return [Action(Do.REPUBLISH)]
            return []
        if not self.lockstep:
            return []
        waited = now - self._wait_since
        locked = self.state == SimState.LOCKED
        if not locked and self.t.resend_after < waited < self.t.lockstep_timeout:
            # a reader that matched late (or a refused answer) missed it; duplicates are
            # ignored
            self._say('debug', f'sample t = {self._t():.1f} s unanswered for {waited:.2f} s: '
                      'republished')
            return [Action(Do.REPUBLISH)]
        if now >= self._repair_until and waited > (
                self.period if locked else self.t.lockstep_timeout):
            self._lock(f'no actuator command for period t = {self._t():.1f} s within '
                       f'{self.t.lockstep_timeout:g} s')
            return [Action(Do.STEP_LOCKED)]
        return []

    # ------------------------------------------------------------------ inside

    def _t(self) -> float:
        return self.k * self.period

    def _say(self, level: str, text: str) -> None:
        self.notices.append(Notice(level, text))

    def _behind(self, now: float) -> bool:
        """Whether the paced schedule (rtf > 0) is due a step at ``now``."""
        if self.rtf == 0.0:
            return True
        elapsed = now - self._run_since
        return self.k < self._k_run + math.floor(elapsed * self.rtf / self.period + 1e-9)

    def _step_with(self, payload: object) -> Action:
        if self.state == SimState.LOCKED:
            self.state = SimState.RUNNING
            self._say('info', f'actuator commands back at t = {self._t():.1f} s: actuators '
                      'follow the controller again')
        return Action(Do.STEP, payload)

    def _lock(self, why: str) -> None:
        if self.state == SimState.RUNNING:
            self.state = SimState.LOCKED
            self._say('error', f'{why} at t = {self._t():.1f} s: actuators locked (shifter '
                      'holds the movable mass, pump stopped) until commands return')


class SamplePairing:
    """The controller's pairing: which state sample to command, and "guidance lost".

    A sample is the (odom, internal_state) pair with one stamp, and with ``nav`` (flying the
    navigator's estimate) the ``nav/odom`` of that stamp too, unless the latest lags the
    state by more than ``nav_hold`` s of sim time: then it is held.  In lockstep each sample
    t_k is answered once, after the set-point stamped t_k when guidance is due at t_k
    (k % every == 0); a republished sample is answered again (the simulator still waits).
    In real time each sample (a republished one too) is answered the moment it is
    complete, and the control timer (on sim time, :meth:`tick`) repeats the latest at the
    control rate: a simulator waiting for a fresh command stops sim time, so a command that
    waited for a tick (or for a /clock not yet matched) would never come.  Stamps are
    integer nanoseconds.
    """

    def __init__(self, period: float, every: int, lockstep: bool, timeouts: Timeouts,
                 nav: bool = False, nav_hold: float = float('inf')) -> None:
        self.period = period
        self.need_nav = nav
        #: ns of sim time a nav/odom may lag the state before the last one is held
        self.nav_hold_ns = nav_hold * 1e9
        self.period_ns = round(period * 1e9)
        self.every = every
        self.lockstep = lockstep
        self.timeout = timeouts.guidance_timeout
        self.guidance_lost = False
        self.sample_ns = -1  # stamp of the latest complete sample
        self._odom_ns = self._internal_ns = self._nav_ns = -1
        self._pending_ns = -1  # a complete sample not answered yet (lockstep)
        self._pending_wall = 0.0  # wall time it became complete
        self._sp_ns = -1
        self._sp_wall = 0.0

    def tick(self) -> int | None:
        """Real time: the control timer fired; the stamp to command (the latest complete
        sample, again if nothing newer) or None before any."""
        return self.sample_ns if self.sample_ns >= 0 else None

    def odom(self, stamp_ns: int, now: float) -> int | None:
        """An odom sample arrived; returns the stamp to command now (lockstep) or None."""
        self._odom_ns = stamp_ns
        return self._pair(now)

    def internal(self, stamp_ns: int, now: float) -> int | None:
        """An internal_state sample arrived; as :meth:`odom`."""
        self._internal_ns = stamp_ns
        return self._pair(now)

    def nav(self, stamp_ns: int, now: float) -> int | None:
        """A nav/odom sample arrived; as :meth:`odom`."""
        self._nav_ns = stamp_ns
        return self._pair(now)

    def _pair(self, now: float) -> int | None:
        if self._odom_ns < 0 or self._odom_ns != self._internal_ns:
            return None
        if self.need_nav and self._nav_ns != self._odom_ns and not self.nav_held:
            return None
        t_ns = self._odom_ns
        if t_ns != self._pending_ns:  # not a republished sample (the simulator waiting)
            self._pending_wall = now
        self._pending_ns = t_ns
        self.sample_ns = t_ns
        if self.lockstep:
            return self.answer()
        return t_ns  # real time: answered now (a republished one again: the simulator waits)

    @property
    def nav_held(self) -> bool:
        """The last nav/odom lags the state by more than ``nav_hold`` s: it is held."""
        return 0 <= self._nav_ns and self._odom_ns - self._nav_ns > self.nav_hold_ns

    def setpoint(self, stamp_ns: int, now: float) -> tuple[bool, int | None]:
        """A set-point arrived: (guidance back after being lost, stamp to command or None)."""
        self._sp_ns = stamp_ns
        self._sp_wall = now
        back, self.guidance_lost = self.guidance_lost, False
        return back, (self.answer() if self.lockstep else None)

    def answer(self) -> int | None:
        """Lockstep: the pending sample's stamp once its set-point condition holds."""
        t_ns = self._pending_ns
        if t_ns < 0:
            return None
        k = round(t_ns / self.period_ns)
        if k % self.every == 0 and self._sp_ns != t_ns and not self.guidance_lost:
            return None  # guidance is due at t_k: wait for its set-point
        self._pending_ns = -1
        return t_ns

    def watch(self, now: float, holding: bool) -> str | None:
        """Whether guidance is lost now (the reason, once) during a mission.

        ``holding``: the current set-point is HOLD (no mission: nothing is due).
        """
        if self.guidance_lost or self._sp_ns < 0 or self.sample_ns < 0:
            return None
        if holding or now - self._sp_wall < self.timeout:
            return None
        if self.lockstep:
            if self._pending_ns < 0 or now - self._pending_wall < self.timeout:
                return None  # no sample held back for its set-point (long enough)
            why = (f'the sample t = {self._pending_ns * 1e-9:.1f} s waited '
                   f'{now - self._pending_wall:.1f} s for its set-point')
        else:
            sim_gap = (self.sample_ns - self._sp_ns) * 1e-9
            if sim_gap <= 2 * self.every * self.period:
                return None  # the graph paused (sim time stopped): nobody is due a set-point
            why = f'no set-point for {now - self._sp_wall:.1f} s ({sim_gap:.1f} s of sim time)'
        self.guidance_lost = True
        return why


class ControllerWatch:
    """Guidance's watch of the controller: the simulator steps, no actuator_cmd.

    Only wall time in which a new state sample arrived counts: when the whole graph pauses
    (sim time stops, nobody is due a command) or this node was not scheduled (a
    :class:`StallWatch` stall: messages may still be queued behind the tick) the evidence is
    neither way.
    """

    def __init__(self, timeouts: Timeouts, period: float, now: float) -> None:
        self.timeout = timeouts.controller_timeout
        self.period = period
        self.lost = False
        self.silent = 0.0  # wall s the simulator stepped without any actuator_cmd
        self._stall = StallWatch(period, self.timeout / 2, now)
        self._last = now
        self._cmd_seen = self._state_seen = False

    def command(self) -> None:
        """An actuator_cmd arrived."""
        self._cmd_seen = True

    def new_sample(self) -> None:
        """A new state sample arrived (the simulator stepped)."""
        self._state_seen = True

    def reset(self) -> None:
        """A new mission: no silence counted yet."""
        self.silent = 0.0

    def watch(self, now: float, active: bool) -> bool | None:
        """Watch tick: True when the controller became lost, False when back, else None."""
        gap, self._last = now - self._last, now
        stalled = self._stall.tick(now) > 0.0
        if self._cmd_seen or not active:
            self.silent = 0.0
        elif self._state_seen and not stalled:
            self.silent += gap
        self._cmd_seen = self._state_seen = False
        lost = self.silent >= self.timeout
        change = None if lost == self.lost else lost
        self.lost = lost
        return change


class InputWatch:
    """Inputs silent for longer than ``timeout`` wall s, reported once (and once fresh)."""

    def __init__(self, names: Iterable[str], timeout: float) -> None:
        self.timeout = timeout
        self._wall = dict.fromkeys(names, -math.inf)
        self._stale: set[str] = set()

    def seen(self, name: str, now: float) -> None:
        """``name`` delivered a message."""
        self._wall[name] = now

    def watch(self, now: float) -> list[tuple[str, bool, float]]:
        """Changes since the last call: (name, stale, age s)."""
        out = []
        for name, wall in self._wall.items():
            if wall == -math.inf:
                continue
            age = now - wall
            stale = age > self.timeout
            if stale != (name in self._stale):
                (self._stale.add if stale else self._stale.discard)(name)
                out.append((name, stale, age))
        return out
