# ruff: noqa: N806  (thesis symbols: J1, V, D, L, M_DL, F, Z ...)
"""Glider equations of motion: full 3D (thesis eqs. 2.3–2.31) and the vertical plane (2.32–2.45).

State layouts (docs/CONTRACT.md), all SI, thesis frames (inertial NED, body FRD, origin CB)::

    X3 = [x, y, z, q0, q1, q2, q3, Ω1, Ω2, Ω3, v1, v2, v3, rP1, rP2, rP3, PP1, PP2, PP3, m_b]
    X2 = [x, z, θ, Ω2, v1, v3, rP1, rP3, PP1, PP3, m_b]

q is the unit quaternion body → inertial (scalar first; no gimbal lock), Ω and v the body
angular and linear velocity, r_P the movable-mass position, P_P its momentum
(P_P = m̄ (v + Ω × r_P + ṙ_P), eq. 2.7), m_b the ballast mass. Inputs: u = (u1, u2, u3) the
force on the movable mass (N, body), u4 = ṁ_b (kg/s).

Modelling choices (each made once, here):

* **Mass matrix without m_b.** M = m_s I + M_f with m_s = m_h + m_w (thesis eq. 2.13 with
  m_w = 0) and the force of eq. 2.19, F = (M v + P_P) × Ω + m_0 g Rᵀk + F_ext − u: the
  ballast enters only through the net buoyancy m_0 (eq. 2.2). This is the model the thesis
  states in chapter 2 after Leonard & Graver (2001) and uses in its vertical-plane
  equations 2.36/2.37 (m1, m3 constant). Equation 3.14 writes (M + m_b I) v, the form of
  the fuller model (Graver 2005; Bhatta & Leonard) in which the ballast is a point mass
  carrying momentum m_b v; we do not mix the two: the spiral equilibria of
  ``equilibria.py`` are solved with *this* right-hand side, so they are fixed points of
  what is integrated. Straight glides (Ω = 0, all reference values of the thesis) are the
  same in both models.
* **Hydrodynamic forces in the current frame.** Drag D, side force SF and lift L
  (eqs. 2.23–2.25) act along the current-frame axes (e1 along the velocity) and are rotated
  into the body by R_BC(α, β) as in Leonard & Graver (2001) and Bhatta & Leonard:
  F_ext = R_BC (−D, SF, −L)ᵀ. The first column of R_BC is v/V, so α = atan2(v3, v1)
  (= eq. 2.30 for v1 > 0; drag opposes the velocity for any v) and β = asin(v2/V) (2.31).
* **Side-force sign.** SF = −K_β β V² with K_β > 0: the force opposes the sideslip, as lift
  (−K_L α V² along e3) opposes the angle of attack and as the yaw and roll coefficients
  (K_MY > 0 weather-cock, K_MR < 0 dihedral) are stabilising. The printed 2.24 lost its
  sign (pitfall 3 of docs/PITFALLS.md); with +K_β β V² the fin force would push with the sideslip.
* **Hydrodynamic moments about the body axes.** T_ext = (M_DL1, M_DL2, M_DL3) of eqs.
  2.26–2.28 directly in the body frame: the coefficients are body-axis stability
  derivatives (roll, pitch, yaw moments) and the damping terms K_qi Ω_i multiply body rates,
  so rotating them by R_BC as well would turn a pure roll-rate damping into yaw torque.
  At the small α, β where the model is valid (§2.2.2) the two choices differ by O(α, β)
  cross terms; in the vertical plane (β = 0, rotation about e2) they coincide exactly.
* **Vertical plane = exact restriction of 3D.** :func:`rhs_planar` includes the term
  −Ω2 (r_P1 P_P1 + r_P3 P_P3) of (Ω × r_P) × P_P that printed eq. 2.35 drops (spec NOTES
  item 1) and the pitch-rate damping K_q2 Ω2 V² of 2.27 (K_q2 = 0 for ROGUE as in 2.45).

The right-hand sides are scalar float code (``math`` only): at this size numpy's per-call
overhead would cost ten times the arithmetic. ``*_array`` wrappers take and return numpy.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glider_ros.model.current import Current
from glider_ros.model.frames import quat_from_euler
from glider_ros.model.params import Vehicle

__all__ = [
    "N_STATE_3D",
    "N_STATE_PLANAR",
    "STATE_3D_NAMES",
    "STATE_PLANAR_NAMES",
    "X2_BODY",
    "X2_DEPTH",
    "X2_M_B",
    "X2_POSITION",
    "X2_P_P",
    "X2_RATES",
    "X2_R_P",
    "X2_THETA",
    "X2_VELOCITY",
    "X3_BODY",
    "X3_DEPTH",
    "X3_M_B",
    "X3_POSE",
    "X3_POSITION",
    "X3_P_P",
    "X3_QUATERNION",
    "X3_RATES",
    "X3_R_P",
    "X3_VELOCITY",
    "Hydro",
    "hydrodynamics",
    "ivp_fun",
    "mass_accel_affine3d",
    "mass_accel_affine_planar",
    "mass_accel_gain3d",
    "mass_accel_gain_planar",
    "momentum_from_rate",
    "planar_from_state3d",
    "r_p_dot3d",
    "rhs3d",
    "rhs3d_array",
    "rhs3d_current",
    "rhs_planar",
    "rhs_planar_array",
    "rhs_planar_current",
    "state3d_from_planar",
]

STATE_3D_NAMES = (
    "x", "y", "z", "q0", "q1", "q2", "q3", "Omega1", "Omega2", "Omega3",
    "v1", "v2", "v3", "r_P1", "r_P2", "r_P3", "P_P1", "P_P2", "P_P3", "m_b",
)  # fmt: skip
STATE_PLANAR_NAMES = (
    "x", "z", "theta", "Omega2", "v1", "v3", "r_P1", "r_P3", "P_P1", "P_P3", "m_b",
)  # fmt: skip
N_STATE_3D = len(STATE_3D_NAMES)
N_STATE_PLANAR = len(STATE_PLANAR_NAMES)

# Named fields of X3 and X2; a derivative dX/dt has its state's layout. Slices are module
# constants: indexing with one costs what a literal ``x[13:16]`` does.
X3_POSITION = slice(0, 3)  # x, y, z (m, NED)
X3_QUATERNION = slice(3, 7)  # q0..q3, body → NED, scalar first
X3_RATES = slice(7, 10)  # Ω1, Ω2, Ω3 (rad/s, body)
X3_VELOCITY = slice(10, 13)  # v1, v2, v3 (m/s, body, through the water)
X3_R_P = slice(13, 16)  # movable-mass position (m, body)
X3_P_P = slice(16, 19)  # movable-mass momentum (kg m/s, body)
X3_M_B = 19  # ballast mass (kg)
X3_DEPTH = 2  # z (m, down)
X3_POSE = slice(0, 7)  # position and quaternion (what odometry carries)
X3_BODY = slice(7, 20)  # Ω, v, r_P, P_P, m_b: everything after the pose
X2_POSITION = slice(0, 2)  # x, z (m; x north, z down)
X2_THETA = 2  # pitch θ (rad)
X2_RATES = slice(3, 4)  # Ω2 (rad/s)
X2_VELOCITY = slice(4, 6)  # v1, v3 (m/s)
X2_R_P = slice(6, 8)  # r_P1, r_P3 (m)
X2_P_P = slice(8, 10)  # P_P1, P_P3 (kg m/s)
X2_M_B = 10  # ballast mass (kg)
X2_DEPTH = 1  # z (m, down)
X2_BODY = slice(3, 11)  # Ω2, v, r_P, P_P, m_b: everything after the pose

State = tuple[float, ...]  # a state X3 or X2, or its derivative, as plain floats


def rhs3d(
    t: float, x: Sequence[float], u: Sequence[float], u4: float, veh: Vehicle
) -> State:
    """Right-hand side of the 3D equations of motion, thesis eqs. 2.3–2.9 (scalar code).

    Parameters
    ----------
    t : float
        Time (s); the model is autonomous.
    x : sequence of 20 floats
        State X3 (module docstring).
    u : sequence of 3 floats
        Force on the movable mass, body frame (N).
    u4 : float
        Ballast rate ṁ_b (kg/s).
    veh : Vehicle

    Returns
    -------
    tuple of 20 floats
        dX3/dt.
    """
    (_, _, _, q0, q1, q2, q3, w1, w2, w3, v1, v2, v3,
     r1, r2, r3, p1, p2, p3, m_b) = x  # fmt: skip
    u1, u2, u3 = u
    (m1, m2, m3, J1, J2, J3, mbar, m0_fixed, g, KD0, KD, KL0, KL, Kb,
     KM0, KM, KMY, KMR, Kq1, Kq2, Kq3) = veh.coeffs  # fmt: skip
    m0 = m0_fixed + m_b  # eq. 2.2

    # R(q) body -> inertial (eq. 2.11); its third row is R^T k, gravity in the body.
    R11 = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    R12 = 2.0 * (q1 * q2 - q0 * q3)
    R13 = 2.0 * (q1 * q3 + q0 * q2)
    R21 = 2.0 * (q1 * q2 + q0 * q3)
    R22 = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    R23 = 2.0 * (q2 * q3 - q0 * q1)
    k1 = 2.0 * (q1 * q3 - q0 * q2)
    k2 = 2.0 * (q2 * q3 + q0 * q1)
    k3 = 1.0 - 2.0 * (q1 * q1 + q2 * q2)

    # Hydrodynamics, eqs. 2.23–2.31: forces in the current frame, rotated by R_BC(α, β).
    vxz2 = v1 * v1 + v3 * v3
    V2 = vxz2 + v2 * v2
    if V2 > 0.0:
        V = math.sqrt(V2)
        vxz = math.sqrt(vxz2)
        alpha = math.atan2(v3, v1)
        beta = math.atan2(v2, vxz)
        if vxz > 0.0:
            ca, sa = v1 / vxz, v3 / vxz
        else:
            ca, sa = 1.0, 0.0
        cb, sb = vxz / V, v2 / V
        D = (KD0 + KD * alpha * alpha) * V2
        L = (KL0 + KL * alpha) * V2
        SF = -Kb * beta * V2  # opposes sideslip (module docstring)
        Fe1 = -D * ca * cb - SF * ca * sb + L * sa
        Fe2 = -D * sb + SF * cb
        Fe3 = -D * sa * cb - SF * sa * sb - L * ca
        Te1 = (KMR * beta + Kq1 * w1) * V2  # body axes (module docstring)
        Te2 = (KM0 + KM * alpha + Kq2 * w2) * V2
        Te3 = (KMY * beta + Kq3 * w3) * V2
    else:
        Fe1 = Fe2 = Fe3 = Te1 = Te2 = Te3 = 0.0

    # Force, eq. 2.19: F = (M v + P_P) x Ω + m0 g R^T k + F_ext − u.
    a1 = m1 * v1 + p1
    a2 = m2 * v2 + p2
    a3 = m3 * v3 + p3
    m0g = m0 * g
    F1 = a2 * w3 - a3 * w2 + m0g * k1 + Fe1 - u1
    F2 = a3 * w1 - a1 * w3 + m0g * k2 + Fe2 - u2
    F3 = a1 * w2 - a2 * w1 + m0g * k3 + Fe3 - u3

    # Torque, eq. 2.20: T = (JΩ + r_P x P_P) x Ω + (M v) x v + (Ω x r_P) x P_P
    #                      + m̄ g r_P x R^T k + T_ext − r_P x u.
    h1 = J1 * w1 + r2 * p3 - r3 * p2
    h2 = J2 * w2 + r3 * p1 - r1 * p3
    h3 = J3 * w3 + r1 * p2 - r2 * p1
    c1 = w2 * r3 - w3 * r2  # Ω x r_P
    c2 = w3 * r1 - w1 * r3
    c3 = w1 * r2 - w2 * r1
    mg = mbar * g
    T1 = (h2 * w3 - h3 * w2 + (m2 - m3) * v2 * v3 + c2 * p3 - c3 * p2
          + mg * (r2 * k3 - r3 * k2) + Te1 - (r2 * u3 - r3 * u2))
    T2 = (h3 * w1 - h1 * w3 + (m3 - m1) * v3 * v1 + c3 * p1 - c1 * p3
          + mg * (r3 * k1 - r1 * k3) + Te2 - (r3 * u1 - r1 * u3))
    T3 = (h1 * w2 - h2 * w1 + (m1 - m2) * v1 * v2 + c1 * p2 - c2 * p1
          + mg * (r1 * k2 - r2 * k1) + Te3 - (r1 * u2 - r2 * u1))

    return (
        R11 * v1 + R12 * v2 + R13 * v3,  # eq. 2.4: ḃ = R v
        R21 * v1 + R22 * v2 + R23 * v3,
        k1 * v1 + k2 * v2 + k3 * v3,
        -0.5 * (q1 * w1 + q2 * w2 + q3 * w3),  # eq. 2.3 as q̇ = ½ q ⊗ (0, Ω)
        0.5 * (q0 * w1 + q2 * w3 - q3 * w2),
        0.5 * (q0 * w2 + q3 * w1 - q1 * w3),
        0.5 * (q0 * w3 + q1 * w2 - q2 * w1),
        T1 / J1, T2 / J2, T3 / J3,  # eq. 2.5
        F1 / m1, F2 / m2, F3 / m3,  # eq. 2.6
        p1 / mbar - v1 - c1,  # eq. 2.7
        p2 / mbar - v2 - c2,
        p3 / mbar - v3 - c3,
        u1, u2, u3,  # eq. 2.8
        u4,  # eq. 2.9
    )


def rhs_planar(
    t: float, x: Sequence[float], u1: float, u3: float, u4: float, veh: Vehicle
) -> State:
    """Right-hand side in the vertical plane, thesis eqs. 2.32–2.45 (scalar code).

    Exact restriction of :func:`rhs3d` to ψ = φ = 0, v2 = Ω1 = Ω3 = r_P2 = P_P2 = u2 = 0:
    eq. 2.35 with the term −Ω2 (r_P1 P_P1 + r_P3 P_P3) it drops (pitfall 1) and the
    pitch damping K_q2 Ω2 V² of eq. 2.27.

    Parameters
    ----------
    t : float
        Time (s); the model is autonomous.
    x : sequence of 11 floats
        State X2 = [x, z, θ, Ω2, v1, v3, rP1, rP3, PP1, PP3, m_b].
    u1, u3 : float
        Force on the movable mass along e1, e3 (N).
    u4 : float
        Ballast rate (kg/s).
    veh : Vehicle
    """
    _, _, theta, w2, v1, v3, r1, r3, p1, p3, m_b = x
    (m1, _, m3, _, J2, _, mbar, m0_fixed, g, KD0, KD, KL0, KL, _,
     KM0, KM, _, _, _, Kq2, _) = veh.coeffs  # fmt: skip
    m0 = m0_fixed + m_b  # eq. 2.2
    cth, sth = math.cos(theta), math.sin(theta)
    V2 = v1 * v1 + v3 * v3
    if V2 > 0.0:
        V = math.sqrt(V2)
        alpha = math.atan2(v3, v1)  # eq. 2.30
        ca, sa = v1 / V, v3 / V
        D = (KD0 + KD * alpha * alpha) * V2  # eq. 2.43
        L = (KL0 + KL * alpha) * V2  # eq. 2.44
        M_DL = (KM0 + KM * alpha + Kq2 * w2) * V2  # eq. 2.45 + K_q2 of 2.27
    else:
        ca, sa, D, L, M_DL = 1.0, 0.0, 0.0, 0.0, 0.0
    return (
        v1 * cth + v3 * sth,  # eq. 2.32
        -v1 * sth + v3 * cth,  # eq. 2.33
        w2,  # eq. 2.34
        ((m3 - m1) * v3 * v1 - mbar * g * (r1 * cth + r3 * sth) + M_DL
         - w2 * (r1 * p1 + r3 * p3) - r3 * u1 + r1 * u3) / J2,  # eq. 2.35 + pitfall 1
        (-m3 * v3 * w2 - p3 * w2 - m0 * g * sth + L * sa - D * ca - u1) / m1,  # eq. 2.36
        (m1 * v1 * w2 + p1 * w2 + m0 * g * cth - L * ca - D * sa - u3) / m3,  # eq. 2.37
        p1 / mbar - v1 - r3 * w2,  # eq. 2.38
        p3 / mbar - v3 + r1 * w2,  # eq. 2.39
        u1,  # eq. 2.40
        u3,  # eq. 2.41
        u4,  # eq. 2.42
    )


# --------------------------------------------------------------------------- moving water


def rhs3d_current(
    t: float, x: Sequence[float], u: Sequence[float], u4: float, veh: Vehicle,
    current: Current,
) -> State:
    """:func:`rhs3d` in moving water (docs/MODEL.md "Moving water").

    The state's v, Ω, P_P are relative to the water at the glider (v is v_r = v_g − Rᵀ v_c,
    the velocity through the water); the still-water equations hold in the frame that
    translates with that water, plus the position kinematics ẋ = R v_r + v_c and, for a
    current that varies in space or time, the water-acceleration terms (Fossen 2011 §10.3;
    Thomasson & Woolsey 2013):

    * Froude–Krylov + apparent gravity: gravity g k → g k − a_w on the net buoyancy m_0 and
      on the movable mass, a_w = ∂v_c/∂t + (∇v_c) v_c the water's acceleration;
    * frame acceleration along the path: −(M + (m_b + m̄) I) Rᵀ δ on the body and −m̄ r_P × Rᵀ δ
      about the CB, δ = (∇v_c) R v_r (the glider moves through a sheared field).

    ``current`` is sampled once, at the glider's position and ``t``. In a uniform steady
    current only the position rate changes (exact Galilean invariance).
    """
    d = rhs3d(t, x, u, u4, veh)
    (north, east, down, q0, q1, q2, q3, _, _, _, _, _, _,
     r1, r2, r3, _, _, _, m_b) = x  # fmt: skip
    v_c, dv_dt, g = current.sample(t, north, east, down)  # g: horizontal rows of ∇v_c
    c1, c2 = v_c
    if current.steady_uniform:  # ẋ, ẏ carried; ż and the rest unchanged
        return (d[0] + c1, d[1] + c2, *d[X3_DEPTH:])
    (w1, w2, w3, dq0, dq1, dq2, dq3, dw1, dw2, dw3, dv1, dv2, dv3,
     dr1, dr2, dr3, dp1, dp2, dp3, dm_b) = d  # fmt: skip  (w: R v_r, through the water, NED)
    # horizontal water: the third rows of ∇v_c, a_w and δ are zero
    aw1 = dv_dt[0] + g[0] * c1 + g[1] * c2  # a_w = ∂v_c/∂t + (∇v_c) v_c
    aw2 = dv_dt[1] + g[3] * c1 + g[4] * c2
    dl1 = g[0] * w1 + g[1] * w2 + g[2] * w3  # δ = (∇v_c) R v_r
    dl2 = g[3] * w1 + g[4] * w2 + g[5] * w3
    # Rᵀ of a_w and δ: the first two rows of R (eq. 2.11 from q)
    R11 = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    R12 = 2.0 * (q1 * q2 - q0 * q3)
    R13 = 2.0 * (q1 * q3 + q0 * q2)
    R21 = 2.0 * (q1 * q2 + q0 * q3)
    R22 = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    R23 = 2.0 * (q2 * q3 - q0 * q1)
    A1, A2, A3 = R11 * aw1 + R21 * aw2, R12 * aw1 + R22 * aw2, R13 * aw1 + R23 * aw2
    B1, B2, B3 = R11 * dl1 + R21 * dl2, R12 * dl1 + R22 * dl2, R13 * dl1 + R23 * dl2
    m1, m2, m3, J1, J2, J3, mbar, m0_fixed = veh.coeffs[:8]
    m0 = m0_fixed + m_b  # eq. 2.2
    solid = m_b + mbar
    E1, E2, E3 = A1 + B1, A2 + B2, A3 + B3  # a_f = a_w + δ in the body
    return (
        w1 + c1, w2 + c2, w3,
        dq0, dq1, dq2, dq3,
        dw1 - mbar * (r2 * E3 - r3 * E2) / J1,
        dw2 - mbar * (r3 * E1 - r1 * E3) / J2,
        dw3 - mbar * (r1 * E2 - r2 * E1) / J3,
        dv1 - (m0 * A1 + (m1 + solid) * B1) / m1,
        dv2 - (m0 * A2 + (m2 + solid) * B2) / m2,
        dv3 - (m0 * A3 + (m3 + solid) * B3) / m3,
        dr1, dr2, dr3, dp1, dp2, dp3, dm_b,  # ṙ_P, Ṗ_P, ṁ_b unchanged
    )


def rhs_planar_current(
    t: float, x: Sequence[float], u1: float, u3: float, u4: float, veh: Vehicle,
    current: Current,
) -> State:
    """:func:`rhs_planar` in moving water: :func:`rhs3d_current` restricted to the x–z
    plane (x north). The current's northward component is the along-track one; the
    scenario refuses a cross-plane component for the planar model."""
    d = rhs_planar(t, x, u1, u3, u4, veh)
    s = current.sample(t, x[0], 0.0, x[X2_DEPTH])  # x[0]: x, the north position
    c1 = s.v[0]
    if current.steady_uniform:  # ẋ carried (x north); ż and the rest unchanged
        return (d[0] + c1, *d[X2_DEPTH:])
    _, _, theta, _, _, _, r1, r3, _, _, m_b = x
    w1, w3, dth, dw2, dv1, dv3, dr1, dr3, dp1, dp3, dm_b = d
    g = s.grad
    aw1 = s.dv_dt[0] + g[0] * c1  # a_w (horizontal)
    dl1 = g[0] * w1 + g[2] * w3  # δ
    cth, sth = math.cos(theta), math.sin(theta)
    A1, A3 = aw1 * cth, aw1 * sth  # Rᵀ a_w (eqs. 2.32/2.33)
    B1, B3 = dl1 * cth, dl1 * sth  # Rᵀ δ
    m1, _, m3, _, J2, _, mbar, m0_fixed = veh.coeffs[:8]
    m0 = m0_fixed + m_b  # eq. 2.2
    solid = m_b + mbar
    return (
        w1 + c1, w3, dth,
        dw2 - mbar * (r3 * (A1 + B1) - r1 * (A3 + B3)) / J2,
        dv1 - (m0 * A1 + (m1 + solid) * B1) / m1,
        dv3 - (m0 * A3 + (m3 + solid) * B3) / m3,
        dr1, dr3, dp1, dp3, dm_b,  # ṙ_P, Ṗ_P, ṁ_b unchanged
    )


# --------------------------------------------------------------------------- helpers


def r_p_dot3d(x: Sequence[float], veh: Vehicle) -> tuple[float, float, float]:
    """Movable-mass velocity ṙ_P = P_P/m̄ − v − Ω × r_P (m/s, body), eq. 2.7."""
    w1, w2, w3, v1, v2, v3, r1, r2, r3, p1, p2, p3, _ = x[X3_BODY]  # Ω, v, r_P, P_P, m_b
    mbar = veh.m_bar
    return (
        p1 / mbar - v1 - (w2 * r3 - w3 * r2),
        p2 / mbar - v2 - (w3 * r1 - w1 * r3),
        p3 / mbar - v3 - (w1 * r2 - w2 * r1),
    )


def momentum_from_rate(
    v: Sequence[float], omega: Sequence[float], r_p: Sequence[float],
    r_p_dot: Sequence[float], m_bar: float,
) -> tuple[float, float, float]:
    """P_P = m̄ (v + Ω × r_P + ṙ_P) (kg m/s, body), inverse of eq. 2.7."""
    v1, v2, v3 = v
    w1, w2, w3 = omega
    r1, r2, r3 = r_p
    d1, d2, d3 = r_p_dot
    return (
        m_bar * (v1 + w2 * r3 - w3 * r2 + d1),
        m_bar * (v2 + w3 * r1 - w1 * r3 + d2),
        m_bar * (v3 + w1 * r2 - w2 * r1 + d3),
    )


def mass_accel_affine3d(
    x: Sequence[float], veh: Vehicle
) -> tuple[tuple[float, float, float], tuple[tuple[float, ...], ...]]:
    """Movable-mass acceleration of the model as r̈_P = Z + F u (thesis eq. 3.16).

    Differentiating eq. 2.7 gives r̈_P = u/m̄ − v̇ − Ω̇ × r_P − Ω × ṙ_P; with v̇, Ω̇ affine
    in u (eqs. 2.5, 2.6, 2.19, 2.20), F = I/m̄ + M⁻¹ − r̂_P J⁻¹ r̂_P (eq. 3.22) and Z is
    r̈_P at u = 0 (eq. 3.23 for this model: M without m_b, see module docstring).

    Returns
    -------
    Z : tuple of 3 floats (m/s²)
    F : 3×3 nested tuple (1/kg), symmetric positive definite
    """
    d = rhs3d(0.0, x, (0.0, 0.0, 0.0), 0.0, veh)
    w1, w2, w3 = x[X3_RATES]
    r1, r2, r3 = x[X3_R_P]
    dw1, dw2, dw3 = d[X3_RATES]
    dv1, dv2, dv3 = d[X3_VELOCITY]
    rd1, rd2, rd3 = d[X3_R_P]
    Z = (
        -dv1 - (dw2 * r3 - dw3 * r2) - (w2 * rd3 - w3 * rd2),
        -dv2 - (dw3 * r1 - dw1 * r3) - (w3 * rd1 - w1 * rd3),
        -dv3 - (dw1 * r2 - dw2 * r1) - (w1 * rd2 - w2 * rd1),
    )
    return Z, mass_accel_gain3d(r1, r2, r3, veh)


def mass_accel_affine_planar(
    x: Sequence[float], veh: Vehicle
) -> tuple[tuple[float, float], tuple[tuple[float, float], tuple[float, float]]]:
    """(r̈_P1, r̈_P3) = Z + F (u1, u3) of the planar model (thesis eqs. 3.24–3.30).

    Returns
    -------
    Z : tuple of 2 floats (m/s²)
    F : 2×2 nested tuple (1/kg), eq. 3.29
    """
    d = rhs_planar(0.0, x, 0.0, 0.0, 0.0, veh)
    _, _, _, w2, _, _, r1, r3, _, _, _ = x
    _, _, _, dw2, dv1, dv3, rd1, rd3, _, _, _ = d
    Z = (-dv1 - dw2 * r3 - w2 * rd3, -dv3 + dw2 * r1 + w2 * rd1)  # eqs. 3.24, 3.25
    return Z, mass_accel_gain_planar(r1, r3, veh)


def mass_accel_gain3d(
    r1: float, r2: float, r3: float, veh: Vehicle
) -> tuple[tuple[float, float, float], ...]:
    """F = I/m̄ + M⁻¹ − r̂_P J⁻¹ r̂_P (1/kg, 3×3 nested tuple, symmetric), thesis eq. 3.22.

    r1, r2, r3 is the movable-mass position r_P (m, body). −r̂ J⁻¹ r̂ = r̂ᵀ J⁻¹ r̂.
    """
    d1, d2, d3, i1, i2, i3 = veh.accel_gain_consts
    return (
        (d1 + r3 * r3 * i2 + r2 * r2 * i3, -r1 * r2 * i3, -r1 * r3 * i2),
        (-r1 * r2 * i3, d2 + r3 * r3 * i1 + r1 * r1 * i3, -r2 * r3 * i1),
        (-r1 * r3 * i2, -r2 * r3 * i1, d3 + r2 * r2 * i1 + r1 * r1 * i2),
    )


def mass_accel_gain_planar(
    r1: float, r3: float, veh: Vehicle
) -> tuple[tuple[float, float], tuple[float, float]]:
    """F of (r̈_P1, r̈_P3) = Z + F (u1, u3) (1/kg, 2×2 nested tuple), thesis eq. 3.29.

    r1, r3 is the movable-mass position (m, body); the e1–e3 block of :func:`mass_accel_gain3d`.
    """
    d1, _, d3, _, i2, _ = veh.accel_gain_consts
    off = -r1 * r3 * i2
    return ((d1 + r3 * r3 * i2, off), (off, d3 + r1 * r1 * i2))


class Hydro(NamedTuple):
    """Hydrodynamic quantities of a body velocity (eqs. 2.23–2.25, 2.29–2.31)."""

    V: float  # m/s, speed
    alpha: float  # rad, angle of attack
    beta: float  # rad, sideslip
    D: float  # N, drag
    L: float  # N, lift
    SF: float  # N, side force (current-frame e2)


def hydrodynamics(v: Sequence[float], veh: Vehicle) -> Hydro:
    """Speed, α, β and D, L, SF (N) for a body velocity v (eqs. 2.23–2.25, 2.29–2.31)."""
    v1, v2, v3 = (float(c) for c in v)
    V2 = v1 * v1 + v2 * v2 + v3 * v3
    V = math.sqrt(V2)
    alpha = math.atan2(v3, v1) if V2 > 0.0 else 0.0
    beta = math.atan2(v2, math.hypot(v1, v3)) if V2 > 0.0 else 0.0
    return Hydro(
        V, alpha, beta,
        (veh.K_D0 + veh.K_D * alpha**2) * V2,
        (veh.K_L0 + veh.K_L * alpha) * V2,
        -veh.K_beta * beta * V2,
    )


def state3d_from_planar(x2: Sequence[float], y: float = 0.0, psi: float = 0.0) -> State:
    """Embed a planar state in X3 (vertical plane at lateral offset y, heading ψ)."""
    x, z, theta, w2, v1, v3, r1, r3, p1, p3, m_b = (float(c) for c in x2)
    q = quat_from_euler(psi, theta, 0.0)
    return (x * math.cos(psi), y + x * math.sin(psi), z, *q, 0.0, w2, 0.0, v1, 0.0, v3,
            r1, 0.0, r3, p1, 0.0, p3, m_b)


def planar_from_state3d(x3: Sequence[float]) -> State:
    """Project an X3 in the x–z plane (ψ = φ = 0) to X2; θ from the quaternion."""
    (x, _, z, q0, _, q2, _, _, w2, _, v1, _, v3,
     r1, _, r3, p1, _, p3, m_b) = [float(c) for c in x3]  # fmt: skip
    return (x, z, 2.0 * math.atan2(q2, q0), w2, v1, v3, r1, r3, p1, p3, m_b)


def rhs3d_array(
    t: float, x: ArrayLike, u: ArrayLike, u4: float, veh: Vehicle
) -> NDArray[np.float64]:
    """:func:`rhs3d` taking and returning numpy arrays (analysis, ``solve_ivp``)."""
    return np.array(rhs3d(t, np.asarray(x, float).tolist(), np.asarray(u, float).tolist(),
                          float(u4), veh))


def rhs_planar_array(
    t: float, x: ArrayLike, u1: float, u3: float, u4: float, veh: Vehicle
) -> NDArray[np.float64]:
    """:func:`rhs_planar` taking and returning numpy arrays."""
    return np.array(rhs_planar(t, np.asarray(x, float).tolist(), float(u1), float(u3),
                               float(u4), veh))


def ivp_fun(
    veh: Vehicle, u: Sequence[float], u4: float, planar: bool = False
) -> Callable[[float, NDArray[np.float64]], NDArray[np.float64]]:
    """``f(t, x)`` for ``scipy.integrate.solve_ivp`` with constant inputs.

    ``u`` is (u1, u2, u3); in the plane u2 is ignored.
    """
    uu = tuple(float(c) for c in u)
    if planar:
        return lambda t, x: np.array(rhs_planar(t, x.tolist(), uu[0], uu[2], u4, veh))
    return lambda t, x: np.array(rhs3d(t, x.tolist(), uu, u4, veh))
