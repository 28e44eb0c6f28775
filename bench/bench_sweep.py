"""Sweep benchmark (issue 16 "Must show"): 1,000 runs of ``aligned_3d`` with random targets
and uniform currents on an embedded Dask cluster (one worker per core), compiled loop; wall
time and aggregate simulated seconds per wall second, beside the scalar loop's figure (a few
of the same runs in this process, times the cores), and the per-run ratio of the compiled loop
to the scalar one on those runs and on one run of each thesis scenario.

Run: ``.venv/bin/python bench/bench_sweep.py [SAMPLES]`` (part of ``make bench``).
Aim: >= 30,000 simulated s per wall s (ten times the scalar per-core figure times the cores).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from glider_ros.model.fast import run_fast
from glider_ros.model.scenario import list_scenarios, load_scenario
from glider_ros.model.simulate import build_mission
from glider_ros.sweep.runner import execute
from glider_ros.sweep.spec import Sweep, load_sweep

AIM = 30_000.0
SCALAR_RUNS = 3
SWEEP = """
sweep:
  scenario: aligned_3d
  samples: {samples}
  seed: 2026
  loop: fast
parameters:
  target.position_ned: {{ring: {{center: [20.0, 20.0], radius: [300.0, 700.0],
                                 bearing_deg: [0.0, 360.0]}}}}
  current: {{speed: {{uniform: [0.0, 0.1]}}, direction_deg: {{uniform: [0.0, 360.0]}}}}
"""


def _per_run(sweep: Sweep, draws: list[tuple[tuple[float, ...], ...]]
             ) -> tuple[float, np.ndarray, np.ndarray]:
    """(simulated s, scalar s, compiled s) of the same runs, each built, flown and measured
    (metrics) in this process on one core, in wall and CPU time ((wall, CPU) pairs); the
    compiled loop warmed up first."""
    run_fast(build_mission(sweep.scenario_for(draws[0])))  # compile or load the cache
    sim = 0.0
    scalar, fast = np.zeros(2), np.zeros(2)
    for values in draws:
        t0 = np.array([time.perf_counter(), time.process_time()])
        res = build_mission(sweep.scenario_for(values)).run()
        t1 = np.array([time.perf_counter(), time.process_time()])
        res_fast = run_fast(build_mission(sweep.scenario_for(values)))
        fast += np.array([time.perf_counter(), time.process_time()]) - t1
        scalar += t1 - t0
        sim += res.metrics["sim_time_s"]
        assert res_fast.metrics["sim_time_s"] == res.metrics["sim_time_s"]
    return sim, scalar, fast


def _thesis_ratios() -> list[tuple[str, float, float]]:
    """(scenario, scalar CPU s, compiled CPU s) of one run of each thesis scenario (still
    water, no battery limit, the true state: what the compiled twin flies), built, flown and
    measured in this process (CPU time: a loaded machine does not move it)."""
    out = []
    for name in list_scenarios():
        sc = load_scenario(name)
        if sc.current is not None or sc.energy.end_below > 0.0 or sc.navigation.onboard:
            continue
        run_fast(build_mission(sc))  # this guidance kind compiled or loaded
        t0 = time.process_time()
        build_mission(sc).run()
        t1 = time.process_time()
        run_fast(build_mission(sc))
        out.append((name, t1 - t0, time.process_time() - t1))
    return out


def main() -> int:
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    cores = os.cpu_count() or 1
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "bench_sweep.yaml"
        f.write_text(SWEEP.format(samples=samples))
        sweep = load_sweep(f)
        draws = sweep.draws()
        thesis = _thesis_ratios()
        sim, per_scalar, per_fast = _per_run(sweep, draws[:SCALAR_RUNS])
        scalar = sim / per_scalar[0]
        t0 = time.perf_counter()
        out = execute(sweep, Path(tmp) / "out", workers=cores)
        total_wall = time.perf_counter() - t0
        s = out.summary
    agg = s["sim_time_total_s"] / total_wall
    print(f"sweep: {s['runs']} runs of aligned_3d (random targets 300-700 m, currents 0-0.1 "
          f"m/s), {cores} worker processes, compiled loop")
    print(f"  outcomes {s['outcomes']}, success {s['success_rate']:.3f} "
          f"(95 % {s['success_rate_ci95'][0]:.3f}-{s['success_rate_ci95'][1]:.3f})")
    print(f"  wall {total_wall:.1f} s (cluster start, compile or cache load, runs, results); "
          f"{s['sim_time_total_s']:.0f} simulated s")
    print(f"  aggregate: {agg:,.0f} simulated s per wall s (aim >= {AIM:,.0f}); runs alone "
          f"{s['sim_per_wall_s']:,.0f}")
    print(f"  the workers' CPU: {s['worker_cpu_time_s']:.1f} s, "
          f"{s['sim_per_worker_cpu_s']:,.0f} simulated s per CPU s (x{cores} = "
          f"{s['sim_per_worker_cpu_s'] * cores:,.0f}: the runs alone on idle cores)")
    print(f"  scalar loop: {scalar:,.0f} simulated s per wall s on one core "
          f"({SCALAR_RUNS} of the same runs), x{cores} cores = {scalar * cores:,.0f}; "
          f"sweep / that = {agg / (scalar * cores):.1f}x")
    (ws, cs), (wf, cf) = per_scalar / SCALAR_RUNS * 1e3, per_fast / SCALAR_RUNS * 1e3
    print(f"  per run (build, fly, metrics; {SCALAR_RUNS} of the runs, one core): scalar "
          f"{cs:,.0f} ms CPU ({ws:,.0f} wall), compiled {cf:,.1f} ms CPU ({wf:,.1f} wall): "
          f"{cs / cf:.1f}x in CPU, {ws / wf:.1f}x in wall (aim >= 10x)")
    print("  per run on the thesis scenarios, CPU, scalar / compiled: " + ", ".join(
        f"{n} {a * 1e3:,.0f} / {b * 1e3:,.1f} ms = {a / b:.0f}x" for n, a, b in thesis))
    print(f"  load average: {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end, on "
          f"{cores} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
