"""The surface phase and the surfacing policy (docs/MODEL.md "Surface phase"), and missions
flown on the navigator's estimate: surfacing every N s of diving or once the position
uncertainty exceeds a bound, afloat level at z = 0 drifting with the water until the first
GPS fix, then diving again; the three-dive mission in a cross current reaches its target on
the estimate and misses on the thesis guidance."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from glider_ros.model.frames import euler_from_quat
from glider_ros.model.guidance import GlideMode
from glider_ros.model.outcome import Outcome
from glider_ros.model.params import GliderConfigError, merge_parameter_files, merge_sections
from glider_ros.model.scenario import load_scenario, scenario_from_parameters, scenario_path
from glider_ros.model.sensors import surface_reading
from glider_ros.model.simulate import MissionResult, build_mission


def variant(name: str, **override: Any):
    """Scenario ``name`` with sections overridden, validated as a file would be."""
    sc = load_scenario(name)
    merged = merge_sections(merge_parameter_files(*sc.files), override)
    return scenario_from_parameters(merged, f"{scenario_path(name)} + test override")


def _events(res: MissionResult, kind: str) -> list:
    return [e for e in res.events if e.kind == kind]


def _afloat(res: MissionResult) -> list[tuple[int, int]]:
    """Index ranges (start, end) where the recorded state is afloat: at z = 0, at rest."""
    rest = (res.x[:, 2] == 0.0) & np.all(res.x[:, 10:13] == 0.0, axis=1)
    edges = np.flatnonzero(np.diff(rest.astype(int)))
    starts, ends = edges[::2] + 1, edges[1::2] + 1
    return list(zip(starts.tolist(), ends.tolist(), strict=False))


def test_surfaces_every_n_seconds_floats_drifts_waits_for_a_fix_and_dives_again() -> None:
    sc = variant("crosscurrent_3d", scenario={"time_limit": 6000.0},
                 navigation={"surface_every": 1000.0, "surface_wait": 20.0})
    res = build_mission(sc).run()
    surf, dives = _events(res, "surfacing"), _events(res, "dive")
    assert len(surf) >= 3 and len(dives) >= 3
    tops = [e.t for e in _events(res, "boundary") if e.data["which"] == "d_min"]
    for s in surf:
        assert s.data["reason"] == "time"
        assert s.data["depth_m"] < sc.guidance.d_min  # at the top of a climb
    # the first top after 1000 s of diving (a yo takes about 1395 s): every climb surfaces
    assert tops == []
    afloat = _afloat(res)
    assert len(afloat) >= len(dives)
    cfg = sc.sensors
    for (i, j), dive in zip(afloat, dives, strict=False):
        x = res.x[i:j]
        _, theta, phi = euler_from_quat(x[0, 3:7])
        assert theta == 0.0 and phi == 0.0
        duration = res.t[j] - res.t[i]
        # first fix after the acquisition time (on the 1 s grid), then the configured wait
        wait = cfg.gps_acquisition_time + 20.0
        assert wait <= duration <= wait + cfg.gps_period + 2 * sc.timing.guidance_period
        drift = (x[-1, 1] - x[0, 1]) / (res.t[j - 1] - res.t[i])
        assert drift == pytest.approx(sc.current.east, abs=1e-9)  # carried by the water
        assert x[-1, 0] == pytest.approx(x[0, 0], abs=1e-9)
        # the dive decided at the last afloat sample, the next state on the down glide
        assert dive.t == pytest.approx(res.t[j - 1])
        assert res.mode[j - 2] == GlideMode.SURFACE
        assert res.mode[j - 1] in (GlideMode.DOWN, GlideMode.TURN)
        assert res.x[j, 2] == 0.0 and res.x[j, 10] > 0.25  # inflected onto the down glide
    m = res.metrics
    assert m["surfacings_for_fix"] == len(dives)
    assert m["depth_overshoot_m"] < 1.0  # the dives from the surface are not an overshoot


def test_surfaces_when_the_position_uncertainty_exceeds_the_bound() -> None:
    # sigma = sqrt(3² + (0.05 t)²) reaches 100 m after 2000 s: the top of the second yo
    sc = variant("crosscurrent_3d", scenario={"time_limit": 3200.0},
                 navigation={"max_position_sigma": 100.0, "surface_every": 0.0})
    res = build_mission(sc).run()
    (surf,) = _events(res, "surfacing")
    assert surf.data["reason"] == "uncertainty"
    assert surf.data["position_sigma_m"] >= 100.0
    tops = [e.t for e in _events(res, "boundary") if e.data["which"] == "d_min"]
    assert len(tops) == 1 and tops[0] < 2000.0 < surf.t


def test_cross_current_mission_reaches_on_the_estimate_and_misses_on_the_thesis_guidance(
) -> None:
    on = build_mission(load_scenario("crosscurrent_3d")).run()
    off = build_mission(load_scenario("crosscurrent_dr_3d")).run()
    for res in (on, off):
        assert res.complete
        assert res.metrics["surfacings_for_fix"] == 2  # three dives
        assert res.metrics["navigation"] == "estimate"
    est = on.metrics["current_estimates_ned"]
    for c in est:  # default noise: within 3 cm/s of the 0.1 m/s east current
        assert math.hypot(c[0], c[1] - 0.1) < 0.03
    assert on.metrics["closest_approach_m"] < 10.0  # inside the proximity cylinder
    assert on.metrics["surfacing_distance_m"] < 30.0
    assert off.metrics["closest_approach_m"] > 100.0
    assert off.metrics["surfacing_distance_m"] > 100.0


def test_thesis_scenarios_fly_the_truth_without_surface_phase() -> None:
    sc = load_scenario("aligned_3d")
    assert sc.navigation.source == "truth" and not sc.navigation.policy.active
    mission = build_mission(sc)
    assert mission.loop.onboard is None and mission.loop.surface is None


def test_planar_refuses_estimate_and_policy() -> None:
    for nav in ({"source": "estimate"}, {"surface_every": 600.0}):
        with pytest.raises(GliderConfigError, match="planar model flies the truth"):
            variant("target_700_100_2d", navigation=nav)
    with pytest.raises(GliderConfigError, match=r"navigation\.source"):
        variant("aligned_3d", navigation={"source": "dead_reckoning"})


def test_final_climb_on_the_estimate_ends_at_the_surface() -> None:
    """On the estimate the depth flown is the pressure's: afloat at z = 0 it reads the
    sensor's bias (+500 Pa: 0.05 m), never 0. The climb to the surface after "unreachable
    against the current" (mode SURFACE, afloat once it broaches) ends there all the same:
    the surface is where the sensor reads no deeper than its surface_reading."""
    sc = variant("crosscurrent_short_3d", current={"north": -0.25, "east": 0.0})
    assert surface_reading(sc.sensors) == pytest.approx(1000.0 / (1025.0 * 9.81))
    res = build_mission(sc).run()
    (unreachable,) = _events(res, "unreachable_against_current")
    (surfaced,) = _events(res, "surfaced")
    assert res.complete and res.outcome.name == "UNREACHABLE", res.halt
    assert res.metrics["outcome_reason"] == "against_current"
    # declared afloat, after the first fix measured the current; at the surface at once
    assert res.x[-1, 2] == 0.0
    assert surfaced.t - unreachable.t <= 2 * sc.timing.guidance_period
    assert surfaced.t < 1000.0 < sc.info.time_limit


@pytest.mark.parametrize(("name", "target"), [("aligned_3d", (200.0, 600.0, 0.0)),
                                              ("target_700_100_2d", (1400.0, 0.0, 100.0))])
def test_a_mission_begun_at_the_surface_after_another_dives_from_there(
        name: str, target: tuple[float, float, float]) -> None:
    # the graph's simulator flies one mission after another: the last one ended on the climb
    # at the surface, and the glider held on it (4 periods more, as the guidance's end reached
    # a loaded simulator in a CI run) rose out of the water once the next began: halted
    m = build_mission(load_scenario(name))
    assert m.run().outcome == Outcome.REACHED
    loop, desc = m.loop, m.loop.description
    for _ in range(4):
        loop.step()
    assert loop.guidance.at_surface(desc.depth(loop.x))
    north, east, _ = desc.ned(loop.x)
    loop.mission_begins(loop.k, loop.x)
    loop.guidance.set_target(loop.t, target, loop.x)
    ned = []
    for _ in range(round(300.0 / loop.timing.control_period)):
        loop.step()
        ned.append(desc.ned(loop.x))
    depth = [d for _, _, d in ned]
    assert min(depth) >= -0.01 and max(depth) > 10.0
    # the dive starts where the glider surfaced, on the down glide of every mission's start
    np.testing.assert_allclose(ned[0], (north, east, 0.0), atol=0.01)


def test_the_first_mission_starts_from_the_scenario_initial_state() -> None:
    m = build_mission(load_scenario("aligned_3d"))
    x0 = m.loop.x
    m.loop.mission_begins(0, x0)  # sample 0: no mission before it
    m.loop.step()
    ref = build_mission(load_scenario("aligned_3d"))
    ref.loop.step()
    assert m.loop.x == ref.loop.x
