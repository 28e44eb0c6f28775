"""One model description: the named state slices index the documented layouts, and the code
that works for both models asks the description instead of branching on the model name."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from model_fixtures import ROGUE, SLOCUM

from glider_ros.model import dynamics as dyn
from glider_ros.model.description import MODEL_3D, MODEL_PLANAR, ModelDescription, describe
from glider_ros.model.dynamics import (
    STATE_3D_NAMES,
    STATE_PLANAR_NAMES,
    planar_from_state3d,
    rhs3d,
    rhs_planar,
    state3d_from_planar,
)
from glider_ros.model.equilibria import spiral_glide, straight_glide
from glider_ros.model.simulate import diverged, halt_reason

PACKAGE = Path(__file__).resolve().parent.parent / 'glider_ros'


def test_named_slices_index_the_documented_names() -> None:
    """X3_* / X2_* pick the fields docs/CONTRACT.md names, in order."""
    n3, n2 = STATE_3D_NAMES, STATE_PLANAR_NAMES
    assert n3[dyn.X3_POSITION] == ('x', 'y', 'z')
    assert n3[dyn.X3_QUATERNION] == ('q0', 'q1', 'q2', 'q3')
    assert n3[dyn.X3_POSE] == n3[dyn.X3_POSITION] + n3[dyn.X3_QUATERNION]
    assert n3[dyn.X3_RATES] == ('Omega1', 'Omega2', 'Omega3')
    assert n3[dyn.X3_VELOCITY] == ('v1', 'v2', 'v3')
    assert n3[dyn.X3_R_P] == ('r_P1', 'r_P2', 'r_P3')
    assert n3[dyn.X3_P_P] == ('P_P1', 'P_P2', 'P_P3')
    assert n3[dyn.X3_M_B] == 'm_b' and n3[dyn.X3_DEPTH] == 'z'
    assert n3[dyn.X3_BODY] == (n3[dyn.X3_RATES] + n3[dyn.X3_VELOCITY] + n3[dyn.X3_R_P]
                               + n3[dyn.X3_P_P] + (n3[dyn.X3_M_B],))
    assert n3[dyn.X3_POSE] + n3[dyn.X3_BODY] == n3
    assert n2[dyn.X2_POSITION] == ('x', 'z') and n2[dyn.X2_THETA] == 'theta'
    assert n2[dyn.X2_RATES] == ('Omega2',) and n2[dyn.X2_VELOCITY] == ('v1', 'v3')
    assert n2[dyn.X2_R_P] == ('r_P1', 'r_P3') and n2[dyn.X2_P_P] == ('P_P1', 'P_P3')
    assert n2[dyn.X2_M_B] == 'm_b' and n2[dyn.X2_DEPTH] == 'z'
    assert n2[:dyn.X2_BODY.start] + n2[dyn.X2_BODY] == n2
    for desc, prefix in ((MODEL_3D, 'X3'), (MODEL_PLANAR, 'X2')):
        assert desc.names == (n3 if desc is MODEL_3D else n2)
        assert desc.n_state == len(desc.names)
        for field in ('position', 'rates', 'velocity', 'r_p', 'p_p', 'm_b', 'body'):
            assert getattr(desc, field) == getattr(dyn, f'{prefix}_{field.upper()}'), field
        assert desc.depth_index == getattr(dyn, f'{prefix}_DEPTH')
    assert MODEL_3D.quaternion == dyn.X3_QUATERNION and MODEL_PLANAR.quaternion is None


def test_the_derivative_shares_the_state_layout() -> None:
    """dX/dt by the named slices: ṙ_P of eq. 2.7, Ṗ_P = u (2.8), ṁ_b = u4 (2.9), ẋ_pos = R v."""
    x3 = spiral_glide(SLOCUM, math.radians(30.0), phi=math.radians(20.0), V=0.3).state3d()
    u, u4 = (0.01, 0.002, -0.003), 1e-4
    d = rhs3d(0.0, x3, u, u4, SLOCUM)
    assert d[dyn.X3_P_P] == u and d[dyn.X3_M_B] == u4
    assert d[dyn.X3_R_P] == pytest.approx(dyn.r_p_dot3d(x3, SLOCUM), abs=1e-15)
    assert math.dist(d[dyn.X3_POSITION], (0.0, 0.0, 0.0)) == pytest.approx(
        MODEL_3D.speed(x3), rel=1e-12)
    x2 = straight_glide(ROGUE, math.radians(-30.0), V=0.3).state_planar()
    d2 = rhs_planar(0.0, x2, 0.01, -0.003, u4, ROGUE)
    assert d2[dyn.X2_P_P] == (0.01, -0.003) and d2[dyn.X2_M_B] == u4
    assert d2[dyn.X2_THETA] == x2[dyn.X2_RATES][0]  # eq. 2.34: θ̇ = Ω2


@pytest.mark.parametrize('desc', [MODEL_3D, MODEL_PLANAR], ids=['3d', 'planar'])
def test_description_answers_for_both_models(desc: ModelDescription) -> None:
    """depth, NED position, speed, body rate and the 3D embedding, one way for both."""
    x3 = spiral_glide(SLOCUM, math.radians(-25.0), phi=math.radians(15.0), V=0.35).state3d(
        (12.0, -3.0, 40.0), 0.7)
    x2 = planar_from_state3d(state3d_from_planar(
        straight_glide(ROGUE, math.radians(-30.0), V=0.3).state_planar(12.0, 40.0)))
    x = x2 if desc.planar else x3
    assert describe(desc.name) is desc
    assert desc.depth(x) == 40.0
    assert desc.ned(x) == ((12.0, 0.0, 40.0) if desc.planar else (12.0, -3.0, 40.0))
    assert desc.ned(x) == tuple(desc.to_3d(x)[dyn.X3_POSITION])
    assert desc.position_of(desc.ned(x)) == tuple(x[desc.position])
    assert desc.position_of((0.3, -0.2, 0.0)) == ((0.3, 0.0) if desc.planar else (0.3, -0.2, 0.0))
    assert desc.rate(x) == pytest.approx(math.hypot(*desc.to_3d(x)[dyn.X3_RATES]), rel=1e-15)
    assert desc.speed(x) == pytest.approx(MODEL_3D.speed(desc.to_3d(x)), rel=1e-15)
    assert desc.from_3d(desc.to_3d(x)) == pytest.approx(x, abs=1e-15)


def test_divergence_and_surface_stops_read_the_description() -> None:
    """diverged / halt_reason take the model's description: speed, rate, depth by name."""
    x3 = list(straight_glide(SLOCUM, math.radians(-30.0), V=0.3).state3d((0.0, 0.0, 5.0)))
    x2 = list(planar_from_state3d(x3))
    assert diverged(x3, MODEL_3D) == '' and diverged(x2, MODEL_PLANAR) == ''
    for x, desc in ((x3, MODEL_3D), (x2, MODEL_PLANAR)):
        fast = list(x)
        fast[desc.velocity.start] = 6.0
        assert diverged(fast, desc).startswith('diverged (speed')
        spun = list(x)
        spun[desc.rates.stop - 1] = 6.0
        assert diverged(spun, desc).startswith('diverged (body rate')
        up = list(x)
        up[desc.depth_index] = -1.5
        assert halt_reason(up, desc) == 'above the surface (depth -1.5 m)'
        bad = list(x)
        bad[desc.m_b] = math.nan
        assert diverged(bad, desc) == 'not finite'


#: a comparison with the model's name: what :func:`describe` answers instead
_MODEL_BRANCH = re.compile(r"""(==|!=)\s*['"]planar['"]|\bself\.planar\b|\bif\b[^:]*\bplanar\b""")


def test_nodes_ask_the_description_not_the_model_name() -> None:
    """No `== 'planar'` / `self.planar` branch in the nodes and their ROS helpers."""
    found = []
    for path in [*(PACKAGE / 'nodes').glob('*.py'), PACKAGE / 'ros' / 'node_params.py',
                 PACKAGE / 'ros' / 'conversions.py']:
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if _MODEL_BRANCH.search(line.split('#')[0]):
                found.append(f'{path.name}:{n}: {line.strip()}')
    assert not found, '\n'.join(found)
