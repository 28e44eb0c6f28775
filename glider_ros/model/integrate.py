"""Fixed-step classical Runge–Kutta (order 4) on plain tuples of floats.

The per-step path of the simulator: no numpy per call. Inputs are held constant over the
step (zero-order hold, docs/CONTRACT.md "Timing"). ``step3d`` renormalises the attitude
quaternion after every substep (RK4 does not preserve |q| = 1; the drift is O(h⁵) per step).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glider_ros.model.dynamics import (
    N_STATE_3D,
    N_STATE_PLANAR,
    X3_BODY,
    X3_POSITION,
    X3_QUATERNION,
    State,
    rhs3d,
    rhs_planar,
)
from glider_ros.model.params import Vehicle

__all__ = ["from_array", "rk4_timed", "step3d", "step_planar", "to_array"]


def step3d(
    x: Sequence[float], u: Sequence[float], u4: float, h: float, n: int, veh: Vehicle,
    renormalize: bool = True,
) -> State:
    """Advance the 3D model by ``h`` seconds with ``n`` RK4 substeps of ``h / n``.

    Parameters
    ----------
    x : sequence of 20 floats
        State X3 at the start of the step.
    u : sequence of 3 floats
        Movable-mass force (N, body), held over the step.
    u4 : float
        Ballast rate (kg/s), held over the step.
    h : float
        Step duration (s).
    n : int
        Number of RK4 substeps (>= 1).
    veh : Vehicle
    renormalize : bool
        Rescale the quaternion to unit length after each substep.

    Returns
    -------
    tuple of 20 floats
        State at the end of the step.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1 (got {n})")
    dt = h / n
    half = 0.5 * dt
    sixth = dt / 6.0
    u = (float(u[0]), float(u[1]), float(u[2]))
    x = tuple(x)
    for _ in range(n):
        k1 = rhs3d(0.0, x, u, u4, veh)
        k2 = rhs3d(0.0, [a + half * b for a, b in zip(x, k1, strict=True)], u, u4, veh)
        k3 = rhs3d(0.0, [a + half * b for a, b in zip(x, k2, strict=True)], u, u4, veh)
        k4 = rhs3d(0.0, [a + dt * b for a, b in zip(x, k3, strict=True)], u, u4, veh)
        x = tuple(a + sixth * (b1 + 2.0 * (b2 + b3) + b4)
                  for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True))
        if renormalize:
            q0, q1, q2, q3 = x[X3_QUATERNION]
            s = 1.0 / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
            x = (*x[X3_POSITION], q0 * s, q1 * s, q2 * s, q3 * s, *x[X3_BODY])
    return x


def step_planar(
    x: Sequence[float], u1: float, u3: float, u4: float, h: float, n: int, veh: Vehicle
) -> State:
    """Advance the vertical-plane model by ``h`` seconds with ``n`` RK4 substeps.

    Parameters are those of :func:`step3d` with the planar state X2 and inputs u1, u3 (N).
    """
    if n < 1:
        raise ValueError(f"n must be >= 1 (got {n})")
    dt = h / n
    half = 0.5 * dt
    sixth = dt / 6.0
    x = tuple(x)
    for _ in range(n):
        k1 = rhs_planar(0.0, x, u1, u3, u4, veh)
        k2 = rhs_planar(0.0, [a + half * b for a, b in zip(x, k1, strict=True)], u1, u3, u4, veh)
        k3 = rhs_planar(0.0, [a + half * b for a, b in zip(x, k2, strict=True)], u1, u3, u4, veh)
        k4 = rhs_planar(0.0, [a + dt * b for a, b in zip(x, k3, strict=True)], u1, u3, u4, veh)
        x = tuple(a + sixth * (b1 + 2.0 * (b2 + b3) + b4)
                  for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True))
    return x


def rk4_timed(
    f: Callable[[float, Sequence[float]], State], x: Sequence[float], t: float, h: float,
    n: int, quaternion: slice | None,
) -> State:
    """Advance ``x`` from time ``t`` by ``h`` seconds with ``n`` RK4 substeps of ``f(t, x)``.

    The path of a time- or position-dependent right-hand side (moving water): the stages are
    evaluated at t, t + dt/2, t + dt/2, t + dt. ``quaternion`` (e.g. ``slice(3, 7)``) names
    the attitude quaternion renormalised after every substep, None for none.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1 (got {n})")
    dt = h / n
    half = 0.5 * dt
    sixth = dt / 6.0
    x = tuple(x)
    for i in range(n):
        ti = t + i * dt
        k1 = f(ti, x)
        k2 = f(ti + half, [a + half * b for a, b in zip(x, k1, strict=True)])
        k3 = f(ti + half, [a + half * b for a, b in zip(x, k2, strict=True)])
        k4 = f(ti + dt, [a + dt * b for a, b in zip(x, k3, strict=True)])
        x = tuple(a + sixth * (b1 + 2.0 * (b2 + b3) + b4)
                  for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True))
        if quaternion is not None:
            q0, q1, q2, q3 = x[quaternion]
            s = 1.0 / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
            x = (*x[:quaternion.start], q0 * s, q1 * s, q2 * s, q3 * s, *x[quaternion.stop:])
    return x


def to_array(x: Sequence[float]) -> NDArray[np.float64]:
    """State tuple → 1-D float64 array."""
    return np.asarray(x, dtype=np.float64)


def from_array(x: ArrayLike) -> State:
    """1-D array (X3 or X2) → tuple of Python floats, checked for length."""
    arr = np.asarray(x, dtype=np.float64).ravel()
    if arr.size not in (N_STATE_3D, N_STATE_PLANAR):
        raise ValueError(f"state has {arr.size} elements, expected {N_STATE_3D} or "
                         f"{N_STATE_PLANAR}")
    return tuple(arr.tolist())
