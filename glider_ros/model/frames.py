"""Attitude helpers in the thesis frames: inertial NED, body FRD (thesis §2.1.1).

The attitude is a unit quaternion ``q = (q0, q1, q2, q3)`` (scalar first) rotating body
vectors into the inertial frame, so ``R(q)`` is the matrix R of thesis eq. 2.3/2.11. Euler
angles are yaw ψ, pitch θ, roll φ with R = Rz(ψ) Ry(θ) Rx(φ) (eq. 2.11). Scalar functions
return tuples (fast, for the per-step path); ``*_matrix`` functions return numpy arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "euler_from_quat",
    "euler_from_rotation",
    "euler_rates",
    "hat",
    "quat_from_euler",
    "quat_from_rotation",
    "quat_multiply",
    "quat_normalize",
    "rotation_from_euler",
    "rotation_matrix",
    "wrap_angle",
]

Quat = tuple[float, float, float, float]


def wrap_angle(a: float) -> float:
    """Wrap an angle to [-π, π) (rad)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def hat(a: Sequence[float]) -> NDArray[np.float64]:
    """Skew matrix â with â b = a × b (thesis eq. 2.10)."""
    a1, a2, a3 = a
    return np.array([[0.0, -a3, a2], [a3, 0.0, -a1], [-a2, a1, 0.0]])


def quat_multiply(p: Sequence[float], q: Sequence[float]) -> Quat:
    """Hamilton product p ⊗ q (scalar first)."""
    p0, p1, p2, p3 = p
    q0, q1, q2, q3 = q
    return (
        p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
        p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
        p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
        p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0,
    )


def quat_normalize(q: Sequence[float]) -> Quat:
    """Unit quaternion along q, sign chosen so that q0 >= 0."""
    q0, q1, q2, q3 = q
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    if n == 0.0:
        raise ValueError("zero quaternion")
    if q0 < 0.0:
        n = -n
    return (q0 / n, q1 / n, q2 / n, q3 / n)


def quat_from_euler(psi: float, theta: float, phi: float) -> Quat:
    """Quaternion of R = Rz(ψ) Ry(θ) Rx(φ) (thesis eq. 2.11), angles in rad."""
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    return (
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    )


def rotation_matrix(q: Sequence[float]) -> NDArray[np.float64]:
    """R(q), body → inertial (3×3), for a unit quaternion."""
    q0, q1, q2, q3 = q
    return np.array([
        [1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2)],
        [2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1)],
        [2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)],
    ])


def rotation_from_euler(psi: float, theta: float, phi: float) -> NDArray[np.float64]:
    """R of thesis eq. 2.11 from yaw ψ, pitch θ, roll φ (rad)."""
    cps, sps = math.cos(psi), math.sin(psi)
    cth, sth = math.cos(theta), math.sin(theta)
    cph, sph = math.cos(phi), math.sin(phi)
    return np.array([
        [cps * cth, -sps * cph + cps * sth * sph, sps * sph + cps * cph * sth],
        [sps * cth, cps * cph + sph * sth * sps, -cps * sph + sth * sps * cph],
        [-sth, cth * sph, cth * cph],
    ])


def euler_from_rotation(r: NDArray[np.float64]) -> tuple[float, float, float]:
    """(ψ, θ, φ) in rad from R (eq. 2.11); θ in [-π/2, π/2], ψ and φ in [-π, π]."""
    theta = -math.asin(max(-1.0, min(1.0, float(r[2, 0]))))
    phi = math.atan2(float(r[2, 1]), float(r[2, 2]))
    psi = math.atan2(float(r[1, 0]), float(r[0, 0]))
    return psi, theta, phi


def euler_from_quat(q: Sequence[float]) -> tuple[float, float, float]:
    """(ψ, θ, φ) in rad from a unit quaternion (scalar code)."""
    q0, q1, q2, q3 = q
    s = 2.0 * (q0 * q2 - q1 * q3)  # -R31 = sin θ
    theta = math.asin(max(-1.0, min(1.0, s)))
    phi = math.atan2(2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    psi = math.atan2(2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    return psi, theta, phi


def quat_from_rotation(r: NDArray[np.float64]) -> Quat:
    """Unit quaternion (q0 >= 0) of a rotation matrix (Shepperd's method)."""
    m = np.asarray(r, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
    elif m[0, 0] >= m[1, 1] and m[0, 0] >= m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = ((m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s)
    elif m[1, 1] >= m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s)
    return quat_normalize(tuple(float(c) for c in q))


def euler_rates(
    phi: float, theta: float, omega: Sequence[float]
) -> tuple[float, float, float]:
    """(φ̇, θ̇, ψ̇) in rad/s from body rates Ω (thesis eq. 2.12); singular at θ = ±π/2."""
    w1, w2, w3 = omega
    sph, cph = math.sin(phi), math.cos(phi)
    cth, tth = math.cos(theta), math.tan(theta)
    return (
        w1 + sph * tth * w2 + cph * tth * w3,
        cph * w2 - sph * w3,
        (sph * w2 + cph * w3) / cth,
    )
