"""The events of a track recorded through the graph (``events_from_series``: the runner's
watch and the bag analysis, from the mode and mission-state series and the event kinds the
guidance statuses carry) give the metrics the guidance's own events give headless (issue 11
item 2: the same figures on every path). Found on crosscurrent_short_3d: the dives after a
surfacing for a fix were not derived (the surface counted as a 2 m top overshoot instead of
0.178 m) and the turn's end was taken after the LAST turn (2499 s, a final turn cut short by
the cylinder, instead of 947 s)."""

from __future__ import annotations

import dataclasses

import pytest
from model_fixtures import CONFIG, scenario_run

from glider_ros.model.guidance import GuidanceEvent
from glider_ros.model.metrics import mission_metrics
from glider_ros.model.mission import apply_mission, load_mission
from glider_ros.model.outcome import Outcome
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission
from glider_ros.model.track import events_from_series, track_from_result

EVENT_METRICS = ('depth_overshoot_m', 'depth_overshoot_top_m', 'depth_overshoot_bottom_m',
                 'mission_time_s', 'turn_complete_time_s', 'cylinder_entry_time_s',
                 'surfacing_distance_m', 'surfacing_point_ned')


def _metrics(sc, res, reported: bool | None) -> tuple[dict, dict]:
    """(headless metrics, metrics of the track whose events come from its series and, with
    ``reported``, the event kinds the statuses carry at their stamps)."""
    tr = track_from_result(res)
    g = sc.guidance
    bounds = (g.d_min, g.d_max)
    kinds = [GuidanceEvent(e.t, e.kind) for e in res.events] if reported else None
    graph = dataclasses.replace(tr, events=events_from_series(
        tr.model, tr.t, tr.mode, tr.mission_state, tr.xi_d, tr.outcome,
        sc.schedule is not None, kinds))
    return (mission_metrics(tr, bounds, g.surface_depth),
            mission_metrics(graph, bounds, g.surface_depth))


@pytest.mark.parametrize('reported', [True, False], ids=['status events', 'modes only'])
def test_series_events_give_the_headless_metrics(reported: bool) -> None:
    sc = load_scenario('crosscurrent_short_3d')
    res = scenario_run('crosscurrent_short_3d')
    assert res.outcome == Outcome.REACHED
    kinds = [e.kind for e in res.events]
    assert kinds.count('dive') == 3 and kinds.count('turn_complete') == 1
    ref, ours = _metrics(sc, res, reported)
    for key in EVENT_METRICS:
        assert ours[key] == ref[key], key
    assert ours['depth_overshoot_top_m'] < 0.5  # not the surface after a fix (d_min 2 m)
    assert ours['turn_complete_time_s'] < 1000.0  # not the end of its last turn


def test_status_events_of_a_waypoint_mission() -> None:
    """The turns onto the square's sides end on up legs: only the status events show
    them."""
    plan = load_mission(CONFIG / 'missions' / 'square_1km.yaml')
    sc = apply_mission(load_scenario(plan.base), plan)
    res = build_mission(sc, plan=plan).run()
    assert res.outcome == Outcome.REACHED
    ref, ours = _metrics(sc, res, True)
    assert ref['turn_complete_time_s'] is not None
    for key in EVENT_METRICS:
        if key in ref:
            assert ours[key] == ref[key], key
