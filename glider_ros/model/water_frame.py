"""Guidance toward a target fixed in the water: it flies in the frame that drifts with a
uniform current (docs/MODEL.md "Moving water", "A target fixed in the water").

In a uniform, steady current v_c the water frame moves rigidly over ground, and the glider's
motion through the water does not depend on v_c (Galilean invariance). A target fixed in the
water (a drifter, a tagged water mass, a Lagrangian station) is then reached exactly as in
still water if guidance sees positions relative to the water: ground position − v_c·t, and
so are the waypoints of a survey of a drifting water mass.
:class:`WaterFrameGuidance` feeds the wrapped guidance those positions; every other
attribute (mission state, events, set-points) is the wrapped guidance's own. A target given
over ground at time t (the ``target`` topic, an action goal) is where that water is at t.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any

from glider_ros.model.description import ModelDescription
from glider_ros.model.mission import Leg

__all__ = ["WaterFrameGuidance"]


class WaterFrameGuidance:
    """``inner`` guidance fed positions in the water frame of a uniform current.

    Parameters
    ----------
    inner
        The guidance (2D or 3D) to wrap.
    desc
        The model's description (where the position is in the state).
    drift_ned
        The current (north, east, down), m/s; in the plane (north, down) is used.
    """

    def __init__(self, inner: Any, desc: ModelDescription,
                 drift_ned: tuple[float, float, float]) -> None:
        v = desc.position_of(drift_ned)
        object.__setattr__(self, "_inner", inner)
        object.__setattr__(self, "_pos", desc.position)
        object.__setattr__(self, "_v", v)
        object.__setattr__(self, "_t", 0.0)  # s, the latest update or set_target

    def water_position(self, t: float, position: tuple[float, ...]) -> tuple[float, ...]:
        """Ground position (m, NED) at sim time ``t`` (s) → water-frame position (m)."""
        return tuple(p - v * t for p, v in zip(position, self._v, strict=True))

    def _state(self, t: float, state: Any) -> tuple[float, ...]:
        x = tuple(state)
        pos = self._pos
        return (*x[:pos.start], *self.water_position(t, x[pos]), *x[pos.stop:])

    @property
    def target_ned(self) -> tuple[float, float, float] | None:
        """Where the target is over ground now (m, NED; the latest update's time), so the
        status and the metrics measure the ground track against the drifting target."""
        tgt = self._inner.target_ned
        if tgt is None:
            return None
        vn, ve = self._v[0], (0.0 if len(self._v) == 2 else self._v[1])
        return tgt[0] + vn * self._t, tgt[1] + ve * self._t, tgt[2]

    def update(self, t: float, state: Any) -> Any:
        """The wrapped guidance's update on the water-frame state."""
        object.__setattr__(self, "_t", t)
        return self._inner.update(t, self._state(t, state))

    def _ne(self, t: float, north: float, east: float) -> tuple[float, float]:
        vn, ve = self._v[0], (0.0 if len(self._v) == 2 else self._v[1])
        return north - vn * t, east - ve * t

    def set_target(self, t: float, target_ned: tuple[float, float, float], state: Any) -> None:
        """A target over ground at ``t`` (m, NED): the water that is there then."""
        n, e, d = target_ned
        object.__setattr__(self, "_t", t)
        self._inner.set_target(t, (*self._ne(t, n, e), d), self._state(t, state))

    def set_mission(self, t: float, route: Iterable[Leg], state: Any,
                    band: tuple[float, float] | None = None) -> None:
        """Waypoints over ground at ``t``: the water that is there then (3D only)."""
        legs = [dataclasses.replace(leg, **dict(zip(("north", "east"),
                                                    self._ne(t, leg.north, leg.east),
                                                    strict=True))) for leg in route]
        object.__setattr__(self, "_t", t)
        self._inner.set_mission(t, legs, self._state(t, state), band)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)

    def __setattr__(self, name: str, value: Any) -> None:
        setattr(self._inner, name, value)
