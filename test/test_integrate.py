"""Fixed-step RK4: order against DOP853, quaternion norm, planar/3D consistency, API."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from model_fixtures import ROGUE, SLOCUM
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from glider_ros.model.dynamics import ivp_fun, momentum_from_rate, state3d_from_planar
from glider_ros.model.equilibria import straight_glide
from glider_ros.model.frames import quat_from_euler
from glider_ros.model.integrate import from_array, step3d, step_planar, to_array

T_END = 5.0


def _x3() -> tuple[float, ...]:
    """A disturbed 3D glide: every state moves during the 5 s segment."""
    v, w, r = (0.3, 0.01, 0.02), (0.01, 0.02, -0.01), (0.02, 0.01, 0.04)
    p = momentum_from_rate(v, w, r, (0.001, 0.0, -0.002), SLOCUM.m_bar)
    return (0.0, 0.0, 10.0, *quat_from_euler(0.3, -0.5, 0.1), *w, *v, *r, *p, 0.8)


def _x2() -> tuple[float, ...]:
    eq = straight_glide(ROGUE, math.radians(-30.0), V=0.3)
    x = list(eq.state_planar(z=10.0))
    x[3] += 0.02  # pitch rate
    x[8] += 0.05  # movable-mass momentum
    return tuple(x)


def _ratios(errors: list[float]) -> list[float]:
    return [a / b for a, b in itertools.pairwise(errors)]


def test_rk4_3d_is_fourth_order() -> None:
    """Halving the step divides the error against DOP853 (rtol = atol = 1e-12) by ~2^4."""
    u, u4 = (0.05, 0.02, -0.03), 0.001
    ref = solve_ivp(ivp_fun(SLOCUM, u, u4), (0.0, T_END), np.array(_x3()), method='DOP853',
                    rtol=1e-12, atol=1e-12).y[:, -1]
    errors = [np.max(np.abs(np.array(step3d(_x3(), u, u4, T_END, n, SLOCUM)) - ref))
              for n in (20, 40, 80, 160)]
    assert errors[-1] < 1e-6
    assert_allclose(_ratios(errors), 16.0, rtol=0.1)


def test_rk4_planar_is_fourth_order() -> None:
    u1, u3, u4 = 0.02, -0.01, 0.0005
    ref = solve_ivp(ivp_fun(ROGUE, (u1, 0.0, u3), u4, planar=True), (0.0, T_END),
                    np.array(_x2()), method='DOP853', rtol=1e-12, atol=1e-12).y[:, -1]
    errors = [np.max(np.abs(np.array(step_planar(_x2(), u1, u3, u4, T_END, n, ROGUE)) - ref))
              for n in (100, 200, 400, 800)]
    assert errors[-1] < 1e-6
    assert_allclose(_ratios(errors), 16.0, rtol=0.1)


def test_quaternion_renormalisation() -> None:
    x = step3d(_x3(), (0.05, 0.02, -0.03), 0.0, T_END, 10, SLOCUM)
    assert math.fsum(c * c for c in x[3:7]) == pytest.approx(1.0, abs=1e-15)
    drift = step3d(_x3(), (0.05, 0.02, -0.03), 0.0, T_END, 10, SLOCUM, renormalize=False)
    assert math.fsum(c * c for c in drift[3:7]) != pytest.approx(1.0, abs=1e-12)


def test_planar_and_3d_steps_agree() -> None:
    """Same motion up to RK4 truncation (θ is integrated linearly, q is not)."""
    x2 = _x2()
    a = step_planar(x2, 0.01, 0.02, 0.001, 1.0, 200, ROGUE)
    b = step3d(state3d_from_planar(x2), (0.01, 0.0, 0.02), 0.001, 1.0, 200, ROGUE)
    theta = 2.0 * math.atan2(b[5], b[3])
    assert_allclose(a, (b[0], b[2], theta, b[8], b[10], b[12], b[13], b[15], b[16], b[18],
                        b[19]), rtol=0.0, atol=1e-9)
    assert (b[1], b[4], b[6], b[7], b[9], b[11], b[14], b[17]) == (0.0,) * 8


def test_inputs_are_not_mutated_and_arrays_convert() -> None:
    x = list(_x3())
    before = list(x)
    out = step3d(x, [0.0, 0.0, 0.0], 0.0, 0.1, 2, SLOCUM)
    assert x == before and isinstance(out, tuple) and len(out) == 20
    assert from_array(to_array(out)) == out
    with pytest.raises(ValueError, match='state has 5 elements'):
        from_array(np.zeros(5))
    with pytest.raises(ValueError, match='n must be >= 1'):
        step3d(x, (0.0, 0.0, 0.0), 0.0, 0.1, 0, SLOCUM)
