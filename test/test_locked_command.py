"""Locked actuators (model.control.locked_command): the shifter stops the movable mass relative
to the hull within one held control period and the pump stops."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pytest
from numpy.testing import assert_allclose

from glider_ros.model.control import locked_command
from glider_ros.model.dynamics import r_p_dot3d
from glider_ros.model.params import Vehicle
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission


def _r_p_dot(x: Sequence[float], veh: Vehicle, planar: bool) -> tuple[float, float, float]:
    """ṙ_P (m/s, body) of X2 (eqs. 2.38–2.39) or X3 (eq. 2.7)."""
    if planar:
        return (x[8] / veh.m_bar - x[4] - x[7] * x[3], 0.0,
                x[9] / veh.m_bar - x[5] + x[6] * x[3])
    return r_p_dot3d(x, veh)


@pytest.mark.parametrize('name', ['target_700_100_2d', 'aligned_3d'])
def test_mass_stops_within_one_period(name: str) -> None:
    """From the state of fastest mass motion in the first 60 s of the mission."""
    sc = load_scenario(name)
    loop = build_mission(sc).loop
    planar = sc.info.model == 'planar'
    fastest, speed = loop.x, 0.0
    for _ in range(round(60.0 / sc.timing.control_period)):
        loop.step()
        s = math.hypot(*_r_p_dot(loop.x, sc.vehicle, planar))
        if s > speed:
            fastest, speed = loop.x, s
    assert speed > 1e-3  # the mass is moving (m/s): the case is not trivial
    period = sc.timing.control_period
    cmd = locked_command(fastest, sc.vehicle, sc.info.model, period)
    after = loop.integrate(fastest, cmd)
    # relative velocity about zero after the held period (Z varies a little over it)
    assert math.hypot(*_r_p_dot(after, sc.vehicle, planar)) < 0.02 * speed
    # constant deceleration: the mass travels half of ṙ_P * period, then holds there
    rd = _r_p_dot(fastest, sc.vehicle, planar)
    slots = ((0, 6), (2, 7)) if planar else ((0, 13), (1, 14), (2, 15))  # (ṙ_P, r_P index)
    assert_allclose([after[i] - fastest[i] for _, i in slots],
                    [rd[c] * period / 2 for c, _ in slots], rtol=0.0, atol=0.05 * speed * period)
    assert_allclose([cmd.r_p_d[c] for c, _ in slots], [fastest[i] for _, i in slots], atol=0.0)
    # the pump is stopped: no ballast change over the period
    assert cmd.u4 == 0.0
    assert after[-1] == fastest[-1]
