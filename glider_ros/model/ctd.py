"""A synthetic CTD (conductivity, temperature, depth) sampled at the glider (docs/MODEL.md
"Synthetic CTD", the ``ctd:`` section).

The water's potential temperature θ (°C, referenced to 0 dbar) and practical salinity S_P
come from the scenario's gridded current file when it holds them
(:class:`glider_ros.model.gridded_water.GriddedWater`: interpolated at the glider's time
and position, latitude φ and longitude λ the glider's), else from a depth profile in the
scenario (linear between rows, held beyond the ends; φ, λ the ``datum:``'s, required: the
mission's extent is a few km). At each sample, with TEOS-10 (the ``gsw`` package): the sea
pressure p = gsw.p_from_z(−z, φ) (dbar), absolute salinity S_A = gsw.SA_from_SP(S_P, p, λ,
φ), conservative temperature Θ = gsw.CT_from_pt(S_A, θ), the in-situ temperature
t = gsw.t_from_CT(S_A, Θ, p) and the conductivity C = gsw.C_from_SP(S_P, t, p) (mS/cm). The
instrument then measures t and C with white noise (seeded, one PCG64 stream of its own) and
the salinity and density a glider's processing would derive from them:
S_P = gsw.SP_from_C(C, t, p), ρ = gsw.rho(S_A, Θ, p) with S_A, Θ of the measured values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import gsw
import numpy as np

from glider_ros.model.params import NON_NEGATIVE, POSITIVE, GliderConfigError, param

if TYPE_CHECKING:
    from glider_ros.model.gridded_water import GriddedWater

__all__ = ["CTD", "CTDConfig", "CTDSample"]


@dataclass(frozen=True)
class CTDConfig:
    """The ``ctd:`` section (absent: no CTD). The profile may be left out (empty) when the
    gridded current file holds T and S."""

    depths: tuple[float, ...] = param("m", "profile depths, increasing", default=())
    potential_temperature: tuple[float, ...] = param("degC", "θ at the depths (ITS-90, "
                                                     "referenced to 0 dbar)", default=())
    salinity: tuple[float, ...] = param("PSU", "practical salinity at the depths",
                                        default=())
    period: float = param("s", "sample period (a multiple of timing.control_period)",
                          check=POSITIVE, default=1.0)
    temperature_noise: float = param("degC", "temperature noise, standard deviation",
                                     check=NON_NEGATIVE, default=0.002)
    conductivity_noise: float = param("S/m", "conductivity noise, standard deviation",
                                      check=NON_NEGATIVE, default=0.0003)
    seed: int = param("-", "seed of the noise (its own stream)", default=2)

    def __post_init__(self) -> None:
        n = len(self.depths)
        if len(self.potential_temperature) != n or len(self.salinity) != n:
            raise GliderConfigError("ctd: depths, potential_temperature and salinity need "
                                    "the same length (>= 1, or all empty with T/S in the "
                                    "current file)")
        if any(b <= a for a, b in zip(self.depths, self.depths[1:], strict=False)):
            raise GliderConfigError("ctd.depths must increase")
        if not all(0.0 < s < 42.0 for s in self.salinity):
            raise GliderConfigError("ctd.salinity must be within (0, 42) PSU")
        if not all(-2.5 < t < 40.0 for t in self.potential_temperature):
            raise GliderConfigError("ctd.potential_temperature must be within (-2.5, 40) degC")
        if self.seed < 0:
            raise GliderConfigError(f"ctd.seed must be >= 0 (got {self.seed})")


@dataclass(frozen=True)
class CTDSample:
    """One CTD sample: what the instrument reports (SI but for the oceanographic units
    the data formats use)."""

    t: float  # s, sim time
    pressure: float  # dbar, sea pressure
    temperature: float  # degC, in situ, ITS-90 (measured)
    conductivity: float  # S/m (measured)
    salinity: float  # PSU, practical, from the measured C, t, p
    density: float  # kg/m^3, in situ, from the measured values


class CTD:
    """Samples at the glider of the gridded T/S, or else of the ``ctd:`` profile (module
    docstring).

    Parameters
    ----------
    cfg : CTDConfig
    latitude_deg, longitude_deg : float
        The datum (where the profile is).
    gridded : GriddedWater, optional
        T and S of the current file; None: the profile (which must then have rows).
    """

    def __init__(self, cfg: CTDConfig, latitude_deg: float, longitude_deg: float,
                 gridded: GriddedWater | None = None) -> None:
        if gridded is None and not cfg.depths:
            raise GliderConfigError("ctd: no profile (depths, potential_temperature, "
                                    "salinity) and no sea_water_potential_temperature / "
                                    "sea_water_salinity in a gridded current file")
        self.cfg = cfg
        self.lat, self.lon = latitude_deg, longitude_deg
        self.gridded = gridded
        self.rng = np.random.Generator(np.random.PCG64(cfg.seed))
        self._z = np.asarray(cfg.depths, dtype=float)
        self._pt = np.asarray(cfg.potential_temperature, dtype=float)
        self._sp = np.asarray(cfg.salinity, dtype=float)

    def water(self, depth: float, t: float = 0.0, north: float = 0.0,
              east: float = 0.0) -> tuple[float, float, float, float]:
        """θ (degC), S_P (PSU), latitude and longitude (deg) of the water at ``depth`` m, time
        ``t`` s and (``north``, ``east``) m of the datum (the profile: depth alone)."""
        g = self.gridded
        if g is not None:
            ts = g.at(t, north, east, depth)
            if ts is not None:
                return (*ts, *g.geodetic(north, east))
        return (float(np.interp(depth, self._z, self._pt)),
                float(np.interp(depth, self._z, self._sp)), self.lat, self.lon)

    def truth(self, depth: float, t: float = 0.0, north: float = 0.0,
              east: float = 0.0) -> tuple[float, float, float, float, float]:
        """Sea pressure (dbar), in-situ temperature (degC), conductivity (S/m), latitude and
        longitude (deg) of the water at ``depth`` m (time and place as :meth:`water`),
        noise-free."""
        z = max(depth, 0.0)
        pt, sp, lat, lon = self.water(z, t, north, east)
        p = float(gsw.p_from_z(-z, lat))
        sa = gsw.SA_from_SP(sp, p, lon, lat)
        temp = float(gsw.t_from_CT(sa, gsw.CT_from_pt(sa, pt), p))
        c = float(gsw.C_from_SP(sp, temp, p)) / 10.0  # mS/cm -> S/m
        return p, temp, c, lat, lon

    def sample(self, t_s: float, depth: float, north: float = 0.0,
               east: float = 0.0) -> CTDSample:
        """A measured sample at time ``t_s`` (s), ``depth`` (m) and (``north``, ``east``) m
        of the datum."""
        p, t, c, lat, lon = self.truth(depth, t_s, north, east)
        t += self.cfg.temperature_noise * self.rng.standard_normal()
        c += self.cfg.conductivity_noise * self.rng.standard_normal()
        c = max(c, 0.0)
        sp = float(gsw.SP_from_C(10.0 * c, t, p))
        sa = gsw.SA_from_SP(sp, p, lon, lat)
        rho = float(gsw.rho(sa, gsw.CT_from_t(sa, t, p), p))
        return CTDSample(t_s, p, t, c, sp, rho)
