# ruff: noqa: N803, N806  (thesis symbols: F, Z, X1, X3, Y, D, L ...)
"""Feedback-linearizing controller with a PD/P outer loop (thesis §3.2, eqs. 3.15–3.35).

Inner loop (thesis eqs. 3.16–3.19): the movable-mass acceleration of the model is affine in
the force u on the mass, r̈_P = Z + F u, so u = F⁻¹(−Z + ω) makes r̈_P = ω (eq. 3.20) and
u4 = ω4 makes ṁ_b = ω4 (3.21). F and Z are written here in closed form for the model that
``dynamics.py`` integrates (its module docstring): M = m_h I + M_f *without* m_b (so the
(M + m_b I) of eq. 3.23 is M here, pitfall 2 of docs/PITFALLS.md), lift/drag/side force
rotated from the current frame, side force −K_β β V², and in the plane the pitch term
−Ω2 (r_P1 P_P1 + r_P3 P_P3) that printed 2.35 drops (pitfall 1, enters Y of eq. 3.30).
A test checks them against the model's own affine dependence on u
(``dynamics.mass_accel_affine3d``) and r̈_P = ω.

Outer loop (thesis eqs. 3.33–3.35): ω_i = −K_pi (r_Pi − r_Pid) − K_di ṙ_Pi,
ω4 = −K_pm (m_b − m_bd). The thesis gives no r_P3 gains (it holds r_P3 = 0.04 m): the
configuration files set K_p3 = K_p1, K_d3 = K_d1.

Heading hold (thesis eq. 4.8 applied every control period): when the set-point asks for it,
r_P2d = r_p_d[1] + s·K·wrap(ψ_d − ψ), s = −1 on upward glides (ξ_d > 0, pitfall 5) and +1
otherwise, clipped to ±``heading_r_p2_max``.

The command is computed once per control period from the state at its start and held
(zero-order hold, docs/CONTRACT.md "Timing"); the per-period code is scalar float code.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from glider_ros.model.description import MODEL_3D as X3
from glider_ros.model.description import MODEL_PLANAR as X2
from glider_ros.model.dynamics import (
    mass_accel_gain3d,
    mass_accel_gain_planar,
    momentum_from_rate,
    r_p_dot3d,
    rhs3d,
    rhs_planar,
)
from glider_ros.model.frames import euler_from_quat, euler_rates, quat_from_euler, wrap_angle
from glider_ros.model.guidance import Setpoint
from glider_ros.model.integrate import step3d, step_planar
from glider_ros.model.params import NON_NEGATIVE, POSITIVE, GliderConfigError, Vehicle, param

__all__ = [
    "Command",
    "ControlConfig",
    "Controller",
    "closed_form_fz3d",
    "closed_form_fz_planar",
    "closed_loop_eigenvalues",
    "locked_command",
    "state3d_from_parts",
    "state_planar_from_parts",
]


@dataclass(frozen=True)
class ControlConfig:
    """The ``control:`` section of a parameter file (thesis eqs. 3.33–3.35, SI units).

    Actuator limits are off by default so the thesis can be reproduced; with
    ``limit_actuators`` the set-points are clipped to the mass travel and ballast capacity and
    the pump rate |u4| to ``pump_rate_max``.
    """

    K_p1: float = param("1/s^2", "PD gain on r_P1 (eq. 3.34)", check=POSITIVE)
    K_d1: float = param("1/s", "PD gain on r_P1 rate (eq. 3.34)", check=POSITIVE)
    K_p2: float = param("1/s^2", "PD gain on r_P2 (eq. 3.34)", check=POSITIVE)
    K_d2: float = param("1/s", "PD gain on r_P2 rate (eq. 3.34)", check=POSITIVE)
    K_p3: float = param("1/s^2", "PD gain on r_P3 (= K_p1: the thesis gives none)", check=POSITIVE)
    K_d3: float = param("1/s", "PD gain on r_P3 rate (= K_d1)", check=POSITIVE)
    K_pm: float = param("1/s", "P gain on the ballast (eq. 3.33)", check=POSITIVE)
    heading_r_p2_max: float = param(
        "m", "limit on |r_P2d| from the heading law (eq. 4.8)", check=POSITIVE, default=0.02
    )
    limit_actuators: bool = param("-", "apply the actuator limits below", default=False)
    r_p1_max: float = param("m", "movable-mass travel |r_P1|", check=POSITIVE, default=0.1)
    r_p2_max: float = param("m", "movable-mass travel |r_P2|", check=POSITIVE, default=0.05)
    m_b_min: float = param("kg", "ballast capacity, lower", check=NON_NEGATIVE, default=0.0)
    m_b_max: float = param("kg", "ballast capacity, upper", check=POSITIVE, default=10.0)
    pump_rate_max: float = param("kg/s", "ballast pump rate |u4|", check=POSITIVE, default=1.0)

    def __post_init__(self) -> None:
        if self.m_b_min >= self.m_b_max:
            raise GliderConfigError(
                f"m_b_min ({self.m_b_min}) must be below m_b_max ({self.m_b_max})"
            )


class Command(NamedTuple):
    """One held control: u (N, body FRD; planar u2 = 0), u4 (kg/s), and for records the
    effective movable-mass set-point r_Pd (m) and the commanded acceleration ω (m/s²)."""

    u: tuple[float, float, float]
    u4: float
    r_p_d: tuple[float, float, float]
    omega: tuple[float, float, float]


# ----------------------------------------------------------------------------- F and Z


def closed_form_fz3d(
    x: Sequence[float], veh: Vehicle
) -> tuple[tuple[float, float, float], tuple[tuple[float, float, float], ...]]:
    """Z and F of r̈_P = Z + F u (thesis eqs. 3.22–3.23) for the 3D state X3.

    F = I/m̄ + M⁻¹ − r̂_P J⁻¹ r̂_P;
    Z = −M⁻¹[(M v + P_P) × Ω + m_0 g Rᵀk + F_ext] − Ω × ṙ_P
        − (J⁻¹[(JΩ + r_P × P_P) × Ω + (M v) × v + (Ω × r_P) × P_P + m̄ g r_P × Rᵀk + T_ext]) × r_P
    with P_P = m̄(v + Ω × r_P + ṙ_P) (eq. 2.7) and M without m_b (module docstring).

    Returns
    -------
    Z : (3,) m/s²;  F : 3×3 nested tuple, 1/kg
    """
    (_, _, _, q0, q1, q2, q3, w1, w2, w3, v1, v2, v3,
     r1, r2, r3, p1, p2, p3, m_b) = x  # fmt: skip
    (m1, m2, m3, J1, J2, J3, mbar, m0_fixed, g, KD0, KD, KL0, KL, Kb,
     KM0, KM, KMY, KMR, Kq1, Kq2, Kq3) = veh.coeffs  # fmt: skip
    k1 = 2.0 * (q1 * q3 - q0 * q2)  # Rᵀk, gravity direction in the body
    k2 = 2.0 * (q2 * q3 + q0 * q1)
    k3 = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    # hydrodynamics (eqs. 2.23–2.31): current-frame forces rotated by R_BC(α, β)
    vxz2 = v1 * v1 + v3 * v3
    V2 = vxz2 + v2 * v2
    if V2 > 0.0:
        vxz = math.sqrt(vxz2)
        V = math.sqrt(V2)
        alpha = math.atan2(v3, v1)
        beta = math.atan2(v2, vxz)
        ca, sa = (v1 / vxz, v3 / vxz) if vxz > 0.0 else (1.0, 0.0)
        cb, sb = vxz / V, v2 / V
        D = (KD0 + KD * alpha * alpha) * V2
        L = (KL0 + KL * alpha) * V2
        SF = -Kb * beta * V2
        Fe1 = -D * ca * cb - SF * ca * sb + L * sa
        Fe2 = -D * sb + SF * cb
        Fe3 = -D * sa * cb - SF * sa * sb - L * ca
        Te1 = (KMR * beta + Kq1 * w1) * V2
        Te2 = (KM0 + KM * alpha + Kq2 * w2) * V2
        Te3 = (KMY * beta + Kq3 * w3) * V2
    else:
        Fe1 = Fe2 = Fe3 = Te1 = Te2 = Te3 = 0.0
    m0g = (m0_fixed + m_b) * g
    # M⁻¹[(M v + P_P) × Ω + m0 g Rᵀk + F_ext]
    a1, a2, a3 = m1 * v1 + p1, m2 * v2 + p2, m3 * v3 + p3
    dv1 = (a2 * w3 - a3 * w2 + m0g * k1 + Fe1) / m1
    dv2 = (a3 * w1 - a1 * w3 + m0g * k2 + Fe2) / m2
    dv3 = (a1 * w2 - a2 * w1 + m0g * k3 + Fe3) / m3
    # J⁻¹[(JΩ + r_P × P_P) × Ω + (M v) × v + (Ω × r_P) × P_P + m̄ g r_P × Rᵀk + T_ext]
    h1 = J1 * w1 + r2 * p3 - r3 * p2
    h2 = J2 * w2 + r3 * p1 - r1 * p3
    h3 = J3 * w3 + r1 * p2 - r2 * p1
    c1 = w2 * r3 - w3 * r2
    c2 = w3 * r1 - w1 * r3
    c3 = w1 * r2 - w2 * r1
    mg = mbar * g
    dw1 = (h2 * w3 - h3 * w2 + (m2 - m3) * v2 * v3 + c2 * p3 - c3 * p2
           + mg * (r2 * k3 - r3 * k2) + Te1) / J1  # fmt: skip
    dw2 = (h3 * w1 - h1 * w3 + (m3 - m1) * v3 * v1 + c3 * p1 - c1 * p3
           + mg * (r3 * k1 - r1 * k3) + Te2) / J2  # fmt: skip
    dw3 = (h1 * w2 - h2 * w1 + (m1 - m2) * v1 * v2 + c1 * p2 - c2 * p1
           + mg * (r1 * k2 - r2 * k1) + Te3) / J3  # fmt: skip
    # ṙ_P (eq. 2.7)
    d1 = p1 / mbar - v1 - c1
    d2 = p2 / mbar - v2 - c2
    d3 = p3 / mbar - v3 - c3
    Z = (
        -dv1 - (w2 * d3 - w3 * d2) - (dw2 * r3 - dw3 * r2),
        -dv2 - (w3 * d1 - w1 * d3) - (dw3 * r1 - dw1 * r3),
        -dv3 - (w1 * d2 - w2 * d1) - (dw1 * r2 - dw2 * r1),
    )
    return Z, mass_accel_gain3d(r1, r2, r3, veh)


def closed_form_fz_planar(
    x: Sequence[float], veh: Vehicle
) -> tuple[tuple[float, float], tuple[tuple[float, float], tuple[float, float]]]:
    """Z and F of (r̈_P1, r̈_P3) = Z + F (u1, u3) (thesis eqs. 3.29–3.30) for X2.

    Z = (−X1/m1 − ṙ_P3 Ω2 − r_P3 Y/J2,  −X3/m3 + ṙ_P1 Ω2 + r_P1 Y/J2) with
    X1 = −m3 v3 Ω2 − P_P3 Ω2 − m0 g sinθ + L sinα − D cosα,
    X3 = m1 v1 Ω2 + P_P1 Ω2 + m0 g cosθ − L cosα − D sinα,
    Y = (m3 − m1) v1 v3 − m̄ g (r_P1 cosθ + r_P3 sinθ) + M_DL − Ω2 (r_P1 P_P1 + r_P3 P_P3)
    (the last term: pitfall 1; M_DL includes K_q2 Ω2 V²). P_P3 = m̄(v3 + ṙ_P3 − r_P1 Ω2) and
    P_P1 = m̄(v1 + ṙ_P1 + r_P3 Ω2) are the thesis' m̄(…) brackets.
    """
    _, _, theta, w2, v1, v3, r1, r3, p1, p3, m_b = x
    (m1, _, m3, _, J2, _, mbar, m0_fixed, g, KD0, KD, KL0, KL, _,
     KM0, KM, _, _, _, Kq2, _) = veh.coeffs  # fmt: skip
    cth, sth = math.cos(theta), math.sin(theta)
    V2 = v1 * v1 + v3 * v3
    if V2 > 0.0:
        V = math.sqrt(V2)
        alpha = math.atan2(v3, v1)
        ca, sa = v1 / V, v3 / V
        D = (KD0 + KD * alpha * alpha) * V2
        L = (KL0 + KL * alpha) * V2
        M_DL = (KM0 + KM * alpha + Kq2 * w2) * V2
    else:
        ca, sa, D, L, M_DL = 1.0, 0.0, 0.0, 0.0, 0.0
    m0g = (m0_fixed + m_b) * g
    X1 = -m3 * v3 * w2 - p3 * w2 - m0g * sth + L * sa - D * ca
    X3 = m1 * v1 * w2 + p1 * w2 + m0g * cth - L * ca - D * sa
    Y = ((m3 - m1) * v1 * v3 - mbar * g * (r1 * cth + r3 * sth) + M_DL
         - w2 * (r1 * p1 + r3 * p3))  # fmt: skip
    rd1 = p1 / mbar - v1 - r3 * w2  # eq. 2.38
    rd3 = p3 / mbar - v3 + r1 * w2  # eq. 2.39
    Z = (-X1 / m1 - rd3 * w2 - r3 * Y / J2, -X3 / m3 + rd1 * w2 + r1 * Y / J2)
    return Z, mass_accel_gain_planar(r1, r3, veh)


def _solve3(F: Sequence[Sequence[float]], b: Sequence[float]) -> tuple[float, float, float]:
    """Solve the symmetric 3×3 system F u = b (Cramer, scalar)."""
    (a, bb, c), (_, e, f), (_, _, i) = F
    b1, b2, b3 = b
    A = e * i - f * f
    B = c * f - bb * i
    C = bb * f - c * e
    det = a * A + bb * B + c * C
    E = a * i - c * c
    Fc = bb * c - a * f
    I_ = a * e - bb * bb
    return (
        (A * b1 + B * b2 + C * b3) / det,
        (B * b1 + E * b2 + Fc * b3) / det,
        (C * b1 + Fc * b2 + I_ * b3) / det,
    )


def _solve2(F: Sequence[Sequence[float]], b1: float, b3: float) -> tuple[float, float, float]:
    """Solve the symmetric 2×2 system F (u1, u3) = (b1, b3); returns (u1, 0, u3)."""
    (a, b), (_, c) = F
    det = a * c - b * b
    return ((c * b1 - b * b3) / det, 0.0, (a * b3 - b * b1) / det)


def locked_command(x: Sequence[float], veh: Vehicle, model: str, period: float) -> Command:
    """Locked actuators: brake the movable mass relative to the hull within one period, pump off.

    The inner loop of eqs. 3.18/3.27 with ω = −ṙ_P / ``period`` (m/s², ṙ_P from eq. 2.7 or
    2.38–2.39): held over the period it takes ṙ_P to about zero (exactly, if Z were constant
    over it); u4 = 0 (kg/s). ``model`` is '3d' (``x`` = X3) or 'planar' (X2); ``period`` in s.
    The returned r_p_d is the current r_P (m), the position the shifter holds.
    """
    if model == "planar":
        _, _, _, w2, v1, v3, r1, r3, p1, p3, _ = x
        o1 = -(p1 / veh.m_bar - v1 - r3 * w2) / period  # eq. 2.38
        o3 = -(p3 / veh.m_bar - v3 + r1 * w2) / period  # eq. 2.39
        (z1, z3), F = closed_form_fz_planar(x, veh)
        om, r_hold = (o1, 0.0, o3), (r1, 0.0, r3)
        u = _solve2(F, o1 - z1, o3 - z3)  # eq. 3.27
    else:
        d1, d2, d3 = r_p_dot3d(x, veh)  # eq. 2.7
        om = (-d1 / period, -d2 / period, -d3 / period)
        Z, F = closed_form_fz3d(x, veh)
        u = _solve3(F, (om[0] - Z[0], om[1] - Z[1], om[2] - Z[2]))  # eq. 3.18
        r1, r2, r3 = x[X3.r_p]
        r_hold = (r1, r2, r3)
    return Command(u, 0.0, r_hold, om)


# ----------------------------------------------------------------------------- controller


class Controller:
    """u = F⁻¹(−Z + ω), u4 = ω4 with the PD/P outer loop (thesis eqs. 3.18–3.19, 3.33–3.35).

    Parameters
    ----------
    veh : Vehicle
    cfg : ControlConfig
    model : {'3d', 'planar'}
        Selects the state layout of :meth:`command` (X3 or X2, docs/CONTRACT.md).

    Notes
    -----
    The boundary is the model's state vector. A node that receives position, attitude,
    velocities, r_P, ṙ_P and m_b builds it with :func:`state3d_from_parts` (or
    :func:`state_planar_from_parts`) and calls :meth:`command` once per control period; the
    returned command is held until the next period.
    """

    def __init__(self, veh: Vehicle, cfg: ControlConfig, model: str = "3d") -> None:
        if model not in ("3d", "planar"):
            raise ValueError(f"model must be '3d' or 'planar', got {model!r}")
        self.veh = veh
        self.cfg = cfg
        self.model = model

    def _targets(self, sp: Setpoint, psi: float) -> tuple[float, float, float, float]:
        """Effective (r_P1d, r_P2d, r_P3d, m_bd) (m, kg) after the heading law (eq. 4.8) and
        the actuator limits; ``psi`` is the current yaw (rad)."""
        cfg = self.cfg
        r1d, r2d, r3d = sp.r_p_d
        m_bd = sp.m_b_d
        if sp.hold_heading:
            s = -1.0 if sp.xi_d > 0.0 else 1.0  # pitfall 5: upward legs turn the other way
            lim = cfg.heading_r_p2_max
            r2d = min(lim, max(-lim, r2d + s * sp.heading_gain * wrap_angle(sp.psi_d - psi)))
        if cfg.limit_actuators:
            r1d = min(cfg.r_p1_max, max(-cfg.r_p1_max, r1d))
            r2d = min(cfg.r_p2_max, max(-cfg.r_p2_max, r2d))
            m_bd = min(cfg.m_b_max, max(cfg.m_b_min, m_bd))
        return r1d, r2d, r3d, m_bd

    def _u4(self, m_b: float, m_bd: float) -> float:
        """Ballast rate u4 = ω4 (kg/s) from the P law on m_b (kg), pump-rate limited."""
        cfg = self.cfg
        u4 = -cfg.K_pm * (m_b - m_bd)  # eq. 3.33
        if cfg.limit_actuators:
            u4 = min(cfg.pump_rate_max, max(-cfg.pump_rate_max, u4))
        return u4

    def command(self, x: Sequence[float], sp: Setpoint) -> Command:
        """The held command for state ``x`` (X3 or X2) and set-point ``sp``."""
        if self.model == "planar":
            return self._command_planar(x, sp)
        return self._command3d(x, sp)

    def _command3d(self, x: Sequence[float], sp: Setpoint) -> Command:
        cfg = self.cfg
        q0, q1, q2, q3 = x[X3.quaternion]
        psi = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
        r1d, r2d, r3d, m_bd = self._targets(sp, psi)
        w1, w2, w3, v1, v2, v3, r1, r2, r3, p1, p2, p3, m_b = x[X3.body]
        mbar = self.veh.m_bar
        d1 = p1 / mbar - v1 - (w2 * r3 - w3 * r2)  # eq. 2.7
        d2 = p2 / mbar - v2 - (w3 * r1 - w1 * r3)
        d3 = p3 / mbar - v3 - (w1 * r2 - w2 * r1)
        om = (
            -cfg.K_p1 * (r1 - r1d) - cfg.K_d1 * d1,  # eq. 3.34
            -cfg.K_p2 * (r2 - r2d) - cfg.K_d2 * d2,
            -cfg.K_p3 * (r3 - r3d) - cfg.K_d3 * d3,
        )
        Z, F = closed_form_fz3d(x, self.veh)
        u = _solve3(F, (om[0] - Z[0], om[1] - Z[1], om[2] - Z[2]))  # eq. 3.18
        return Command(u, self._u4(m_b, m_bd), (r1d, r2d, r3d), om)

    def _command_planar(self, x: Sequence[float], sp: Setpoint) -> Command:
        cfg = self.cfg
        r1d, _, r3d, m_bd = self._targets(sp, 0.0)
        _, _, _, w2, v1, v3, r1, r3, p1, p3, m_b = x
        mbar = self.veh.m_bar
        d1 = p1 / mbar - v1 - r3 * w2  # eq. 2.38
        d3 = p3 / mbar - v3 + r1 * w2  # eq. 2.39
        o1 = -cfg.K_p1 * (r1 - r1d) - cfg.K_d1 * d1  # eq. 3.35
        o3 = -cfg.K_p3 * (r3 - r3d) - cfg.K_d3 * d3
        (z1, z3), F = closed_form_fz_planar(x, self.veh)
        u = _solve2(F, o1 - z1, o3 - z3)  # eq. 3.27
        return Command(u, self._u4(m_b, m_bd), (r1d, 0.0, r3d), (o1, 0.0, o3))


# ----------------------------------------------------------------------------- node boundary


def state3d_from_parts(
    pos_ned: Sequence[float],
    quat: Sequence[float],
    omega_frd: Sequence[float],
    v_frd: Sequence[float],
    r_p: Sequence[float],
    r_p_dot: Sequence[float],
    m_b: float,
    veh: Vehicle,
) -> tuple[float, ...]:
    """X3 from message fields: position NED (m), quaternion body→NED (scalar first), Ω and v
    in body FRD (rad/s, m/s), r_P and ṙ_P (m, m/s, body FRD), m_b (kg); P_P from eq. 2.7."""
    p = momentum_from_rate(v_frd, omega_frd, r_p, r_p_dot, veh.m_bar)
    return (*map(float, pos_ned), *map(float, quat), *map(float, omega_frd),
            *map(float, v_frd), *map(float, r_p), *p, float(m_b))  # fmt: skip


def state_planar_from_parts(
    x: float, z: float, theta: float, omega2: float, v1: float, v3: float,
    r_p1: float, r_p3: float, r_p1_dot: float, r_p3_dot: float, m_b: float, veh: Vehicle,
) -> tuple[float, ...]:
    """X2 from planar fields (SI; θ pitch rad); P_P1, P_P3 from eqs. 2.38–2.39."""
    mb = veh.m_bar
    p1 = mb * (v1 + r_p3 * omega2 + r_p1_dot)
    p3 = mb * (v3 - r_p1 * omega2 + r_p3_dot)
    return (float(x), float(z), float(theta), float(omega2), float(v1), float(v3),
            float(r_p1), float(r_p3), p1, p3, float(m_b))  # fmt: skip


# ----------------------------------------------------------------------------- stability


def _reduced_to_state3d(z: Sequence[float], psi: float) -> tuple[float, ...]:
    """X3 at the origin from reduced coordinates z = [φ, θ, (ψ), Ω, v, r_P, P_P, m_b]."""
    if len(z) == 16:
        phi, theta, psi, *rest = z
    else:
        phi, theta, *rest = z
    return (0.0, 0.0, 0.0, *quat_from_euler(psi, theta, phi), *rest)


def _state3d_to_reduced(x: Sequence[float], with_psi: bool) -> list[float]:
    psi, theta, phi = euler_from_quat(x[X3.quaternion])
    head = [phi, theta, psi] if with_psi else [phi, theta]
    return [*head, *x[X3.body]]


def closed_loop_eigenvalues(
    veh: Vehicle, cfg: ControlConfig, model: str, x_eq: Sequence[float], sp: Setpoint,
    period: float, substeps: int = 1, eps: float = 1e-6,
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Eigenvalues of the closed loop linearised at an equilibrium (thesis §3.3).

    The state is reduced to the coordinates the loop acts on: planar X2 without (x, z);
    3D (φ, θ, Ω, v, r_P, P_P, m_b), plus ψ when the set-point holds the heading (position
    drops out, ψ_d is held fixed). Returns the eigenvalues of the continuous loop
    (u = F⁻¹(−Z + ω) applied continuously; rad/s) and of the sampled-data loop with the
    command held over ``period`` s and RK4 with ``substeps`` (the discrete map's
    multipliers, stable inside the unit circle). Jacobians by central differences with the
    relative step ``eps``.
    """
    ctrl = Controller(veh, cfg, model)
    if model == "planar":
        after = X2.position.stop  # the loop does not act on (x, z)
        z0 = list(x_eq[after:])
        head = tuple(float(c) for c in x_eq[X2.position])

        def to_x(z: Sequence[float]) -> tuple[float, ...]:
            return (*head, *z)

        def cont(z: Sequence[float]) -> list[float]:
            x = to_x(z)
            c = ctrl.command(x, sp)
            return list(rhs_planar(0.0, x, c.u[0], c.u[2], c.u4, veh)[after:])

        def disc(z: Sequence[float]) -> list[float]:
            x = to_x(z)
            c = ctrl.command(x, sp)
            return list(step_planar(x, c.u[0], c.u[2], c.u4, period, substeps, veh)[after:])
    else:
        with_psi = sp.hold_heading
        psi0 = euler_from_quat(x_eq[X3.quaternion])[0]
        z0 = _state3d_to_reduced(x_eq, with_psi)

        def cont(z: Sequence[float]) -> list[float]:
            x = _reduced_to_state3d(z, psi0)
            c = ctrl.command(x, sp)
            d = rhs3d(0.0, x, c.u, c.u4, veh)
            phi, theta = z[0], z[1]
            rates = euler_rates(phi, theta, x[X3.rates])
            head = [rates[0], rates[1], rates[2]] if with_psi else [rates[0], rates[1]]
            return [*head, *d[X3.body]]

        def disc(z: Sequence[float]) -> list[float]:
            x = _reduced_to_state3d(z, psi0)
            c = ctrl.command(x, sp)
            return _state3d_to_reduced(step3d(x, c.u, c.u4, period, substeps, veh), with_psi)

    def jac(f: Any, wrap_first: int) -> NDArray[np.float64]:
        n = len(z0)
        out = np.empty((n, n))
        for j in range(n):
            h = eps * max(1.0, abs(z0[j]))
            zp, zm = list(z0), list(z0)
            zp[j] += h
            zm[j] -= h
            col = np.subtract(f(zp), f(zm))
            for i in range(wrap_first):  # angle differences
                col[i] = wrap_angle(float(col[i]))
            out[:, j] = col / (2.0 * h)
        return out

    n_ang = 0 if model == "planar" else (3 if sp.hold_heading else 2)
    return np.linalg.eigvals(jac(cont, 0)), np.linalg.eigvals(jac(disc, n_ang))
