"""A current from a CF-convention NetCDF file (ocean-model analysis/forecast layout).

The file holds the eastward and northward sea water velocity (found by their CF standard
names ``eastward_sea_water_velocity`` / ``northward_sea_water_velocity``, e.g. the ``uo`` /
``vo`` of the global physics analyses) on dimensions time, depth, latitude, longitude
(found by standard name or axis attribute, in any order), in m/s. It is opened with xarray
and read lazily: only a brick of cells around the glider (``BRICK`` cells each way in
latitude and longitude, all depths, ``BRICK_TIMES`` time steps) is in memory, and a new brick
is read when the glider's cell leaves it, so a file larger than memory works.

Interpolation is multilinear in (time, depth, latitude, longitude); ∂v/∂t and ∇v are those of
the interpolant in the glider's cell. The glider's geodetic position comes from pymap3d at an
anchor point and, within ``ANCHOR_RADIUS`` of it, from the local Jacobian of the same
transformation (position error below 2 mm at 100 m; pymap3d costs milliseconds per call).

Rules (docs/MODEL.md "Moving water"):

* refused at start, in one line: a missing file, no velocity variables, a missing time /
  depth / latitude / longitude coordinate, units other than m/s, a start or target outside
  the grid (horizontally), a speed above 3 m/s anywhere (unless ``allow_fast``);
* non-finite values (land, below the sea floor, ``_FillValue``) are water at rest: 0 m/s;
* above the shallowest and below the deepest level the values of that level are held;
* a glider that leaves the grid horizontally or outlasts the file's times is told once
  (logged warning, :attr:`GriddedCurrent.left`) and then flies in the values held at the
  grid's edge (the nearest edge cell, the last time).
"""

from __future__ import annotations

import bisect
import itertools
import logging
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from glider_ros.model.current import (
    MAX_PLAUSIBLE_SPEED,
    Current,
    CurrentConfig,
    CurrentSample,
)
from glider_ros.model.geo import Datum, ned_to_geodetic
from glider_ros.model.params import GliderConfigError

__all__ = ["BRICK", "BRICK_TIMES", "GriddedCurrent", "brick_start", "coordinate", "find_dim",
           "locate", "seconds_since"]

BRICK = 6  # cells each way in latitude and longitude kept in memory
BRICK_TIMES = 4  # time steps kept in memory
CELL_CACHE = 256  # cells kept (bounds, corners) before the cache starts afresh
ANCHOR_RADIUS = 100.0  # m: pymap3d re-anchors when the glider is this far from the anchor
EAST = "eastward_sea_water_velocity"
NORTH = "northward_sea_water_velocity"
_MS = {"m s-1", "m/s", "m s**-1", "m.s-1", "meter second-1", "meters second-1",
       "m sec-1", "meter/second", "meters/second", "m s^-1"}
_AXES = {
    "time": ({"time"}, "T"),
    "depth": ({"depth"}, "Z"),
    "latitude": ({"latitude"}, "Y"),
    "longitude": ({"longitude"}, "X"),
}
_log = logging.getLogger(__name__)


def _find_velocity(ds: Any, standard_name: str, path: Path) -> Any:
    for name in ds.data_vars:
        if ds[name].attrs.get("standard_name") == standard_name:
            return ds[name]
    raise GliderConfigError(f"current.file {path}: no variable with standard_name "
                            f"{standard_name} (has {sorted(map(str, ds.data_vars))})")


def find_dim(var: Any, ds: Any, kind: str, path: Path, required: bool = True) -> str | None:
    """The dimension of ``var`` that is its ``kind`` ('time', 'depth', 'latitude',
    'longitude') coordinate, by standard name, axis attribute or name; missing: refused in
    one line, or None if not ``required``."""
    names, axis = _AXES[kind]
    for dim in var.dims:
        attrs = ds[dim].attrs if dim in ds.coords or dim in ds.variables else {}
        if attrs.get("standard_name") in names or attrs.get("axis") == axis or dim in names:
            return str(dim)
    if not required:
        return None
    raise GliderConfigError(f"current.file {path}: variable {var.name} has no {kind} "
                            f"coordinate (dimensions {list(var.dims)})")


def coordinate(values: np.ndarray, what: str, path: Path) -> list[float]:
    """A coordinate's values as floats, refused in one line unless finite and increasing."""
    v = [float(c) for c in np.asarray(values, dtype=np.float64)]
    if not v or not all(math.isfinite(c) for c in v):
        raise GliderConfigError(f"current.file {path}: {what} coordinate is empty or not "
                                "finite")
    if any(b <= a for a, b in itertools.pairwise(v)):
        raise GliderConfigError(f"current.file {path}: {what} coordinate must increase")
    return v


def seconds_since(t: np.ndarray, first: Any) -> np.ndarray:
    """Times ``t`` (datetime64, or numbers in seconds: units decoded by xarray) as seconds
    since ``first``."""
    if np.issubdtype(t.dtype, np.datetime64):
        return (t - first) / np.timedelta64(1, "s")
    return np.asarray(t, dtype=np.float64) - float(first)


def brick_start(it: int, iy: int, ix: int, nt: int, ny: int, nx: int) -> tuple[int, int, int]:
    """First (time, latitude, longitude) index of the brick read around the cell (it, iy,
    ix) of a grid of (nt, ny, nx) points (module docstring)."""
    return (max(0, min(it - 1, nt - BRICK_TIMES)), max(0, min(iy - BRICK, ny - 2 * BRICK - 2)),
            max(0, min(ix - BRICK, nx - 2 * BRICK - 2)))


def locate(axis: list[float], c: float) -> tuple[int, float, bool]:
    """(i, w, inside): c lies between axis[i] and axis[i + 1] at fraction w (clamped to the
    ends, where inside is False); a single-point axis gives (0, 0, c == that point)."""
    n = len(axis)
    if n == 1:
        return 0, 0.0, c == axis[0]
    if not c > axis[0]:
        return 0, 0.0, c == axis[0]
    if c >= axis[-1]:
        return n - 2, 1.0, c == axis[-1]
    i = bisect.bisect_right(axis, c) - 1
    return i, (c - axis[i]) / (axis[i + 1] - axis[i]), True


class GriddedCurrent(Current):
    """Water velocity interpolated from a CF NetCDF file (module docstring)."""

    def __init__(self, path: Path, ds: Any, u: Any, v: Any, dims: dict[str, str],
                 datum: Datum, time_offset: float) -> None:
        self.path = path
        self.dataset = ds  # the opened file (xarray.Dataset, lazy)
        self.datum = datum
        self.time_offset = time_offset
        self._dims = dims
        self._u = u.transpose(dims["time"], dims["depth"], dims["latitude"], dims["longitude"])
        self._v = v.transpose(*self._u.dims)
        t = np.asarray(ds[dims["time"]].values)
        self.t_first = t[0]  # the file's first record: time 0 of the mission's clock
        self.times = coordinate(seconds_since(t, t[0]), "time", path)
        self.depths = coordinate(ds[dims["depth"]].values, "depth", path)
        self.lats = coordinate(ds[dims["latitude"]].values, "latitude", path)
        self.lons = coordinate(ds[dims["longitude"]].values, "longitude", path)
        self.left: tuple[float, float, float, float] | None = None  # (t, n, e, d) first exit
        self._brick: tuple[int, int, int] | None = None  # (t0, lat0, lon0) index of the brick
        self._bu: np.ndarray | None = None
        self._bv: np.ndarray | None = None
        self._cell: tuple[Any, ...] | None = None  # the 4D cell of the last sample
        self._cells: dict[tuple[Any, ...], tuple[Any, ...]] = {}  # cells met lately
        self._at_time: tuple[Any, ...] = (math.nan, None, (), ())  # (ft, cell, u, v at ft)
        self._anchor: tuple[float, ...] | None = None

    # ------------------------------------------------------------------ opening

    @classmethod
    def open(cls, cfg: CurrentConfig, datum: object | None,
             config_dir: object | None) -> GriddedCurrent:
        """Open and check ``cfg.file`` (relative: to ``config_dir``); refuse it in one line."""
        import xarray as xr

        if not isinstance(datum, Datum):
            raise GliderConfigError("current.kind gridded needs the 'datum' section")
        path = Path(str(cfg.file))
        if not path.is_absolute() and config_dir is not None:
            path = Path(str(config_dir)) / path
        if not path.is_file():
            raise GliderConfigError(f"current.file {path}: no such file")
        try:
            ds = xr.open_dataset(path, mask_and_scale=True, decode_times=True)
        except Exception as exc:  # any reader error is a refused file
            raise GliderConfigError(f"current.file {path}: not a readable NetCDF file "
                                    f"({type(exc).__name__}: {exc})") from None
        u = _find_velocity(ds, EAST, path)
        v = _find_velocity(ds, NORTH, path)
        for var in (u, v):
            units = str(var.attrs.get("units", "")).strip()
            if units not in _MS:
                raise GliderConfigError(f"current.file {path}: {var.name} is in "
                                        f"{units or 'no units'!r}, expected m/s ('m s-1')")
        dims = {k: find_dim(u, ds, k, path) for k in _AXES}
        if set(v.dims) != set(u.dims):
            raise GliderConfigError(f"current.file {path}: {u.name} and {v.name} have "
                                    "different dimensions")
        extra = set(u.dims) - set(dims.values())
        if extra:
            raise GliderConfigError(f"current.file {path}: {u.name} has extra dimensions "
                                    f"{sorted(extra)}")
        cur = cls(path, ds, u, v, dims, datum, cfg.time_offset)
        if not cfg.allow_fast:
            peak = cfg.scale * cur.peak_speed()
            if peak > MAX_PLAUSIBLE_SPEED:
                raise GliderConfigError(
                    f"current.file {path}: speed up to {peak:.3g} m/s is implausible (> "
                    f"{MAX_PLAUSIBLE_SPEED} m/s); set current.allow_fast: true to fly it")
        if not 0.0 <= cfg.time_offset <= cur.times[-1]:
            raise GliderConfigError(f"current.time_offset {cfg.time_offset:g} s lies outside "
                                    f"the file's times (0 to {cur.times[-1]:g} s)")
        return cur

    def peak_speed(self) -> float:
        """Largest finite speed in the file (m/s), read one time step at a time."""
        peak = 0.0
        for it in range(len(self.times)):
            uu = np.asarray(self._u[it].values, dtype=np.float64)
            vv = np.asarray(self._v[it].values, dtype=np.float64)
            s = np.hypot(uu, vv)
            s = s[np.isfinite(s)]
            if s.size:
                peak = max(peak, float(s.max()))
        return peak

    def geodetic(self, n: float, e: float) -> tuple[float, float]:
        """(latitude, longitude) in degrees of the local point (n, e) m at the surface."""
        a = self._anchor
        if a is None or abs(n - a[0]) > ANCHOR_RADIUS or abs(e - a[1]) > ANCHOR_RADIUS:
            lat0, lon0, _ = ned_to_geodetic(self.datum, n, e, 0.0)
            lat_n, lon_n, _ = ned_to_geodetic(self.datum, n + 1.0, e, 0.0)
            lat_e, lon_e, _ = ned_to_geodetic(self.datum, n, e + 1.0, 0.0)
            a = (n, e, lat0, lon0, lat_n - lat0, lat_e - lat0, lon_n - lon0, lon_e - lon0)
            self._anchor = a
        dn, de = n - a[0], e - a[1]
        return a[2] + a[4] * dn + a[5] * de, a[3] + a[6] * dn + a[7] * de

    def check_position(self, n: float, e: float, d: float, what: str) -> None:
        lat, lon = self.geodetic(n, e)
        if not (self.lats[0] <= lat <= self.lats[-1] and self.lons[0] <= lon <= self.lons[-1]):
            raise GliderConfigError(
                f"{what} ({n:g}, {e:g}) m = ({lat:.5f}, {lon:.5f}) deg lies outside the grid "
                f"of current.file {self.path} (latitude {self.lats[0]:g} to "
                f"{self.lats[-1]:g}, longitude {self.lons[0]:g} to {self.lons[-1]:g} deg)")

    # ------------------------------------------------------------------ sampling

    def _load_brick(self, it: int, iy: int, ix: int) -> None:
        t0, y0, x0 = brick_start(it, iy, ix, len(self.times), len(self.lats), len(self.lons))
        sel = {self._u.dims[0]: slice(t0, t0 + BRICK_TIMES),
               self._u.dims[2]: slice(y0, y0 + 2 * BRICK + 2),
               self._u.dims[3]: slice(x0, x0 + 2 * BRICK + 2)}
        bu = np.asarray(self._u.isel(sel).values, dtype=np.float64)
        bv = np.asarray(self._v.isel(sel).values, dtype=np.float64)
        self._bu = np.where(np.isfinite(bu), bu, 0.0)  # land / fill: water at rest
        self._bv = np.where(np.isfinite(bv), bv, 0.0)
        self._brick = (t0, y0, x0)

    def _axis_cell(self, axis: list[float], c: float) -> tuple[float, float, float, float,
                                                              int, bool]:
        """(lo, hi, k, w0, i, inside) of the cell of ``axis`` holding ``c``: the fraction is
        w = (c − lo) k + w0 for lo <= c <= hi; k = 0 on a held end (beyond the axis)."""
        i, w, inside = locate(axis, c)
        if len(axis) == 1:
            return -math.inf, math.inf, 0.0, 0.0, 0, inside
        if not inside:
            if w == 0.0:
                return -math.inf, axis[0], 0.0, 0.0, i, False
            return axis[-1], math.inf, 0.0, 1.0, i, False
        lo, hi = axis[i], axis[i + 1]
        return lo, hi, 1.0 / (hi - lo), 0.0, i, True

    def _find_cell(self, ft: float, d: float, lat: float, lon: float) -> tuple[Any, ...]:
        """The 4D cell of a point: from the cells met lately (a glider and its guidance go
        back and forth between a few), else read from the brick."""
        ct = self._axis_cell(self.times, ft)
        cz = self._axis_cell(self.depths, d)
        cy = self._axis_cell(self.lats, lat)
        cx = self._axis_cell(self.lons, lon)
        key = (ct[4], ct[5], cz[4], cz[5], cy[4], cy[5], cx[4], cx[5])
        cell = self._cells.get(key)
        if cell is None:
            if len(self._cells) >= CELL_CACHE:
                self._cells.clear()
            cell = self._cells[key] = self._load_cell(ct, cz, cy, cx)
        self._cell = cell
        return cell

    def _load_cell(self, ct: tuple[Any, ...], cz: tuple[Any, ...], cy: tuple[Any, ...],
                   cx: tuple[Any, ...]) -> tuple[Any, ...]:
        """Read the 16 corners of u and v of the cell (from the brick, reading a new brick
        when needed) with its bounds."""
        it, iz, iy, ix = ct[4], cz[4], cy[4], cx[4]
        nt, nz, ny, nx = (len(self.times), len(self.depths), len(self.lats), len(self.lons))
        need = (it, min(it + 1, nt - 1), iy, min(iy + 1, ny - 1), ix, min(ix + 1, nx - 1))
        b = self._brick
        if (b is None or not (b[0] <= need[0] and need[1] < b[0] + BRICK_TIMES)
                or not (b[1] <= need[2] and need[3] < b[1] + 2 * BRICK + 2)
                or not (b[2] <= need[4] and need[5] < b[2] + 2 * BRICK + 2)):
            self._load_brick(it, iy, ix)
            b = self._brick
        assert b is not None and self._bu is not None and self._bv is not None
        idx = np.ix_((need[0] - b[0], need[1] - b[0]), (iz, min(iz + 1, nz - 1)),
                     (need[2] - b[1], need[3] - b[1]), (need[4] - b[2], need[5] - b[2]))
        cu = self._bu[idx].reshape(2, 8)
        cv = self._bv[idx].reshape(2, 8)
        cell = (ct[0], ct[1], cz[0], cz[1], cy[0], cy[1], cx[0], cx[1],  # bounds
                ct[2], ct[3], cz[2], cz[3], cy[2], cy[3], cx[2], cx[3],  # k, w0 per axis
                tuple(cu[0].tolist()), tuple((cu[1] - cu[0]).tolist()),  # u at t0, slope
                tuple(cv[0].tolist()), tuple((cv[1] - cv[0]).tolist()),  # v at t0, slope
                ct[5] and cy[5] and cx[5], cy[5] and cx[5])  # inside (all; horizontally)
        return cell

    def sample(self, t: float, n: float, e: float, d: float) -> CurrentSample:
        a = self._anchor
        if a is None or abs(n - a[0]) > ANCHOR_RADIUS or abs(e - a[1]) > ANCHOR_RADIUS:
            self.geodetic(n, e)
            a = self._anchor
            assert a is not None
        dn, de = n - a[0], e - a[1]
        lat = a[2] + a[4] * dn + a[5] * de
        lon = a[3] + a[6] * dn + a[7] * de
        ft = t + self.time_offset
        c = self._cell
        if c is None or not (c[0] <= ft <= c[1] and c[2] <= d <= c[3] and c[4] <= lat <= c[5]
                             and c[6] <= lon <= c[7]):
            c = self._find_cell(ft, d, lat, lon)
        if not c[20] and self.left is None:
            self.left = (t, n, e, d)
            where = "the file's times" if c[21] else "the grid"
            _log.warning("glider left %s of current.file %s at t = %.1f s, (%.1f, %.1f, %.1f) "
                         "m NED: flying on in the values held at its edge", where,
                         self.path, t, n, e, d)
        kt, kz, ky, kx = c[8], c[10], c[12], c[14]
        wt = (ft - c[0]) * kt + c[9] if kt else c[9]
        wz = (d - c[2]) * kz + c[11] if kz else c[11]
        wy = (lat - c[4]) * ky + c[13] if ky else c[13]
        wx = (lon - c[6]) * kx + c[15] if kx else c[15]
        tl = self._at_time
        if tl[0] != ft or tl[1] is not c:  # RK4 stages share times: lerp once per time
            bu, su, bv, sv = c[16], c[17], c[18], c[19]
            tl = self._at_time = (ft, c, [b + wt * s for b, s in zip(bu, su, strict=True)],
                                  [b + wt * s for b, s in zip(bv, sv, strict=True)])
        ve, ez, ey, ex = _trilinear(tl[2], wz, wy, wx)
        vn, nz, ny, nx = _trilinear(tl[3], wz, wy, wx)
        if kt:
            at_e = _trilinear_value(c[17], wz, wy, wx) * kt
            at_n = _trilinear_value(c[19], wz, wy, wx) * kt
        else:
            at_e = at_n = 0.0
        # per metre: ∂/∂n = ∂/∂lat dlat/dn + ∂/∂lon dlon/dn, likewise ∂/∂e
        ny, nx, ey, ex = ny * ky, nx * kx, ey * ky, ex * kx
        return tuple.__new__(CurrentSample, (
            (vn, ve), (at_n, at_e),
            (ny * a[4] + nx * a[6], ny * a[5] + nx * a[7], nz * kz,
             ey * a[4] + ex * a[6], ey * a[5] + ex * a[7], ez * kz)))


def _trilinear_value(f: Sequence[float], wz: float, wy: float, wx: float) -> float:
    """The value alone of :func:`_trilinear`."""
    f0, f1, f2, f3, f4, f5, f6, f7 = f
    a00 = f0 + wx * (f1 - f0)
    a01 = f2 + wx * (f3 - f2)
    a10 = f4 + wx * (f5 - f4)
    a11 = f6 + wx * (f7 - f6)
    g0 = a00 + wy * (a01 - a00)
    return g0 + wz * (a10 + wy * (a11 - a10) - g0)


def _trilinear(f: Sequence[float], wz: float, wy: float, wx: float
               ) -> tuple[float, float, float, float]:
    """Value and the derivatives along the unit cell's z, y, x of the trilinear interpolant
    of the 8 corners ``f`` (index 4 iz + 2 iy + ix) at the fractions (wz, wy, wx)."""
    f0, f1, f2, f3, f4, f5, f6, f7 = f
    a00 = f0 + wx * (f1 - f0)  # z0 y0
    a01 = f2 + wx * (f3 - f2)  # z0 y1
    a10 = f4 + wx * (f5 - f4)  # z1 y0
    a11 = f6 + wx * (f7 - f6)  # z1 y1
    g0 = a00 + wy * (a01 - a00)
    g1 = a10 + wy * (a11 - a10)
    x0 = (f1 - f0) + wy * ((f3 - f2) - (f1 - f0))
    x1 = (f5 - f4) + wy * ((f7 - f6) - (f5 - f4))
    y0, y1 = a01 - a00, a11 - a10
    return (g0 + wz * (g1 - g0), g1 - g0, y0 + wz * (y1 - y0), x0 + wz * (x1 - x0))
