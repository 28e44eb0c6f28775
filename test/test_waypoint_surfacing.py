"""The surfacing rules of a waypoint mission flown (issue 14 with issue 13's surface phase):
``each_waypoint`` climbs so as to broach at the waypoint, floats for a GPS fix and takes the
waypoint as reached only when the fix is within its arrival radius (else dives toward it
again); ``every`` is the navigation's surfacing after N s of diving. Headless, on the
navigator's estimate in a cross current (default sensor noise)."""

from __future__ import annotations

from typing import Any

import pytest
from test_surface_phase import variant

from glider_ros.model.guidance import GlideMode
from glider_ros.model.mission import apply_mission, mission_from_mapping
from glider_ros.model.simulate import build_mission

RADIUS = 30.0


def _plan(rule: dict[str, Any]):
    return mission_from_mapping({"mission": {
        "name": "two", "scenario": "crosscurrent_short_3d", "arrival_radius": RADIUS,
        "surfacing": rule, "limits": {"mission_time": 5000.0},
        "waypoints": [{"north": 300.0, "east": 0.0, "name": "A"},
                      {"north": 300.0, "east": 250.0, "name": "B"}]}}, "test")


def test_each_waypoint_surfaces_there_and_reaches_it_on_a_fix() -> None:
    plan = _plan({"rule": "each_waypoint"})
    # the base scenario without its own surfacing every 600 s: only the waypoints'
    sc = apply_mission(variant("crosscurrent_short_3d", navigation={"surface_every": 0.0}),
                       plan)
    assert sc.navigation.policy.at_waypoints and sc.navigation.surface_every == 0.0
    res = build_mission(sc, plan=plan).run()
    assert res.complete and res.outcome.name == "REACHED", res.halt
    ev = [e for e in res.events if e.kind in ("surfacing", "waypoint_retry", "dive",
                                              "waypoint_reached", "next_waypoint",
                                              "cylinder_entered")]
    kinds = [e.kind for e in ev]
    # A: the first surfacing misses it (the current is not known yet: the dead reckoning
    # is ~0.1 m/s x 1000 s off), the fix says so, the glider dives toward A again; the
    # second fix is within the radius: A reached, on to B at that dive. B, the last, is
    # surfaced at too (no cylinder, no spiral): reached on a fix, the mission ends there.
    assert kinds[:7] == ["surfacing", "waypoint_retry", "dive", "surfacing",
                         "waypoint_reached", "next_waypoint", "dive"]
    assert kinds[-2:] == ["surfacing", "waypoint_reached"] and "cylinder_entered" not in kinds
    assert all(e.data["reason"] == "waypoint" for e in ev if e.kind == "surfacing")
    retry, reached = ev[1], ev[4]
    assert retry.data["distance_m"] > RADIUS and reached.data["distance_m"] <= RADIUS
    assert reached.t == ev[5].t == ev[6].t  # decided at the dive after the fix
    # afloat (mode SURFACE at z = 0) from the broach to that decision, the fix in between
    i = int(res.t.searchsorted(reached.t))
    assert res.x[i, 2] == 0.0 and res.mode[i - 1] == GlideMode.SURFACE
    assert ev[-1].data["distance_m"] <= RADIUS and res.x[-1, 2] == 0.0  # ends afloat at B
    assert res.miss_distance == ev[-1].data["distance_m"]
    rows = res.metrics["waypoints"]
    assert [r["name"] for r in rows] == ["A", "B"]
    assert all(r["within_radius"] for r in rows)
    for row in rows:  # surfaced at each: the last surfacing (true) within the radius
        assert row["surfacings"] >= 1 and row["surfacing_distances_m"][-1] <= RADIUS
    assert rows[0]["surfacings"] == 2 and rows[0]["surfacing_distances_m"][0] > RADIUS
    assert rows[0]["reached_time_s"] == pytest.approx(reached.t)


def test_every_is_the_navigations_surfacing_after_n_seconds_of_diving() -> None:
    plan = _plan({"rule": "every", "every_s": 900.0})
    sc = apply_mission(variant("crosscurrent_short_3d", navigation={"surface_every": 0.0}),
                       plan)
    assert sc.navigation.surface_every == 900.0 and not sc.navigation.policy.at_waypoints
    res = build_mission(sc, plan=plan).run()
    surf = [e for e in res.events if e.kind == "surfacing"]
    assert surf and all(e.data["reason"] == "time" for e in surf)
    assert res.metrics["surfacings_for_fix"] >= len(surf) - 1
    assert sum(r["surfacings"] for r in res.metrics["waypoints"]) == len(surf)
    assert res.metrics["cylinder_entry_time_s"] is not None  # the last: cylinder, spiral
