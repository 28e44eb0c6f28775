"""The surface phase of a 3D glider between dives (docs/MODEL.md "Surface phase").

The model has no free surface, so the glider afloat is kinematic: when it broaches (z ≤ 0) on
a climb the guidance flies to the surface (set-point mode SURFACE), it floats level (θ = φ =
0, heading kept) at z = 0, at rest in the water (v = Ω = ṙ_P = 0; r_P and m_b held), and
drifts with the surface current v_c(t, x, y, 0). When the guidance dives again (mode DOWN or
TURN) the glider inflects at once onto the down-glide equilibrium at the same point and
heading: the state every mission starts from.
"""

from __future__ import annotations

from collections.abc import Sequence

from glider_ros.model.control import state3d_from_parts
from glider_ros.model.current import Current
from glider_ros.model.description import MODEL_3D, ModelDescription
from glider_ros.model.dynamics import X3_DEPTH, X3_M_B, X3_POSITION, X3_QUATERNION, X3_R_P
from glider_ros.model.equilibria import Equilibrium
from glider_ros.model.frames import euler_from_quat, quat_from_euler
from glider_ros.model.guidance import GlideMode
from glider_ros.model.params import Vehicle

__all__ = ["SurfacePhase", "dive_state"]

_ZERO3 = (0.0, 0.0, 0.0)


class SurfacePhase:
    """Afloat or not; the floating, drifting and inflecting states (module docstring).

    Parameters
    ----------
    veh : Vehicle
    dive : Equilibrium
        The down glide the glider inflects onto.
    current : Current or None
        The water (None: still).
    """

    def __init__(self, veh: Vehicle, dive: Equilibrium, current: Current | None) -> None:
        self.veh = veh
        self.dive = dive
        self.current = current
        self.afloat = False

    def next_state(self, x: tuple[float, ...], t: float, mode: GlideMode, h: float
                   ) -> tuple[float, ...] | None:
        """The state h s after ``x`` (time t) if the glider is or comes afloat, the
        inflected state if it dives, else None (the dynamics integrate)."""
        if self.afloat and mode in (GlideMode.DOWN, GlideMode.TURN):
            self.afloat = False
            return dive_state(x, self.dive, MODEL_3D)
        if not self.afloat:
            if mode != GlideMode.SURFACE or x[X3_DEPTH] > 0.0:
                return None
            self.afloat = True
            x = self.floating(x)
        return self.drift(x, t, h)

    def floating(self, x: Sequence[float]) -> tuple[float, ...]:
        """``x`` afloat: level at z = 0, heading kept, at rest in the water."""
        north, east, _ = x[X3_POSITION]
        psi, _, _ = euler_from_quat(x[X3_QUATERNION])
        return state3d_from_parts((north, east, 0.0), quat_from_euler(psi, 0.0, 0.0), _ZERO3,
                                  _ZERO3, tuple(x[X3_R_P]), _ZERO3, x[X3_M_B], self.veh)

    def drift(self, x: tuple[float, ...], t: float, h: float) -> tuple[float, ...]:
        """``x`` afloat h s later: carried by the surface water."""
        if self.current is None:
            return x
        north, east, depth = x[X3_POSITION]
        vn, ve = self.current.velocity(t, north, east, 0.0)[:2]
        return (north + vn * h, east + ve * h, depth, *x[X3_POSITION.stop:])


def dive_state(x: Sequence[float], dive: Equilibrium, model: ModelDescription
               ) -> tuple[float, ...]:
    """The glider of state ``x`` (of ``model``) on the ``dive`` glide at the surface (z = 0)
    above its position, its heading kept: the state a dive starts from."""
    x3 = model.to_3d(x)
    north, east, _ = x3[X3_POSITION]
    if model.planar:
        return dive.state_planar(north, 0.0)
    psi, _, _ = euler_from_quat(x3[X3_QUATERNION])
    return dive.state3d((north, east, 0.0), psi)
