"""The battery (issue 15 item 2): the mission limit "surface and end below X %" and the empty
battery that ends a mission, headless and through the graph (real processes, DDS, the
recorder), the simulator's ``battery`` topic (sensor_msgs/BatteryState) equal to the headless
account, the summary's and the bag's energy by consumer, the energy figure; bad battery
messages refused."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image
from sensor_msgs.msg import BatteryState

from glider_ros.bag.analysis import load_series
from glider_ros.model.energy import WH, mission_energy
from glider_ros.model.fast import FastLoopUnsupportedError, run_fast
from glider_ros.model.outcome import Outcome, OutcomeReason, exit_status
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import battery_meter, build_mission
from glider_ros.model.track import track_from_result
from glider_ros.ros.conversions import (
    ConversionError,
    battery_fraction_from_msg,
    battery_to_msg,
    ns_to_stamp,
)

SCENARIO = 'low_battery_3d'
MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']


def _headless():
    sc = load_scenario(SCENARIO)
    return sc, build_mission(sc).run()


def test_low_battery_surfaces_and_ends_headless() -> None:
    sc, res = _headless()
    assert (res.outcome, res.outcome_reason) == (Outcome.ABORTED, OutcomeReason.LOW_BATTERY)
    assert exit_status(res.outcome) == 4 and res.complete  # it surfaced: guidance ended it
    low = [e for e in res.events if e.kind == 'battery_low']
    assert len(low) == 1
    assert res.metrics['cylinder_entry_time_s'] is None  # the transit ended before
    # the event comes at the first sample whose account is below the limit
    tr = track_from_result(res)
    k = int(np.searchsorted(res.t, low[0].t - 1e-9))
    cfg, g = sc.energy, sc.guidance
    spent = [mission_energy(cfg, sc.vehicle.g, res.t[:j + 1], tr.pos_ned[:j + 1, 2],
                            tr.m_b[:j + 1], tr.r_p[:j + 1], g.surface_depth, g.d_min).total
             for j in (k - 1, k)]
    before, at = (1.0 - e / cfg.battery_capacity for e in spent)
    assert before >= cfg.end_below > at
    assert low[0].data['state_of_charge'] == pytest.approx(at, abs=1e-12)
    # then it climbs to the surface (mode SURFACE) and the mission is complete there
    modes = [e.data['mode'] for e in res.events if e.kind == 'mode' and e.t >= low[0].t]
    assert modes == ['SURFACE']
    assert res.metrics['surfacing_point_ned'] is not None


def test_no_limit_without_end_below_and_fast_loop_refuses_a_limit() -> None:
    sc = load_scenario('aligned_3d')
    assert sc.energy.end_below == 0.0 and not build_mission(sc).loop.meter.below_limit
    with pytest.raises(FastLoopUnsupportedError, match='end_below'):
        run_fast(build_mission(load_scenario(SCENARIO)))


EMPTY_WH = 0.05  # Wh: aligned_3d runs out in its first dive, at 279.8 s


def _empty_scenario(tmp_path: Path) -> Path:
    """aligned_3d on a battery it empties in its first dive, no limit (a file)."""
    base = load_scenario('aligned_3d')
    doc = yaml.safe_load(base.files[1].read_text())
    params = doc['/**']['ros__parameters']
    params['scenario'].update(name='empty_battery_3d', vehicle_file=str(base.files[0]))
    params['energy'] = {'battery_capacity_wh': EMPTY_WH}
    path = tmp_path / 'empty_battery_3d.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def test_empty_battery_ends_the_mission_headless(tmp_path: Path) -> None:
    """The first period whose account empties the battery ends the mission there: outcome
    aborted, reason battery_empty (exit 4), the halt saying so; the compiled loop, which
    cannot stop there, refuses such a run instead of flying on."""
    sc = load_scenario(str(_empty_scenario(tmp_path)))
    res = build_mission(sc).run()
    assert (res.outcome, res.outcome_reason) == (Outcome.ABORTED, OutcomeReason.BATTERY_EMPTY)
    assert exit_status(res.outcome) == 4 and not res.complete
    assert res.halt.startswith('battery empty at t = ') and 'pump off' in res.halt
    tr, g = track_from_result(res), sc.guidance
    meter = battery_meter(sc)
    for k in range(len(res.t) - 1):
        assert not meter.empty, k  # nothing ended it before
        meter.step(0.1, tr.pos_ned[k, 2], tr.m_b[k + 1] - tr.m_b[k],
                   float(np.linalg.norm(tr.r_p[k + 1] - tr.r_p[k])), tr.pos_ned[k + 1, 2])
    spent = mission_energy(sc.energy, sc.vehicle.g, res.t, tr.pos_ned[:, 2], tr.m_b, tr.r_p,
                           g.surface_depth, g.d_min).total
    assert spent < EMPTY_WH * WH  # the state of the last row still had charge ...
    assert res.metrics['max_depth_m'] > 20.0  # ... mid-dive
    assert res.halt == f'battery empty at t = {res.t[-1] + 0.1:.1f} s: the actuators ' \
        'stopped (pump off, shifter holding)'
    with pytest.raises(FastLoopUnsupportedError, match='battery ran out'):
        run_fast(build_mission(sc))


def test_battery_message_and_refusals() -> None:
    sc = load_scenario(SCENARIO)
    meter = battery_meter(sc)
    meter.step(0.1, 50.0, -1e-4, 0.001, 50.0)
    msg = battery_to_msg(meter, ns_to_stamp(100_000_000), 'base_link')
    cfg = sc.energy
    assert msg.percentage == pytest.approx(meter.fraction, rel=1e-6)
    assert msg.voltage * msg.charge == pytest.approx(meter.remaining / 3600.0, rel=1e-6)
    assert msg.capacity == pytest.approx(cfg.battery_capacity_wh / cfg.battery_voltage,
                                         rel=1e-6)
    assert -msg.voltage * msg.current == pytest.approx(meter.power, rel=1e-6) and \
        meter.power > cfg.hotel_power_diving
    assert msg.power_supply_status == BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    assert math.isnan(msg.temperature)
    assert battery_fraction_from_msg(msg) == pytest.approx(meter.fraction, rel=1e-6)
    for bad in (math.nan, -0.1, 1.5, math.inf):
        with pytest.raises(ConversionError, match='battery percentage'):
            battery_fraction_from_msg(BatteryState(percentage=bad))


def test_low_battery_through_the_graph(ros_env: dict[str, str], tmp_path: Path) -> None:
    out = subprocess.run([*MISSION, SCENARIO, '--json', '--runs', str(tmp_path),
                          '--wall-limit', '600'],
                         env=ros_env, capture_output=True, text=True, timeout=800)
    assert out.stdout.strip(), out.stderr  # the summary, whatever the outcome
    doc = json.loads(out.stdout)
    sc, res = _headless()
    assert out.returncode == exit_status(res.outcome) == 4, out.stderr
    assert doc['stopped_by'] == 'complete'
    m = doc['metrics']
    assert (m['outcome'], m['outcome_reason']) == ('aborted', 'low_battery')
    ref = res.metrics
    # the limit is acted on at the guidance update after the battery sample (within one
    # guidance period of the headless loop): the same mission to a few metres
    assert abs(m['mission_time_s'] - ref['mission_time_s']) <= 2 * sc.timing.guidance_period
    np.testing.assert_allclose(m['surfacing_point_ned'], ref['surfacing_point_ned'], atol=1.0)
    for key in ('energy_total_wh', 'energy_pump_wh', 'energy_hotel_wh'):
        assert m['energy'][key] == pytest.approx(ref['energy'][key], rel=0.01), key
    # the bag: the battery topic is the headless account sample for sample while both fly
    # the same states; the analysis gives the energy by consumer and draws energy.png
    run = Path(doc['run_dir'])
    s = load_series(run / 'bag')
    assert np.all(np.diff(s.battery_fraction) <= 1e-7)  # a battery only drains
    meter, tr = battery_meter(sc), track_from_result(res)
    low = next(e.t for e in res.events if e.kind == 'battery_low')
    # a sample every battery_period (1 s), the first one below the limit (guidance acts on
    # it at once) and the mission's last (what the analysis reads as its end)
    t_bat = np.round(s.t_battery, 6)
    whole = np.arange(0.0, s.t[-1] - 1.0, 1.0)
    assert np.isin(whole, t_bat).all(), 'a battery sample every second'
    assert np.isclose(t_bat, low, atol=1e-6).any(), 'the first sample below the limit'
    assert t_bat.max() == pytest.approx(s.t[-1], abs=1e-6), "the mission's last sample"
    off = t_bat[np.abs(t_bat - np.round(t_bat)) > 1e-6]  # not on a whole second
    assert all(min(abs(t - low), abs(t - s.t[-1])) < 1e-6 for t in off), off
    fractions = [1.0]
    for k in range(len(res.t) - 1):
        meter.step(0.1, tr.pos_ned[k, 2], tr.m_b[k + 1] - tr.m_b[k],
                   float(np.linalg.norm(tr.r_p[k + 1] - tr.r_p[k])), tr.pos_ned[k + 1, 2])
        fractions.append(meter.fraction)
    before = s.t_battery <= low
    np.testing.assert_allclose(s.battery_fraction[before],
                               np.interp(s.t_battery[before], res.t, fractions), atol=1e-6)
    assert s.battery_fraction[-1] < sc.energy.end_below
    ours = json.loads((run / 'analysis' / 'metrics.json').read_text())
    assert ours['energy']['energy_figures'] == 'bag'
    assert ours['energy']['state_of_charge_end'] == pytest.approx(
        1.0 - ours['energy']['energy_total_wh'] * WH / sc.energy.battery_capacity, abs=1e-5)
    with Image.open(run / 'analysis' / 'energy.png') as img:
        assert img.size[0] > 400 and len(img.getcolors(1 << 16) or range(1 << 16)) > 8


def test_empty_battery_through_the_graph(ros_env: dict[str, str], tmp_path: Path) -> None:
    """The simulator stops at the same period as the headless loop, publishes the empty
    battery first, and the runner's outcome is aborted / battery_empty (exit 4)."""
    path = _empty_scenario(tmp_path)
    out = subprocess.run([*MISSION, str(path), '--json', '--runs', str(tmp_path / 'runs'),
                          '--wall-limit', '300'],
                         env=ros_env, capture_output=True, text=True, timeout=400)
    assert out.stdout.strip(), out.stderr
    doc = json.loads(out.stdout)
    res = build_mission(load_scenario(str(path))).run()
    assert out.returncode == 4, out.stderr
    assert doc['stopped_by'] == 'simulator_halted'
    m = doc['metrics']
    assert (m['outcome'], m['outcome_reason']) == ('aborted', 'battery_empty')
    assert res.halt in doc['reason']  # the same period, the same words
    s = load_series(Path(doc['run_dir']) / 'bag')
    before = s.t_battery < s.t_battery[-1]  # (a halted simulator republishes its state)
    assert s.battery_fraction[-1] == 0.0 and np.all(s.battery_fraction[before] > 0.0)
    assert s.t_battery[-1] == pytest.approx(res.t[-1] + 0.1)
