"""One description per model ('3d', 'planar'): state size, named fields, right-hand side,
step, depth, speed, body rate, NED position and the conversion to/from the 3D state.

Code that works for both models asks :func:`describe` instead of branching on the model
name. The named slices (``position``, ``quaternion``, ``rates``, ``velocity``, ``r_p``,
``p_p``, ``m_b``, ``body``) are those of :mod:`glider_ros.model.dynamics` (``X3_*``,
``X2_*``) and index the layouts of docs/CONTRACT.md and of their derivatives; a field the
plane does not have (the quaternion) is ``None`` there.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from glider_ros.model.current import Current
from glider_ros.model.dynamics import (
    N_STATE_3D,
    N_STATE_PLANAR,
    STATE_3D_NAMES,
    STATE_PLANAR_NAMES,
    X2_BODY,
    X2_DEPTH,
    X2_M_B,
    X2_P_P,
    X2_POSITION,
    X2_R_P,
    X2_RATES,
    X2_VELOCITY,
    X3_BODY,
    X3_DEPTH,
    X3_M_B,
    X3_P_P,
    X3_POSITION,
    X3_QUATERNION,
    X3_R_P,
    X3_RATES,
    X3_VELOCITY,
    State,
    planar_from_state3d,
    rhs3d_current,
    rhs_planar_current,
    state3d_from_planar,
)
from glider_ros.model.integrate import rk4_timed, step3d, step_planar
from glider_ros.model.params import Vehicle

__all__ = ["MODEL_3D", "MODEL_PLANAR", "ModelDescription", "describe"]


@dataclass(frozen=True)
class ModelDescription:
    """How one model lays out and advances its state (module docstring)."""

    name: str
    n_state: int
    names: tuple[str, ...]
    position: slice  # NED position: (x, y, z) in 3D, (x, z) in the plane (m)
    quaternion: slice | None  # body → NED, scalar first (3D only)
    rates: slice  # body angular velocity Ω (rad/s): (Ω1, Ω2, Ω3) or (Ω2,)
    velocity: slice  # body velocity through the water v (m/s): (v1, v2, v3) or (v1, v3)
    r_p: slice  # movable-mass position (m, body)
    p_p: slice  # movable-mass momentum (kg m/s, body)
    m_b: int  # ballast mass (kg)
    depth_index: int  # z (m, down)
    body: slice  # Ω, v, r_P, P_P, m_b: everything after the pose (position, attitude)

    @property
    def planar(self) -> bool:
        """True for the vertical-plane model."""
        return self.quaternion is None

    def depth(self, x: Sequence[float]) -> float:
        """Depth z (m)."""
        return x[self.depth_index]

    def speed(self, x: Sequence[float]) -> float:
        """Speed through the water |v| (m/s)."""
        return math.sqrt(sum(c * c for c in x[self.velocity]))

    def rate(self, x: Sequence[float]) -> float:
        """Body angular rate |Ω| (rad/s)."""
        return math.sqrt(sum(c * c for c in x[self.rates]))

    def ned(self, x: Sequence[float]) -> tuple[float, float, float]:
        """Position (north, east, down) (m); the plane is the x–z plane (east = 0)."""
        if self.planar:
            north, down = x[self.position]
            return north, 0.0, down
        north, east, down = x[self.position]
        return north, east, down

    def position_of(self, ned: Sequence[float]) -> tuple[float, ...]:
        """A (north, east, down) vector (m or m/s) as this model's position field: the plane
        keeps (north, down); the inverse of :meth:`ned` where east is 0."""
        north, east, down = ned
        return (north, down) if self.planar else (north, east, down)

    def to_3d(self, x: Sequence[float]) -> State:
        """The state as X3 (the plane embedded at y = 0, ψ = 0)."""
        return state3d_from_planar(x) if self.planar else tuple(x)

    def from_3d(self, x3: Sequence[float]) -> State:
        """X3 as this model's state (the plane: projected)."""
        return planar_from_state3d(x3) if self.planar else tuple(x3)

    def step(self, x: Sequence[float], u: Sequence[float], u4: float, t: float, h: float,
             n: int, veh: Vehicle, current: Current | None = None) -> State:
        """The state ``h`` s after ``x`` (time ``t``) with (u, u4) held, RK4 with ``n``
        substeps; in still water (``current`` None) exactly the thesis' path."""
        if current is None:
            if self.planar:
                return step_planar(x, u[0], u[2], u4, h, n, veh)
            return step3d(x, u, u4, h, n, veh)
        f: Callable[[float, Sequence[float]], State]
        if self.planar:
            u1, u3 = u[0], u[2]

            def f(tt: float, xx: Sequence[float]) -> State:
                return rhs_planar_current(tt, xx, u1, u3, u4, veh, current)
        else:
            uu = (u[0], u[1], u[2])

            def f(tt: float, xx: Sequence[float]) -> State:
                return rhs3d_current(tt, xx, uu, u4, veh, current)
        return rk4_timed(f, x, t, h, n, self.quaternion)


MODEL_3D = ModelDescription(
    "3d", N_STATE_3D, STATE_3D_NAMES, position=X3_POSITION, quaternion=X3_QUATERNION,
    rates=X3_RATES, velocity=X3_VELOCITY, r_p=X3_R_P, p_p=X3_P_P, m_b=X3_M_B,
    depth_index=X3_DEPTH, body=X3_BODY)
MODEL_PLANAR = ModelDescription(
    "planar", N_STATE_PLANAR, STATE_PLANAR_NAMES, position=X2_POSITION, quaternion=None,
    rates=X2_RATES, velocity=X2_VELOCITY, r_p=X2_R_P, p_p=X2_P_P, m_b=X2_M_B,
    depth_index=X2_DEPTH, body=X2_BODY)
_MODELS = {m.name: m for m in (MODEL_3D, MODEL_PLANAR)}


def describe(model: str) -> ModelDescription:
    """The description of model ``'3d'`` or ``'planar'``."""
    try:
        return _MODELS[model]
    except KeyError:
        raise ValueError(f"model must be '3d' or 'planar', got {model!r}") from None
