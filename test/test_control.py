# ruff: noqa: N806  (thesis symbols F, Z)
"""Feedback-linearizing controller (thesis §3.2–3.3): F and Z in closed form against the model,
r̈_P = ω, outer loop, heading law, actuator limits, closed-loop stability."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from model_fixtures import ROGUE, SLOCUM
from numpy.testing import assert_allclose

from glider_ros.model.control import (
    ControlConfig,
    Controller,
    closed_form_fz3d,
    closed_form_fz_planar,
    closed_loop_eigenvalues,
    state3d_from_parts,
    state_planar_from_parts,
)
from glider_ros.model.dynamics import (
    mass_accel_affine3d,
    mass_accel_affine_planar,
    r_p_dot3d,
    rhs3d,
    rhs_planar,
)
from glider_ros.model.frames import quat_from_euler
from glider_ros.model.guidance import GlideMode, Setpoint
from glider_ros.model.params import GliderConfigError, section_to_dataclass
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_glide_set, build_mission, equilibrium_setpoints

VEH3 = SLOCUM
VEH2 = ROGUE


def _random_state3d(rng: np.random.Generator) -> tuple[float, ...]:
    q = quat_from_euler(*rng.uniform(-1.0, 1.0, 3))
    return (*rng.uniform(-10, 10, 3), *q, *rng.uniform(-0.2, 0.2, 3),
            rng.uniform(0.1, 0.8), *rng.uniform(-0.1, 0.1, 2), *rng.uniform(-0.05, 0.05, 3),
            *rng.uniform(-2.0, 2.0, 3), rng.uniform(0.5, 1.5))  # fmt: skip


def _random_planar(rng: np.random.Generator) -> tuple[float, ...]:
    return (*rng.uniform(-10, 10, 2), rng.uniform(-0.8, 0.8), rng.uniform(-0.2, 0.2),
            rng.uniform(0.1, 0.5), rng.uniform(-0.1, 0.1), *rng.uniform(-0.05, 0.05, 2),
            *rng.uniform(-1.0, 1.0, 2), rng.uniform(0.5, 1.5))  # fmt: skip


def _rddot3d(x: tuple[float, ...], u: tuple[float, float, float]) -> np.ndarray:
    """Movable-mass acceleration of the integrated model: d/dt of eq. 2.7 from rhs3d."""
    d = rhs3d(0.0, x, u, 0.0, VEH3)
    w, r, rd = np.array(x[7:10]), np.array(x[13:16]), np.array(d[13:16])
    return (np.array(u) / VEH3.m_bar - np.array(d[10:13]) - np.cross(d[7:10], r)
            - np.cross(w, rd))  # fmt: skip


def _rddot_planar(x: tuple[float, ...], u1: float, u3: float) -> np.ndarray:
    d = rhs_planar(0.0, x, u1, u3, 0.0, VEH2)
    w2, r1, r3 = x[3], x[6], x[7]
    return np.array([
        u1 / VEH2.m_bar - d[4] - d[7] * w2 - r3 * d[3],  # eq. 3.24
        u3 / VEH2.m_bar - d[5] + d[6] * w2 + r1 * d[3],  # eq. 3.25
    ])


@pytest.mark.parametrize("seed", range(20))
def test_closed_form_fz3d_matches_model_affine_dependence(seed: int) -> None:
    x = _random_state3d(np.random.default_rng(seed))
    Z, F = closed_form_fz3d(x, VEH3)
    # Z is r̈_P at u = 0; column j of F is r̈_P(e_j) − r̈_P(0) (r̈_P is affine in u)
    z0 = _rddot3d(x, (0.0, 0.0, 0.0))
    cols = [_rddot3d(x, tuple(float(c) for c in e)) - z0 for e in np.eye(3)]
    assert_allclose(Z, z0, rtol=1e-10, atol=1e-12)
    assert_allclose(np.array(F), np.column_stack(cols), rtol=1e-9, atol=1e-12)
    Zm, Fm = mass_accel_affine3d(x, VEH3)
    assert_allclose(Z, Zm, rtol=1e-10, atol=1e-13)
    assert_allclose(F, Fm, rtol=1e-13)


@pytest.mark.parametrize("seed", range(20))
def test_closed_form_fz_planar_matches_model(seed: int) -> None:
    x = _random_planar(np.random.default_rng(seed))
    Z, F = closed_form_fz_planar(x, VEH2)
    z0 = _rddot_planar(x, 0.0, 0.0)
    c1 = _rddot_planar(x, 1.0, 0.0) - z0
    c3 = _rddot_planar(x, 0.0, 1.0) - z0
    assert_allclose(Z, z0, rtol=1e-10, atol=1e-12)
    assert_allclose(np.array(F), np.column_stack([c1, c3]), rtol=1e-9, atol=1e-12)
    Zm, Fm = mass_accel_affine_planar(x, VEH2)
    assert_allclose(Z, Zm, rtol=1e-10, atol=1e-13)
    assert_allclose(F, Fm, rtol=1e-13)


def test_planar_z_has_the_notes_item1_term() -> None:
    """The −Ω2 (r_P1 P_P1 + r_P3 P_P3) pitch term changes Z (dropping it breaks the match)."""
    x = _random_planar(np.random.default_rng(7))
    Z, _ = closed_form_fz_planar(x, VEH2)
    term = -x[3] * (x[6] * x[8] + x[7] * x[9]) / VEH2.J2
    assert abs(term) > 1e-6
    assert_allclose(Z[0], _rddot_planar(x, 0.0, 0.0)[0], rtol=1e-10)


@pytest.fixture(scope="module")
def aligned_run():  # one 3D closed-loop run, 600 s of the aligned mission
    sc = load_scenario("aligned_3d")
    sc = dataclasses.replace(sc, info=dataclasses.replace(sc.info, time_limit=600.0))
    return build_mission(sc).run()


def test_feedback_linearization_exact_along_3d_run(aligned_run) -> None:
    res = aligned_run
    worst = 0.0
    for i in range(0, len(res.t), 7):
        x = tuple(res.x[i])
        acc = _rddot3d(x, tuple(res.u[i]))
        worst = max(worst, float(np.max(np.abs(acc - res.omega[i]))))
    assert worst < 1e-9, worst


def test_feedback_linearization_exact_along_2d_run() -> None:
    res = build_mission(load_scenario("switch_2d")).run()
    err = [np.max(np.abs(_rddot_planar(tuple(x), u[0], u[2]) - om[[0, 2]]))
           for x, u, om in zip(res.x, res.u, res.omega, strict=True)]
    assert max(err) < 1e-9


def test_outer_loop_pd_and_ballast_p() -> None:
    cfg = load_scenario("aligned_3d").control
    ctrl = Controller(VEH3, cfg, "3d")
    x = _random_state3d(np.random.default_rng(3))
    sp = Setpoint(GlideMode.DOWN, -0.5, (0.01, 0.0, 0.04), 1.2)
    cmd = ctrl.command(x, sp)
    rd = r_p_dot3d(x, VEH3)
    expect = [-cfg.K_p1 * (x[13] - 0.01) - cfg.K_d1 * rd[0],  # eq. 3.34
              -cfg.K_p2 * (x[14] - 0.0) - cfg.K_d2 * rd[1],
              -cfg.K_p3 * (x[15] - 0.04) - cfg.K_d3 * rd[2]]
    assert_allclose(cmd.omega, expect, rtol=1e-14)
    assert cmd.u4 == pytest.approx(-cfg.K_pm * (x[19] - 1.2), rel=1e-14)  # eq. 3.33


def test_heading_law_sign_flips_on_upward_legs_and_is_limited() -> None:
    cfg = load_scenario("aligned_3d").control
    ctrl = Controller(VEH3, cfg, "3d")
    x = list(_random_state3d(np.random.default_rng(4)))
    x[3:7] = quat_from_euler(0.0, -0.5, 0.0)
    down = Setpoint(GlideMode.DOWN, -0.5, (0.0, 0.0, 0.04), 1.0, 0.1, True, 0.02)
    up = dataclasses.replace(down, mode=GlideMode.UP, xi_d=0.5)
    assert ctrl.command(x, down).r_p_d[1] == pytest.approx(0.002, rel=1e-12)
    assert ctrl.command(x, up).r_p_d[1] == pytest.approx(-0.002, rel=1e-12)
    # wrap: ψ_d − ψ = 350° is −10°; a large error saturates at heading_r_p2_max
    wrapped = dataclasses.replace(down, psi_d=math.radians(350.0))
    assert ctrl.command(x, wrapped).r_p_d[1] == pytest.approx(-0.02 * math.radians(10.0))
    big = dataclasses.replace(down, psi_d=3.0)
    assert ctrl.command(x, big).r_p_d[1] == pytest.approx(cfg.heading_r_p2_max)


def test_actuator_limits_clip_setpoint_and_pump_rate() -> None:
    cfg = load_scenario("limited_3d").control
    assert cfg.limit_actuators
    ctrl = Controller(VEH3, cfg, "3d")
    x = list(_random_state3d(np.random.default_rng(5)))
    x[19] = 1.0
    sp = Setpoint(GlideMode.DOWN, -0.5, (0.2, -0.1, 0.04), 5.0)
    cmd = ctrl.command(x, sp)
    assert cmd.r_p_d[:2] == (cfg.r_p1_max, -cfg.r_p2_max)
    assert cmd.u4 == pytest.approx(min(cfg.pump_rate_max, cfg.K_pm * (cfg.m_b_max - 1.0)))
    x[19] = cfg.m_b_max + 0.01  # beyond capacity (m_bd is clipped): pump back, rate-limited
    assert ctrl.command(x, sp).u4 == pytest.approx(-cfg.K_pm * 0.01)
    x[19] = cfg.m_b_min - 1.0
    assert ctrl.command(x, sp).u4 == cfg.pump_rate_max
    off = Controller(VEH3, dataclasses.replace(cfg, limit_actuators=False), "3d")
    assert off.command(x, sp).r_p_d[:2] == (0.2, -0.1)


def test_control_config_errors_name_the_key() -> None:
    with pytest.raises(GliderConfigError, match=r"f\.yaml: control\.K_pm: must be > 0"):
        section_to_dataclass(ControlConfig, {"K_p1": 1.0, "K_d1": 1.0, "K_p2": 1.0,
                                             "K_d2": 1.0, "K_p3": 1.0, "K_d3": 1.0,
                                             "K_pm": 0.0}, "f.yaml", "control")
    with pytest.raises(GliderConfigError, match="m_b_min"):
        dataclasses.replace(load_scenario("aligned_3d").control, m_b_min=2.0, m_b_max=1.0)


def test_state_from_parts_round_trip() -> None:
    x = _random_state3d(np.random.default_rng(6))
    rd = r_p_dot3d(x, VEH3)
    y = state3d_from_parts(x[0:3], x[3:7], x[7:10], x[10:13], x[13:16], rd, x[19], VEH3)
    assert_allclose(y, x, rtol=1e-13, atol=1e-15)
    p = _random_planar(np.random.default_rng(6))
    rd1 = p[8] / VEH2.m_bar - p[4] - p[7] * p[3]
    rd3 = p[9] / VEH2.m_bar - p[5] + p[6] * p[3]
    y2 = state_planar_from_parts(*p[:8], rd1, rd3, p[10], VEH2)
    assert_allclose(y2, p, rtol=1e-13, atol=1e-15)


def _guidance_equilibria(name: str):
    sc = load_scenario(name)
    gs = build_glide_set(sc.vehicle, sc.guidance, sc.info.model)
    return [(sc, mode.name, eq.state_planar() if sc.info.model == "planar" else eq.state3d(), sp)
            for mode, eq, sp in equilibrium_setpoints(gs, sc.info.model,
                                                      sc.guidance.heading_gain)]


@pytest.mark.parametrize(
    ("sc", "label", "x", "sp"),
    _guidance_equilibria("target_700_100_2d") + _guidance_equilibria("aligned_3d"),
    ids=lambda v: v if isinstance(v, str) else "",
)
def test_closed_loop_stable_at_guidance_equilibria(sc, label, x, sp) -> None:
    cont, disc = closed_loop_eigenvalues(sc.vehicle, sc.control, sc.info.model, x, sp,
                                         sc.timing.control_period, sc.timing.substeps)
    assert cont.real.max() < -1e-3, (label, cont)
    assert np.abs(disc).max() < 1.0 - 1e-4, (label, disc)
    # the slowest mode is far below the sampling rate: its multiplier is e^{λT}
    slowest = math.exp(cont.real.max() * sc.timing.control_period)
    assert np.abs(disc).max() == pytest.approx(slowest, abs=2e-3)
