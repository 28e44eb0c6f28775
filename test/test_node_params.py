"""Nodes refuse to start on a bad parameter file, with one line naming the parameter, and
headless refuses the same files with the same words (issue 9 item 8: one validation path,
``scenario_from_parameters``, run on the values as given before any process starts)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from glider_ros.cli.headless import main as headless_main
from glider_ros.model.params import merge_sections, read_parameter_file
from glider_ros.model.scenario import config_dir

VEHICLE = config_dir() / 'slocum_3d.yaml'
SCENARIO = config_dir() / 'scenarios' / 'aligned_3d.yaml'


def _override(tmp_path: Path, body: str) -> Path:
    path = tmp_path / 'bad.yaml'
    path.write_text('/**:\n  ros__parameters:\n' + body)
    return path


INT_FOR_DOUBLE = 'expected a double (write 1.0, not 1), got integer'
BAD = [  # (node, file body, the refusal both give)
    ('simulator', '    vehicle:\n      m: 50\n', f'vehicle.m: {INT_FOR_DOUBLE} 50'),
    ('controller', '    control:\n      K_pz: 0.1\n', 'control.K_pz: unknown key'),
    ('guidance', '    guidance:\n      d_max: -3.0\n', 'guidance.d_max: must be > 0 (got -3.0)'),
    ('simulator', '    timing:\n      guidance_period: 0.25\n',
     'timing.guidance_period (0.25 s) must be an integer multiple of control_period'),
    ('simulator', '    sensors:\n      pressure_noise: -1.0\n', 'sensors.pressure_noise'),
    ('guidance', '    sensors:\n      heading_noise_deg: .nan\n', 'sensors.heading_noise_deg'),
    ('navigator', '    sensors:\n      gps_noise: -3.0\n', 'sensors.gps_noise'),
    ('navigator', '    sensors:\n      attitude_noise_deg: .inf\n', 'sensors.attitude_noise_deg'),
    # issue 9 item 8: headless accepted these, or read 1.0e12 as a string
    ('controller', '    vehicle:\n      m_w: 0\n', f'vehicle.m_w: {INT_FOR_DOUBLE} 0'),
    ('guidance', '    scenario:\n      time_limit: 6000\n',
     f'scenario.time_limit: {INT_FOR_DOUBLE} 6000'),
    ('simulator', '    target:\n      position_ned: [500, 60, 0]\n',
     f'target.position_ned[0]: {INT_FOR_DOUBLE} 500'),
    ('guidance', '    target:\n      position_ned: [500.0, 60.0, 500.0]\n',
     'target.position_ned: target depth 500 m is outside [0, 100] m (guidance.d_max)'),
    ('controller', '    guidance:\n      d_max: -1.0e12\n',
     'guidance.d_max: must be > 0 (got -1000000000000.0)'),
    # accepted without a word (K_L 0: a ZeroDivisionError traceback, exit 1)
    ('controller', '    vehicle:\n      K_L: 0.0\n', 'vehicle.K_L: must be > 0 (got 0.0)'),
    ('simulator', '    vehicle:\n      K_D: -45.0\n', 'vehicle.K_D: must be > 0 (got -45.0)'),
    ('guidance', '    guidance:\n      surface_depth: -5.0\n',
     'guidance.surface_depth: must be >= 0 (got -5.0)'),
]
NODE_ONLY = [  # a timeout set that breaks an ordering rule (docs/CONTRACT.md, "Timeouts")
    ('controller', '    guidance_timeout: 6.0\n',
     'timeouts: guidance_timeout < lockstep_timeout does not hold (lockstep_timeout 5, '
     'guidance_timeout 6)'),
    ('guidance', '    stall_repair: 2.0\n', 'timeouts: DDS heartbeat (3 s) < stall_repair'),
    # aligned_3d flies the truth: the navigator has nothing to do
    ('navigator', '    lockstep: true\n', 'no onboard navigation'),
    # a value that makes no sense is refused with the allowed range, not run on silently
    ('simulator', '    real_time_factor: 0.0\n',
     'parameter real_time_factor: 0.0 (as fast as the graph allows) needs lockstep:=true; '
     'in real time give a value in (0, 1000]'),
    ('simulator', '    max_speed: 0.0\n', 'parameter max_speed: 0.0 is outside (0, 1000] '),
    ('simulator', '    max_rate: .nan\n', 'parameter max_rate: nan is outside (0, 1000] '),
    ('guidance', '    status_period: -1.0\n', 'parameter status_period: -1.0 is outside '
     '[0, 3600] '),
]


@pytest.mark.parametrize(('node', 'body', 'expected'), BAD + NODE_ONLY)
def test_bad_parameter_refuses_start(node: str, body: str, expected: str, tmp_path: Path,
                                     ros_env: dict[str, str]) -> None:
    bad = _override(tmp_path, body)
    out = subprocess.run(
        [sys.executable, '-m', f'glider_ros.nodes.{node}', '--ros-args', '--params-file',
         str(VEHICLE), '--params-file', str(SCENARIO), '--params-file', str(bad)],
        env=ros_env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith(f'glider-{node}: refusing to start: ')
    assert lines[0].startswith(f'glider-{node}: refusing to start: ')
    assert expected in lines[0]


@pytest.mark.parametrize(('body', 'expected'), [case[1:] for case in BAD])
def test_headless_refuses_the_same_files(body: str, expected: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """The scenario file with the same override, run headless: exit 2, the same words."""
    params = merge_sections(read_parameter_file(SCENARIO),
                            read_parameter_file(_override(tmp_path, body)))
    params['scenario']['vehicle_file'] = str(VEHICLE)
    path = tmp_path / 'scenario.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
    assert headless_main([str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f': {expected}' in err[0], err


def test_mission_parameters_reach_every_node_over_the_scenario_file(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    """glider-mission --mission: the mission's parameters (dive band, time limit, surfacing)
    go in a parameter file after the scenario's, for node_command and composed_command
    alike, and the node declares them over the scenario file's values (a ``-p`` does not:
    the scenario file's d_max stays)."""
    import rclpy
    from rclpy.context import Context

    from glider_ros.cli.mission import mission_params
    from glider_ros.model.mission import apply_mission, mission_from_mapping
    from glider_ros.model.scenario import load_scenario
    from glider_ros.ros.graph import composed_command, node_command
    from glider_ros.ros.node_params import declare_scenario

    plan = mission_from_mapping({'mission': {
        'name': 'm', 'scenario': 'crosscurrent_short_3d', 'arrival_radius': 30.0,
        'dive_band': {'d_min': 3.0, 'd_max': 20.0}, 'surfacing': {'rule': 'each_waypoint'},
        'limits': {'mission_time': 900.0}, 'waypoints': [{'north': 100.0, 'east': 0.0}]}},
        'test')
    base = load_scenario(plan.base)
    sc = apply_mission(base, plan)
    assert base.guidance.d_max == 50.0 and not base.navigation.surface_at_waypoints
    path = tmp_path / 'mission_params.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': mission_params(sc)}}))
    composed = composed_command(['simulator', 'guidance'], sc, '/glider', True, 0.0,
                                tmp_path / 'own.yaml', params_files=[path])
    single = node_command('guidance', sc, '/glider', True, 0.0, params_files=[path])
    files = [a for i, a in enumerate(single) if i and single[i - 1] == '--params-file']
    assert files == [*map(str, sc.files), str(path)]
    assert str(path) in composed and composed.index(str(path)) > composed.index(str(sc.files[1]))

    def declared(argv: list[str]):
        context = Context()
        rclpy.init(args=argv[argv.index('--ros-args'):], context=context,
                   domain_id=int(ros_env['ROS_DOMAIN_ID']))
        try:
            node = rclpy.create_node('guidance', namespace='/glider', context=context)
            try:
                return declare_scenario(node)
            finally:
                node.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)

    got = declared(single)
    assert (got.guidance.d_min, got.guidance.d_max) == (3.0, 20.0)
    assert got.info.time_limit == 900.0 and got.navigation.surface_at_waypoints
    assert declared(node_command('guidance', sc, '/glider', True, 0.0,
                                 ['guidance.d_max:=20.0'])).guidance.d_max == 50.0


def test_lockstep_nodes_run_on_the_stamps_not_on_clock(tmp_path: Path) -> None:
    """glider-mission's nodes other than the simulator: sim time (a /clock subscription) in
    real time only; in lockstep ``use_sim_time:=false``, so /clock wakes none of them each
    period (their default, without it, is true): one process each and composed alike."""
    from glider_ros.model.scenario import load_scenario
    from glider_ros.ros.graph import composed_command, node_command

    sc = load_scenario('crosscurrent_short_3d')
    names = ('simulator', 'navigator', 'controller', 'guidance')
    for lockstep in (True, False):
        want = f'use_sim_time:={str(not lockstep).lower()}'
        for name in names:
            cmd = node_command(name, sc, '/glider', lockstep, 0.0 if lockstep else 1.0)
            assert (want in cmd) == (name != 'simulator'), (name, lockstep, cmd)
        own = tmp_path / f'own_{lockstep}.yaml'
        composed_command(names, sc, '/glider', lockstep, 0.0, own)
        params = yaml.safe_load(own.read_text())
        for name in names[1:]:
            assert params[f'/**/{name}']['ros__parameters']['use_sim_time'] is not lockstep
        assert 'use_sim_time' not in params['/**/simulator']['ros__parameters']


def test_nodes_of_one_process_date_discovery_from_its_first_node(ros_env: dict[str, str]) -> None:
    """Nodes composed in one process share its DDS participant, made with the first node:
    ``created`` (from when the simulator's look for another /clock counts) is the first
    node's for every later one, so glider-composed builds the simulator last and the look
    runs while the others are built."""
    script = ('import sys, time, rclpy\n'
              'from glider_ros.nodes.controller import ControllerNode\n'
              'from glider_ros.nodes.guidance import GuidanceNode\n'
              'rclpy.init(args=sys.argv)\n'
              'first = ControllerNode()\n'
              'time.sleep(0.3)\n'
              'later = GuidanceNode()\n'
              'print(later.created == first.created, time.monotonic() - later.created >= 0.3)\n')
    files = [config_dir() / 'slocum_3d.yaml', config_dir() / 'scenarios' / 'aligned_3d.yaml']
    out = subprocess.run([sys.executable, '-c', script, '--ros-args',
                          *[a for f in files for a in ('--params-file', str(f))],
                          '-p', 'lockstep:=true'], env=ros_env, capture_output=True,
                         text=True, timeout=120)
    assert out.stdout.split() == ['True', 'True'], out.stderr
