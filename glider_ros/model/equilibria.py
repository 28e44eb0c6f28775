"""Steady glides: straight (thesis eqs. 3.6–3.12) and spiral (eqs. 3.13–3.14).

Straight glides are solved in closed form as in the thesis. Spiral glides are solved
numerically on :func:`glider_ros.model.dynamics.rhs3d` itself (Ω̇ = v̇ = 0 with u = 0,
Ω = ω3 Rᵀk, P_P = m̄ (v + Ω × r_P)), so every equilibrium returned is a fixed point of the
integrated model (eq. 3.14's (M + m_b I) belongs to a different mass model, see
``dynamics``). Angles in rad, SI units; ξ is the glide path angle, positive up.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from glider_ros.model.dynamics import (
    X3_BODY,
    X3_DEPTH,
    X3_RATES,
    X3_VELOCITY,
    momentum_from_rate,
    rhs3d,
)
from glider_ros.model.frames import quat_from_euler
from glider_ros.model.params import GliderConfigError, Vehicle

__all__ = [
    "Equilibrium",
    "angle_of_attack",
    "feasible_glide_angles",
    "opposite_ballast",
    "spiral_glide",
    "steady_residual",
    "straight_glide",
]

Vec3 = tuple[float, float, float]

_SPIRAL_TOL = 1e-11  # max |Ω̇|, |v̇|, |ξ error| accepted from the solver (rad/s², m/s², rad)


@dataclasses.dataclass(frozen=True)
class Equilibrium:
    """A steady glide of the 3D model (straight: φ = β = ω3 = 0).

    Attributes are SI / rad. ``omega3`` is the turn rate ψ̇ (rad/s, + turns right, NED);
    Ω = ω3 Rᵀk is the body angular velocity.
    """

    kind: str  # "straight" or "spiral"
    xi: float  # rad, glide path angle, + up
    V: float  # m/s, speed (eq. 2.29)
    alpha: float  # rad, angle of attack (eq. 2.30)
    beta: float  # rad, sideslip (eq. 2.31)
    theta: float  # rad, pitch
    phi: float  # rad, roll
    omega3: float  # rad/s, turn rate
    r_p: Vec3  # m, movable-mass position (body)
    m_b: float  # kg, ballast
    m0: float  # kg, net buoyancy m_0 (eq. 2.2), + sinks
    v: Vec3  # m/s, body velocity
    Omega: Vec3  # rad/s, body angular velocity
    p_p: Vec3  # kg m/s, movable-mass momentum (eq. 2.7)

    @property
    def radius(self) -> float:
        """Helix radius V cos ξ / |ω3| (m); ``inf`` for a straight glide."""
        if self.omega3 == 0.0:
            return math.inf
        return self.V * math.cos(self.xi) / abs(self.omega3)

    @property
    def period(self) -> float:
        """Time for one helix turn 2π/|ω3| (s); ``inf`` for a straight glide."""
        return math.inf if self.omega3 == 0.0 else 2.0 * math.pi / abs(self.omega3)

    @property
    def vertical_speed(self) -> float:
        """Rise rate V sin ξ (m/s, + up)."""
        return self.V * math.sin(self.xi)

    def state3d(self, position: Sequence[float] = (0.0, 0.0, 0.0), psi: float = 0.0
                ) -> tuple[float, ...]:
        """Full 3D state X3 of this glide at ``position`` (NED, m) and heading ψ (rad)."""
        q = quat_from_euler(psi, self.theta, self.phi)
        x, y, z = (float(c) for c in position)
        return (x, y, z, *q, *self.Omega, *self.v, *self.r_p, *self.p_p, self.m_b)

    def state_planar(self, x: float = 0.0, z: float = 0.0) -> tuple[float, ...]:
        """Vertical-plane state X2 at (x, z) (m); straight glides with r_P2 = 0 only."""
        if self.kind != "straight" or self.r_p[1] != 0.0:
            raise GliderConfigError("only a straight glide has a vertical-plane state")
        return (x, z, self.theta, 0.0, self.v[0], self.v[2], self.r_p[0], self.r_p[2],
                self.p_p[0], self.p_p[2], self.m_b)

    def as_dict(self) -> dict[str, Any]:
        """Thesis-symbol keys, SI units, angles in degrees with a ``_deg`` suffix."""
        deg = math.degrees
        return {
            "kind": self.kind,
            "xi_deg": deg(self.xi), "V": self.V,
            "alpha_deg": deg(self.alpha), "beta_deg": deg(self.beta),
            "theta_deg": deg(self.theta), "phi_deg": deg(self.phi),
            "omega3": self.omega3,
            "r_P1": self.r_p[0], "r_P2": self.r_p[1], "r_P3": self.r_p[2],
            "m_b": self.m_b, "m_0": self.m0,
            "v1": self.v[0], "v2": self.v[1], "v3": self.v[2],
            "Omega1": self.Omega[0], "Omega2": self.Omega[1], "Omega3": self.Omega[2],
            "P_P1": self.p_p[0], "P_P2": self.p_p[1], "P_P3": self.p_p[2],
            "radius": None if math.isinf(self.radius) else self.radius,
            "period": None if math.isinf(self.period) else self.period,
            "vertical_speed": self.vertical_speed,
        }  # fmt: skip


def steady_residual(eq: Equilibrium, veh: Vehicle) -> float:
    """Max |derivative| of Ω, v, r_P, P_P, m_b of ``rhs3d`` at ``eq`` with u = 0, u4 = 0."""
    d = rhs3d(0.0, eq.state3d(), (0.0, 0.0, 0.0), 0.0, veh)
    return max(abs(c) for c in d[X3_BODY])


# --------------------------------------------------------------------------- straight


def feasible_glide_angles(veh: Vehicle) -> tuple[float, float]:
    """Bounds of the feasible straight-glide angles (rad), thesis eqs. 3.8/3.9.

    Returns ``(xi_down_max, xi_up_min)``: feasible are ξ in (−π/2, xi_down_max] and
    [xi_up_min, π/2) (the discriminant of eq. 3.6 is >= 0).
    """
    ratio = veh.K_L0 / veh.K_L
    root_ = math.sqrt(ratio * ratio + veh.K_D0 / veh.K_D)
    c = 2.0 * veh.K_D / veh.K_L
    return math.atan(c * (ratio - root_)), math.atan(c * (ratio + root_))


def _feasible_text(veh: Vehicle) -> str:
    lo, hi = feasible_glide_angles(veh)
    return (f"feasible glide angles are xi <= {math.degrees(lo):.3f} deg (down) or "
            f"xi >= {math.degrees(hi):.3f} deg (up), |xi| < 90 deg")


def angle_of_attack(xi: float, veh: Vehicle) -> float:
    """Equilibrium α (rad) for glide angle ξ (rad): the small root of eq. 3.6 (eq. 3.10).

    Raises
    ------
    GliderConfigError
        ξ outside the range of eqs. 3.8/3.9.
    """
    if not math.isfinite(xi):
        raise GliderConfigError(f"glide angle xi must be a finite number (got {xi})")
    if not (math.isfinite(xi) and abs(xi) < 0.5 * math.pi) or xi == 0.0:
        raise GliderConfigError(f"glide angle {math.degrees(xi):.3f} deg: {_feasible_text(veh)}")
    t = math.tan(xi)
    b = veh.K_L / veh.K_D * t
    c = (veh.K_D0 + veh.K_L0 * t) / veh.K_D
    disc = b * b - 4.0 * c  # eq. 3.7
    if disc < 0.0:
        raise GliderConfigError(f"glide angle {math.degrees(xi):.3f} deg is infeasible: "
                                f"{_feasible_text(veh)}")
    # root of α² + b α + c = 0 of smaller magnitude, written without cancellation
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    return c / q


def _straight(veh: Vehicle, xi: float, alpha: float, speed: float, m_b: float,
              r_p3: float) -> Equilibrium:
    theta = xi + alpha
    v = (speed * math.cos(alpha), 0.0, speed * math.sin(alpha))
    # eq. 3.12 (m_3 − m_1 = m_f3 − m_f1)
    r_p1 = -r_p3 * math.tan(theta) + (
        (veh.m3 - veh.m1) * v[0] * v[2] + (veh.K_M0 + veh.K_M * alpha) * speed**2
    ) / (veh.m_bar * veh.g * math.cos(theta))
    r_p = (r_p1, 0.0, r_p3)
    zero = (0.0, 0.0, 0.0)
    return Equilibrium(
        kind="straight", xi=xi, V=speed, alpha=alpha, beta=0.0, theta=theta, phi=0.0,
        omega3=0.0, r_p=r_p, m_b=m_b, m0=veh.excess_mass(m_b), v=v, Omega=zero,
        p_p=momentum_from_rate(v, zero, r_p, zero, veh.m_bar),
    )


def _lift_drag_factor(veh: Vehicle, xi: float, alpha: float) -> float:
    """m_0 g / V² at a straight glide, from eq. 3.11."""
    return (-math.sin(xi) * (veh.K_D0 + veh.K_D * alpha**2)
            + math.cos(xi) * (veh.K_L0 + veh.K_L * alpha))


def straight_glide(veh: Vehicle, xi: float, *, V: float | None = None,  # noqa: N803
                   m_b: float | None = None, r_p3: float = 0.04) -> Equilibrium:
    """Straight glide at angle ξ (rad) from a speed V (m/s) or a ballast m_b (kg).

    Thesis eqs. 3.6–3.12 with r_P3 fixed (m). Give exactly one of ``V`` and ``m_b``.

    Raises
    ------
    GliderConfigError
        ξ infeasible (eqs. 3.8/3.9), V <= 0, a speed needing a ballast outside
        0 .. m (the displaced fluid), r_P3 not finite, or a ballast that cannot hold ξ (its
        net buoyancy has the wrong sign or is zero).
    """
    if (V is None) == (m_b is None):
        raise GliderConfigError("give exactly one of the speed V and the ballast m_b")
    if not math.isfinite(r_p3):
        raise GliderConfigError(f"movable-mass position r_P3 must be a finite length (got "
                                f"{r_p3} m)")
    alpha = angle_of_attack(xi, veh)
    factor = _lift_drag_factor(veh, xi, alpha)
    if V is not None:
        if not math.isfinite(V):
            raise GliderConfigError(f"speed V must be a finite number > 0 m/s (got {V})")
        if not V > 0.0:
            raise GliderConfigError(f"speed V must be > 0 m/s (got {V})")
        m0 = factor * V * V / veh.g  # eq. 3.11
        m_b = m0 + veh.m_b_neutral
        if not 0.0 <= m_b <= veh.m:
            raise GliderConfigError(
                f"speed V = {V:g} m/s needs a ballast m_b = {m_b:.4g} kg, outside 0 .. "
                f"{veh.m:g} kg (the displaced fluid m): no glide of this vehicle")
        return _straight(veh, xi, alpha, V, m_b, r_p3)
    if not math.isfinite(m_b):
        raise GliderConfigError(f"ballast m_b must be a finite number in 0 .. {veh.m:g} kg "
                                f"(got {m_b})")
    if not 0.0 <= m_b <= veh.m:
        raise GliderConfigError(f"ballast m_b = {m_b} kg is outside 0 .. {veh.m:g} kg (the "
                                "displaced fluid m)")
    m0 = veh.excess_mass(m_b)
    if not math.isfinite(m0) or m0 * factor <= 0.0:
        direction = "down (m_b > " if xi < 0.0 else "up (m_b < "
        raise GliderConfigError(
            f"ballast m_b = {m_b} kg gives net buoyancy m_0 = {m0:.4f} kg, which cannot glide "
            f"at xi = {math.degrees(xi):.3f} deg: gliding {direction}"
            f"{veh.m_b_neutral:.4f} kg) needs m_0 {'>' if xi < 0.0 else '<'} 0"
        )
    return _straight(veh, xi, alpha, math.sqrt(m0 * veh.g / factor), m_b, r_p3)


def opposite_ballast(veh: Vehicle, m_b: float) -> float:
    """Ballast with the same |m_0| and the opposite sign (kg): the thesis' m_bu from m_bd."""
    return 2.0 * veh.m_b_neutral - m_b


# --------------------------------------------------------------------------- spiral


def _spiral_state(z: Sequence[float], veh: Vehicle, xi: float, fixed: dict[str, float]
                  ) -> Equilibrium:
    """Equilibrium candidate from the unknowns z = (α, β, θ, ω3, r_P1, a, b).

    ``a`` is φ or r_P2 (whichever is not fixed), ``b`` is m_b or V.
    """
    alpha, beta, theta, omega3, r_p1, a, b = (float(c) for c in z)
    phi = fixed.get("phi", a)
    r_p2 = fixed.get("r_p2", a)
    speed = fixed.get("V", b)
    m_b = fixed.get("m_b", b)
    ca, cb = math.cos(alpha), math.cos(beta)
    v = (speed * ca * cb, speed * math.sin(beta), speed * math.sin(alpha) * cb)
    # Ω = ω3 Rᵀk, Rᵀk = (−sin θ, sin φ cos θ, cos φ cos θ) (eq. 2.11)
    k_b = (-math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta))
    omega = (omega3 * k_b[0], omega3 * k_b[1], omega3 * k_b[2])
    r_p = (r_p1, r_p2, fixed["r_p3"])
    return Equilibrium(
        kind="spiral", xi=xi, V=speed, alpha=alpha, beta=beta, theta=theta, phi=phi,
        omega3=omega3, r_p=r_p, m_b=m_b, m0=veh.excess_mass(m_b), v=v, Omega=omega,
        p_p=momentum_from_rate(v, omega, r_p, (0.0, 0.0, 0.0), veh.m_bar),
    )


def _spiral_residual(z: Sequence[float], veh: Vehicle, xi: float, fixed: dict[str, float]
                     ) -> list[float]:
    eq = _spiral_state(z, veh, xi, fixed)
    d = rhs3d(0.0, eq.state3d(), (0.0, 0.0, 0.0), 0.0, veh)
    # Ω̇ = 0, v̇ = 0 (eqs. 3.13/3.14 for this model) and the glide angle: ż = −V sin ξ
    return [*d[X3_RATES], *d[X3_VELOCITY], d[X3_DEPTH] / eq.V + math.sin(xi)]


def spiral_glide(
    veh: Vehicle, xi: float, *, phi: float | None = None, r_p2: float | None = None,
    V: float | None = None, m_b: float | None = None, r_p3: float = 0.04,  # noqa: N803
    steps: int = 0,
) -> Equilibrium:
    """Steady spiral glide of the 3D model (thesis §3.1.2, eqs. 3.13–3.14), solved numerically.

    Parameters
    ----------
    veh : Vehicle
    xi : float
        Glide path angle (rad, + up), |ξ| beyond the straight-glide limit of eqs. 3.8/3.9.
    phi, r_p2 : float
        Exactly one: the roll angle (rad, + right wing down) or the lateral mass offset (m).
    V, m_b : float
        Exactly one: the speed (m/s) or the ballast (kg).
    r_p3 : float
        Fixed vertical movable-mass position (m).
    steps : int
        Continuation steps from the straight glide (0: about one per 2° of roll or 2 mm of
        r_P2, at least 4).

    Raises
    ------
    GliderConfigError
        Infeasible angle, ballast or speed, or no spiral found (the message says what is).
    """
    if (phi is None) == (r_p2 is None):
        raise GliderConfigError("give exactly one of the roll phi and the offset r_P2")
    if (V is None) == (m_b is None):
        raise GliderConfigError("give exactly one of the speed V and the ballast m_b")
    straight = straight_glide(veh, xi, V=V, m_b=m_b, r_p3=r_p3)
    target = phi if phi is not None else r_p2
    if not math.isfinite(target):
        what = "roll phi" if phi is not None else "lateral movable-mass offset r_P2"
        raise GliderConfigError(f"{what} must be a finite number (got {target})")
    if phi is not None and abs(phi) >= 0.5 * math.pi:
        raise GliderConfigError(f"roll {math.degrees(phi):.1f} deg: |phi| must be < 90 deg")
    if target == 0.0:
        return straight
    key_a = "phi" if phi is not None else "r_p2"
    key_b = "V" if V is not None else "m_b"
    if steps <= 0:
        scale = math.radians(2.0) if phi is not None else 0.002
        steps = max(4, math.ceil(abs(target) / scale))
    free_a = straight.r_p[1] if key_a == "phi" else straight.phi
    free_b = straight.m_b if key_b == "V" else straight.V
    z = np.array([straight.alpha, 0.0, straight.theta, 0.0, straight.r_p[0], free_a, free_b])
    fixed = {"r_p3": r_p3, key_b: V if V is not None else m_b}
    reached = 0.0
    # imported here: scipy.optimize costs about 0.3 s of CPU to import, and a planar
    # glider's processes (and the mission runner) never solve a spiral
    from scipy.optimize import root

    for i in range(1, steps + 1):
        fixed[key_a] = target * i / steps
        sol = root(_spiral_residual, z, args=(veh, xi, fixed), method="hybr",
                   options={"xtol": 1e-13})
        if not (sol.success and np.all(np.isfinite(sol.x)) and np.max(np.abs(sol.x - z)) < 1.0):
            break
        z = sol.x
        eq = _spiral_state(z, veh, xi, fixed)
        err = max(abs(c) for c in _spiral_residual(z, veh, xi, fixed))
        if not (err < _SPIRAL_TOL and eq.V > 0.0 and abs(eq.beta) < 0.5 * math.pi):
            break
        reached = fixed[key_a]
        if i == steps:
            return eq
    if key_a == "phi":
        what, got = f"roll {math.degrees(target):.2f} deg", f"{math.degrees(reached):.2f} deg"
    else:
        what, got = f"r_P2 = {target:.4f} m", f"{reached:.4f} m"
    raise GliderConfigError(
        f"no steady spiral found at xi = {math.degrees(xi):.2f} deg with {what}: the spiral "
        f"family from the straight glide was followed up to {got}; try a smaller roll or "
        f"offset ({_feasible_text(veh)})"
    )
