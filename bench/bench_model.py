"""Speed of the per-step path: µs per right-hand side, per RK4 step and per control command.

Run: ``.venv/bin/python bench/bench_model.py`` (``make bench`` runs every bench script).
Best of 5 repeats, so the figure is the machine's, not the neighbours' load.
"""

from __future__ import annotations

import math
import timeit
from collections.abc import Callable
from pathlib import Path

from glider_ros.model.control import Controller
from glider_ros.model.dynamics import mass_accel_affine3d, rhs3d, rhs_planar
from glider_ros.model.equilibria import spiral_glide, straight_glide
from glider_ros.model.guidance import GlideMode, Setpoint
from glider_ros.model.integrate import step3d, step_planar
from glider_ros.model.params import load_vehicle
from glider_ros.model.scenario import load_scenario

CONFIG = Path(__file__).resolve().parent.parent / "config"


def _us(fn: Callable[[], object], number: int) -> float:
    """Best-of-5 wall time per call in microseconds."""
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6


def main() -> None:
    """Print the figures."""
    slocum = load_vehicle(CONFIG / "slocum_3d.yaml")
    rogue = load_vehicle(CONFIG / "rogue_2d.yaml")
    sc = load_scenario("aligned_3d")
    period, substeps = sc.timing.control_period, sc.timing.substeps
    x3 = spiral_glide(slocum, math.radians(30.0), phi=math.radians(20.0), V=0.3).state3d()
    x2 = straight_glide(rogue, math.radians(-30.0), V=0.3).state_planar()
    u = (0.01, 0.002, -0.003)
    ctrl = Controller(sc.vehicle, sc.control, "3d")
    sp = Setpoint(GlideMode.UP, math.radians(30.0), (0.0, 0.0, 0.04), 0.96, 0.1, True, 0.02)
    rows = [
        ("rhs3d (SLOCUM spiral state)", _us(lambda: rhs3d(0.0, x3, u, 0.0, slocum), 20000)),
        ("rhs_planar (ROGUE)", _us(lambda: rhs_planar(0.0, x2, 0.01, -0.003, 0.0, rogue),
                                   20000)),
        ("step3d, 1 RK4 substep", _us(lambda: step3d(x3, u, 0.0, 0.05, 1, slocum), 5000)),
        (f"step3d, control period {period} s / {substeps} substep(s)",
         _us(lambda: step3d(x3, u, 0.0, period, substeps, slocum), 3000)),
        ("step_planar, 1 RK4 substep",
         _us(lambda: step_planar(x2, 0.01, -0.003, 0.0, 0.05, 1, rogue), 5000)),
        ("Controller.command, 3D with heading hold",
         _us(lambda: ctrl.command(x3, sp), 10000)),
        ("mass_accel_affine3d (Z, F of eq. 3.16)",
         _us(lambda: mass_accel_affine3d(x3, slocum), 10000)),
    ]
    print("glider model, microseconds per call (best of 5)")
    for name, us in rows:
        print(f"  {name:44s} {us:8.2f} us")
    per_hour = (rows[3][1] + rows[5][1]) * 3600.0 / period * 1e-6
    print(f"  => 1 h of simulated 3D flight ({period} s control period, {substeps} substep(s), "
          f"step + command): {per_hour:.2f} s of CPU")


if __name__ == "__main__":
    main()
