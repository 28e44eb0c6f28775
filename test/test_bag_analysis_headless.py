"""The bag analysis of a headless mission written as the node graph would publish it gives
the headless metrics (frames, closest approach, surfacing, depth overshoot) within the
issue's 0.05 m, with the depth bounds and model taken from the bag's custom_data and the
target from the guidance status: the same metric set (issue 10 item 12: turn, cylinder entry,
target reached, outcome ...) from the one metrics function over the one mission track (issue
11 item 2), plus the bag's extras. crosscurrent_short_3d (surfacings for a fix, a second turn
cut short by the cylinder) gave a 2 m top overshoot and the turn complete at 2499 s from the
bag, 0.178 m and 947 s headless: the bag's events now come from the statuses' events."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from model_fixtures import scenario_run

from glider_ros.bag.analysis import load_series, mission_metrics
from glider_ros.bag.headless_bag import write_headless_bag
from glider_ros.model.scenario import load_scenario

BAG_EXTRAS = {'dives', 'ballast_pumped_kg', 'mass_travel_m', 'scenario'}
#: the navigator's figures: from its topics, which a headless bag does not carry
NAVIGATION = {'navigation', 'surfacings_for_fix', 'dr_error_at_surfacing_m',
              'current_estimates_ned', 'current_truth_dive_mean_ned',
              'current_estimate_error_m_s'}


@pytest.mark.parametrize('scenario', ['target_700_100_2d', 'aligned_3d', 'switch_2d',
                                      'crosscurrent_short_3d', 'drifting_target_3d'])
def test_bag_metrics_match_headless(tmp_path: Path, scenario: str) -> None:
    sc = load_scenario(scenario)
    res = scenario_run(scenario)
    assert res.metrics['outcome'] in ('reached', 'finished')
    bag = write_headless_bag(tmp_path / scenario, sc, res)
    ours = mission_metrics(load_series(bag))  # bounds, surface depth, model: custom_data
    ref = res.metrics
    assert ours['scenario'] == scenario
    assert set(ours) == (set(ref) - NAVIGATION) | BAG_EXTRAS
    for key in ('max_depth_m', 'depth_overshoot_m', 'depth_overshoot_top_m',
                'depth_overshoot_bottom_m', 'closest_approach_m', 'surfacing_distance_m',
                'closest_approach_point_ned', 'surfacing_point_ned', 'drift_m',
                'cross_track_max_m', 'cross_track_rms_m'):
        if key in ref:
            assert ours[key] == pytest.approx(ref[key], abs=0.05), key
    for key in ('mission_time_s', 'turn_time_s', 'turn_complete_time_s', 'sim_time_s',
                'cylinder_entry_time_s', 'target_reached_time_s', 'closest_approach_time_s',
                'initial_heading_error_deg', 'miss_distance_m'):
        if ref.get(key) is not None:
            assert ours[key] == pytest.approx(ref[key], abs=1e-6), key
    if res.target_ned is not None:  # a schedule's end (its time limit) is not in the bag
        assert (ours['outcome'], ours['outcome_reason']) == (ref['outcome'],
                                                             ref['outcome_reason'])
    for a, b in zip(ours.get('switches', []), ref.get('switches', []), strict=True):
        assert a == pytest.approx(b, abs=1e-6)
    # the energy account from the bag's ballast, r_P and depth is the headless one
    assert ours['energy'].pop('energy_figures') == 'bag'
    assert ours['energy'] == pytest.approx(ref['energy'], rel=1e-9, abs=1e-12)
    assert ours['dives'] >= 1
    assert ours['ballast_pumped_kg'] > 0.0 and ours['mass_travel_m'] > 0.0


def test_samples_after_the_mission_end_are_not_the_mission(tmp_path: Path) -> None:
    # the graph steps a few periods more before the simulator hears of the end (5 at load
    # 4 here, 249 in a loaded CI run): they gave 0.5 s more sim time, 0.11 m more made good
    # and more hotel energy than the same mission headless and in the runner's summary
    sc = load_scenario('aligned_3d')
    res = scenario_run('aligned_3d')
    s = load_series(write_headless_bag(tmp_path / 'bag', sc, res))
    assert s.t_complete == s.t[-1]
    more = np.arange(1, 6) * sc.timing.control_period

    def longer(t: np.ndarray, *values: np.ndarray) -> list[np.ndarray]:
        return [np.concatenate([t, t[-1] + more])] + [
            np.concatenate([v, np.repeat(v[-1:], len(more), axis=0)]) for v in values]

    t, pos, euler = longer(s.t, s.pos_ned, s.euler)
    pos[-len(more):, 0] += np.cumsum(np.full(len(more), 0.02))  # on along the climb
    t_int, r_p, m_b, m_b_dot = longer(s.t_internal, s.r_p, s.m_b, s.m_b_dot)
    t_state, state, target = longer(s.t_state, s.state, s.status_target)
    held = dataclasses.replace(s, t=t, pos_ned=pos, euler=euler, t_internal=t_int, r_p=r_p,
                               m_b=m_b, m_b_dot=m_b_dot, t_state=t_state, state=state,
                               status_target=target)
    assert mission_metrics(held) == mission_metrics(s)
    assert mission_metrics(held)['sim_time_s'] == res.metrics['sim_time_s']


def test_every_series_is_cut_with_its_time_base() -> None:
    # a series added to MissionSeries without its time base in _SAMPLED_ON would keep the
    # samples after the mission's end (or fail the cut on its length)
    from glider_ros.bag.analysis import _SAMPLED_ON, MissionSeries
    cut = {name for base, names in _SAMPLED_ON.items() for name in (base, *names)}
    arrays = {f.name for f in dataclasses.fields(MissionSeries)
              if f.type in ('Array', 'NDArray[np.int64]')}
    assert arrays - cut == {'estimates'}  # cut on its own time column
