"""Moving water through the graph: glider-mission on cross_current_3d (real processes, DDS,
MCAP bag) flies what the headless loop flies, records the true current and the guidance's
estimate, and the bag analysis draws the current and drift and measures them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from glider_ros.bag.reader import iter_decoded
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission
from glider_ros.ros.conversions import pose_twist_from_odometry

MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']
TOL_M = 0.05


def fly(ros_env: dict[str, str], runs: Path, scenario: str) -> dict:
    """glider-mission ``scenario`` recorded into ``runs``: its summary, once it completed
    with a bag the recorder closed itself."""
    out = subprocess.run([*MISSION, scenario, '--json', '--runs', str(runs),
                          '--wall-limit', '600'],
                         env=ros_env, capture_output=True, text=True, timeout=700)
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc['stopped_by'] == 'complete'
    assert doc['exit_codes']['recorder'] == 0, (doc['exit_codes'], doc['notes'])
    return doc


def test_cross_current_through_the_graph(ros_env: dict[str, str], tmp_path: Path) -> None:
    sc = load_scenario('cross_current_3d')
    mission = build_mission(sc)
    headless = mission.run().metrics
    doc = fly(ros_env, tmp_path, 'cross_current_3d')
    graph = doc['metrics']
    for key in ('closest_approach_point_ned', 'surfacing_point_ned'):
        np.testing.assert_allclose(graph[key], headless[key], atol=TOL_M, err_msg=key)
    bag = next(tmp_path.glob('*/bag'))
    truth = [m for _, m in iter_decoded(bag, ['/glider/water_current'])]
    estimate = [m for _, m in iter_decoded(bag, ['/glider/water_current_estimate'])]
    assert len(truth) > 1000 and len(estimate) > 100
    cur = sc.current
    assert cur is not None
    for msgs in (truth, estimate):  # odom ENU: x east, y north
        v = np.array([(m.vector.x, m.vector.y, m.vector.z) for m in msgs])
        np.testing.assert_allclose(v, np.tile((cur.east, cur.north, 0.0), (len(v), 1)),
                                   atol=1e-12)
        assert {m.header.frame_id for m in msgs} == {'odom'}

    # guidance says the crab angle it flies: up to asin(c / U) across the line of sight,
    # and the last one as the headless guidance's
    status = [m for _, m in iter_decoded(bag, ['/glider/guidance_status'])]
    crab = np.array([m.crab_angle for m in status if m.mission_state == 1])  # transit
    bound = np.arcsin(0.1 / mission.loop.guidance.water_speed)
    assert np.abs(crab).max() == pytest.approx(bound, rel=0.05), np.degrees(crab).max()
    assert status[-1].crab_angle == pytest.approx(mission.loop.guidance.crab, abs=1e-3)

    # the bag analysis: current.png, and drift / cross-track error from the bag alone
    analysis = bag.parent / 'analysis'
    assert (analysis / 'current.png').stat().st_size > 10_000
    from_bag = json.loads((analysis / 'metrics.json').read_text())
    assert abs(from_bag['cross_track_max_m'] - headless['cross_track_max_m']) < TOL_M
    assert from_bag['current_max_m_s'] == pytest.approx(0.1, abs=1e-9)
    # the whole mission in the bag: the drift of the recorded current is headless's (a
    # loaded machine lost the bag's last second: 1.8-6.2 m short, before the nodes waited
    # for their samples to be acknowledged and the recorder got its own grace)
    assert abs(from_bag['drift_m'] - headless['drift_m']) < TOL_M, doc['notes']


def test_galilean_invariance_through_the_graph(ros_env: dict[str, str], tmp_path: Path) -> None:
    """drifting_target_3d (aligned_3d toward a target fixed in water moving at a uniform
    0.14 m/s) through the graph: every recorded odom is the still-water headless aligned_3d
    through the water (attitude, rates, velocity to 1e-9) and over ground its track plus
    v_c·t (to 1e-9 m), over the whole mission."""
    sc = load_scenario('drifting_target_3d')
    cur = sc.current
    assert cur is not None and cur.target_drifts
    still = build_mission(load_scenario('aligned_3d')).run()
    doc = fly(ros_env, tmp_path, 'drifting_target_3d')
    # runner, bag analysis and headless measure to where the drifting target is
    drifting = build_mission(sc).run().metrics
    from_bag = json.loads(next(tmp_path.glob('*/analysis/metrics.json')).read_text())
    for key in ('closest_approach_m', 'surfacing_distance_m'):
        assert abs(doc['metrics'][key] - drifting[key]) < 1e-6, key
        assert abs(from_bag[key] - drifting[key]) < 1e-6, key
    odom = [m for _, m in iter_decoded(next(tmp_path.glob('*/bag')), ['/glider/odom'])]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in odom])
    k = np.rint(t / sc.timing.control_period).astype(int)
    flown = k < len(still.t)  # the graph holds its last samples a period or two longer
    assert len(set(k[flown])) == len(still.t)  # every sample of the whole mission
    k = k[flown]
    graph = np.array([pose_twist_from_odometry(m) for m, f in zip(odom, flown, strict=True)
                      if f])
    ref = still.x[k, :13]
    np.testing.assert_allclose(graph[:, 3:], ref[:, 3:], rtol=0.0, atol=1e-9)
    drift = np.outer(k * sc.timing.control_period, (cur.north, cur.east, 0.0))
    np.testing.assert_allclose(graph[:, :3], ref[:, :3] + drift, rtol=1e-12, atol=1e-9)
    assert np.abs(drift).max() > 100.0  # the water did carry the glider
