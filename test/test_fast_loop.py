"""The compiled closed loop against the scalar reference (issue 16 "Must show"): the thesis
scenarios and random sweep samples give the same closest approach and surfacing point (within
1e-6 m) and the same events at the same steps."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from model_fixtures import scenario_run

from glider_ros.model.fast import FastLoopUnsupportedError, run_fast
from glider_ros.model.scenario import list_scenarios, load_scenario
from glider_ros.model.simulate import MissionResult, build_mission
from glider_ros.sweep.spec import load_sweep

TOL_M = 1e-6


def _close(a: object, b: object) -> bool:
    if isinstance(a, str):
        return a == b
    return bool(np.allclose(np.asarray(b, float), np.asarray(a, float), atol=TOL_M, rtol=0.0))


def assert_same_mission(ref: MissionResult, fast: MissionResult) -> None:
    """Events (time, kind, figures) equal; closest approach, surfacing point within 1e-6 m."""
    assert [(e.t, e.kind) for e in fast.events] == [(e.t, e.kind) for e in ref.events]
    for a, b in zip(ref.events, fast.events, strict=True):
        assert a.data.keys() == b.data.keys(), a.kind
        for k, v in a.data.items():
            assert _close(v, b.data[k]), (a.kind, k, v, b.data[k])
    assert fast.complete == ref.complete
    assert fast.t.shape == ref.t.shape and np.array_equal(fast.mode, ref.mode)
    m, n = ref.metrics, fast.metrics
    for key in ("closest_approach_m", "surfacing_distance_m", "mission_time_s"):
        if m.get(key) is None:
            assert n.get(key) is None, key
        else:
            assert abs(n[key] - m[key]) <= TOL_M, (key, m[key], n[key])
    for key in ("closest_approach_point_ned", "surfacing_point_ned"):
        if m.get(key) is not None:
            assert np.abs(np.subtract(n[key], m[key])).max() <= TOL_M, key
    assert np.abs(fast.x - ref.x).max() < 1e-6


#: the thesis' scenarios: still water (a gridded field is the scalar loop's alone), no
#: battery limit (the scalar loop's alone too)
THESIS = [n for n in list_scenarios() if load_scenario(n).current is None
          and load_scenario(n).energy.end_below == 0.0]


@pytest.mark.parametrize("name", THESIS)
def test_thesis_scenarios_fast_equals_scalar(name: str) -> None:
    ref = scenario_run(name)
    fast = run_fast(build_mission(load_scenario(name)))
    assert_same_mission(ref, fast)
    assert fast.metrics.keys() == ref.metrics.keys()


SAMPLE_SWEEP = """
sweep:
  scenario: {scenario}
  samples: 3
  seed: 5
parameters:
{parameters}
"""


@pytest.mark.parametrize("scenario, parameters", [
    ("aligned_3d", "  target.position_ned: {ring: {center: [20.0, 20.0], radius: [80.0, 160.0]}}\n"
                   "  initial.yaw_offset_deg: {uniform: [-90.0, 90.0]}\n"
                   "  vehicle.K_D: {uniform: [0.9, 1.1], relative: true}\n"
                   "  current: {speed: {uniform: [0.02, 0.15]}, direction_deg: "
                   "{uniform: [0.0, 360.0]}}\n"),
    ("target_700_100_2d", "  target.position_ned: {box: {north: [150.0, 250.0], "
                          "depth: [20.0, 60.0]}}\n"
                          "  vehicle.K_L: {uniform: [0.9, 1.1], relative: true}\n"
                          "  current: {speed: {uniform: [0.0, 0.1]}, direction_deg: "
                          "{choice: [0.0, 180.0]}}\n"),
    ("aligned_3d", "  target.position_ned: {ring: {center: [20.0, 20.0], radius: [150.0, 200.0],"
                   " bearing_deg: [0.0, 30.0]}}\n"
                   "  current: {speed: {uniform: [0.3, 0.4]}, direction_deg: "
                   "{uniform: [180.0, 210.0]}}\n  # against\n"),  # unreachable
])
def test_random_sweep_samples_fast_equals_scalar(tmp_path: Path, scenario: str,
                                                 parameters: str) -> None:
    f = tmp_path / "s.yaml"
    f.write_text(SAMPLE_SWEEP.format(scenario=scenario, parameters=parameters))
    sweep = load_sweep(f)
    for values in sweep.draws():
        sc = sweep.scenario_for(values)
        ref = build_mission(sc).run()
        assert_same_mission(ref, run_fast(build_mission(sc)))
        if "against" in parameters:
            assert "unreachable_against_current" in {e.kind for e in ref.events}


def test_fast_loop_refuses_what_it_does_not_model(tmp_path: Path) -> None:
    with pytest.raises(FastLoopUnsupportedError, match="RK4 only"):
        run_fast(build_mission(load_scenario("switch_2d"), integrator="dop853"))
    f = tmp_path / "s.yaml"
    f.write_text(SAMPLE_SWEEP.format(scenario="aligned_3d",
                                     parameters="  initial.yaw_offset_deg: {value: 0.0}\n"))
    sweep = load_sweep(f)
    merged = sweep.merged_for(sweep.draws()[0])
    merged["current"] = {"kind": "profile", "depths": [0.0, 50.0], "profile_north": [0.0, 0.1],
                         "profile_east": [0.0, 0.0]}
    from glider_ros.model.scenario import scenario_from_parameters

    with pytest.raises(FastLoopUnsupportedError, match="uniform steady current only"):
        run_fast(build_mission(scenario_from_parameters(merged, "profile")))


def test_time_limit_ends_the_fast_run_like_the_scalar() -> None:
    sc = load_scenario("aligned_3d")
    sc = dataclasses.replace(sc, info=dataclasses.replace(sc.info, time_limit=300.0))
    ref, fast = build_mission(sc).run(), run_fast(build_mission(sc))
    assert not ref.complete and not fast.complete
    assert len(fast.t) == math.floor(300.0 / sc.timing.control_period + 1e-9)
    assert_same_mission(ref, fast)


def test_fast_loop_refuses_onboard_navigation() -> None:
    for name in list_scenarios():
        mission = build_mission(load_scenario(name))
        if mission.loop.onboard is not None or mission.loop.surface is not None:
            with pytest.raises(FastLoopUnsupportedError, match="true state only"):
                run_fast(mission)
            return
    pytest.fail("no scenario flies onboard navigation")


_SECOND_PROCESS = """
import dataclasses
from glider_ros.model.fast import kernels, run_fast
from glider_ros.model.fast.cache import is_compiled
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission
cached = is_compiled()
sc = load_scenario("aligned_3d")
run_fast(build_mission(dataclasses.replace(sc, info=dataclasses.replace(sc.info, time_limit=2.0))))
st = kernels.run_loop.stats
print(cached, sum(st.cache_hits.values()), sum(st.cache_misses.values()))
"""


def test_a_second_process_loads_the_compiled_loop_from_the_disk_cache() -> None:
    """Once compiled (here, by this module's runs), the loop is in numba's on-disk cache: a
    new process (the next sweep) finds it there (what glider-sweep checks before it says
    "compiling") and loads it, no compile (a cache miss)."""
    import subprocess
    import sys

    from glider_ros.model.fast.cache import cache_directory, is_compiled

    sc = load_scenario("aligned_3d")
    run_fast(build_mission(dataclasses.replace(sc, info=dataclasses.replace(sc.info,
                                                                            time_limit=2.0))))
    assert is_compiled() and cache_directory() is not None
    assert any(Path(cache_directory()).glob("kernels.run_loop-*.nbi"))
    done = subprocess.run([sys.executable, "-c", _SECOND_PROCESS], capture_output=True,
                          text=True, timeout=300, check=True)
    assert done.stdout.split() == ["True", "1", "0"], done.stdout + done.stderr
