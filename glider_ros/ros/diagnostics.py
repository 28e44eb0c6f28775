"""Node health on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), once per wall second.

Every glider node (:class:`glider_ros.ros.node_params.GliderNode`) has a
:class:`NodeDiagnostics` that reports, as statuses named ``<node>: <task>`` (the
diagnostic_updater convention, so ``rqt_robot_monitor`` and Foxglove's diagnostics panels
group them by node):

- ``timer``: the fixed-rate timer's achieved rate and jitter (wall intervals between its
  callbacks since start: mean, std, min, max); WARN when a tick came more than
  ``LATE_FACTOR`` periods late (the timer caught up);
- ``inputs``: per subscribed topic the wall age of its latest message, the count and the
  refused count; WARN when a graph input went quiet for ``STALE_AFTER`` s after it had
  flowed, or when messages were refused since the last report;
- the recorder (no timer, no executor: its own loop) reports ``bag`` (:func:`bag_status`),
  stamped with the wall clock;
- node checks added with :meth:`NodeDiagnostics.add` (the simulator's actuator lock,
  guidance's mission state, the controller's set-point source), built with the functions
  :func:`actuator_status`, :func:`guidance_status` and :func:`setpoint_status`.

The last report is also published when the node closes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from glider_ros.model.guidance import Setpoint
from glider_ros.ros import qos

TOPIC = '/diagnostics'
PERIOD = 1.0  # s wall between two reports
STALE_AFTER = 2.0  # s wall: a graph input this long quiet (after it flowed) is stale
LATE_FACTOR = 3.0  # a timer interval above this many mean intervals is a late tick

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


@dataclass
class Check:
    """What one status says: level (OK/WARN/ERROR), a one-line message, key-value pairs."""

    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)


@dataclass
class _Input:
    graph: bool  # one of the graph's own streams (stale when it stops), not a user topic
    count: int = 0
    last: float = -math.inf  # monotonic s of the latest message


class InputLog:
    """Arrival times and counts of a node's subscriptions (fed by GliderNode.subscribe)."""

    def __init__(self) -> None:
        self.inputs: dict[str, _Input] = {}

    def track(self, topic: str, graph: bool) -> Callable[[], None]:
        """Register ``topic``; return the function to call on each of its messages."""
        entry = self.inputs.setdefault(topic, _Input(graph))

        def seen() -> None:
            entry.count += 1
            entry.last = time.monotonic()
        return seen


def statuses(node: str, hardware: str, checks: dict[str, Check]) -> list[DiagnosticStatus]:
    """The statuses ``<node>: <task>`` of one report, from the checks by task."""
    return [DiagnosticStatus(level=c.level, name=f'{node}: {task}', message=c.message,
                             hardware_id=hardware,
                             values=[KeyValue(key=k, value=v) for k, v in c.values.items()])
            for task, c in checks.items()]


def _fmt(value: float) -> str:
    return f'{value:.6g}'


def timer_check(stats: object | None) -> Check:
    """The ``timer`` status from a :class:`~glider_ros.ros.node_params.TimerStats` (or None)."""
    if stats is None:
        return Check(OK, 'no fixed-rate timer (lockstep: paced by the samples)')
    n, mean, std, low, high = stats.summary()
    if n == 0:
        return Check(OK, 'timer not fired yet', {'intervals': '0'})
    values = {'intervals': str(n), 'rate_hz': _fmt(1.0 / mean), 'mean_s': _fmt(mean),
              'jitter_std_s': _fmt(std), 'min_s': _fmt(low), 'max_s': _fmt(high)}
    text = f'{1.0 / mean:.4g} Hz, jitter {std * 1e3:.3g} ms (std)'
    if high > LATE_FACTOR * mean:
        return Check(WARN, f'{text}; a tick came {high * 1e3:.0f} ms after the previous one '
                     '(caught up)', values)
    return Check(OK, text, values)


def input_check(log: InputLog, refused: Callable[[str], int], new_refusals: int,
                now: float) -> Check:
    """The ``inputs`` status: ages, counts and refusals per topic (module docstring)."""
    values: dict[str, str] = {}
    stale = []
    for topic, entry in sorted(log.inputs.items()):
        age = now - entry.last
        values[f'{topic} age_s'] = _fmt(age) if entry.count else 'never'
        values[f'{topic} messages'] = str(entry.count)
        values[f'{topic} refused'] = str(refused(topic))
        if entry.graph and entry.count and age > STALE_AFTER:
            stale.append(f'{topic} {age:.1f} s')
    if stale:
        return Check(WARN, 'stale inputs: ' + ', '.join(stale), values)
    if new_refusals:
        return Check(WARN, f'{new_refusals} messages refused in the last report period', values)
    return Check(OK, 'inputs flowing' if log.inputs else 'no inputs', values)


def actuator_status(locked: bool, halted: bool, running: bool) -> Check:
    """The simulator's ``actuators`` status."""
    values = {'locked': str(locked).lower(), 'halted': str(halted).lower(),
              'running': str(running).lower()}
    if halted:
        return Check(WARN, 'integration stopped', values)
    if locked:
        return Check(WARN, 'actuators locked (no actuator command): shifter holds the '
                     'movable mass, pump stopped', values)
    return Check(OK, 'stepping, actuators follow the controller' if running
                 else 'waiting for a mission', values)


def guidance_status(state: str, mode: str, distance_m: float, controller_lost: bool) -> Check:
    """Guidance's ``mission`` status: mission state, glide mode, distance to the target."""
    values = {'mission_state': state, 'mode': mode, 'distance_to_target_m': _fmt(distance_m),
              'controller_lost': str(controller_lost).lower()}
    if controller_lost:
        return Check(ERROR, f'{state}, {mode}: controller lost', values)
    return Check(OK, f'{state}, {mode}', values)


def bag_status(bag: str, counts: dict[str, int], lost: dict[str, int], size: int) -> Check:
    """The recorder's ``bag`` status: messages written per topic, lost ones, bytes."""
    values = {'bag': bag, 'topics': str(len(counts)), 'messages': str(sum(counts.values())),
              'messages_lost': str(sum(lost.values())), 'bytes': str(size)}
    values.update({f'{t} messages': str(n) for t, n in sorted(counts.items())})
    values.update({f'{t} lost': str(n) for t, n in sorted(lost.items())})
    text = f'{sum(counts.values())} messages on {len(counts)} topics, {size / 1e6:.3g} MB'
    if lost:
        return Check(WARN, f'{text}; {sum(lost.values())} lost (the writer no longer had '
                     'them)', values)
    return Check(OK, text, values)


def setpoint_text(sp: Setpoint) -> str:
    """One line of a set-point for the debug log (degrees, m, kg)."""
    r1, r2, r3 = sp.r_p_d
    text = (f'{sp.mode.name.lower()}, xi_d {math.degrees(sp.xi_d):.2f} deg, r_Pd ({r1:.4f}, '
            f'{r2:.4f}, {r3:.4f}) m, m_bd {sp.m_b_d:.4f} kg')
    if sp.hold_heading:
        text += f', psi_d {math.degrees(sp.psi_d):.1f} deg'
    return text


def setpoint_status(mode: str, guidance_lost: bool) -> Check:
    """The controller's ``setpoint`` status: the glide mode it flies, guidance lost."""
    values = {'mode': mode, 'guidance_lost': str(guidance_lost).lower()}
    if guidance_lost:
        return Check(ERROR, f'guidance lost: flying the up glide to the surface ({mode})',
                     values)
    return Check(OK, f'following guidance ({mode})', values)


class NodeDiagnostics:
    """A node's ``/diagnostics`` publisher, on a steady 1 Hz timer (module docstring)."""

    def __init__(self, node: Node, refused: Callable[[str], int],
                 stats: Callable[[], object | None]) -> None:
        self._clock = node.get_clock()  # held: a node may shadow its _clock attribute later
        self._refused = refused
        self._stats = stats
        self._checks: dict[str, Callable[[], Check]] = {}
        self._refused_before = 0
        self.inputs = InputLog()
        self._pub = node.create_publisher(DiagnosticArray, TOPIC, qos.DIAGNOSTICS)
        self._name = node.get_name()
        self._hardware = node.get_namespace().strip('/') or 'glider'
        node.create_timer(PERIOD, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def add(self, task: str, check: Callable[[], Check]) -> None:
        """Report ``check()`` as the status ``<node>: <task>``."""
        self._checks[task] = check

    def statuses(self) -> list[DiagnosticStatus]:
        """The statuses of one report."""
        refused = sum(self._refused(t) for t in self.inputs.inputs)
        checks = {'timer': timer_check(self._stats()),
                  'inputs': input_check(self.inputs, self._refused,
                                        refused - self._refused_before, time.monotonic())}
        self._refused_before = refused
        checks.update({task: fn() for task, fn in self._checks.items()})
        return statuses(self._name, self._hardware, checks)

    def publish(self) -> None:
        """Publish one DiagnosticArray stamped with the node's clock (sim time in a real-time
        graph; wall time in the simulator and in a lockstep graph's nodes, off /clock)."""
        msg = DiagnosticArray(status=self.statuses())
        msg.header.stamp = self._clock.now().to_msg()
        self._pub.publish(msg)
