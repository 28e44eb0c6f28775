"""Straight and spiral glides: the thesis' reference values and steadiness in the 3D model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from model_fixtures import ROGUE, SLOCUM
from numpy.testing import assert_allclose

from glider_ros.model.dynamics import rhs3d, rhs_planar
from glider_ros.model.equilibria import (
    angle_of_attack,
    feasible_glide_angles,
    opposite_ballast,
    spiral_glide,
    steady_residual,
    straight_glide,
)
from glider_ros.model.params import GliderConfigError

rad, deg = math.radians, math.degrees


def _printed(value: float, digits: int) -> dict:
    """Tolerance of a number printed with ``digits`` decimals: half a unit of the last one."""
    return {'desired': value, 'atol': 0.5 * 10.0**-digits, 'rtol': 0.0}


# ---------------------------------------------------------------- PARAMETERS.md reference table


def test_feasible_glide_angles_2d_and_3d() -> None:
    down, up = feasible_glide_angles(ROGUE)
    assert_allclose(deg(up), **_printed(16.146, 3))  # thesis |ξ| > 16.15°
    assert_allclose(deg(up), **_printed(16.15, 2))
    assert deg(down) == pytest.approx(-deg(up), rel=1e-15)
    down, up = feasible_glide_angles(SLOCUM)
    assert_allclose([deg(down), deg(up)], **_printed(8.000, 3) | {'desired': [-8.0, 8.0]})


def test_2d_ballast_down_and_up() -> None:
    eq = straight_glide(ROGUE, rad(-30.0), V=0.3)
    assert_allclose(eq.m_b, **_printed(1.3541, 4))  # thesis 1.354 kg
    assert_allclose(opposite_ballast(ROGUE, eq.m_b), **_printed(0.6459, 4))  # thesis 0.646 kg
    assert eq.r_p[2] == 0.04


def test_2d_initial_glide_minus_45_with_printed_ballast() -> None:
    eq = straight_glide(ROGUE, rad(-45.0), m_b=1.354)
    assert_allclose(deg(eq.theta), **_printed(-41.56, 2))  # thesis θ_0
    assert_allclose(eq.v[0], **_printed(0.3647, 4))  # thesis 0.365
    assert_allclose(eq.v[0], **_printed(0.365, 3))
    assert_allclose(eq.v[2], **_printed(0.022, 3))
    assert_allclose(eq.r_p[0], **_printed(0.022, 3))  # r_P10 with r_P3 = 0.04 m
    assert eq.v[1] == 0.0 and eq.r_p[1] == 0.0


def test_3d_straight_glide_minus_45() -> None:
    eq = straight_glide(SLOCUM, rad(-45.0), V=0.3)
    assert_allclose(deg(eq.theta), **_printed(-44.147, 3))  # thesis −44.15°
    assert_allclose(deg(eq.theta), **_printed(-44.15, 2))


# ---------------------------------------------------------------- straight glides


def test_alpha_is_the_small_root_of_3_6() -> None:
    for veh in (ROGUE, SLOCUM):
        for xi_deg in (-80, -45, -30, -20, 20, 30, 60):
            xi = rad(xi_deg)
            alpha = angle_of_attack(xi, veh)
            poly = alpha**2 + veh.K_L / veh.K_D * math.tan(xi) * alpha + (
                veh.K_D0 + veh.K_L0 * math.tan(xi)) / veh.K_D
            assert poly == pytest.approx(0.0, abs=1e-14)
            assert abs(alpha) < rad(15) and math.copysign(1, alpha) == -math.copysign(1, xi)


@pytest.mark.parametrize('veh', [ROGUE, SLOCUM], ids=['rogue', 'slocum'])
@pytest.mark.parametrize('xi_deg', [-60.0, -45.0, -30.0, -20.0, 20.0, 30.0, 45.0])
def test_straight_glides_are_steady(veh, xi_deg: float) -> None:
    eq = straight_glide(veh, rad(xi_deg), V=0.35)
    assert steady_residual(eq, veh) < 1e-9
    assert max(abs(c) for c in rhs_planar(0.0, eq.state_planar(), 0.0, 0.0, 0.0, veh)[3:]) < 1e-9
    assert deg(eq.theta - eq.alpha) == pytest.approx(xi_deg, rel=1e-14)
    back = straight_glide(veh, eq.xi, m_b=eq.m_b)  # (ξ, m_b) inverts (ξ, V)
    assert_allclose([back.V, *back.r_p], [0.35, *eq.r_p], rtol=1e-12)


def test_state3d_places_and_heads_the_glide() -> None:
    eq = straight_glide(SLOCUM, rad(-30.0), V=0.3)
    x = eq.state3d(position=(10.0, 20.0, 5.0), psi=rad(90.0))
    d = rhs3d(0.0, x, (0.0, 0.0, 0.0), 0.0, SLOCUM)
    assert x[:3] == (10.0, 20.0, 5.0)
    assert_allclose(d[:3], [0.0, 0.3 * math.cos(eq.xi), -0.3 * math.sin(eq.xi)], atol=1e-15)


# ---------------------------------------------------------------- spiral glides


@pytest.mark.parametrize('xi_deg', [30.0, -30.0])
@pytest.mark.parametrize('phi_deg', [10.0, 20.0, 30.0, -25.0])
def test_spirals_are_steady(xi_deg: float, phi_deg: float) -> None:
    eq = spiral_glide(SLOCUM, rad(xi_deg), phi=rad(phi_deg), V=0.3)
    assert steady_residual(eq, SLOCUM) < 1e-9
    assert eq.phi == rad(phi_deg) and eq.V == 0.3 and eq.r_p[2] == 0.04
    d = rhs3d(0.0, eq.state3d(), (0.0, 0.0, 0.0), 0.0, SLOCUM)
    assert -d[2] / eq.V == pytest.approx(math.sin(rad(xi_deg)), abs=1e-12)
    assert eq.radius == pytest.approx(math.hypot(d[0], d[1]) / abs(eq.omega3), rel=1e-12)
    assert eq.period == pytest.approx(2 * math.pi / abs(eq.omega3), rel=1e-15)
    # mass to the right rolls right; upward glides then turn left, downward ones right
    assert math.copysign(1, eq.r_p[1]) == math.copysign(1, phi_deg)
    assert math.copysign(1, eq.omega3) == math.copysign(1, phi_deg) * -math.copysign(1, xi_deg)


def test_spiral_radii_near_notes_item_6() -> None:
    """NOTES item 6: ξ = 30°, roll 10°/20°/30° → about 60/30/18 m (SLOCUM-like set)."""
    radii = [spiral_glide(SLOCUM, rad(30.0), phi=rad(p), V=0.3).radius for p in (10, 20, 30)]
    assert_allclose(radii, [60.0, 30.0, 18.0], rtol=0.1)


def test_spiral_from_offset_and_ballast_agree_with_roll_and_speed() -> None:
    eq = spiral_glide(SLOCUM, rad(-30.0), phi=rad(15.0), V=0.3)
    by_offset = spiral_glide(SLOCUM, rad(-30.0), r_p2=eq.r_p[1], m_b=eq.m_b)
    assert steady_residual(by_offset, SLOCUM) < 1e-9
    assert_allclose([by_offset.phi, by_offset.V, by_offset.r_p[0], by_offset.omega3],
                    [eq.phi, eq.V, eq.r_p[0], eq.omega3], rtol=1e-8)


def test_zero_roll_spiral_is_the_straight_glide() -> None:
    assert spiral_glide(SLOCUM, rad(30.0), phi=0.0, V=0.3) == straight_glide(
        SLOCUM, rad(30.0), V=0.3)


def test_spiral_rotation_is_about_the_vertical() -> None:
    """Ω = ω3 Rᵀk: the inertial angular velocity R Ω is vertical (thesis §3.1.2)."""
    from glider_ros.model.frames import rotation_matrix

    eq = spiral_glide(SLOCUM, rad(30.0), phi=rad(20.0), V=0.3)
    r = rotation_matrix(eq.state3d(psi=1.0)[3:7])
    assert_allclose(r @ np.array(eq.Omega), [0.0, 0.0, eq.omega3], atol=1e-16)


# ---------------------------------------------------------------- infeasible requests


@pytest.mark.parametrize(('call', 'message'), [
    (lambda: straight_glide(ROGUE, rad(-10.0), V=0.3),
     'glide angle -10.000 deg is infeasible: feasible glide angles are xi <= -16.146 deg '
     '(down) or xi >= 16.146 deg (up), |xi| < 90 deg'),
    (lambda: straight_glide(SLOCUM, rad(5.0), m_b=0.9),
     'glide angle 5.000 deg is infeasible: feasible glide angles are xi <= -8.000 deg'),
    (lambda: straight_glide(ROGUE, rad(30.0), m_b=1.354),
     'ballast m_b = 1.354 kg gives net buoyancy m_0 = 0.3540 kg, which cannot glide at '
     'xi = 30.000 deg: gliding up (m_b < 1.0000 kg) needs m_0 < 0'),
    (lambda: straight_glide(ROGUE, rad(-30.0), m_b=1.0),
     'gliding down (m_b > 1.0000 kg) needs m_0 > 0'),
    (lambda: straight_glide(ROGUE, rad(-30.0), V=-0.3), 'speed V must be > 0 m/s (got -0.3)'),
    (lambda: straight_glide(ROGUE, rad(-30.0)), 'give exactly one of the speed V and the '
     'ballast m_b'),
    (lambda: straight_glide(ROGUE, rad(90.0), V=0.3), 'glide angle 90.000 deg'),
    (lambda: spiral_glide(SLOCUM, rad(30.0), phi=rad(80.0), V=0.3),
     'no steady spiral found at xi = 30.00 deg with roll 80.00 deg: the spiral family from '
     'the straight glide was followed up to'),
    (lambda: spiral_glide(SLOCUM, rad(30.0), phi=0.1, r_p2=0.01, V=0.3),
     'give exactly one of the roll phi and the offset r_P2'),
    (lambda: spiral_glide(SLOCUM, rad(3.0), phi=0.1, V=0.3), 'glide angle 3.000 deg is '
     'infeasible'),
])
def test_infeasible_requests_say_what_is_feasible(call, message: str) -> None:
    with pytest.raises(GliderConfigError) as info:
        call()
    assert message in str(info.value)
