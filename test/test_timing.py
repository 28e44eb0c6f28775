"""The timing core (glider_ros/ros/timing.py) on a fake clock: every corner case the graph
tests found (dropped sample resent on the DDS heartbeat, own stall, controller death, guidance
death, command after lock) and the real-time command age, in milliseconds."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import pytest

from glider_ros.model.params import GliderConfigError
from glider_ros.ros.timing import (
    DDS_HEARTBEAT,
    Action,
    ControllerWatch,
    Do,
    InputWatch,
    SamplePairing,
    SimState,
    StallWatch,
    StepGate,
    Timeouts,
)

T = Timeouts()
PERIOD = 0.1
NS = 100_000_000  # one period in ns


class Sim:
    """A simulator node without ROS: performs the gate's actions and records them."""

    def __init__(self, lockstep: bool, rtf: float) -> None:
        self.gate = StepGate(PERIOD, lockstep, rtf, T, 0.5, 0.0)
        self.done: list[tuple[float, Do, object]] = []
        self.ages: list[int] = []  # periods between each STEP's sample and its command
        self.log: list[str] = []
        self.debug: list[str] = []  # --log-level debug lines

    def do(self, actions: Iterable[Action], now: float) -> list[Do]:
        out = []
        for a in actions:
            self.done.append((now, a.do, a.command))
            if a.do == Do.STEP and isinstance(a.command, tuple):
                self.ages.append(self.gate.k - a.command[1])
            out.append(a.do)
            if a.do in (Do.STEP, Do.STEP_LOCKED):
                self.gate.stepped(now)
        self.log += [n.text for n in self.gate.notices if n.level != 'debug']
        self.debug += [n.text for n in self.gate.notices if n.level == 'debug']
        self.gate.notices.clear()
        return out

    def start(self, now: float = 0.0) -> None:
        assert self.do(self.gate.mission(True, now), now) == [Do.REPUBLISH]

    def watch_until(self, t0: float, t1: float, dt: float = T.watch_period) -> list[Do]:
        out, now = [], t0
        while now < t1 - 1e-9:
            now += dt
            out += self.do(self.gate.watch(now), now)
        return out

    def steps(self, kind: Do) -> int:
        return sum(1 for _, d, _ in self.done if d == kind)


# ---------------------------------------------------------------- lockstep


def test_lockstep_steps_on_the_command_of_the_period_only() -> None:
    sim = Sim(lockstep=True, rtf=0.0)
    assert sim.do(sim.gate.command(0, 'before', 0.0), 0.0) == []  # idle: held for later
    sim.start(0.01)
    assert sim.do(sim.gate.command(0, 'c0', 0.02), 0.02) == [Do.STEP]
    assert sim.gate.k == 1
    assert sim.do(sim.gate.command(0, 'dup', 0.03), 0.03) == []  # a duplicate of a past one
    assert sim.do(sim.gate.command(2, 'future', 0.03), 0.03) == []
    assert sim.do(sim.gate.command(1, 'c1', 0.04), 0.04) == [Do.STEP]
    assert [c for _, d, c in sim.done if d == Do.STEP] == ['c0', 'c1']
    assert sim.gate.state == SimState.RUNNING and sim.log == ['mission started at t = 0.0 s']


def test_dropped_command_resent_on_the_heartbeat_is_no_lock() -> None:
    """A command dropped by the transport comes back on the writer's heartbeat (3 s): the
    sample is republished meanwhile, and lockstep_timeout (5 s) has not run out."""
    sim = Sim(lockstep=True, rtf=0.0)
    sim.start()
    done = sim.watch_until(0.0, DDS_HEARTBEAT)
    assert set(done) == {Do.REPUBLISH} and len(done) >= 25  # from resend_after on
    assert sim.do(sim.gate.command(0, 'late', DDS_HEARTBEAT), DDS_HEARTBEAT) == [Do.STEP]
    assert not any('locked' in line for line in sim.log)


def test_lockstep_controller_death_locks_once_then_steps_at_wall_speed() -> None:
    sim = Sim(lockstep=True, rtf=0.0)
    sim.start()
    done = sim.watch_until(0.0, T.lockstep_timeout + 1.05)
    assert done.count(Do.STEP_LOCKED) >= 4  # at wall speed (one per period waited)
    first = next(t for t, d, _ in sim.done if d == Do.STEP_LOCKED)
    assert T.lockstep_timeout < first < T.lockstep_timeout + 2 * T.watch_period
    locked = [line for line in sim.log if 'actuators locked' in line]
    assert len(locked) == 1 and 'within 5 s' in locked[0]
    assert sim.gate.state == SimState.LOCKED


def test_command_after_lock_unlocks_and_steps() -> None:
    sim = Sim(lockstep=True, rtf=0.0)
    sim.start()
    sim.watch_until(0.0, 5.5)
    k = sim.gate.k
    assert sim.do(sim.gate.command(k, 'back', 5.55), 5.55) == [Do.STEP]
    assert sim.gate.state == SimState.RUNNING
    assert sim.log[-1].startswith(f'actuator commands back at t = {k * PERIOD:.1f} s')
    assert sim.do(sim.gate.command(k - 1, 'old', 5.56), 5.56) == []  # past period


def test_own_stall_in_lockstep_is_not_a_lost_controller() -> None:
    """The simulator itself stopped 6 s (SIGSTOP): its next watch tick is late, so the wait
    starts again and no lock comes within stall_repair (the command, dropped meanwhile, is
    resent on the heartbeat)."""
    sim = Sim(lockstep=True, rtf=0.0)
    sim.start()
    sim.watch_until(0.0, 0.2)
    assert sim.do(sim.gate.watch(6.2), 6.2) == []  # the late tick
    done = sim.watch_until(6.2, 6.2 + DDS_HEARTBEAT)
    assert Do.STEP_LOCKED not in done
    assert sim.do(sim.gate.command(0, 'resent', 9.2), 9.2) == [Do.STEP]
    assert not any('locked' in line for line in sim.log)
    assert any(line.startswith('watchdog 5.90 s late: not scheduled') for line in sim.debug)


def test_paced_lockstep_keeps_the_schedule() -> None:
    """Paced at 2x: a command that arrives early waits for its tick; the schedule is on wall
    time since the start, a late tick catches up."""
    sim = Sim(lockstep=True, rtf=2.0)
    sim.start(0.0)
    assert sim.do(sim.gate.command(0, 'c0', 0.01), 0.01) == []  # not due before 0.05 s
    assert sim.do(sim.gate.tick(0.05), 0.05) == [Do.STEP]
    sim.do(sim.gate.command(1, 'c1', 0.06), 0.06)
    assert sim.do(sim.gate.tick(0.1), 0.1) == [Do.STEP]
    assert sim.gate.k == 2


# ---------------------------------------------------------------- real time


def _realtime_with_controller(sim: Sim, t_end: float, lag_periods: int = 0,
                              silent: tuple[float, float] = (0.0, 0.0)) -> None:
    """Ticks every period / rtf; the controller answers each new sample ``lag_periods``
    ticks later, except while ``silent`` (wall s interval)."""
    dt = sim.gate.tick_period
    now = 0.0
    pending: list[tuple[float, int]] = []
    last_k = -1
    while now < t_end:
        now = round(now + dt, 9)
        if sim.gate.k != last_k:
            last_k = sim.gate.k
            pending.append((now + lag_periods * dt, sim.gate.k))
        for due, k in list(pending):
            if due <= now:
                pending.remove((due, k))
                if not silent[0] <= now < silent[1]:
                    sim.gate.command(k, ('u', k), now)
        sim.do(sim.gate.tick(now), now)


def test_real_time_steps_on_the_latest_command() -> None:
    sim = Sim(lockstep=False, rtf=10.0)
    sim.start()
    _realtime_with_controller(sim, 1.0)
    assert sim.gate.k >= 98 and sim.steps(Do.STEP) >= 97
    assert sim.gate.achieved_factor(1.0) == pytest.approx(10.0, rel=0.03)
    assert not any('not kept' in line or 'locked' in line for line in sim.log)


def test_real_time_never_integrates_on_an_old_command() -> None:
    """The controller answers 4 periods late (a loaded machine): the simulator waits instead
    of holding the old command, says once that x10 is not kept, and the achieved factor
    drops; no step ever uses a command more than command_max_age periods old."""
    sim = Sim(lockstep=False, rtf=10.0)
    sim.start()
    _realtime_with_controller(sim, 2.0, lag_periods=4)
    assert len(sim.ages) > 50 and max(sim.ages) <= T.command_max_age
    assert sum('not kept' in line for line in sim.log) == 1
    assert 'real time x10 not kept' in next(line for line in sim.log if 'not kept' in line)
    assert sim.gate.achieved_factor(2.0) < 0.8 * 10.0
    assert not any('locked' in line for line in sim.log)
    assert sim.do(sim.gate.mission(False, 2.0, 'complete'), 2.0) == []
    assert sim.log[-1].startswith('mission complete at t = ')
    assert 'achieved x' in sim.log[-1] and 'of the requested x10' in sim.log[-1]


def test_real_time_controller_death_locks_once_without_a_burst() -> None:
    """Commands stop at 1 s wall: the simulator waits (old command), locks after
    command_timeout and steps locked on the paced schedule from then (no catch-up burst)."""
    sim = Sim(lockstep=False, rtf=10.0)
    sim.start()
    _realtime_with_controller(sim, 4.0, silent=(1.0, 99.0))
    locked = [line for line in sim.log if 'actuators locked' in line]
    assert len(locked) == 1 and 'no actuator command for 1 s' in locked[0]
    lock_steps = [t for t, d, _ in sim.done if d == Do.STEP_LOCKED]
    assert lock_steps[0] == pytest.approx(2.0, abs=0.02)  # 1 s after the last command
    per_tick: dict[float, int] = {}
    for t in lock_steps:
        per_tick[t] = per_tick.get(t, 0) + 1
    assert max(per_tick.values()) <= 1  # paced, not caught up
    assert len(lock_steps) == pytest.approx(200, abs=3)  # 2 s at x10


def test_real_time_waits_for_the_first_command_of_a_mission() -> None:
    """Real time: sim time waits at the mission start until the controller answers (it may
    still be matching its topics on a loaded machine), the sample republished every
    resend_after; the first command starts the paced schedule, with no lock."""
    sim = Sim(lockstep=False, rtf=10.0)
    sim.start()
    done = [d for i in range(1, 100) for d in sim.do(sim.gate.tick(i * 0.01), i * 0.01)]
    assert Do.STEP not in done and Do.STEP_LOCKED not in done and sim.gate.k == 0
    assert done.count(Do.REPUBLISH) == 3  # at 0.25, 0.5, 0.75 s
    sim.gate.command(0, ('u', 0), 0.995)
    assert sim.do(sim.gate.tick(1.0), 1.0) == [Do.STEP]
    assert sim.log == ['mission started at t = 0.0 s']


def test_real_time_no_controller_at_the_start_locks_after_lockstep_timeout() -> None:
    sim = Sim(lockstep=False, rtf=10.0)
    sim.start()
    t = T.lockstep_timeout
    assert Do.STEP_LOCKED not in sim.do(sim.gate.tick(t - 0.01), t - 0.01)
    assert sim.do(sim.gate.tick(t + 0.01), t + 0.01) == [Do.STEP_LOCKED]
    assert sim.log[-1].startswith(f'no actuator command within {t:g} s of the mission start')
    assert sim.do(sim.gate.tick(t + 0.02), t + 0.02) == [Do.STEP_LOCKED]  # paced from there


def test_real_time_own_stall_does_not_lock() -> None:
    """The simulator stopped 1.5 s (more than command_timeout): that time does not count
    against the command, and no lock for stall_repair after it."""
    sim = Sim(lockstep=False, rtf=10.0)
    sim.start()
    _realtime_with_controller(sim, 0.5)
    k = sim.gate.k
    sim.gate.command(k, ('u', k), 0.5)
    done = sim.do(sim.gate.tick(2.0), 2.0)  # 1.5 s late
    assert Do.STEP_LOCKED not in done
    assert not any('locked' in line for line in sim.log)


def test_halt_stops_integration_and_republishes() -> None:
    sim = Sim(lockstep=True, rtf=0.0)
    sim.start()
    sim.gate.halt()
    assert sim.do(sim.gate.command(0, 'c', 0.1), 0.1) == []
    assert sim.do(sim.gate.watch(1.0), 1.0) == [Do.REPUBLISH]
    assert sim.do(sim.gate.mission(True, 1.1), 1.1) == []  # no new mission once halted


# ---------------------------------------------------------------- controller pairing


def test_pairing_waits_for_the_due_setpoint() -> None:
    p = SamplePairing(PERIOD, 10, True, T)
    assert p.odom(10 * NS, 0.0) is None and p.internal(10 * NS, 0.0) is None  # k = 10 due
    assert p.setpoint(10 * NS, 0.01) == (False, 10 * NS)
    assert p.odom(11 * NS, 0.02) is None and p.internal(11 * NS, 0.02) == 11 * NS  # not due
    assert p.internal(11 * NS, 0.03) == 11 * NS  # a republished sample: answered again


def test_dropped_setpoint_resent_on_the_heartbeat_is_not_guidance_lost() -> None:
    p = SamplePairing(PERIOD, 10, True, T)
    p.setpoint(0, 0.0)
    p.odom(0, 0.0)
    assert p.internal(0, 0.0) == 0
    p.odom(10 * NS, 0.1)
    assert p.internal(10 * NS, 0.1) is None
    assert p.watch(0.1 + DDS_HEARTBEAT, False) is None
    assert p.setpoint(10 * NS, 0.1 + DDS_HEARTBEAT) == (False, 10 * NS)


def test_guidance_death_in_lockstep() -> None:
    """The due set-point never comes: after guidance_timeout the controller says why once
    and answers the waiting sample (with the abort glide); a set-point later is 'back'."""
    p = SamplePairing(PERIOD, 10, True, T)
    p.setpoint(0, 0.0)
    p.odom(0, 0.0)
    p.internal(0, 0.0)
    p.odom(10 * NS, 0.1)
    p.internal(10 * NS, 0.1)
    assert p.watch(0.1 + T.guidance_timeout - 0.01, False) is None
    why = p.watch(0.1 + T.guidance_timeout + 0.01, False)
    assert why is not None and 'the sample t = 1.0 s waited 4.0 s for its set-point' in why
    assert p.watch(10.0, False) is None  # once
    assert p.answer() == 10 * NS
    p.odom(20 * NS, 10.1)
    assert p.internal(20 * NS, 10.1) == 20 * NS  # no more waiting for guidance
    assert p.setpoint(30 * NS, 11.0) == (True, None)


def test_guidance_lost_not_during_hold_nor_a_paused_graph() -> None:
    p = SamplePairing(PERIOD, 10, False, T)
    p.setpoint(0, 0.0)
    p.odom(5 * NS, 0.0)
    p.internal(5 * NS, 0.0)
    assert p.watch(100.0, True) is None  # HOLD: no mission
    assert p.watch(100.0, False) is None  # sim time stood still: nobody is due
    p.odom(25 * NS, 100.0)
    p.internal(25 * NS, 100.0)
    why = p.watch(100.0, False)
    assert why is not None and '(2.5 s of sim time)' in why


def test_real_time_each_sample_is_answered_at_once() -> None:
    """Real time: every complete sample is answered when it completes (no tick needed: the
    /clock may come later, or not yet be matched at start-up), a republished one again
    (the simulator waits for it at a mission start); the control timer repeats the
    latest."""
    p = SamplePairing(PERIOD, 10, False, T)
    assert p.tick() is None  # nothing to command yet
    p.setpoint(0, 0.0)
    assert p.odom(100 * NS, 0.0) is None  # its internal_state not in yet
    assert p.internal(100 * NS, 0.0) == 100 * NS
    assert p.odom(100 * NS, 0.5) == 100 * NS  # republished: answered again
    assert p.tick() == 100 * NS  # the timer repeats it
    for k in (101, 102, 103):
        p.odom(k * NS, 1.0)
        assert p.internal(k * NS, 1.0) == k * NS
    assert p.tick() == 103 * NS


def test_real_time_catch_up_after_a_stall_is_answered_not_locked() -> None:
    """The simulator stopped 3 s (SIGSTOP) at x5: its late tick catches up on the old command
    until that is command_max_age old, then waits for a fresh one and sim time stops.  The
    controller (a timer on sim time, which fires once for the jump, before the odom) must
    answer those samples, or no tick ever comes again and the simulator locks when
    stall_repair ends (the CI flake of test_stalled_simulator_is_not_a_lost_controller)."""
    sim = Sim(lockstep=False, rtf=5.0)
    p = SamplePairing(PERIOD, 10, False, T)
    p.setpoint(0, 0.0)
    sim.start()
    dt = sim.gate.tick_period
    now, published = 0.0, -1  # sample 0: published at the mission start
    while now < 12.0:
        now = round(now + dt, 9)
        if 4.0 <= now < 7.0:
            continue  # stopped: no tick, no message handled
        sim.do(sim.gate.tick(now), now)
        new = range(published + 1, sim.gate.k + 1)
        answers = []
        if len(new) > 1:  # a jump: the /clock messages first, the timer fires once
            answers.append(p.tick())
        for k in new:
            p.odom(k * NS, now)
            answers.append(p.internal(k * NS, now))
        if len(new) == 1:  # one step: the sample, then its tick
            answers.append(p.tick())
        published = sim.gate.k
        for t_ns in answers:
            if t_ns is not None:
                sim.gate.command(t_ns // NS, ('u', t_ns // NS), now)
    assert not any('locked' in line for line in sim.log), sim.log
    assert sim.gate.k * PERIOD > 40.0  # x5 before and after the stall
    assert max(sim.ages) <= T.command_max_age


# ---------------------------------------------------------------- guidance's watch


def test_controller_watch_lost_back_and_own_stall() -> None:
    w = ControllerWatch(T, 0.25, 0.0)
    now = 0.0
    for _ in range(7):  # 1.75 s of steps without a command
        now += 0.25
        w.new_sample()
        assert w.watch(now, True) is None
    now += 0.25
    w.new_sample()
    assert w.watch(now, True) is True  # 2.0 s
    w.command()
    assert w.watch(now + 0.25, True) is False
    w2 = ControllerWatch(T, 0.25, 0.0)
    w2.new_sample()
    assert w2.watch(3.0, True) is None and w2.silent == 0.0  # own stall: not counted
    w3 = ControllerWatch(T, 0.25, 0.0)
    for i in range(1, 20):
        assert w3.watch(0.25 * i, True) is None  # no new sample: the graph paused


# ---------------------------------------------------------------- helpers and timeouts


def test_stall_watch() -> None:
    s = StallWatch(0.1, 0.5, 0.0)
    assert s.tick(0.1) == 0.0 and s.tick(0.65) == 0.0
    assert s.tick(1.5) == pytest.approx(0.75)


def test_input_watch_reports_changes_once() -> None:
    w = InputWatch(('odom', 'internal_state'), 1.0)
    assert w.watch(5.0) == []  # nothing ever seen: not stale
    w.seen('odom', 5.0)
    assert w.watch(5.5) == []
    assert w.watch(6.2) == [('odom', True, pytest.approx(1.2))]
    assert w.watch(7.0) == []
    w.seen('odom', 7.1)
    assert w.watch(7.2) == [('odom', False, pytest.approx(0.1))]


def test_default_timeouts_hold_every_ordering() -> None:
    T.check()


@pytest.mark.parametrize('change, rule', [
    ({'guidance_timeout': 6.0}, 'guidance_timeout < lockstep_timeout'),
    ({'guidance_timeout': 2.5}, 'DDS heartbeat (3 s) < guidance_timeout'),
    ({'stall_repair': 2.0}, 'DDS heartbeat (3 s) < stall_repair'),
    ({'resend_after': 5.0}, 'resend_after < lockstep_timeout'),
    ({'command_timeout': 3.0}, 'command_timeout <= controller_timeout'),
    ({'watch_period': 0.6}, 'watch_period <= command_timeout / 2'),
])
def test_bad_ordering_refused_in_one_line(change: dict[str, float], rule: str) -> None:
    with pytest.raises(GliderConfigError) as err:
        dataclasses.replace(T, **change).check()
    text = str(err.value)
    assert '\n' not in text and text.startswith(f'timeouts: {rule} does not hold (')
