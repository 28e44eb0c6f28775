"""Temperature and salinity from the scenario's CF NetCDF current file (docs/MODEL.md
"Synthetic CTD").

When ``current.file`` also holds the CF ``sea_water_potential_temperature`` (θ, °C or K,
referenced to 0 dbar; e.g. the ``thetao`` of the global physics analyses) and
``sea_water_salinity`` (practical salinity S_P, ``1e-3`` or PSU; ``so``), the synthetic CTD
samples them at the glider: the same multilinear interpolation in (time, depth, latitude,
longitude) as the current (:mod:`glider_ros.model.gridded_current`), on the current's clock
(``current.time_offset`` after the file's first record), the glider's geodetic position from
the current's, and the same lazy reading by bricks of cells. Each variable may sit on its own
grid (its own coordinates, found by standard name or axis); one without a time dimension is a
climatology, constant in time. Beyond the grid the values of its edge are held.

Non-finite cells (land, below the sea floor, ``_FillValue``) are no water: the interpolation
takes the finite corners of the glider's cell with their weights renormalised; a cell with no
finite corner holds the glider's last sample. Refused at start, in one line: only one of the
two variables, units other than those above, values outside the CTD's plausible range
(θ within (−2.5, 40) °C, S_P within (0, 42)) anywhere, or no water at the start.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from glider_ros.model.gridded_current import (
    BRICK,
    BRICK_TIMES,
    GriddedCurrent,
    brick_start,
    coordinate,
    find_dim,
    locate,
    seconds_since,
)
from glider_ros.model.params import GliderConfigError

__all__ = ["POTENTIAL_TEMPERATURE", "SALINITY", "GriddedField", "GriddedWater"]

POTENTIAL_TEMPERATURE = "sea_water_potential_temperature"
SALINITY = "sea_water_salinity"
_PRACTICAL = "sea_water_practical_salinity"  # CF's newer name of the same quantity
_CELSIUS = {"degC", "degree_Celsius", "degrees_Celsius", "Celsius", "celsius", "deg_C",
            "degrees_C", "degree_C", "C"}
_KELVIN = {"K", "kelvin", "degree_Kelvin", "degrees_Kelvin"}
_PSU = {"1e-3", "0.001", "psu", "PSU", "pss-78", "PSS-78", "1", "g kg-1", "g/kg"}
#: plausible ranges (the ``ctd:`` profile's checks)
THETA_RANGE = (-2.5, 40.0)  # degC
SALINITY_RANGE = (0.0, 42.0)  # PSU


class GriddedField:
    """One scalar variable of the file, interpolated (module docstring).

    Parameters
    ----------
    var : xarray.DataArray
        The variable (dimensions depth, latitude, longitude and optionally time).
    ds : xarray.Dataset
        Its dataset (for the coordinates).
    path : Path
        The file (for the messages).
    t_first : numpy.datetime64 or float
        The current's first record: time 0 of :meth:`value`'s ``ft``.
    scale, offset : float
        value = scale · stored + offset (units to °C or PSU).
    """

    def __init__(self, var: Any, ds: Any, path: Path, t_first: Any, scale: float = 1.0,
                 offset: float = 0.0) -> None:
        self.name = str(var.name)
        dims = {k: find_dim(var, ds, k, path, required=k != "time")
                for k in ("time", "depth", "latitude", "longitude")}
        extra = set(var.dims) - set(dims.values())
        if extra:
            raise GliderConfigError(f"current.file {path}: {var.name} has extra dimensions "
                                    f"{sorted(extra)}")
        if dims["time"] is None:  # a climatology: one time, held
            var = var.expand_dims("__time__")
            dims["time"] = "__time__"
            self.times = [0.0]
        else:
            t = np.asarray(ds[dims["time"]].values)
            self.times = coordinate(seconds_since(t, t_first), "time", path)
        self._var = var.transpose(dims["time"], dims["depth"], dims["latitude"],
                                  dims["longitude"])
        self.depths = coordinate(ds[dims["depth"]].values, "depth", path)
        self.lats = coordinate(ds[dims["latitude"]].values, "latitude", path)
        self.lons = coordinate(ds[dims["longitude"]].values, "longitude", path)
        self.scale, self.offset = scale, offset
        self._brick: tuple[int, int, int] | None = None
        self._values: np.ndarray | None = None

    def value_range(self) -> tuple[float, float]:
        """(min, max) of the finite values (converted), read one time step at a time; (nan,
        nan) if none is finite."""
        lo, hi = math.inf, -math.inf
        for it in range(len(self.times)):
            a = np.asarray(self._var[it].values, dtype=np.float64)
            a = a[np.isfinite(a)] * self.scale + self.offset
            if a.size:
                lo, hi = min(lo, float(a.min())), max(hi, float(a.max()))
        return (lo, hi) if lo <= hi else (math.nan, math.nan)

    def _corners(self, it: int, iy: int, ix: int) -> tuple[int, int, int]:
        """The brick holding the cell (it, iy, ix) and its corners + 1 (read when needed);
        its first indices."""
        nt, ny, nx = len(self.times), len(self.lats), len(self.lons)
        b = self._brick
        if (b is None or not (b[0] <= it and min(it + 1, nt - 1) < b[0] + BRICK_TIMES)
                or not (b[1] <= iy and min(iy + 1, ny - 1) < b[1] + 2 * BRICK + 2)
                or not (b[2] <= ix and min(ix + 1, nx - 1) < b[2] + 2 * BRICK + 2)):
            b = brick_start(it, iy, ix, nt, ny, nx)
            d = self._var.dims
            sel = {d[0]: slice(b[0], b[0] + BRICK_TIMES),
                   d[2]: slice(b[1], b[1] + 2 * BRICK + 2),
                   d[3]: slice(b[2], b[2] + 2 * BRICK + 2)}
            self._values = np.asarray(self._var.isel(sel).values, dtype=np.float64)
            self._brick = b
        return b

    def value(self, ft: float, depth: float, lat: float, lon: float) -> float:
        """The interpolated value (°C or PSU) at ``ft`` s of the current's clock, ``depth`` m,
        ``lat``, ``lon`` deg; NaN where no corner of the cell is finite."""
        axes = (self.times, self.depths, self.lats, self.lons)
        cells = [locate(a, c) for a, c in zip(axes, (ft, depth, lat, lon), strict=True)]
        b = self._corners(cells[0][0], cells[2][0], cells[3][0])
        idx, weights = [], []
        for (i, w, _), a, first in zip(cells, axes, (b[0], 0, b[1], b[2]), strict=True):
            hi = min(i + 1, len(a) - 1)
            idx.append((i - first, hi - first))
            weights.append((1.0 - w, w))
        assert self._values is not None
        corners = self._values[np.ix_(*idx)]
        w4 = np.einsum("i,j,k,l->ijkl", *map(np.asarray, weights))
        ok = np.isfinite(corners)
        if not ok.any():
            return math.nan
        total = float(w4[ok].sum())
        v = (float((corners[ok] * w4[ok]).sum()) / total if total > 0.0
             else float(corners[ok].mean()))  # exactly on the face of a masked corner
        return v * self.scale + self.offset


def _find(ds: Any, names: tuple[str, ...]) -> Any | None:
    for name in ds.data_vars:
        if ds[name].attrs.get("standard_name") in names:
            return ds[name]
    return None


def _units(var: Any) -> str:
    return str(var.attrs.get("units", "")).strip()


class GriddedWater:
    """θ and S_P of the current file at the glider (module docstring); :meth:`open` gives
    None when the file has neither."""

    def __init__(self, current: GriddedCurrent, theta: GriddedField,
                 salinity: GriddedField) -> None:
        self.current = current
        self.theta, self.salinity = theta, salinity
        self._last: tuple[float, float] | None = None

    @classmethod
    def open(cls, current: GriddedCurrent) -> GriddedWater | None:
        """θ and S_P of ``current``'s file, checked (refused in one line), or None if the
        file holds neither."""
        ds, path = current.dataset, current.path
        th = _find(ds, (POTENTIAL_TEMPERATURE,))
        sa = _find(ds, (SALINITY, _PRACTICAL))
        if th is None and sa is None:
            return None
        if th is None or sa is None:
            missing = POTENTIAL_TEMPERATURE if th is None else SALINITY
            raise GliderConfigError(f"current.file {path}: has {(th if sa is None else sa).name}"
                                    f" but no variable with standard_name {missing} (the CTD "
                                    "takes both from the file or both from ctd: profile)")
        tu, su = _units(th), _units(sa)
        if tu in _CELSIUS:
            offset = 0.0
        elif tu in _KELVIN:
            offset = -273.15
        else:
            raise GliderConfigError(f"current.file {path}: {th.name} is in "
                                    f"{tu or 'no units'!r}, expected degC or K")
        if su not in _PSU:
            raise GliderConfigError(f"current.file {path}: {sa.name} is in "
                                    f"{su or 'no units'!r}, expected practical salinity "
                                    "('1e-3' or PSU)")
        theta = GriddedField(th, ds, path, current.t_first, offset=offset)
        salinity = GriddedField(sa, ds, path, current.t_first)
        for f, (lo, hi), what in ((theta, THETA_RANGE, "degC"),
                                  (salinity, SALINITY_RANGE, "PSU")):
            vmin, vmax = f.value_range()
            if not (lo < vmin and vmax < hi):
                raise GliderConfigError(
                    f"current.file {path}: {f.name} spans {vmin:.4g} to {vmax:.4g} {what}, "
                    f"outside the plausible ({lo:g}, {hi:g}) {what}")
        return cls(current, theta, salinity)

    def check_start(self, t: float, n: float, e: float, d: float) -> None:
        """Refuse (one line) a start with no water in the file's T/S."""
        if self.at(t, n, e, d) is None:
            lat, lon = self.current.geodetic(n, e)
            raise GliderConfigError(
                f"start ({n:g}, {e:g}, {d:g}) m = ({lat:.5f}, {lon:.5f}) deg has no water in "
                f"the T/S of current.file {self.current.path} (land or below the sea floor)")

    def at(self, t: float, n: float, e: float, d: float) -> tuple[float, float] | None:
        """θ (degC) and S_P (PSU) at time ``t`` s (the mission's clock) and NED (n, e, d) m:
        the last finite sample where the cell has no water (None before any)."""
        lat, lon = self.current.geodetic(n, e)
        ft = t + self.current.time_offset
        th = self.theta.value(ft, d, lat, lon)
        sp = self.salinity.value(ft, d, lat, lon)
        if math.isfinite(th) and math.isfinite(sp):
            self._last = (th, sp)
        return self._last

    def geodetic(self, n: float, e: float) -> tuple[float, float]:
        """(latitude, longitude) deg of (n, e) m (the current's)."""
        return self.current.geodetic(n, e)
