"""Moving water (docs/MODEL.md "Moving water"): Galilean invariance over whole missions,
RK4 convergence in a sheared, tidal current, the invariants of the relative-velocity
formulation, and the still-water path untouched."""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

import numpy as np
import pytest
from model_fixtures import CONFIG, SLOCUM
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from test_dynamics import ROGUE, _random_planar

from glider_ros.model.current import (
    CurrentConfig,
    ProfileCurrent,
    TidalCurrent,
    UniformCurrent,
    build_current,
)
from glider_ros.model.description import MODEL_3D, MODEL_PLANAR
from glider_ros.model.dynamics import (
    rhs3d,
    rhs3d_current,
    rhs_planar_current,
    state3d_from_planar,
)
from glider_ros.model.equilibria import straight_glide
from glider_ros.model.frames import rotation_matrix
from glider_ros.model.params import GliderConfigError, merge_parameter_files, section_to_dataclass
from glider_ros.model.scenario import load_scenario, scenario_from_parameters
from glider_ros.model.simulate import build_mission


@pytest.mark.parametrize(("scenario", "v_c"), [
    ("aligned_3d", (0.07, -0.12, 0.0)),
    ("target_700_100_2d", (0.15, 0.0, 0.0)),
])
def test_galilean_invariance_over_a_whole_mission(scenario: str,
                                                  v_c: tuple[float, float, float]) -> None:
    """Uniform steady current: relative motion = still-water motion (to the last bit, within
    1e-9), ground track = still track + v_c t to 1e-9 m + 1e-12 relative (the round-off of
    the position sums: 1.2e-9 m after 1380 m in 2D) over the whole mission."""
    sc = load_scenario(scenario)
    still = build_mission(sc).run()
    # toward a target fixed in the water: guidance flies the water frame (water_frame.py)
    moving_sc = dataclasses.replace(sc, current=CurrentConfig(
        kind="uniform", north=v_c[0], east=v_c[1], target_drifts=True))
    moving = build_mission(moving_sc).run()
    planar = sc.info.model == "planar"
    assert moving.complete and still.complete
    assert moving.x.shape == still.x.shape
    desc = MODEL_PLANAR if planar else MODEL_3D
    n_pos = desc.position.stop
    assert np.max(np.abs(moving.x[:, n_pos:] - still.x[:, n_pos:])) <= 1e-9
    drift = np.outer(moving.t, (v_c[0], v_c[2]) if planar else v_c)
    assert_allclose(moving.x[:, :n_pos], still.x[:, :n_pos] + drift, rtol=1e-12, atol=1e-9)
    # the ground track did move: this is no still-water run
    assert np.max(np.abs(moving.x[:, 0] - still.x[:, 0])) > 100.0
    # the metrics measure to where the drifting target is (updated each guidance period)
    for key in ("closest_approach_m", "surfacing_distance_m"):
        assert abs(moving.metrics[key] - still.metrics[key]) < 0.2, key


def test_zero_current_reproduces_still_water_exactly() -> None:
    """The moving-water path with v_c = 0 is the still-water path to the last bit."""
    sc = load_scenario("aligned_3d")
    sc = dataclasses.replace(sc, info=dataclasses.replace(sc.info, time_limit=300.0))
    still = build_mission(sc).run()
    zero = build_mission(dataclasses.replace(sc, current=CurrentConfig(kind="uniform"))).run()
    assert np.array_equal(still.x, zero.x)


def _sheared_tide() -> TidalCurrent:
    """Linear shear over the whole depth range (smooth) plus two constituents at periods
    short enough to matter over the test."""
    shear = ProfileCurrent((0.0, 1000.0), (0.05, -0.45), (-0.1, 0.9))
    return TidalCurrent(shear, (0.2, 0.1), (30.0, 120.0), (600.0, 250.0), (10.0, 70.0))


@pytest.mark.parametrize("scenario", ["aligned_3d", "target_700_100_2d"])
def test_rk4_order_in_a_sheared_tidal_current(scenario: str) -> None:
    """Closed loop through a linearly sheared current with two tidal constituents: halving
    the RK4 substep divides the error of the state after 300 s by ~16 (order 4). The shear
    spans all depths the glider visits: a profile's kink (its ends) would cost the order."""
    sc = load_scenario(scenario)
    planar = sc.info.model == "planar"
    cur = CurrentConfig(kind="profile", depths=(-100.0, 1000.0), profile_north=(0.05, -0.45),
                        profile_east=(0.0, 0.0) if planar else (-0.1, 0.9),
                        tide_amplitude=(0.2, 0.1),
                        tide_direction_deg=(0.0, 180.0) if planar else (30.0, 120.0),
                        tide_period=(600.0, 250.0), tide_phase_deg=(10.0, 70.0),
                        compensate=False)  # the dynamics' order, not guidance decisions
    sc = dataclasses.replace(sc, current=cur,
                             info=dataclasses.replace(sc.info, time_limit=300.0))

    def run(n: int) -> np.ndarray:
        return build_mission(sc, timing=dataclasses.replace(sc.timing, substeps=n)).run().x[-1]

    ref = run(32)
    errs = [np.max(np.abs(run(n) - ref)) for n in (1, 2, 4)]
    orders = [math.log2(a / b) for a, b in itertools.pairwise(errs)]
    assert errs[0] > 1e-7  # the current matters at this step
    assert all(3.7 < p < 4.3 for p in orders), (errs, orders)


def test_neutral_glider_at_rest_in_the_water_follows_the_water() -> None:
    """Invariant: a neutrally buoyant, trimmed glider at rest relative to the water (v_r = 0,
    Ω = 0, r_P = 0, m_0 = 0) stays so in any current and drifts along the water's path."""
    current = _sheared_tide()
    x0 = (5.0, -3.0, 40.0, 1.0, 0.0, 0.0, 0.0, *(0.0,) * 12, SLOCUM.m_b_neutral)
    x = MODEL_3D.step(x0, (0.0, 0.0, 0.0), 0.0, 0.0, 900.0, 900, SLOCUM, current)
    assert x[3:] == pytest.approx(x0[3:], abs=1e-15)

    def particle(t: float, p: np.ndarray) -> list[float]:
        return [*current.velocity(t, *p), 0.0]

    sol = solve_ivp(particle, (0.0, 900.0), x0[:3], rtol=1e-12, atol=1e-12)
    assert_allclose(x[:3], sol.y[:, -1], atol=1e-8)


@pytest.mark.parametrize("veh", [ROGUE, SLOCUM], ids=["rogue", "slocum"])
def test_planar_is_the_restriction_of_3d_in_moving_water(veh: Any) -> None:
    """In an along-track sheared tidal current the restricted 3D right-hand side is the
    planar one (1e-12 relative), as in still water."""
    current = TidalCurrent(ProfileCurrent((0.0, 200.0), (0.1, -0.3), (0.0, 0.0)),
                           (0.2,), (180.0,), (500.0,), (20.0,))
    rng = np.random.default_rng(12)
    for _ in range(500):
        x2, (u1, u3, u4) = _random_planar(rng)
        t = float(rng.uniform(0, 1000))
        d2 = rhs_planar_current(t, x2, u1, u3, u4, veh, current)
        x3 = state3d_from_planar(x2)
        d3 = rhs3d_current(t, x3, (u1, 0.0, u3), u4, veh, current)
        q0, q2, dq0, dq2 = x3[3], x3[5], d3[3], d3[5]
        projected = (d3[0], d3[2], 2.0 * (q0 * dq2 - q2 * dq0), d3[8], d3[10], d3[12],
                     d3[13], d3[15], d3[16], d3[18], d3[19])
        assert_allclose(projected, d2, rtol=1e-12, atol=1e-14)
        assert abs(d3[11]) < 1e-13 and abs(d3[7]) < 1e-13 and abs(d3[9]) < 1e-13


def test_water_acceleration_acts_as_apparent_gravity() -> None:
    """A uniform current accelerating at a (no shear): the relative dynamics are the
    still-water ones with g k replaced by g k − a on the net buoyancy and the movable mass
    (a vehicle with g' and a tilted frame would be the same; checked on the force terms)."""
    eq = straight_glide(SLOCUM, math.radians(-30.0), V=0.3, r_p3=0.04)
    x = eq.state3d((0.0, 0.0, 30.0), 0.7)
    tide = TidalCurrent(UniformCurrent(0.0, 0.0), (0.3,), (50.0,), (400.0,), (0.0,))
    t = 100.0
    a = tide.sample(t, 0.0, 0.0, 0.0).dv_dt
    d_still = rhs3d(t, x, (0.0, 0.0, 0.0), 0.0, SLOCUM)
    d_moving = rhs3d_current(t, x, (0.0, 0.0, 0.0), 0.0, SLOCUM, tide)
    rt_a = np.asarray(rotation_matrix(x[3:7])).T @ np.asarray([*a, 0.0])
    m0 = SLOCUM.excess_mass(x[19])
    masses = np.array([SLOCUM.m1, SLOCUM.m2, SLOCUM.m3])
    assert_allclose(np.array(d_moving[10:13]) - d_still[10:13], -m0 * rt_a / masses,
                    rtol=1e-10, atol=1e-16)
    r_p = np.array(x[13:16])
    torque = -SLOCUM.m_bar * np.cross(r_p, rt_a)
    assert_allclose(np.array(d_moving[7:10]) - d_still[7:10],
                    torque / np.array([SLOCUM.J1, SLOCUM.J2, SLOCUM.J3]), rtol=1e-10,
                    atol=1e-18)


@pytest.mark.parametrize(("keys", "words"), [
    ({"kind": "uniform", "north": 2.5, "east": 2.5}, "implausible"),
    ({"kind": "profile", "depths": [0.0, 10.0], "profile_north": [0.1],
      "profile_east": [0.0, 0.0]}, "same length"),
    ({"kind": "profile", "depths": [10.0, 0.0], "profile_north": [0.1, 0.1],
      "profile_east": [0.0, 0.0]}, "must increase"),
    ({"kind": "uniform", "tide_amplitude": [0.1], "tide_period": [100.0]}, "same length"),
    ({"kind": "tidal"}, "current.kind"),
    ({"kind": "gridded"}, "needs current.file"),
])
def test_bad_current_sections_are_refused(keys: dict[str, Any], words: str) -> None:
    with pytest.raises(GliderConfigError, match=words):
        section_to_dataclass(CurrentConfig, keys, "test.yaml", "current")


def test_fast_current_is_accepted_when_allowed() -> None:
    cfg = CurrentConfig(kind="uniform", north=3.5, allow_fast=True)
    assert cfg.peak_speed_bound() == pytest.approx(3.5)


def test_planar_refuses_a_cross_plane_current() -> None:
    merged = merge_parameter_files(CONFIG / "rogue_2d.yaml",
                                   CONFIG / "scenarios" / "target_700_100_2d.yaml")
    merged["current"] = {"kind": "uniform", "east": 0.1}
    with pytest.raises(GliderConfigError, match="x-z plane"):
        scenario_from_parameters(merged, "test")
    merged["current"] = {"kind": "uniform", "north": -0.1}
    assert scenario_from_parameters(merged, "test").current.north == -0.1


def test_velocities_along_a_track_are_the_samples_velocities() -> None:
    rng = np.random.default_rng(7)
    t = np.sort(rng.uniform(0.0, 3600.0, 50))
    pos = rng.uniform([-500.0, -500.0, 0.0], [500.0, 500.0, 200.0], (50, 3))
    for c in (UniformCurrent(0.07, -0.02), ProfileCurrent((0.0, 200.0), (0.1, -0.3), (0.0, 0.2)),
              TidalCurrent(UniformCurrent(0.01, 0.0), (0.3,), (50.0,), (400.0,), (0.0,))):
        v = c.velocities(t, pos)
        assert v.shape == (50, 2)
        assert np.array_equal(v, [c.velocity(ti, *p) for ti, p in zip(t, pos, strict=True)])
        assert c.velocities(t[:0], pos[:0]).shape == (0, 2)


def test_a_target_fixed_in_the_water_needs_a_uniform_current() -> None:
    """target_drifts: a water frame exists only for water that moves as one (no shear, no
    tide) and for guidance that sees the truth (not the navigator's estimate)."""
    with pytest.raises(GliderConfigError, match="target_drifts needs kind 'uniform'"):
        CurrentConfig(kind="profile", depths=(0.0,), profile_north=(0.1,), profile_east=(0.0,),
                      target_drifts=True)
    with pytest.raises(GliderConfigError, match="without a tide"):
        CurrentConfig(kind="uniform", north=0.1, tide_amplitude=(0.1,),
                      tide_direction_deg=(0.0,), tide_period=(600.0,), tide_phase_deg=(0.0,),
                      target_drifts=True)
    sc = load_scenario("crosscurrent_3d")  # flown on the navigator's estimate
    assert sc.navigation.estimate and sc.current is not None
    sc = dataclasses.replace(sc, current=dataclasses.replace(sc.current, target_drifts=True))
    with pytest.raises(GliderConfigError, match="not on the navigator's estimate"):
        build_mission(sc)


def test_scale_multiplies_an_analytic_source_not_its_tide() -> None:
    cfg = CurrentConfig(kind="profile", depths=(0.0, 200.0), profile_north=(0.1, -0.3),
                        profile_east=(0.0, 0.2), scale=0.5, tide_amplitude=(0.3,),
                        tide_direction_deg=(0.0,), tide_period=(400.0,), tide_phase_deg=(0.0,))
    scaled = build_current(cfg)
    source = build_current(dataclasses.replace(cfg, scale=1.0, tide_amplitude=None,
                                               tide_direction_deg=None, tide_period=None,
                                               tide_phase_deg=None))
    assert scaled is not None and source is not None
    n, e = source.velocity(0.0, 0.0, 0.0, 100.0)  # (-0.1, 0.1) m/s
    v = scaled.velocity(0.0, 0.0, 0.0, 100.0)  # the tide at t = 0: 0.3 m/s northward
    assert v == pytest.approx((0.5 * n + 0.3, 0.5 * e), abs=1e-15)
    assert (n, e) == pytest.approx((-0.1, 0.1), abs=1e-15)
    with pytest.raises(GliderConfigError, match="implausible"):
        CurrentConfig(kind="uniform", north=0.5, scale=7.0)
