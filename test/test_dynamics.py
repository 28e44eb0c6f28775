"""3D and vertical-plane right-hand sides: restriction, invariants, frames, affine mass form."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from model_fixtures import ROGUE as ROGUE_2D
from model_fixtures import SLOCUM
from numpy.testing import assert_allclose

from glider_ros.model import frames
from glider_ros.model.dynamics import (
    N_STATE_3D,
    hydrodynamics,
    mass_accel_affine3d,
    mass_accel_affine_planar,
    momentum_from_rate,
    planar_from_state3d,
    r_p_dot3d,
    rhs3d,
    rhs3d_array,
    rhs_planar,
    state3d_from_planar,
)
from glider_ros.model.params import Vehicle

# ROGUE has no lateral coefficients; any positive values must leave the plane untouched.
ROGUE = dataclasses.replace(ROGUE_2D, K_beta=7.0, K_MY=3.0,
                            K_MR=2.0, K_q1=1.5, K_q3=2.5, K_q2=4.0)
LATERAL = (1, 4, 6, 7, 9, 11, 14, 17)  # ẏ, q̇1, q̇3, Ω̇1, Ω̇3, v̇2, ṙ_P2, Ṗ_P2


def _random_planar(rng: np.random.Generator) -> tuple[list[float], tuple[float, float, float]]:
    x2 = [rng.uniform(-500, 500), rng.uniform(0, 200), rng.uniform(-1.4, 1.4),
          rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 1.0), rng.uniform(-0.3, 0.3),
          rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-5, 5),
          rng.uniform(-5, 5), rng.uniform(0, 2)]
    return x2, (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-0.1, 0.1))


def _random_3d(rng: np.random.Generator) -> list[float]:
    q = frames.quat_normalize(rng.normal(size=4))
    return [*rng.uniform(-50, 50, 3), *q, *rng.uniform(-0.2, 0.2, 3),
            *rng.uniform(-0.5, 0.5, 3), *rng.uniform(-0.1, 0.1, 3), *rng.uniform(-4, 4, 3),
            rng.uniform(0, 2)]


@pytest.mark.parametrize('veh', [ROGUE, SLOCUM], ids=['rogue', 'slocum'])
def test_3d_restricted_to_plane_equals_planar(veh: Vehicle) -> None:
    """Thesis §2.3 restriction: 1e-12 relative, lateral derivatives exactly zero."""
    rng = np.random.default_rng(3)
    for _ in range(2000):
        x2, (u1, u3, u4) = _random_planar(rng)
        d2 = rhs_planar(0.0, x2, u1, u3, u4, veh)
        x3 = state3d_from_planar(x2)
        d3 = rhs3d(0.0, x3, (u1, 0.0, u3), u4, veh)
        assert [d3[i] for i in LATERAL] == [0.0] * len(LATERAL)
        q0, q2, dq0, dq2 = x3[3], x3[5], d3[3], d3[5]
        theta_dot = 2.0 * (q0 * dq2 - q2 * dq0)
        projected = (d3[0], d3[2], theta_dot, d3[8], d3[10], d3[12], d3[13], d3[15], d3[16],
                     d3[18], d3[19])
        assert_allclose(projected, d2, rtol=1e-12, atol=1e-300)


def _printed_2_35(x2: list[float], u1: float, u3: float, veh: Vehicle) -> float:
    """Ω̇2 exactly as printed in thesis eq. 2.35 (no Ω2 (r·P) term, no K_q2)."""
    _, _, th, _, v1, v3, r1, r3, _, _, _ = x2
    hyd = hydrodynamics((v1, 0.0, v3), veh)
    m_dl = (veh.K_M0 + veh.K_M * hyd.alpha) * hyd.V**2
    return ((veh.m3 - veh.m1) * v1 * v3 - veh.m_bar * veh.g * (r1 * math.cos(th)
            + r3 * math.sin(th)) + m_dl - r3 * u1 + r1 * u3) / veh.J2


def test_planar_pitch_has_the_term_printed_2_35_drops() -> None:
    """NOTES item 1 and K_q2: ours − printed = (−Ω2 (r_P1 P_P1 + r_P3 P_P3) + K_q2 Ω2 V²)/J2."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        x2, (u1, u3, u4) = _random_planar(rng)
        w2, v1, v3, r1, r3, p1, p3 = x2[3:10]
        ours = rhs_planar(0.0, x2, u1, u3, u4, ROGUE)[3]
        extra = (-w2 * (r1 * p1 + r3 * p3) + ROGUE.K_q2 * w2 * (v1**2 + v3**2)) / ROGUE.J2
        assert ours - _printed_2_35(x2, u1, u3, ROGUE) == pytest.approx(extra, rel=1e-9,
                                                                         abs=1e-12)


def test_heading_equivariance() -> None:
    """Turning the whole state about the vertical changes only ẋ, ẏ (by the same yaw)."""
    rng = np.random.default_rng(11)
    for _ in range(100):
        x = _random_3d(rng)
        u = tuple(rng.uniform(-1, 1, 3))
        d = rhs3d(0.0, x, u, 0.01, SLOCUM)
        dpsi = rng.uniform(-3, 3)
        qz = (math.cos(dpsi / 2), 0.0, 0.0, math.sin(dpsi / 2))
        xr = list(x)
        xr[3:7] = frames.quat_multiply(qz, x[3:7])
        dr = rhs3d(0.0, xr, u, 0.01, SLOCUM)
        assert_allclose(dr[7:], d[7:], rtol=1e-10, atol=1e-13)
        c, s = math.cos(dpsi), math.sin(dpsi)
        assert_allclose(dr[:3], (c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]), atol=1e-13)
        assert abs(sum(a * b for a, b in zip(x[3:7], d[3:7], strict=True))) < 1e-15


def test_hydrodynamic_force_dissipates_and_opposes_sideslip() -> None:
    """At m_0 = 0, Ω = 0, r_P = 0, P_P = m̄ v: M v̇ = F_ext, so F_ext·v = −D V, SF ∝ −β."""
    veh = SLOCUM
    rng = np.random.default_rng(2)
    for _ in range(100):
        v = (rng.uniform(0.1, 1.0), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1))
        x = [0.0, 0.0, 10.0, *frames.quat_from_euler(*rng.uniform(-1, 1, 3)), 0.0, 0.0, 0.0,
             *v, 0.0, 0.0, 0.0, *(veh.m_bar * c for c in v), veh.m_b_neutral]
        d = rhs3d(0.0, x, (0.0, 0.0, 0.0), 0.0, veh)
        f_ext = np.array([veh.m1 * d[10], veh.m2 * d[11], veh.m3 * d[12]])
        hyd = hydrodynamics(v, veh)
        assert f_ext @ np.array(v) == pytest.approx(-hyd.D * hyd.V, rel=1e-12)
        # current-frame axis 2 of R_BC: (−cos α sin β, cos β, −sin α sin β)
        e2c = np.array([-math.cos(hyd.alpha) * math.sin(hyd.beta), math.cos(hyd.beta),
                        -math.sin(hyd.alpha) * math.sin(hyd.beta)])
        assert f_ext @ e2c == pytest.approx(-veh.K_beta * hyd.beta * hyd.V**2, rel=1e-9,
                                            abs=1e-15)


def test_zero_speed_is_finite() -> None:
    x = [0.0] * N_STATE_3D
    x[3] = 1.0
    d = rhs3d(0.0, x, (0.0, 0.0, 0.0), 0.0, SLOCUM)
    assert all(math.isfinite(c) for c in d)
    assert d[12] == pytest.approx(SLOCUM.excess_mass(0.0) * SLOCUM.g / SLOCUM.m3, rel=1e-14)
    assert all(math.isfinite(c) for c in rhs_planar(0.0, [0.0] * 11, 0.0, 0.0, 0.0, ROGUE))


def test_affine_mass_acceleration_matches_the_model() -> None:
    """r̈_P = Z + F u (eq. 3.16) against a central difference of ṙ_P along the flow."""
    rng = np.random.default_rng(7)
    veh = SLOCUM
    for _ in range(30):
        x = np.array(_random_3d(rng))
        u = rng.uniform(-1, 1, 3)
        z, f = mass_accel_affine3d(x.tolist(), veh)
        xdot = rhs3d_array(0.0, x, u, 0.0, veh)
        eps = 1e-6
        fd = (np.array(r_p_dot3d((x + eps * xdot).tolist(), veh))
              - np.array(r_p_dot3d((x - eps * xdot).tolist(), veh))) / (2 * eps)
        assert_allclose(np.array(z) + np.array(f) @ u, fd, rtol=1e-6, atol=1e-8)
        r_hat = frames.hat(x[13:16])
        f_ref = (np.eye(3) / veh.m_bar + np.diag(1 / np.array([veh.m1, veh.m2, veh.m3]))
                 - r_hat @ np.diag(1 / np.array([veh.J1, veh.J2, veh.J3])) @ r_hat)
        assert_allclose(f, f_ref, rtol=1e-14)  # eq. 3.22


def test_planar_affine_is_the_restriction_of_3d() -> None:
    rng = np.random.default_rng(8)
    for _ in range(50):
        x2, _ = _random_planar(rng)
        z2, f2 = mass_accel_affine_planar(x2, ROGUE)
        z3, f3 = mass_accel_affine3d(state3d_from_planar(x2), ROGUE)
        assert_allclose(z2, (z3[0], z3[2]), rtol=1e-10, atol=1e-13)
        assert z3[1] == 0.0
        assert_allclose(f2, [[f3[0][0], f3[0][2]], [f3[2][0], f3[2][2]]], rtol=1e-14)


def test_planar_embedding_round_trip() -> None:
    x2 = (3.0, 7.0, -0.4, 0.01, 0.3, 0.02, 0.01, 0.04, 0.6, 0.05, 1.2)
    assert_allclose(planar_from_state3d(state3d_from_planar(x2)), x2, rtol=1e-15, atol=1e-16)


def test_momentum_from_rate_inverts_eq_2_7() -> None:
    rng = np.random.default_rng(4)
    x = _random_3d(rng)
    p = momentum_from_rate(x[10:13], x[7:10], x[13:16], r_p_dot3d(x, SLOCUM), SLOCUM.m_bar)
    assert_allclose(p, x[16:19], rtol=1e-13)


def test_frames_round_trips() -> None:
    rng = np.random.default_rng(9)
    for _ in range(200):
        psi, theta, phi = rng.uniform(-3.1, 3.1), rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1)
        q = frames.quat_from_euler(psi, theta, phi)
        r = frames.rotation_matrix(q)
        assert_allclose(r, frames.rotation_from_euler(psi, theta, phi), atol=1e-15)  # eq. 2.11
        assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
        assert_allclose(frames.euler_from_quat(q), (psi, theta, phi), atol=1e-12)
        assert_allclose(frames.euler_from_rotation(r), (psi, theta, phi), atol=1e-12)
        assert_allclose(frames.quat_from_rotation(r), frames.quat_normalize(q), atol=1e-14)


def test_euler_rates_match_quaternion_kinematics() -> None:
    """Eq. 2.12 against the derivative of the Euler angles of q under q̇ = ½ q ⊗ (0, Ω)."""
    rng = np.random.default_rng(10)
    for _ in range(50):
        angles = (rng.uniform(-3, 3), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3))
        omega = rng.uniform(-0.5, 0.5, 3)
        q = np.array(frames.quat_from_euler(*angles))
        qdot = 0.5 * np.array(frames.quat_multiply(q, (0.0, *omega)))
        h = 1e-6
        e_plus = np.array(frames.euler_from_quat(q + h * qdot))
        e_minus = np.array(frames.euler_from_quat(q - h * qdot))
        psi_dot, theta_dot, phi_dot = (e_plus - e_minus) / (2 * h)
        assert_allclose(frames.euler_rates(angles[2], angles[1], omega),
                        (phi_dot, theta_dot, psi_dot), rtol=1e-6, atol=1e-9)


def test_wrap_angle() -> None:
    assert_allclose([frames.wrap_angle(a) for a in (0.0, 3.5, -3.5, 7.0, math.pi)],
                    [0.0, 3.5 - 2 * math.pi, 2 * math.pi - 3.5, 7.0 - 2 * math.pi, -math.pi])
