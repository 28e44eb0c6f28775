"""Sweep benchmark (issue 16 "Must show"): 1,000 runs of ``aligned_3d`` with random targets
and uniform currents on an embedded Dask cluster (one worker per core), compiled loop; wall
time and aggregate simulated seconds per wall second, beside the scalar loop's figure (a few
of the same runs in this process, times the cores), and the per-run ratio of the compiled loop
to the scalar one on those runs.

Run: ``.venv/bin/python bench/bench_sweep.py [SAMPLES]`` (part of ``make bench``).
Aim: >= 30,000 simulated s per wall s (ten times the scalar per-core figure times the cores).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from glider_ros.model.fast import run_fast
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
             ) -> tuple[float, float, float]:
    """(simulated s, scalar wall s, compiled wall s) of the same runs, each built, flown and
    measured (metrics) in this process on one core; the compiled loop warmed up first."""
    run_fast(build_mission(sweep.scenario_for(draws[0])))  # compile or load the cache
    sim = scalar = fast = 0.0
    for values in draws:
        t0 = time.perf_counter()
        res = build_mission(sweep.scenario_for(values)).run()
        t1 = time.perf_counter()
        res_fast = run_fast(build_mission(sweep.scenario_for(values)))
        fast += time.perf_counter() - t1
        scalar += t1 - t0
        sim += res.metrics["sim_time_s"]
        assert res_fast.metrics["sim_time_s"] == res.metrics["sim_time_s"]
    return sim, scalar, fast


def main() -> int:
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    cores = os.cpu_count() or 1
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "bench_sweep.yaml"
        f.write_text(SWEEP.format(samples=samples))
        sweep = load_sweep(f)
        draws = sweep.draws()
        sim, wall, wall_fast = _per_run(sweep, draws[:SCALAR_RUNS])
        scalar = sim / wall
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
    print(f"  per run (build, fly, metrics; {SCALAR_RUNS} runs, one core): scalar "
          f"{wall / SCALAR_RUNS * 1e3:,.0f} ms, compiled {wall_fast / SCALAR_RUNS * 1e3:,.1f} ms: "
          f"{wall / wall_fast:.1f}x (aim >= 10x)")
    print(f"  load average: {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end, on "
          f"{cores} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
