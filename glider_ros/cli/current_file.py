"""glider-current-file: write a synthetic ocean-model current file (CF NetCDF).

The layout of the common global physics analyses (dimensions time, depth, latitude,
longitude; ``uo``/``vo`` with the CF standard names eastward/northward_sea_water_velocity,
m s-1), holding a Gaussian eddy that weakens with depth, an eastward shear and an M2 tide,
plus a small island (NaN cells) in one corner. With ``--ts`` it also holds the water's
potential temperature and practical salinity (``thetao`` / ``so`` with the CF standard names
sea_water_potential_temperature, degC, and sea_water_salinity, 1e-3): a thermocline at 30 m
lifted by the eddy (its core 1 °C colder), cooling northward, a diurnal warming of the top
metres, a halocline at 40 m freshening westward; the synthetic CTD samples them
(docs/MODEL.md "Synthetic CTD"). Tests and the ``gridded_3d`` scenario use it: no download
needed.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

import numpy as np

from glider_ros.atomic import atomic_path

PROG = "glider-current-file"
M2 = 44714.2  # s, principal lunar semidiurnal period
DEPTHS = (0.494, 5.0, 10.0, 20.0, 30.0, 50.0, 75.0, 100.0, 125.0, 150.0, 200.0)  # m


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """One line on stderr, exit status 2."""
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def synthetic_field(lat0: float, lon0: float, hours: int = 48, cells: int = 20,
                    spacing_deg: float = 0.002, eddy_speed: float = 0.12,
                    eddy_center_ned: tuple[float, float] = (300.0, -400.0),
                    eddy_radius: float = 600.0, shear_speed: float = 0.06,
                    tide_speed: float = 0.08, tide_direction_deg: float = 30.0,
                    water: bool = False) -> object:
    """The synthetic field as an ``xarray.Dataset`` (module docstring), on a grid of
    ``cells`` + 1 points each way centred on (lat0, lon0) deg, hourly for ``hours`` h; with
    ``water`` the temperature and salinity too."""
    import pymap3d
    import xarray as xr

    half = cells // 2
    lats = lat0 + spacing_deg * np.arange(-half, cells - half + 1)
    lon_step = spacing_deg / max(np.cos(np.radians(lat0)), 1e-3)
    lons = lon0 + lon_step * np.arange(-half, cells - half + 1)
    lat_g, lon_g = np.meshgrid(lats, lons, indexing="ij")
    n, e, _ = pymap3d.geodetic2ned(lat_g, lon_g, 0.0, lat0, lon0, 0.0)
    dn, de = n - eddy_center_ned[0], e - eddy_center_ned[1]
    r = np.hypot(dn, de)
    rr = np.where(r > 0.0, r, 1.0)
    swirl = eddy_speed * (r / eddy_radius) * np.exp(0.5 * (1.0 - (r / eddy_radius) ** 2))
    depth = np.asarray(DEPTHS)
    decay = np.exp(-depth / 150.0)[:, None, None]
    # cyclonic (counter-clockwise seen from above in the northern hemisphere)
    eddy_e = -swirl * dn / rr * decay
    eddy_n = swirl * de / rr * decay
    shear_e = shear_speed * np.clip(1.0 - depth / 200.0, 0.0, None)[:, None, None]
    secs = 3600.0 * np.arange(hours + 1)
    tide = tide_speed * np.cos(2.0 * np.pi * secs / M2)[:, None, None, None]
    chi = np.radians(tide_direction_deg)
    uo = (eddy_e + shear_e)[None] + tide * np.sin(chi)
    vo = eddy_n[None] + tide * np.cos(chi)
    uo[:, :, -3:, -3:] = np.nan  # an island in the north-east corner
    vo[:, :, -3:, -3:] = np.nan
    times = np.datetime64("2026-01-01T00:00:00") + secs.astype("timedelta64[s]")
    coords = {
        "time": ("time", times, {"standard_name": "time", "axis": "T"}),
        "depth": ("depth", depth, {"standard_name": "depth", "axis": "Z", "units": "m",
                                   "positive": "down"}),
        "latitude": ("latitude", lats, {"standard_name": "latitude", "axis": "Y",
                                        "units": "degrees_north"}),
        "longitude": ("longitude", lons, {"standard_name": "longitude", "axis": "X",
                                          "units": "degrees_east"}),
    }
    dims = ("time", "depth", "latitude", "longitude")
    fields = {
        "uo": (dims, uo.astype(np.float32), {"standard_name": "eastward_sea_water_velocity",
                                             "units": "m s-1",
                                             "long_name": "Eastward velocity"}),
        "vo": (dims, vo.astype(np.float32), {"standard_name": "northward_sea_water_velocity",
                                             "units": "m s-1",
                                             "long_name": "Northward velocity"})}
    if water:
        thetao, so = _water(depth, n, e, r / eddy_radius, secs)
        thetao[:, :, -3:, -3:] = np.nan
        so[:, :, -3:, -3:] = np.nan
        fields["thetao"] = (dims, thetao.astype(np.float32), {
            "standard_name": "sea_water_potential_temperature", "units": "degrees_C",
            "long_name": "Potential temperature"})
        fields["so"] = (dims, so.astype(np.float32), {
            "standard_name": "sea_water_salinity", "units": "1e-3", "long_name": "Salinity"})
    return xr.Dataset(
        fields,
        coords=coords,
        attrs={"Conventions": "CF-1.8", "title": "glider_ros synthetic eddy + shear + M2 tide",
               "source": "glider_ros glider-current-file"},
    )


def _water(depth: np.ndarray, n: np.ndarray, e: np.ndarray, r_norm: np.ndarray,
           secs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """θ (degC) and S_P of the module docstring on (time, depth, lat, lon), from the depths
    (m), the grid's NED offsets n, e (m), its distance to the eddy's centre over the eddy's
    radius and the times (s)."""
    z = depth[None, :, None, None]
    core = np.exp(-0.5 * r_norm ** 2)[None, None]  # the cyclonic eddy's cold dome
    day = np.cos(2.0 * np.pi * (secs - 14.0 * 3600.0) / 86400.0)[:, None, None, None]
    theta = (9.0 + 6.0 / (1.0 + np.exp((z - 30.0) / 8.0))
             - 1.0 * core * np.exp(-(((z - 30.0) / 40.0) ** 2))
             - 4e-4 * n[None, None]  # 0.4 degC/km colder northward
             + 0.3 * day * np.exp(-z / 5.0))
    sal = 33.4 + 0.7 / (1.0 + np.exp(-(z - 40.0) / 15.0)) + 1e-4 * e[None, None]
    shape = (len(secs), len(depth), *n.shape)
    return np.broadcast_to(theta, shape).copy(), np.broadcast_to(sal, shape).copy()


def write_netcdf(ds: object, path: Path) -> None:
    """Write ``ds`` to ``path`` atomically (glider_ros.atomic: a temp file beside it, fsync,
    rename; the mode a new file gets); ``path``'s directory must exist."""
    with atomic_path(path) as tmp:
        enc = {"time": {"units": "seconds since 2026-01-01 00:00:00", "dtype": "float64"}}
        ds.to_netcdf(tmp, engine="netcdf4", encoding=enc)  # type: ignore[attr-defined]


def main(argv: Sequence[str] | None = None) -> int:
    p = _Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("out", type=Path, help="NetCDF file to write (.nc)")
    p.add_argument("--lat", type=float, default=43.0, help="grid centre latitude, deg "
                   "(default 43.0, the datum of config/scenarios/gridded_3d.yaml)")
    p.add_argument("--lon", type=float, default=7.5, help="grid centre longitude, deg")
    p.add_argument("--hours", type=int, default=48, help="hourly records (default 48)")
    p.add_argument("--ts", action="store_true", help="also write potential temperature and "
                   "salinity (thetao, so) for the synthetic CTD")
    p.add_argument("--if-missing", action="store_true", help="do nothing if OUT exists")
    args = p.parse_args(argv)
    if not -80.0 <= args.lat <= 80.0 or not -180.0 <= args.lon <= 360.0:
        p.error(f"grid centre ({args.lat}, {args.lon}) deg is not a valid position "
                "(|lat| <= 80)")
    if not 1 <= args.hours <= 10000:
        p.error(f"--hours must be 1..10000 (got {args.hours})")
    if args.out.suffix != ".nc":
        p.error(f"{args.out}: the output file must end in .nc")
    if args.if_missing and args.out.is_file():
        return 0
    if not args.out.parent.is_dir():
        p.error(f"{args.out}: no directory {args.out.parent} (it is not created)")
    try:
        write_netcdf(synthetic_field(args.lat, args.lon, args.hours, water=args.ts),
                     args.out)
    except OSError as exc:
        print(f"{PROG}: error: cannot write {args.out}: {exc.strerror or exc}",
              file=sys.stderr)
        return 2
    print(f"{PROG}: wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
