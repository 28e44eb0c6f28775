"""Waypoint missions: the mission file, its checks, the Slocum goto list, and the guidance
over a sequence of waypoints, headless (glider_ros.model.mission, goto_list,
waypoint_guidance, waypoint_metrics)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from glider_ros.model.geo import DatumConfig, ned_to_geodetic
from glider_ros.model.goto_list import ddmm_to_degrees, parse_goto_list
from glider_ros.model.guidance import GlideMode
from glider_ros.model.mission import apply_mission, load_mission, plan_warnings
from glider_ros.model.params import GliderConfigError
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission

REPO = Path(__file__).resolve().parent.parent
SQUARE = REPO / 'config' / 'missions' / 'square_1km.yaml'
HEADLESS = [sys.executable, '-m', 'glider_ros.cli.headless']
DATUM = DatumConfig(43.0, 7.5)


def _write(tmp_path: Path, body: str, name: str = 'm.yaml') -> Path:
    p = tmp_path / name
    p.write_text(body)
    return p


MINIMAL = """mission:
  name: t
  arrival_radius: 40
  waypoints:
    - {north: 600, east: 0}
    - {north: 600, east: 600, arrival_radius: 30.0, name: corner}
"""


def test_mission_file_loads_every_section() -> None:
    plan = load_mission(SQUARE)
    assert plan.name == 'square_1km' and plan.base == 'aligned_3d'
    assert [w.name for w in plan.waypoints] == ['A', 'B', 'C', 'D']
    assert plan.dive_band == (2.0, 100.0) and plan.loops == 1
    assert plan.limits.mission_time == 30000.0
    legs = list(plan.route())
    assert [(leg.north, leg.east) for leg in legs] == [(1000.0, 0.0), (1000.0, 1000.0),
                                                      (0.0, 1000.0), (0.0, 0.0)]
    assert [leg.last for leg in legs] == [False, False, False, True]
    assert {leg.arrival_radius for leg in legs} == {50.0}


def test_per_waypoint_radius_integers_and_loops(tmp_path: Path) -> None:
    plan = load_mission(_write(tmp_path, MINIMAL + '  loops: 2\n'))
    legs = list(plan.route())
    assert [leg.index for leg in legs] == [0, 1, 0, 1]
    assert [leg.arrival_radius for leg in legs] == [40.0, 30.0, 40.0, 30.0]
    assert legs[-1].last and not any(leg.last for leg in legs[:-1])


@pytest.mark.parametrize('edit, field', [
    (('north: 600, east: 0', 'north: .nan, east: 0'), 'mission.waypoints[0].north'),
    (('north: 600, east: 0', 'north: 600'), 'mission.waypoints[0]'),
    (('north: 600, east: 0', 'north: 600, east: 0, depth: 3'), 'mission.waypoints[0].depth'),
    (('arrival_radius: 40', 'arrival_radius: -4'), 'mission.arrival_radius'),
    (('arrival_radius: 30.0', 'arrival_radius: 0.0'), 'mission.waypoints[1]'),
    (('  name: t\n', '  name: t\n  loops: -1\n'), 'loops'),
    (('  name: t\n', '  name: t\n  surfacing: {rule: sometimes}\n'), 'mission.surfacing'),
    (('  name: t\n', '  name: t\n  dive_band: {d_min: 50, d_max: 10}\n'), 'mission.dive_band'),
    (('  name: t\n', '  name: t\n  limits: {min_energy: 10}\n'), 'min_energy'),
    (('  name: t\n', '  name: t\n  colour: red\n'), 'mission.colour'),
])
def test_bad_field_refused_naming_it(tmp_path: Path, edit: tuple[str, str], field: str) -> None:
    body = MINIMAL.replace(*edit)
    assert body != MINIMAL
    with pytest.raises(GliderConfigError) as exc:
        load_mission(_write(tmp_path, body))
    msg = str(exc.value)
    assert field in msg and '\n' not in msg, msg


def test_empty_list_and_not_a_mission(tmp_path: Path) -> None:
    with pytest.raises(GliderConfigError, match='waypoints: the list is empty'):
        load_mission(_write(tmp_path, 'mission:\n  name: e\n  arrival_radius: 5.0\n'
                                      '  waypoints: []\n'))
    with pytest.raises(GliderConfigError, match="one top-level key 'mission'"):
        load_mission(_write(tmp_path, 'waypoints: []\n'))
    # a mission file given as the scenario says how to give it
    with pytest.raises(GliderConfigError, match='give it with --mission'):
        load_scenario(SQUARE)


def test_operating_area_too_close_and_datum(tmp_path: Path) -> None:
    base = load_scenario('aligned_3d')
    far = load_mission(_write(tmp_path, MINIMAL.replace('north: 600, east: 600',
                                                        'north: 3000, east: 0')))
    with pytest.raises(GliderConfigError, match='outside operating_radius'):
        plan_warnings(apply_mission(base, far), far)
    inside = load_mission(_write(tmp_path, MINIMAL.replace('north: 600, east: 600',
                                                           'north: 620, east: 0')))
    with pytest.raises(GliderConfigError, match='within its arrival radius'):
        plan_warnings(apply_mission(base, inside), inside)
    close = load_mission(_write(tmp_path, MINIMAL.replace('north: 600, east: 600',
                                                          'north: 640, east: 0')))
    warnings = plan_warnings(apply_mission(base, close), close)
    assert len(warnings) == 1 and 'twice the spiral radius' in warnings[0]
    geo = load_mission(_write(tmp_path, MINIMAL.replace('north: 600, east: 0',
                                                        'latitude: 43.005, longitude: 7.5')))
    with pytest.raises(GliderConfigError, match='needs a datum'):
        apply_mission(base, geo)
    with_datum = _write(tmp_path, MINIMAL.replace('north: 600, east: 0',
                                                  'latitude: 43.005, longitude: 7.5')
                        + '  datum: {latitude_deg: 43.0, longitude_deg: 7.5}\n')
    plan = load_mission(with_datum)
    sc = apply_mission(base, plan)
    n, e = next(plan.route(sc.datum)).north, next(plan.route(sc.datum)).east
    assert abs(n - 556.0) < 1.0 and abs(e) < 1e-6  # 0.005 deg of latitude at 43 N
    assert sc.target.position_ned == (n, e, 0.0)


def test_planar_refused_and_surfacing_rules_flown_by_the_navigation(tmp_path: Path) -> None:
    plan = load_mission(_write(tmp_path, MINIMAL))
    with pytest.raises(GliderConfigError, match='need a 3d scenario'):
        apply_mission(load_scenario('target_700_100_2d'), plan)
    assert not apply_mission(load_scenario('aligned_3d'), plan).navigation.onboard
    every = load_mission(_write(tmp_path, MINIMAL + '  surfacing: {rule: every, every_s: '
                                                    '3600}\n'))
    nav = apply_mission(load_scenario('aligned_3d'), every).navigation
    assert nav.surface_every == 3600.0 and nav.onboard and nav.source == 'truth'
    each = load_mission(_write(tmp_path, MINIMAL + '  surfacing: {rule: each_waypoint}\n'))
    nav = apply_mission(load_scenario('crosscurrent_3d'), each).navigation
    assert nav.policy.at_waypoints and nav.surface_every == 3600.0  # the base's stays


# ------------------------------------------------------------------- Slocum goto list

def _ddmm(deg: float) -> str:
    """Decimal degrees as NMEA DDDMM.mmmm."""
    sign = '-' if deg < 0 else ''
    a = abs(deg)
    d = math.floor(a)
    minutes = round((a - d) * 60.0, 4)
    if minutes >= 60.0:  # 42.99999 deg is 43 deg 0.0000', not 42 deg 60.0000'
        d, minutes = d + 1, minutes - 60.0
    return f'{sign}{d * 100 + minutes:.4f}'


def goto_list_text(points_ned: list[tuple[float, float]], extra: str = '',
                   legs: int = -2, dist: float = 40.0) -> str:
    """A goto_l10.ma in the layout Slocum pilots write (tabs, comments, LON before LAT)."""
    rows = []
    for i, (n, e) in enumerate(points_ned):
        lat, lon, _ = ned_to_geodetic(DATUM, n, e, 0.0)
        rows.append(f'{_ddmm(lon)}\t{_ddmm(lat)}\t# wpt {i}')
    return ('behavior_name=goto_list\n'
            '# goto_l10.ma written by the test\n'
            '\n<start:b_arg>\n'
            f'\tb_arg: num_legs_to_run(nodim) {legs}   # -2 traverse list once\n'
            '\tb_arg: start_when(enum) 0     # BAW_IMMEDIATELY\n'
            '\tb_arg: list_stop_when(enum) 7 # BAW_WHEN_WPT_DIST\n'
            f'\tb_arg: list_when_wpt_dist(m) {dist:g}  # used if list_stop_when == 7\n'
            '\tb_arg: initial_wpt(enum) -1   # one after last achieved\n'
            f'\tb_arg: num_waypoints(nodim) {len(points_ned)}\n'
            f'{extra}'
            '<end:b_arg>\n<start:waypoints>\n'
            '#  LON          LAT\n' + '\n'.join(rows) + '\n<end:waypoints>\n')


def test_ddmm() -> None:
    assert ddmm_to_degrees(-7032.064, 180.0) == pytest.approx(-(70 + 32.064 / 60))
    assert ddmm_to_degrees(4138.106, 90.0) == pytest.approx(41 + 38.106 / 60)
    with pytest.raises(GliderConfigError, match='minutes'):
        ddmm_to_degrees(4175.0, 90.0)


def test_goto_list_read() -> None:
    pts = [(600.0, 0.0), (600.0, 600.0), (0.0, 600.0)]
    plan = parse_goto_list(goto_list_text(pts, legs=-1, dist=25.0), 'dir/goto_l10.ma')
    assert plan.name == 'goto_l10' and plan.arrival_radius == 25.0
    assert plan.loops == 0 and plan.leg_count is None and plan.initial == 0
    for (n, e), (pn, pe) in zip(pts, plan.positions(DATUM), strict=True):
        assert abs(pn - n) < 0.2 and abs(pe - e) < 0.2  # 1e-4 minute is 0.19 m
    route = plan.route(DATUM)
    assert [next(route).index for _ in range(7)] == [0, 1, 2, 0, 1, 2, 0]
    three = parse_goto_list(goto_list_text(pts, legs=2), 'goto_l11.ma')
    assert [leg.index for leg in three.route(DATUM)] == [0, 1]
    named = parse_goto_list(goto_list_text(pts).replace('\t# wpt 1', ' | Buoy 7  # wpt 1'),
                            'goto_l12.ma')  # a '|' gives the waypoint its name
    assert [w.name for w in named.waypoints] == ['wp0', 'Buoy 7', 'wp2']


@pytest.mark.parametrize('change, message', [
    (('', '\tb_arg: wpt_units(enum) 0\n'), 'b_arg wpt_units: not supported'),
    (('list_stop_when(enum) 7', 'list_stop_when(enum) 5'), 'b_arg list_stop_when: 5 not '
                                                           'supported'),
    (('start_when(enum) 0', 'start_when(enum) 2'), 'b_arg start_when: 2 not supported'),
    (('num_legs_to_run(nodim) -2', 'num_legs_to_run(nodim) 0'), 'num_legs_to_run: 0 is '
                                                                'illegal'),
    (('num_waypoints(nodim) 2', 'num_waypoints(nodim) 3'), 'the table has 2 waypoints'),
    (('list_when_wpt_dist(m)', 'list_when_wpt_dist(km)'), 'b_arg list_when_wpt_dist: unit'),
    (('behavior_name=goto_list', 'behavior_name=yo'), "line 1: expected 'behavior_name"),
    (('<end:waypoints>', ''), 'no complete <start:waypoints>'),
    (('#  LON          LAT', '-7032.0640'), "line 13: a waypoint is 'LON LAT'"),
    (('#  LON          LAT', '-7032.0640 4175.000'), 'line 13: 4175: 75.000 minutes'),
])
def test_goto_list_refusals(change: tuple[str, str], message: str) -> None:
    text = goto_list_text([(600.0, 0.0), (600.0, 600.0)])
    if change[0]:
        assert change[0] in text
        text = text.replace(*change, 1)
    else:
        text = text.replace('<end:b_arg>', change[1] + '<end:b_arg>')
    with pytest.raises(GliderConfigError) as exc:
        parse_goto_list(text, 'goto_l10.ma')
    assert message in str(exc.value) and '\n' not in str(exc.value), str(exc.value)


# ------------------------------------------------------------------- guidance, headless

def _square_run() -> tuple:
    plan = load_mission(SQUARE)
    sc = apply_mission(load_scenario(plan.base), plan)
    mission = build_mission(sc, plan=plan)
    res = mission.run()
    return plan, res, mission.loop.guidance.closest


def test_square_mission_every_waypoint_within_its_radius() -> None:
    _, res, guidance_closest = _square_run()
    assert res.outcome.name == 'REACHED' and not res.halt
    rows = res.metrics['waypoints']
    assert [r['name'] for r in rows] == ['A', 'B', 'C', 'D']
    for r in rows:
        assert r['within_radius'] and r['closest_approach_m'] <= 50.0, r
        assert r['reached_time_s'] is not None
    times = [r['reached_time_s'] for r in rows]
    assert times == sorted(times)
    assert rows[-1]['closest_approach_m'] < 10.0  # the proximity cylinder at the last
    kinds = [e.kind for e in res.events]
    assert kinds.count('waypoint_reached') == 4 and kinds.count('next_waypoint') == 3
    assert kinds.count('cylinder_entered') == 1 and kinds[-1] == 'surfaced'
    # a line-of-sight turn (eq. 4.8) at each corner, the spiral only at the last
    assert kinds.count('turn_complete') == 3
    spiral = res.t[res.mode == GlideMode.SPIRAL_UP]
    assert spiral.min() >= rows[-1]['reached_time_s'] - 1e-9
    assert res.metrics['depth_overshoot_m'] <= 1.0
    # mission-level figures: the energy per km made good along the route (through the
    # legs' ends: 3.81 km, 1.13 Wh/km), not start to end (0.055 km, 78.8 Wh/km); the start
    # heading to the first waypoint (0 deg), not to the last (133.8 deg)
    energy = res.metrics['energy']
    assert 3.7 < energy['made_good_km'] < 4.1 and energy['wh_per_km'] < 2.0
    assert res.metrics['initial_heading_error_deg'] < 5.0
    # a turn at each corner: each leg's in its row (90 deg corners after the first), the
    # top level the slowest and the mean over the corners (it was the first leg's alone:
    # 0 s; then the mean counted that start's 0 s as a corner)
    turns = [r['turn_time_s'] for r in rows]
    assert rows[0]['initial_heading_error_deg'] < 5.0 and turns[0] == 0.0
    assert all(80.0 < r['initial_heading_error_deg'] < 100.0 for r in rows[1:]), rows
    assert all(turn > 0.0 for turn in turns[1:]), turns
    assert res.metrics['turn_time_s'] == max(turns)
    assert res.metrics['turn_time_mean_s'] == pytest.approx(sum(turns[1:]) / 3)
    assert res.metrics['closest_approach_m'] == pytest.approx(rows[-1]['closest_approach_m'])
    # the action result's closest approaches (the guidance's, sampled every guidance period)
    # are the track's, the last one's spiral included (it stopped at the decision: 9.85 m
    # against 0.87 m on a new user's mission)
    assert guidance_closest == pytest.approx([r['closest_approach_m'] for r in rows], abs=0.2)


def test_closest_approach_is_on_the_last_leg() -> None:
    """A mission back to its start (D = the start): the closest approach to D is the one of
    its last leg, not the start itself (it was 0 m)."""
    from glider_ros.model.metrics import mission_metrics
    from glider_ros.model.track import MissionTrack

    n = 5
    pos = np.array([[0.0, 0.0, 0.0], [500.0, 0.0, 50.0], [1000.0, 0.0, 0.0],
                    [500.0, 0.0, 50.0], [30.0, 0.0, 0.0]])
    target = np.array([[1000.0, 0.0, 0.0]] * 2 + [[0.0, 0.0, 0.0]] * 3)
    tr = MissionTrack(model='3d', t=np.arange(n) * 100.0, pos_ned=pos,
                      euler=np.zeros((n, 3)), mode=np.full(n, int(GlideMode.DOWN)),
                      mission_state=np.ones(n, dtype=np.int64), target_ned=target,
                      r_p=np.zeros((n, 3)), m_b=np.zeros(n), xi_d=np.zeros(n))
    m = mission_metrics(tr, None)
    assert m['closest_approach_m'] == pytest.approx(30.0)
    assert m['closest_approach_time_s'] == pytest.approx(400.0)


def test_the_mission_describes_itself() -> None:
    """The summaries describe the mission, not its base scenario."""
    plan = load_mission(SQUARE)
    sc = apply_mission(load_scenario(plan.base), plan)
    assert sc.info.description == plan.description
    assert plan.description.startswith('Four waypoints on a 1 km square')


def test_one_waypoint_mission_is_the_single_target(tmp_path: Path) -> None:
    """set_target is the one-waypoint mission: the thesis' aligned_3d, flown as a mission
    file with its target and the cylinder radius, gives the same track to the bit."""
    sc = load_scenario('aligned_3d')
    ref = build_mission(sc).run()
    body = ('mission:\n  name: one\n  arrival_radius: 10.0\n  limits: {mission_time: 6000.0}\n'
            '  waypoints:\n    - {north: 500.0, east: 60.0}\n')
    plan = load_mission(_write(tmp_path, body))
    res = build_mission(apply_mission(sc, plan), plan=plan).run()
    assert (res.x == ref.x).all() and res.metrics['closest_approach_m'] == \
        ref.metrics['closest_approach_m']
    assert res.metrics['waypoints'][0]['reached_time_s'] == ref.metrics[
        'cylinder_entry_time_s']


def test_goto_list_converted_and_flown(tmp_path: Path) -> None:
    """A goto list written in the format's own layout, flown headless over aligned_3d with a
    datum: both waypoints within list_when_wpt_dist."""
    ma = _write(tmp_path, goto_list_text([(420.0, 20.0), (420.0, 420.0)], dist=40.0),
                'goto_l10.ma')
    scenario = _write(tmp_path, (REPO / 'config/scenarios/aligned_3d.yaml').read_text()
                      .replace('vehicle_file: slocum_3d.yaml',
                               f'vehicle_file: {REPO / "config/slocum_3d.yaml"}')
                      .replace('time_limit: 6000.0', 'time_limit: 12000.0')
                      + '    datum: {latitude_deg: 43.0, longitude_deg: 7.5}\n', 'geo.yaml')
    out = subprocess.run([*HEADLESS, '--mission', str(ma), str(scenario), '--json'],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    import json

    rows = json.loads(out.stdout)['metrics']['waypoints']
    assert len(rows) == 2 and all(r['within_radius'] for r in rows), rows
    assert all(r['arrival_radius_m'] == 40.0 for r in rows)


def test_headless_bad_mission_one_line(tmp_path: Path) -> None:
    bad = _write(tmp_path, goto_list_text([(600.0, 0.0)], extra='\tb_arg: end_action(enum) '
                                                                '0\n'), 'goto_l10.ma')
    out = subprocess.run([*HEADLESS, '--mission', str(bad)], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2 and out.stdout == ''
    assert out.stderr.count('\n') == 1 and 'b_arg end_action: not supported' in out.stderr


def test_goal_of_a_plan_carries_its_dive_band(tmp_path: Path) -> None:
    """The action goal of a mission file flies the file's dive band: glider-target
    --waypoints sent d_min = d_max = 0 (the guidance's scenario band: a 2-40 m band was
    flown to 100 m), and the guidance reads the band back from the goal."""
    from glider_ros.ros.waypoints_action import goal_from_plan, plan_from_goal

    text = SQUARE.read_text()
    path = tmp_path / 'band.yaml'
    path.write_text(text.replace('d_max: 100.0', 'd_max: 40.0'))
    plan = load_mission(path)
    assert plan.dive_band == (2.0, 40.0)
    goal = goal_from_plan(plan, None)
    assert (goal.d_min, goal.d_max) == (2.0, 40.0)
    assert plan_from_goal(goal, 'odom', 'odom_ned', plan.datum, 50.0)[1] == (2.0, 40.0)
    goal = goal_from_plan(plan, None, (5.0, 60.0))  # a band given wins
    assert (goal.d_min, goal.d_max) == (5.0, 60.0)
