"""``glider-mission``: fly a scenario through the ROS 2 node graph and summarise it.

Starts the simulator, controller and guidance nodes (and the navigator with onboard
navigation) as separate processes (the executables
``ros2 run glider_ros <name>`` starts) with the scenario's parameter files, and the bag
recorder unless ``--no-record`` (:class:`glider_ros.ros.graph.Graph`); waits until they are up;
sends the scenario's target to the ``set_target`` service; shows progress on one refreshing
line (not on a terminal: a line every ``--every`` s of wall time); stops everything when the
mission completes, the time limit passes, the simulator
halts, a node dies, a foreign node publishes on the graph's topics, or on Ctrl-C; prints the
metrics under the names of ``glider-headless``.

With ``--mission FILE`` (a mission YAML or a Slocum ``goto_l*.ma``, docs/MISSIONS.md) the
mission goes to the guidance's ``follow_waypoints`` action instead of the target: the live line
shows the leg, its waypoint and its ETA from the action's feedback, the summary the
per-waypoint figures.

By default the graph runs in lockstep as fast as it can (deterministic: the same numbers as
``glider-headless``).  ``--rtf 1`` paces the lockstep run at wall speed (watch it live);
``--real-time`` runs the nodes on their timers at ``--rtf`` (default 1). The DDS transport of
the run is restricted to the loopback interface (``glider_ros.isolation.loopback_env``)
unless ``--any-interface``.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import importlib.util
import itertools
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, NoReturn

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.validate_namespace import validate_namespace

from glider_ros.atomic import atomic_open
from glider_ros.bag import reader
from glider_ros.bag.analysis import losses_text, recorder_losses, stop_custom_data
from glider_ros.bag.metadata import BagSummary, write_metadata_file
from glider_ros.bag.mission_info import scenario_custom_data
from glider_ros.cli.output import (
    LiveLine,
    OneLineParser,
    finite,
    fmt,
    jsonable,
    non_negative,
    stdout_to_stderr,
    waypoint_table,
)
from glider_ros.isolation import default_profile_env, loopback_env
from glider_ros.model.energy import energy_metrics
from glider_ros.model.metrics import mission_metrics
from glider_ros.model.mission import MissionPlan, apply_mission, load_mission, plan_warnings
from glider_ros.model.navigation import navigation_metrics
from glider_ros.model.outcome import OutcomeReason, exit_status
from glider_ros.model.params import GliderConfigError
from glider_ros.model.scenario import Scenario, list_scenarios, load_scenario
from glider_ros.model.simulate import halt_stop, water_metrics
from glider_ros.model.waypoint_metrics import leg_ends, leg_rows, legs_to_text, waypoint_metrics
from glider_ros.ros.graph import (
    Graph,
    NodeExitedError,
    composed_command,
    executable,
    node_command,
)
from glider_ros.ros.mission_watch import MissionWatch
from glider_ros.ros.shutdown import destroy_nodes, exit_process
from glider_ros.ros.waypoints_action import goal_from_plan, outcome_text

#: what rclpy raises when a call meets an invalid context (rclpy does not export it)
RCLError = rclpy_implementation.RCLError

DEFAULT_SCENARIO = 'aligned_3d'
NODES = ('simulator', 'controller', 'guidance')
UP_TIMEOUT = 60.0  # s wall: the nodes must be up by then (slow, loaded machines)
#: s wall without a new sample in a mission before the runner stops (a hung simulator)
NO_PROGRESS_S = 60.0
MAX_RTF = 1000.0  # the simulator's real_time_factor range
PROGRESS_EVERY_S = 30.0  # s wall between progress lines when stderr is not a terminal
_SAFE_NAME = re.compile(r'[^A-Za-z0-9_.+-]+')


def nodes(sc: Scenario) -> tuple[str, ...]:
    """The node processes of the graph flying ``sc``: the navigator too with onboard
    navigation (``navigation:`` source estimate or a surfacing policy)."""
    return NODES + (('navigator',) if sc.navigation.onboard else ())


def recorder_available() -> bool:
    """Whether the bag recorder (glider_ros.nodes.recorder) is installed."""
    return importlib.util.find_spec('glider_ros.nodes.recorder') is not None


def recorder_custom_data(sc: Scenario, plan: MissionPlan | None = None) -> list[str]:
    """``key=value`` strings the bag carries for glider-analyze (metadata.yaml custom_data):
    the scenario's (:func:`~glider_ros.bag.mission_info.scenario_custom_data`, which the
    guidance also publishes on ``mission_info``), with a waypoint mission its name
    (``mission``) and legs (one pass, ``waypoints``)."""
    legs = []
    if plan is not None:  # the figures' titles name the mission, the base scenario second
        start = sc.initial.position_ned[:2]
        one = itertools.islice(plan.route(sc.datum, start), len(plan.waypoints))
        legs = [f'mission={plan.name}', f'waypoints={legs_to_text(list(one))}']
    return [*(f'{k}={v}' for k, v in scenario_custom_data(sc).items()), *legs]


def recorder_command(bag: Path, sc: Scenario, namespace: str, node_name: str,
                     params_file: Path, plan: MissionPlan | None = None) -> list[str]:
    """``glider-recorder <bag>`` (all topics) as node ``node_name`` in ``namespace``; its
    parameters go through ``params_file`` (written here), so that no scenario name can break
    the command line."""
    params = {'/**': {'ros__parameters': {'custom_data': recorder_custom_data(sc, plan)}}}
    params_file.write_text(yaml.safe_dump(params))
    return [*executable('recorder'), str(bag), '--ros-args', '-r', f'__ns:={namespace}',
            '-r', f'__node:={node_name}', '--params-file', str(params_file)]


def safe_name(name: str) -> str:
    """``name`` as one path component: runs of other characters than letters, digits and
    ``_.+-`` become ``_``, and no leading dot (a scenario name is not a path)."""
    return _SAFE_NAME.sub('_', name).lstrip('.') or 'scenario'


def mission_params(sc: Scenario) -> dict[str, dict[str, Any]]:
    """The parameters that give every node the mission's scenario (``apply_mission``),
    by section: time limit, dive band, the first waypoint as the target (the start
    heading) and the surfacing policy (a navigator, sensors and the surface phase when it
    surfaces). In a parameter file after the scenario's (a ``-p`` loses to the files)."""
    assert sc.target is not None
    g, nav = sc.guidance, sc.navigation
    return {'scenario': {'time_limit': sc.info.time_limit},
            'guidance': {'d_min': g.d_min, 'd_max': g.d_max},
            'target': {'position_ned': [float(c) for c in sc.target.position_ned]},
            'navigation': {'surface_every': nav.surface_every,
                           'surface_at_waypoints': nav.surface_at_waypoints}}


def new_run_dir(runs: Path, sc: Scenario, mission_file: Path | None = None,
                name: str | None = None) -> Path:
    """``runs/<YYYYmmdd-HHMMSS>-<name>/`` (a suffix if two runs start in one second),
    holding copies of the two parameter files the nodes were started with (and of the
    mission file)."""
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    base = f'{stamp}-{safe_name(name or sc.name)}'
    run_dir, n = runs / base, 1
    while run_dir.exists():
        n += 1
        run_dir = runs / f'{base}-{n}'
    run_dir.mkdir(parents=True)
    vehicle_file, scenario_file = sc.files
    shutil.copy2(vehicle_file, run_dir / 'vehicle.yaml')
    shutil.copy2(scenario_file, run_dir / 'scenario.yaml')
    if mission_file is not None:
        shutil.copy2(mission_file, run_dir / f'mission{mission_file.suffix}')
    return run_dir


#: exit status of a Ctrl-C before the flight or during the analysis (a shell's 128 + SIGINT);
#: one in flight ends the mission, whose outcome gives the status
INTERRUPTED = 130


class AnalysisInterruptedError(RuntimeError):
    """A Ctrl-C while glider-analyze drew the figures (the summary is written)."""


class GraphInterruptedError(RuntimeError):
    """A Ctrl-C while the node processes started (no mission flown)."""


def analyze(bag: Path, out: Path, env: dict[str, str], announce: bool = True) -> list[Path]:
    """Run ``glider-analyze`` on the recorded bag (``announce``: say so on stderr first);
    return the files it wrote."""
    again = f'run glider-analyze {bag} --out {out}'
    try:  # from the announcement on: a Ctrl-C right after the line is read is the analysis's
        if announce:
            print('analysing the bag ...', file=sys.stderr, flush=True)
        done = subprocess.run([*executable('analyze'), str(bag), '--out', str(out)],
                              env=env, capture_output=True, text=True)
    except KeyboardInterrupt:  # the child had it too (one process group); it is reaped
        raise AnalysisInterruptedError(f'interrupted while analysing the bag: the figures are '
                                       f'not drawn; {again}') from None
    if done.returncode < 0:  # a signal to the whole process group (timeout, a logout)
        raise RuntimeError(f'glider-analyze was stopped ({signal.Signals(-done.returncode).name}'
                           f'): the figures are not drawn; {again}')
    if done.returncode != 0:
        raise RuntimeError(f'glider-analyze failed on {bag}:\n{done.stderr.strip()}')
    return [Path(line) for line in done.stdout.split('\n') if line.strip()]


def recover_bag(bag: Path) -> str:
    """Complete the bag of a recorder that died (glider-recover); one line on the result."""
    from glider_ros.bag.recover import recover

    try:
        report = recover(bag)
    except Exception as exc:
        return f'bag {bag} not recovered: {exc}'
    return f'bag {bag} recovered: {report.message_count} messages'


def bag_info(bag: Path) -> BagSummary | None:
    """The bag's metadata (one read for what the runner checks and adds), or None when it
    has none to read (not complete, or a recorder killed before it could write it)."""
    try:
        return reader.summary(bag)
    except Exception:
        return None


def bag_losses(info: BagSummary | None) -> dict[str, int] | None:
    """Messages the recorder was told lost (bag metadata ``info``'s custom_data), per topic;
    None when the bag does not say (no metadata, or a recorder killed before it could)."""
    return recorder_losses(info.custom_data if info is not None else {})


def bag_short_of(info: BagSummary | None, namespace: str, samples: int) -> list[str]:
    """What the bag's metadata ``info`` misses of the ``samples`` states the runner received:
    the simulator publishes ``odom``, ``internal_state``, ``/clock`` and ``/tf`` once per
    state, so the bag holds at least ``samples`` of each (none missing, or no metadata to
    say: an empty list)."""
    if info is None:
        return []
    ns = namespace.rstrip('/')
    counts = {t.name: t.message_count for t in info.topics}
    return [f'the bag holds {counts.get(topic, 0)} of the {samples} {topic} samples the '
            'runner received' for topic in (f'{ns}/odom', f'{ns}/internal_state', '/clock',
                                            '/tf') if counts.get(topic, 0) < samples]


def bag_incomplete(lost: dict[str, int] | None, short: list[str]) -> str | None:
    """One note on what the bag misses (the recorder's reported ``lost`` per topic, the
    runner's ``short`` findings), or None when it misses nothing."""
    said = []
    if lost:
        said.append(losses_text(dict(sorted(lost.items()))))
    said += short
    return '; '.join(said) + ': the bag is incomplete' if said else None


#: exit status of a mission whose outcome is a success (0) but whose bag is incomplete
BAG_INCOMPLETE = 6


#: why the flight stopped -> the outcome reason (model.outcome.final_outcome); None: the
#: guidance completed the mission and its outcome stands
STOP_REASONS: dict[str, OutcomeReason | None] = {
    'complete': None, 'time_limit': OutcomeReason.TIME_LIMIT,
    'wall_limit': OutcomeReason.WALL_LIMIT, 'simulator_halted': OutcomeReason.HALTED,
    'no_progress': OutcomeReason.HALTED, 'node_exited': OutcomeReason.NODE_DIED,
    'recorder_lost': OutcomeReason.NODE_DIED, 'interrupted': OutcomeReason.CANCELLED,
    'foreign_publisher': OutcomeReason.CANCELLED,
}


def say(text: str) -> None:
    """One message to the user on stderr, at once."""
    print(f'glider-mission: {text}', file=sys.stderr, flush=True)


class _StopFlightError(Exception):
    """The flight ends early: ``stopped_by`` and why."""

    def __init__(self, stopped_by: str, reason: str) -> None:
        super().__init__(reason)
        self.stopped_by, self.reason = stopped_by, reason


def _fly(graph: Graph, watch: MissionWatch, executor: EventsExecutor, sc: Scenario,
         wall_limit: float, show: LiveLine) -> tuple[str, float]:
    """The mission loop, from the target sent to its end; returns (stopped_by, wall s)."""
    spin = lambda t: executor.spin_once(timeout_sec=t)  # noqa: E731
    t_wall0 = time.monotonic()
    t_seen, t_seen_wall = -1.0, t_wall0
    next_trust = 0.0
    while True:
        if not rclpy.ok():
            raise KeyboardInterrupt
        checks = time.monotonic() + 0.1  # take messages for 0.1 s, then look at them
        while time.monotonic() < checks:
            spin(0.05)
        watch.decode()  # as it goes: the track is ready when the mission ends
        now = time.monotonic()
        wall = now - t_wall0
        dead = graph.dead()
        if dead:
            raise NodeExitedError(dead[0], f'at t = {watch.t_last:.1f} s')
        if now >= next_trust:
            next_trust = now + 0.5
            foreign = watch.foreign()
            if foreign:
                raise _StopFlightError('foreign_publisher', 'not this graph\'s data: ' + '; '.join(
                    f'{topic} published by {", ".join(who)}' for topic, who in foreign.items()))
        show.show(watch.progress_line(wall))
        if watch.finished():
            return 'complete', wall
        if watch.t_last + sc.timing.control_period > sc.info.time_limit + 1e-9:
            return 'time_limit', wall
        if watch.halted is not None:
            raise _StopFlightError('simulator_halted', f'the simulator halted: {watch.halted}')
        if watch.t_last != t_seen:
            t_seen, t_seen_wall = watch.t_last, now
        elif now - t_seen_wall > NO_PROGRESS_S:
            raise _StopFlightError('no_progress', f'no new state for {NO_PROGRESS_S:g} s wall at '
                        f't = {t_seen:.1f} s')
        if wall > wall_limit:
            return 'wall_limit', wall


def _start_graph(graph: Graph, sc: Scenario, *, lockstep: bool, rtf: float, namespace: str,
                 bag: Path | None, recorder: str | None, log_dir: Path, composed: bool,
                 plan: MissionPlan | None) -> None:
    """Start the recorder (node ``recorder``, if not None) and the nodes flying ``sc``: one
    process each, or one composed process."""
    if recorder is not None:
        bag.parent.mkdir(parents=True, exist_ok=True)
        graph.start('recorder', recorder_command(bag, sc, namespace, recorder,
                                                 log_dir / 'recorder_params.yaml', plan))
    files: tuple[Path, ...] = ()
    if plan is not None:  # after the scenario's file: a -p would lose to it
        files = (log_dir / 'mission_params.yaml',)
        files[0].write_text(yaml.safe_dump({'/**': {'ros__parameters': mission_params(sc)}}))
    if composed:
        graph.start('composed', composed_command(nodes(sc), sc, namespace, lockstep, rtf,
                                                 log_dir / 'composed_params.yaml',
                                                 params_files=files))
    else:
        for name in nodes(sc):
            graph.start(name, node_command(name, sc, namespace, lockstep, rtf,
                                           params_files=files))


def run(sc: Scenario, *, lockstep: bool, rtf: float, namespace: str, record: bool,
        bag: Path | None, progress: bool, wall_limit: float, log_dir: Path,
        loopback: bool = True, composed: bool = False,
        plan: MissionPlan | None = None, every: float = PROGRESS_EVERY_S) -> dict[str, Any]:
    """Fly ``sc`` (or the waypoint mission ``plan`` over it) through the graph; return the
    summary (metrics as glider-headless).

    A node that exits, a halted simulator or a foreign publisher ends the flight with
    ``stopped_by`` and ``reason`` in the summary; a recorder that dies is said at once, the
    flight stops and the bag is recovered. Raises RuntimeError only before the mission
    starts (the graph did not come up, the target was refused).
    """
    env = loopback_env() if loopback else default_profile_env()
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.update(env)  # this process's own participant, before rclpy.init
    recorder = f'recorder_{os.getpid()}' if record and bag is not None else None
    graph = Graph(env, log_dir)
    initialized = False
    try:  # the nodes first: this process's participant and watch are made while they start
        _start_graph(graph, sc, lockstep=lockstep, rtf=rtf, namespace=namespace, bag=bag,
                     recorder=recorder, log_dir=log_dir, composed=composed, plan=plan)
        rclpy.init(args=['glider-mission', '--ros-args', '-r', f'__ns:={namespace}'])
        initialized = True
        watch = MissionWatch(sc, namespace, recorder)
    except BaseException as exc:
        # a Ctrl-C while the processes started; after rclpy.init, rclpy's handler shuts the
        # context down instead, and the watch's node then fails ("error creating node: the
        # given context is not valid", which ended the run as an error, exit 1)
        interrupted = isinstance(exc, KeyboardInterrupt) or (
            initialized and isinstance(exc, (RuntimeError, ExternalShutdownException))
            and not rclpy.ok())
        graph.stop()
        rclpy.try_shutdown()
        if interrupted:
            raise GraphInterruptedError('interrupted while the graph started: no mission '
                                        'flown') from None
        raise
    executor = EventsExecutor()
    executor.add_node(watch)
    spin = lambda t: executor.spin_once(timeout_sec=t)  # noqa: E731
    show = LiveLine(progress, every)
    stopped_by, reason, wall, cpu = 'complete', '', 0.0, {}
    t_wall0: float | None = None  # wall time the flight began
    result_future = None  # of the follow_waypoints goal
    action_result = None
    died: dict[str, str] = {}
    notes: list[str] = []
    try:
        ready = (lambda: not watch.missing() and watch.action.server_is_ready()) \
            if plan is not None else (lambda: not watch.missing())
        try:
            graph.wait_until(ready, UP_TIMEOUT, 'the graph', spin)
        except TimeoutError as exc:
            raise RuntimeError(f'{exc}; missing: {", ".join(watch.missing())}') from None
        foreign = watch.foreign()
        if foreign:
            raise RuntimeError('another graph on this ROS domain and namespace ('
                               + '; '.join(f'{t}: {", ".join(w)}' for t, w in foreign.items())
                               + '): use another ROS_DOMAIN_ID or --namespace')
        if plan is not None:
            future = watch.send_goal(goal_from_plan(plan, sc.datum))
            graph.wait_until(future.done, 10.0, 'the follow_waypoints goal response', spin)
            if not future.result().accepted:
                refused = lambda: watch.status is not None and watch.status.message \
                    .startswith('goal refused')  # noqa: E731
                with contextlib.suppress(TimeoutError):
                    graph.wait_until(refused, 2.0, 'the refusal', spin)
                why = watch.status.message if refused() else 'goal rejected'
                raise RuntimeError(f'guidance refused the mission: {why}')
            result_future = future.result().get_result_async()
        else:
            future = watch.send_target()
            graph.wait_until(future.done, 10.0, 'the set_target response', spin)
            answer = future.result()
            if not answer.accepted:
                raise RuntimeError(f'guidance refused the scenario target: {answer.message}')
        cpu0 = {name: node.cpu_seconds() for name, node in graph.nodes.items()}
        t_wall0 = time.monotonic()
        try:
            stopped_by, wall = _fly(graph, watch, executor, sc, wall_limit, show)
        except _StopFlightError as stop:
            stopped_by, reason = stop.stopped_by, stop.reason
        except NodeExitedError as exc:
            node = exc.node
            died[node.name] = node.exit_text()
            stopped_by = 'recorder_lost' if node.name == 'recorder' else 'node_exited'
            reason = f'{node.name} {node.exit_text()} at t = {watch.t_last:.1f} s'
            show.done()
            say(f'{reason}: stopping the flight\n{node.explain()}')
        wall = time.monotonic() - t_wall0
        watch.drain(spin)
        if result_future is not None:
            with contextlib.suppress(TimeoutError):
                graph.wait_until(result_future.done, 5.0, 'the action result', spin)
            if result_future.done():
                r = result_future.result().result
                action_result = {'outcome': outcome_text(r), 'message': r.message,
                                 'closest_approach_m': list(r.closest_approach),
                                 'reached_time_s': list(r.reached_time)}
        cpu = {name: (node.cpu_seconds() - cpu0[name]) / wall if wall > 0 else 0.0
               for name, node in graph.nodes.items()}
        show.show(watch.progress_line(wall), force=True)
    except NodeExitedError as exc:  # before the mission
        raise RuntimeError(str(exc)) from None
    except TimeoutError as exc:
        raise RuntimeError(str(exc)) from None
    except (KeyboardInterrupt, ExternalShutdownException, RCLError) as exc:
        # RCLError: a call that met the context a SIGINT/SIGTERM had just shut down ("rcl
        # node's context is invalid": the run lost its summary); any other is a defect
        if isinstance(exc, RCLError) and rclpy.ok():
            raise
        stopped_by, reason = 'interrupted', 'interrupted'
        if t_wall0 is not None:  # interrupted in flight: the wall time flown
            wall = time.monotonic() - t_wall0
    finally:
        show.done()
        codes = graph.stop()
        executor.shutdown()
        destroy_nodes([watch])
        rclpy.try_shutdown()
    if stopped_by == 'recorder_lost' and bag is not None:
        notes.append(recover_bag(bag))
        say(notes[-1])
    elif codes.get('recorder', 0) != 0 and bag is not None:  # it did not finish the bag
        notes.append(f'the recorder {graph["recorder"].exit_text()} while closing the bag; '
                     + recover_bag(bag))
        say(notes[-1])
    info = bag_info(bag) if 'recorder' in graph else None
    lost = bag_losses(info)
    notes += watch.outside  # a set_target or goal the runner did not send
    stop = STOP_REASONS.get(stopped_by, OutcomeReason.CANCELLED)
    if stopped_by == 'simulator_halted' and watch.halted is not None:
        stop = halt_stop(watch.halted)  # an empty battery, or any other halt
    if stop == OutcomeReason.HALTED and watch.guidance_lost is not None:
        # the controller flew to the surface without guidance: that is why it halted
        stop = OutcomeReason.GUIDANCE_LOST
        reason = f'{reason} (controller: {watch.guidance_lost})'
    if info is not None and stop is not None:  # the bag says what the summary says
        info.custom_data.update(stop_custom_data(stopped_by, stop))
        write_metadata_file(bag, info)
    res = watch.track(stop)
    incomplete = bag_incomplete(lost, bag_short_of(info, namespace, len(res.t)))
    if incomplete:
        notes.append(incomplete)
        say(incomplete)
    status = exit_status(res.outcome)
    if status == 0 and incomplete:
        status = BAG_INCOMPLETE
    g = sc.guidance
    metrics = mission_metrics(res, (g.d_min, g.d_max), g.surface_depth)
    via = ()  # a waypoint mission's distance made good runs through its legs' ends
    if plan is not None:
        start = sc.initial.position_ned
        legs = list(itertools.islice(plan.route(sc.datum, start[:2]), len(leg_rows(res))))
        metrics['waypoints'] = waypoint_metrics(res, legs)
        via = leg_ends(res)
    if len(res.t):  # the energy account of the samples flown (the simulator's battery)
        metrics['energy'] = energy_metrics(sc.energy, sc.vehicle.g, res.t, res.pos_ned,
                                           res.m_b, res.r_p, g.surface_depth, g.d_min, via)
    truth = water_metrics(sc, res, metrics)
    if sc.navigation.onboard:  # the navigator's estimates against the true current
        metrics.update(navigation_metrics(sc.navigation.source, watch.current_estimates,
                                          res.t, truth))
    sim = metrics.get('sim_time_s', 0.0)
    return {
        'scenario': sc.name, 'model': sc.info.model,
        'mission': None if plan is None else plan.name,
        'feedback_messages': watch.feedback_count, 'action_result': action_result,
        'mode': 'lockstep' if lockstep else 'real time', 'requested_rtf': rtf,
        'processes': 'composed' if composed else 'one per node',
        'stopped_by': stopped_by, 'reason': reason, 'died': died, 'notes': notes,
        'wall_time_s': wall,
        'real_time_factor': sim / wall if wall > 0 else None,
        'bag': str(bag) if 'recorder' in graph else None,
        'samples': len(res.t), 'samples_expected': watch.expected_samples(),
        'refused_messages': dict(watch.refused),
        'messages_lost': None if lost is None else sum(lost.values()),
        'messages_lost_by_topic': lost,
        'bag_complete': None if info is None else incomplete is None,
        'exit_codes': codes, 'cpu_fraction': cpu,
        'events': [{'t_s': e.t, 'kind': e.kind} for e in res.events],
        'outcome': res.outcome.name.lower(), 'exit_status': status,
        'metrics': metrics,
    }


class _RefusalError(Exception):
    """A bad argument: one line on stderr, exit status 2."""


def _check(args: argparse.Namespace) -> float:
    """Refuse bad arguments before anything starts; return the real-time factor."""
    rtf = args.rtf if args.rtf is not None else (1.0 if args.real_time else 0.0)
    if not 0.0 <= rtf <= MAX_RTF or (args.real_time and rtf == 0.0):
        raise _RefusalError(f'--rtf must be in (0, {MAX_RTF:g}] (or 0 in lockstep: as fast as '
                       f'possible), not {rtf:g}')
    if args.wall_limit <= 0.0:
        raise _RefusalError(f'--wall-limit must be > 0 s, not {args.wall_limit:g}')
    for opt, path in (('--runs', args.runs), ('--logs', args.logs)):
        if path is not None and path.exists() and not path.is_dir():
            raise _RefusalError(f'{opt} {path} exists and is not a directory')
    if not args.namespace.startswith('/'):
        args.namespace = '/' + args.namespace
    try:
        validate_namespace(args.namespace)
    except Exception as exc:
        why = str(exc).strip().splitlines()[0].removeprefix('Invalid namespace: ').rstrip(':')
        raise _RefusalError(f'--namespace {args.namespace!r}: {why}') from None
    return rtf


def main(argv: list[str] | None = None) -> NoReturn:
    """Entry point of ``glider-mission``: the process ends with the run's exit status
    (:func:`~glider_ros.ros.shutdown.exit_process`, once everything is written)."""
    exit_process(_main(argv), collect=False)


def _main(argv: list[str] | None) -> int:
    epilog = ('scenarios (config/scenarios): ' + ', '.join(list_scenarios())
              + f'. Default: {DEFAULT_SCENARIO}. Watch a run at wall speed with --rtf 1.')
    ap = OneLineParser(prog='glider-mission',
                                 description=__doc__.split('\n')[0].replace('``', ''),
                       epilog=epilog)
    ap.add_argument('scenario', nargs='?', default=None,
                    help=f'scenario name or YAML file (default {DEFAULT_SCENARIO}; with '
                         '--mission: the base scenario, default the mission\'s)')
    ap.add_argument('--mission', type=Path, metavar='FILE',
                    help='fly a waypoint mission (YAML, or a Slocum goto_l*.ma) through the '
                         'follow_waypoints action')
    ap.add_argument('--json', action='store_true', help='print the summary as one JSON document')
    ap.add_argument('--every', type=non_negative, default=PROGRESS_EVERY_S, metavar='S',
                    help='stderr not a terminal (CI, | tee, nohup): the progress as a line '
                         f'every S s of wall time (default {PROGRESS_EVERY_S:g}; 0: none)')
    ap.add_argument('--rtf', type=finite, default=None,
                    help='real-time factor: lockstep default 0 = as fast as possible; '
                         f'--real-time default 1; at most {MAX_RTF:g}')
    ap.add_argument('--real-time', action='store_true',
                    help='nodes on their timers (not lockstep), paced at --rtf')
    ap.add_argument('--namespace', default='/glider', help='node namespace (default /glider)')
    ap.add_argument('--no-record', action='store_true',
                    help='no run directory, no bag, no figures (just the summary)')
    ap.add_argument('--runs', type=Path, default=Path('runs'),
                    help='where run directories go (default ./runs): '
                         '<runs>/<YYYYmmdd-HHMMSS>-<scenario>/ with bag/, the two parameter '
                         'files, summary.json, logs/ and analysis/ (figures, metrics.json)')
    ap.add_argument('--no-analyze', action='store_true',
                    help='record the bag but do not draw the figures')
    ap.add_argument('--wall-limit', type=finite, default=900.0,
                    help='stop after this many wall seconds (default 900)')
    ap.add_argument('--logs', type=Path,
                    help='directory for the node logs (default: <run>/logs, or a temp dir '
                         'with --no-record, removed after a run that ends normally)')
    ap.add_argument('--any-interface', action='store_true',
                    help='let DDS use every network interface (default: loopback only)')
    ap.add_argument('--composed', action='store_true',
                    help='the nodes in one process on one executor (glider-composed), not '
                         'one process each')
    args = ap.parse_args(argv)
    try:
        rtf = _check(args)
        plan = None if args.mission is None else load_mission(args.mission)
        sc = load_scenario(args.scenario or (plan.base if plan else DEFAULT_SCENARIO))
        if plan is not None:
            sc = apply_mission(sc, plan)
            for warning in plan_warnings(sc, plan):
                say(f'warning: {warning}')
        sc.navigation.check_graph(sc.sensors, sc.timing.control_period, sc.datum is not None)
    except (_RefusalError, GliderConfigError) as exc:
        say(str(exc))
        return 2
    record = not args.no_record and recorder_available()
    run_dir = new_run_dir(args.runs, sc, args.mission, plan.name if plan else None) \
        if record else None
    temp_logs = args.logs is None and run_dir is None
    log_dir = args.logs or (run_dir / 'logs' if run_dir else
                            Path(tempfile.mkdtemp(prefix='glider-mission-')))
    log_dir.mkdir(parents=True, exist_ok=True)
    bag = run_dir / 'bag' if run_dir else None
    try:
        with stdout_to_stderr():  # the runner's own DDS participant prints on fd 1
            summary = run(sc, lockstep=not args.real_time, rtf=rtf, namespace=args.namespace,
                          record=record, bag=bag, progress=not args.json,
                          wall_limit=args.wall_limit, log_dir=log_dir,
                          loopback=not args.any_interface, composed=args.composed,
                          plan=plan, every=args.every)
    except GraphInterruptedError as exc:
        say(str(exc) + (_unflown(run_dir, bag, str(exc)) if run_dir is not None else ''))
        return INTERRUPTED
    except RuntimeError as exc:
        say(f'{exc}\n(node logs in {log_dir})')
        return 1
    ok = summary['exit_status'] == 0
    if temp_logs and ok:
        shutil.rmtree(log_dir, ignore_errors=True)
    summary['logs'] = None if temp_logs and ok else str(log_dir)
    summary['run_dir'] = str(run_dir) if run_dir else None
    figures: list[Path] = []
    interrupted = False
    if run_dir is not None:
        with atomic_open(run_dir / 'summary.json', 'w') as f:
            f.write(json.dumps(jsonable(summary), indent=2, default=str) + '\n')
        if summary['bag'] and not args.no_analyze and summary['stopped_by'] != 'recorder_lost':
            try:
                figures = analyze(Path(summary['bag']), run_dir / 'analysis', dict(os.environ),
                                  announce=not args.json)
            except AnalysisInterruptedError as exc:
                say(str(exc))
                interrupted = True
            except RuntimeError as exc:
                say(str(exc))
        summary['analysis'] = [str(f) for f in figures]
    if args.json:
        print(json.dumps(jsonable(summary), indent=2, default=str))
    else:
        _print_summary(summary, sc, figures)
    return INTERRUPTED if interrupted else summary['exit_status']


def _unflown(run_dir: Path, bag: Path | None, why: str) -> str:
    """The run directory of a run interrupted before its flight: a ``summary.json`` saying so
    (it had none), and the recorder's bag completed if it was stopped before it could close
    it (a bag with no metadata.yaml); returns the rest of the line that says where."""
    said = ''
    if bag is not None and bag.is_dir() and not (bag / 'metadata.yaml').exists():
        said = '; ' + recover_bag(bag)
    summary = {'stopped_by': 'interrupted', 'reason': why, 'exit_status': INTERRUPTED,
               'mission_flown': False, 'bag': str(bag) if bag is not None and bag.is_dir()
               else None, 'run_dir': str(run_dir)}
    with atomic_open(run_dir / 'summary.json', 'w') as f:
        f.write(json.dumps(summary, indent=2) + '\n')
    return f' (run: {run_dir}: summary.json, logs/{said})'


def _print_summary(summary: dict[str, Any], sc: Scenario, figures: list[Path]) -> None:
    what = f'scenario {sc.name}' if summary['mission'] is None else \
        f'mission {summary["mission"]} over {sc.name}'
    graph = ', composed' if summary['processes'] == 'composed' else ''
    print(f'{what} ({sc.info.model}) through the graph, {summary["mode"]}{graph}: stopped by '
          f'{summary["stopped_by"]} after {summary["wall_time_s"]:.1f} s of flight (wall), '
          f'real-time factor {summary["real_time_factor"] or 0:.0f}x')
    if summary['reason']:
        print(f'reason: {summary["reason"]}')
    for note in summary['notes']:
        print(note)
    print('metrics:')
    for k, v in summary['metrics'].items():
        if k != 'waypoints':
            print(f'  {k:<28} {fmt(v)}')
    if 'waypoints' in summary['metrics']:
        print(waypoint_table(summary['metrics']['waypoints']))
    if summary['run_dir'] is not None:
        print(f'run: {summary["run_dir"]}  (bag/, vehicle.yaml, scenario.yaml, summary.json, '
              'logs/)')
    for path in figures:
        print(f'  {path}')
    if summary['run_dir'] is None and summary['logs']:
        print(f'node logs: {summary["logs"]}')


if __name__ == '__main__':
    main()
