"""Closed-loop benchmark: real-time factor of every scenario, eigenvalues of the closed loop
at each guidance equilibrium (continuous and sampled at the control period), and a profile
of the 3D aligned mission.

Run: ``.venv/bin/python bench/bench_closed_loop.py`` (part of ``make bench``).
Target (issue 4): real-time factor >= 1000x for ``aligned_3d``.
"""

from __future__ import annotations

import cProfile
import io
import math
import pstats
import time

import numpy as np

from glider_ros.model.control import closed_loop_eigenvalues
from glider_ros.model.guidance import GlideMode
from glider_ros.model.scenario import list_scenarios, load_scenario
from glider_ros.model.simulate import build_glide_set, build_mission, equilibrium_setpoints

TARGET_RTF_3D = 1000.0
LABELS = {GlideMode.DOWN: "down", GlideMode.UP: "up", GlideMode.SPIRAL_UP: "spiral"}


def real_time_factors() -> None:
    print("real-time factor (simulated s per wall s, and per CPU s of this process, which "
          "neighbours' load\n  does not inflate; RK4 at the configured timing):")
    print(f"  {'scenario':<20} {'sim s':>8} {'wall s':>8} {'RTF':>8} {'RTF cpu':>8}  "
          f"{'periods/s':>10}  key figures")
    for name in list_scenarios():
        sc = load_scenario(name)
        mission = build_mission(sc)
        t0, c0 = time.perf_counter(), time.process_time()
        res = mission.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        m = res.metrics
        sim = m["sim_time_s"]
        figs = []
        for key in ("closest_approach_m", "surfacing_distance_m", "mission_time_s",
                    "turn_time_s", "depth_overshoot_m"):
            if m.get(key) is not None:
                figs.append(f"{key}={m[key]:.3f}")
        if "switches" in m:
            s = m["switches"][0]
            figs.append(f"settle={s['settling_time_s']:.1f}s dr_P1={s['r_p1_change_m']:.4f}m")
        flag = ""
        if name == "aligned_3d":
            flag = "  OK" if sim / wall >= TARGET_RTF_3D else f"  BELOW {TARGET_RTF_3D:.0f}x"
        print(f"  {name:<20} {sim:8.0f} {wall:8.2f} {sim / wall:8.0f} {sim / cpu:8.0f}  "
              f"{len(res.t) / wall:10.0f}  {' '.join(figs)}{flag}")


def eigenvalues() -> None:
    print("\nclosed-loop eigenvalues at the guidance equilibria (thesis §3.3):")
    for name in ("target_700_100_2d", "aligned_3d"):
        sc = load_scenario(name)
        gs = build_glide_set(sc.vehicle, sc.guidance, sc.info.model)
        period = sc.timing.control_period
        for mode, eq, sp in equilibrium_setpoints(gs, sc.info.model, sc.guidance.heading_gain):
            label = LABELS[mode]
            hold = sp.hold_heading
            x = eq.state_planar() if sc.info.model == "planar" else eq.state3d()
            cont, disc = closed_loop_eigenvalues(sc.vehicle, sc.control, sc.info.model, x, sp,
                                                 period, sc.timing.substeps)
            extra = ""
            if eq.kind == "spiral":
                extra = (f", roll {math.degrees(eq.phi):.1f} deg, radius {eq.radius:.1f} m, "
                         f"period {eq.period:.0f} s")
            print(f"  {name} {label} glide (xi {math.degrees(eq.xi):+.0f} deg, m_b "
                  f"{eq.m_b:.4f} kg, V {eq.V:.3f} m/s{extra}"
                  f"{', heading hold' if hold else ''}):")
            print(f"    continuous: max Re = {cont.real.max():+.5f} rad/s")
            print("      " + " ".join(f"{c.real:+.4f}{c.imag:+.4f}j"
                                      for c in sorted(cont, key=lambda c: (c.real, c.imag))))
            print(f"    sampled at T = {period} s: max |mu| = {np.abs(disc).max():.6f}")


def period_margin() -> None:
    print("\n3D sampled-data stability vs control period (max |mu| over down/up/spiral, "
          "RK4 x4 per period):")
    sc = load_scenario("aligned_3d")
    gs = build_glide_set(sc.vehicle, sc.guidance, "3d")
    for period in (0.05, 0.1, 0.15, 0.2, 0.3):
        worst = []
        for mode, eq, sp in equilibrium_setpoints(gs, "3d", sc.guidance.heading_gain):
            _, disc = closed_loop_eigenvalues(sc.vehicle, sc.control, "3d", eq.state3d(), sp,
                                              period, 4)
            worst.append(f"{mode.name} {np.abs(disc).max():.6f}")
        print(f"  T = {period:4.2f} s: " + ", ".join(worst))


def profile() -> None:
    print("\nprofile of aligned_3d (cProfile, top 12 by internal time):")
    mission = build_mission(load_scenario("aligned_3d"))
    prof = cProfile.Profile()
    prof.enable()
    mission.run()
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(12)
    lines = [ln for ln in out.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if "ncalls" in ln)
    for ln in lines[start - 1:]:
        print("  " + ln)


if __name__ == "__main__":
    real_time_factors()
    eigenvalues()
    period_margin()
    profile()
