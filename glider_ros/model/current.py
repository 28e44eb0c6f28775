"""Ocean currents: the ``current:`` section and the sources the model samples.

One interface, :class:`Current`: :meth:`Current.sample` returns the horizontal water
velocity v_c = (north, east) (m/s), its partial time derivative ∂v_c/∂t (m/s²) and its
spatial gradient ∂v_c,i/∂x_j (1/s; i = north, east; j = north, east, down) at a position
(NED, m) and time (s). The dynamics sample it once per integration stage at the glider's
centre of buoyancy (docs/MODEL.md "Moving water"). The water moves horizontally: no source
has a vertical velocity, so the interface has none.

Sources (``current.kind``):

* ``uniform``: (north, east) m/s everywhere;
* ``profile``: a table depth → (north, east), linear in depth, held beyond its ends;
* ``gridded``: a CF NetCDF file (:mod:`glider_ros.model.gridded_current`), looked up at the
  glider's geodetic position (needs the scenario's ``datum:``);

to any of which tidal constituents may be added (``tide_*`` lists, one entry per
constituent): A_i cos(2π t / T_i − φ_i) along the direction χ_i (deg clockwise from north,
the flood direction).

A speed above ``MAX_PLAUSIBLE_SPEED`` anywhere is refused unless ``allow_fast`` is set.
``scale`` multiplies the source (not the tide): the same file or profile, stronger or
weaker (a sweep samples it). The guidance may fly a *forecast* that differs from the truth
the model integrates: ``forecast_scale`` and ``forecast_rotation_deg`` scale and rotate the
whole field.
"""

from __future__ import annotations

import bisect
import dataclasses
import itertools
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from glider_ros.model.params import GliderConfigError, param

__all__ = [
    "MAX_PLAUSIBLE_SPEED",
    "Current",
    "CurrentConfig",
    "CurrentSample",
    "ForecastCurrent",
    "ProfileCurrent",
    "TidalCurrent",
    "UniformCurrent",
    "build_current",
]

MAX_PLAUSIBLE_SPEED = 3.0  # m/s: faster water is refused unless current.allow_fast
_ZERO2 = (0.0, 0.0)
_ZERO6 = (0.0,) * 6


class CurrentSample(NamedTuple):
    """The water's (horizontal) velocity field at one point and time."""

    v: tuple[float, float]  # m/s, v_c (north, east)
    dv_dt: tuple[float, float]  # m/s², ∂v_c/∂t
    grad: tuple[float, ...]  # 1/s, ∂v_c,i/∂x_j row-major (i = N, E; j = N, E, D), 6 values


@dataclasses.dataclass(frozen=True)
class CurrentConfig:
    """The ``current:`` section (module docstring); absent = still water."""

    kind: str = param("-", "'uniform', 'profile' or 'gridded'")
    north: float = param("m/s", "uniform current, northward", default=0.0)
    east: float = param("m/s", "uniform current, eastward", default=0.0)
    depths: tuple[float, ...] | None = param("m", "profile depths, increasing", default=None)
    profile_north: tuple[float, ...] | None = param("m/s", "profile northward speeds",
                                                    default=None)
    profile_east: tuple[float, ...] | None = param("m/s", "profile eastward speeds",
                                                   default=None)
    tide_amplitude: tuple[float, ...] | None = param("m/s", "tidal constituent amplitudes",
                                                     default=None)
    tide_direction_deg: tuple[float, ...] | None = param(
        "deg", "flood direction of each constituent, clockwise from north", default=None)
    tide_period: tuple[float, ...] | None = param("s", "constituent periods (M2: 44714.2)",
                                                  default=None)
    tide_phase_deg: tuple[float, ...] | None = param("deg", "constituent phases at t = 0",
                                                     default=None)
    file: str | None = param("-", "gridded: CF NetCDF file (relative: to config/)",
                             default=None)
    time_offset: float = param("s", "gridded: file time of t = 0, seconds after the file's "
                               "first time", default=0.0)
    allow_fast: bool = param("-", f"accept speeds above {MAX_PLAUSIBLE_SPEED} m/s",
                             default=False)
    scale: float = param("-", "the truth = the source (uniform, profile or file) scaled by "
                         "this, before the tide", default=1.0)
    forecast_scale: float = param("-", "guidance forecast = truth scaled by this",
                                  default=1.0)
    forecast_rotation_deg: float = param("deg", "... and rotated by this (clockwise)",
                                         default=0.0)
    compensate: bool = param("-", "guidance allows for the forecast (crab angle)",
                             default=True)
    min_speed_made_good: float = param(
        "m/s", "guidance: less than this along the course = unreachable against the current",
        default=0.02)
    target_drifts: bool = param(
        "-", "the target is fixed in the water (a drifter, a water mass): it drifts with the "
        "uniform current and guidance flies in the water frame, no compensation",
        default=False)

    def __post_init__(self) -> None:
        if self.kind not in ("uniform", "profile", "gridded"):
            raise GliderConfigError(f"current.kind must be 'uniform', 'profile' or "
                                    f"'gridded' (got {self.kind!r})")
        if self.kind == "profile":
            d, n, e = self.depths, self.profile_north, self.profile_east
            if not d or n is None or e is None or not len(d) == len(n) == len(e):
                raise GliderConfigError("current: a profile needs depths, profile_north and "
                                        "profile_east of the same length >= 1")
            if any(b <= a for a, b in itertools.pairwise(d)):
                raise GliderConfigError(f"current.depths must increase (got {list(d)})")
        if self.kind == "gridded" and not self.file:
            raise GliderConfigError("current: kind 'gridded' needs current.file")
        tide = (self.tide_amplitude, self.tide_direction_deg, self.tide_period,
                self.tide_phase_deg)
        if any(c is not None for c in tide):
            if any(c is None for c in tide) or len({len(c) for c in tide}) != 1:
                raise GliderConfigError("current: tide_amplitude, tide_direction_deg, "
                                        "tide_period and tide_phase_deg need the same length")
            if any(p <= 0.0 for p in self.tide_period or ()):
                raise GliderConfigError("current.tide_period: every period must be > 0")
        if self.target_drifts and (self.kind != "uniform" or self.tide_amplitude is not None):
            raise GliderConfigError("current.target_drifts needs kind 'uniform' without a "
                                    "tide (water that moves as one frame)")
        if self.forecast_scale < 0.0:
            raise GliderConfigError("current.forecast_scale must be >= 0")
        if self.scale < 0.0:
            raise GliderConfigError("current.scale must be >= 0")
        peak = self.peak_speed_bound()
        if peak is not None and peak > MAX_PLAUSIBLE_SPEED and not self.allow_fast:
            raise GliderConfigError(
                f"current: speed up to {peak:.3g} m/s is implausible (> "
                f"{MAX_PLAUSIBLE_SPEED} m/s); set current.allow_fast: true to fly it")

    def tide_speed_bound(self) -> float:
        """Σ |A_i| (m/s), the most the tide adds."""
        return sum(abs(a) for a in self.tide_amplitude or ())

    def peak_speed_bound(self) -> float | None:
        """Upper bound of the speed of the analytic sources (m/s); None for gridded."""
        if self.kind == "uniform":
            base = math.hypot(self.north, self.east)
        elif self.kind == "profile":
            base = max(math.hypot(n, e) for n, e in
                       zip(self.profile_north or (), self.profile_east or (), strict=True))
        else:
            return None
        return self.scale * base + self.tide_speed_bound()


class Current(ABC):
    """A water velocity field (module docstring)."""

    #: True when v_c is the same everywhere and at all times (no water acceleration)
    steady_uniform: bool = False

    @abstractmethod
    def sample(self, t: float, n: float, e: float, d: float) -> CurrentSample:
        """v_c, ∂v_c/∂t and ∇v_c at (n, e, d) m NED and time t (s)."""

    def velocity(self, t: float, n: float, e: float, d: float) -> tuple[float, float]:
        """v_c (north, east) m/s at (n, e, d) and t."""
        return self.sample(t, n, e, d).v

    def velocities(self, t: NDArray[np.float64], pos_ned: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
        """(N, 2) v_c (north, east) m/s at the (N, 3) NED positions (m) ``pos_ned`` and the
        times ``t`` (s)."""
        return np.array([self.velocity(float(ti), *p) for ti, p in
                         zip(t, pos_ned, strict=True)], dtype=float).reshape(len(t), 2)

    def check_position(self, n: float, e: float, d: float, what: str) -> None:  # noqa: B027
        """Raise GliderConfigError when (n, e, d) lies outside the field (``what`` names it);
        analytic sources cover all space."""


class UniformCurrent(Current):
    """The same (north, east) m/s everywhere, at all times."""

    steady_uniform = True

    def __init__(self, north: float, east: float) -> None:
        self._sample = CurrentSample((float(north), float(east)), _ZERO2, _ZERO6)

    def sample(self, t: float, n: float, e: float, d: float) -> CurrentSample:
        return self._sample

    def velocities(self, t: NDArray[np.float64], pos_ned: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
        return np.tile(np.array(self._sample.v, dtype=float), (len(t), 1))


class ProfileCurrent(Current):
    """(north, east) m/s linear in depth between table rows, held beyond the ends."""

    def __init__(self, depths: Sequence[float], north: Sequence[float],
                 east: Sequence[float]) -> None:
        self.depths = [float(c) for c in depths]
        self.north = [float(c) for c in north]
        self.east = [float(c) for c in east]

    def sample(self, t: float, n: float, e: float, d: float) -> CurrentSample:
        ds = self.depths
        if not d > ds[0] or len(ds) == 1:  # also a NaN depth (the simulator reports it)
            return CurrentSample((self.north[0], self.east[0]), _ZERO2, _ZERO6)
        if d >= ds[-1]:
            return CurrentSample((self.north[-1], self.east[-1]), _ZERO2, _ZERO6)
        i = bisect.bisect_right(ds, d) - 1
        w = (d - ds[i]) / (ds[i + 1] - ds[i])
        dz = ds[i + 1] - ds[i]
        sn = (self.north[i + 1] - self.north[i]) / dz
        se = (self.east[i + 1] - self.east[i]) / dz
        v = (self.north[i] + w * (self.north[i + 1] - self.north[i]),
             self.east[i] + w * (self.east[i + 1] - self.east[i]))
        return CurrentSample(v, _ZERO2, (0.0, 0.0, sn, 0.0, 0.0, se))


class TidalCurrent(Current):
    """A base field plus harmonic constituents A_i cos(2π t / T_i − φ_i) along χ_i."""

    def __init__(self, base: Current, amplitude: Sequence[float],
                 direction_deg: Sequence[float], period: Sequence[float],
                 phase_deg: Sequence[float]) -> None:
        self.base = base
        self._terms = [
            (a * math.cos(math.radians(chi)), a * math.sin(math.radians(chi)),
             2.0 * math.pi / p, math.radians(ph))
            for a, chi, p, ph in zip(amplitude, direction_deg, period, phase_deg, strict=True)
        ]

    def sample(self, t: float, n: float, e: float, d: float) -> CurrentSample:
        b = self.base.sample(t, n, e, d)
        vn, ve = b.v[0], b.v[1]
        an, ae = b.dv_dt[0], b.dv_dt[1]
        for cn, ce, w, ph in self._terms:
            c, s = math.cos(w * t - ph), math.sin(w * t - ph)
            vn += cn * c
            ve += ce * c
            an -= cn * w * s
            ae -= ce * w * s
        return CurrentSample((vn, ve), (an, ae), b.grad)

    def check_position(self, n: float, e: float, d: float, what: str) -> None:
        self.base.check_position(n, e, d, what)


class ForecastCurrent(Current):
    """Another field scaled by ``scale`` and rotated by ``rotation`` (rad, clockwise seen
    from above, i.e. about NED z): the guidance's forecast of the truth, or the truth of a
    source scaled by ``current.scale``."""

    def __init__(self, truth: Current, scale: float, rotation: float) -> None:
        self.truth = truth
        self.steady_uniform = truth.steady_uniform
        self._c, self._s = scale * math.cos(rotation), scale * math.sin(rotation)

    def _rot(self, a: Sequence[float]) -> tuple[float, float]:
        c, s = self._c, self._s
        return (c * a[0] - s * a[1], s * a[0] + c * a[1])

    def sample(self, t: float, n: float, e: float, d: float) -> CurrentSample:
        b = self.truth.sample(t, n, e, d)
        g = b.grad
        c, s = self._c, self._s
        rows = (c * g[0] - s * g[3], c * g[1] - s * g[4], c * g[2] - s * g[5],
                s * g[0] + c * g[3], s * g[1] + c * g[4], s * g[2] + c * g[5])
        return CurrentSample(self._rot(b.v), self._rot(b.dv_dt), rows)


def build_current(cfg: CurrentConfig | None, datum: object | None = None,
                  config_dir: object | None = None) -> Current | None:
    """The truth field of a ``current:`` section (None: still water).

    ``datum`` (a :class:`glider_ros.model.geo.Datum`) and ``config_dir`` (where a relative
    ``file`` is looked for) are needed by ``kind: gridded`` only.
    """
    if cfg is None:
        return None
    base: Current
    if cfg.kind == "uniform":
        base = UniformCurrent(cfg.north, cfg.east)
    elif cfg.kind == "profile":
        assert cfg.depths and cfg.profile_north and cfg.profile_east
        base = ProfileCurrent(cfg.depths, cfg.profile_north, cfg.profile_east)
    else:
        from glider_ros.model.gridded_current import GriddedCurrent

        base = GriddedCurrent.open(cfg, datum, config_dir)
    if cfg.scale != 1.0:
        base = ForecastCurrent(base, cfg.scale, 0.0)
    if cfg.tide_amplitude:
        assert cfg.tide_direction_deg and cfg.tide_period and cfg.tide_phase_deg
        return TidalCurrent(base, cfg.tide_amplitude, cfg.tide_direction_deg,
                            cfg.tide_period, cfg.tide_phase_deg)
    return base


def forecast_of(cfg: CurrentConfig | None, truth: Current | None) -> Current | None:
    """The guidance's estimate: the truth, scaled and rotated as ``cfg`` says; None when the
    guidance does not compensate (or there is no current)."""
    if cfg is None or truth is None or not cfg.compensate:
        return None
    if cfg.forecast_scale == 1.0 and cfg.forecast_rotation_deg == 0.0:
        return truth
    return ForecastCurrent(truth, cfg.forecast_scale, math.radians(cfg.forecast_rotation_deg))
