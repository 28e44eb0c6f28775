"""OceanGliders OG1.0: one trajectory file for the whole mission, on the dimension
N_MEASUREMENTS (the CTD samples), with the GPS fixes of the surfacings, the deployment and
platform metadata and the CTD as a sensor variable (docs/EXPORT.md). Variable names upper
case, attribute names lower case, dates ``YYYYmmddTHHMMSS``, as OG1.0 asks."""

from __future__ import annotations

import datetime
from pathlib import Path
from typing import Any

import netCDF4
import numpy as np

from glider_ros.export.dac import FILL, SIMULATED, glider_name
from glider_ros.export.profiles import MissionData
from glider_ros.export.write import atomic_netcdf

__all__ = ["write_og1"]

SURFACE_DBAR = 0.5  # dbar: shallower than this the glider is at the surface (GPS fix)
_QC_ATTRS = dict(flag_values=np.array([0, 1, 2, 3, 4, 5, 6, 7, 8, 9], dtype=np.int8),
                 flag_meanings="no_qc_performed good_data probably_good_data "
                 "bad_data_that_are_potentially_correctable bad_data value_changed "
                 "value_below_detection nominal_value interpolated_value missing_value",
                 long_name="quality flag", conventions="Argo reference table 2",
                 valid_min=np.int8(0), valid_max=np.int8(9))

#: (name, column of MissionData.ctd, standard_name, units, long_name, vocabulary)
_CTD = (
    ("PRES", 0, "sea_water_pressure", "dbar", "pressure", "PRESPR01"),
    ("TEMP", 1, "sea_water_temperature", "degC", "sea water temperature", "TEMPPR01"),
    ("CNDC", 2, "sea_water_electrical_conductivity", "mS cm-1", "conductivity", "CNDCST01"),
    ("PSAL", 3, "sea_water_practical_salinity", "1", "practical salinity", "PSALST01"),
    ("DENSITY", 4, "sea_water_density", "kg m-3", "in-situ density", "SIGTEQ01"),
)
#: variable vocabularies: NVS concept ids are http URIs (the OG1 checker refuses https)
_P01 = "http://vocab.nerc.ac.uk/collection/P01/current/"
_OG1 = "http://vocab.nerc.ac.uk/collection/OG1/current/"


def _og_date(t: float) -> str:
    return datetime.datetime.fromtimestamp(t, datetime.UTC).strftime("%Y%m%dT%H%M%S")


def _var(nc: netCDF4.Dataset, name: str, dtype: str, dims: tuple[str, ...], fill: Any,
         **attrs: Any) -> netCDF4.Variable:
    v = nc.createVariable(name, dtype, dims, fill_value=fill)
    v.setncatts(attrs)
    return v


def _gps(data: MissionData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (s since 1970), latitudes, longitudes of the glider at the surface, where it
    takes its GPS fixes: in each gap before, between and after the profiles, the shallowest
    sample if it is above 0.5 dbar (a bottom turn between a descent and an ascent is no
    surfacing)."""
    pressure, n = data.ctd[:, 0], len(data.time)
    edges = [0, *[b for p in data.profiles for b in (p.start, p.stop)], n]
    idx = []
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        lo, hi = max(a - 1, 0), min(b + 1, n)  # the profiles' end samples too
        k = lo + int(np.argmin(pressure[lo:hi]))
        if pressure[k] < SURFACE_DBAR and k not in idx:
            idx.append(k)
    return data.time[idx], data.lat[idx], data.lon[idx]


def write_og1(data: MissionData, out_dir: Path) -> list[Path]:
    """The mission's OG1.0 trajectory file into ``out_dir``; returns its path."""
    name = glider_name(data)
    t0 = float(data.time[0])
    path = out_dir / f"{name}_{_og_date(t0)}_R.nc"
    n = len(data.time)
    profile = np.full(n, -1, dtype=np.int32)  # -1: between profiles
    phase = np.full(n, 0, dtype=np.int8)  # OG1 PHASE: 0 surface, 1 descent, 2 ascent
    for p in data.profiles:
        profile[p.start:p.stop] = p.index
        phase[p.start:p.stop] = 1 if p.direction == "descending" else 2
    now = _og_date(datetime.datetime.now(datetime.UTC).timestamp())
    with atomic_netcdf(path, "NETCDF4") as nc:  # string variables: not classic
        nc.setncatts({
            "title": "OceanGliders trajectory file (simulated)",
            "platform": "sub-surface gliders", "platform_vocabulary":
                "https://vocab.nerc.ac.uk/collection/L06/current/27/",
            "id": f"{name}_{_og_date(t0)}", "comment": SIMULATED,
            "source": "glider_ros simulator: " + SIMULATED,
            "summary": f"{SIMULATED} Scenario {data.scenario}.",
            "contributor_name": "glider_ros", "contributor_email": "none@example.org",
            "contributor_role": "Data scientist", "contributor_role_vocabulary":
                "https://vocab.nerc.ac.uk/collection/W08/current/",
            "contributing_institutions": "glider_ros (simulation)",
            "contributing_institutions_role": "Operator",
            "contributing_institutions_role_vocabulary":
                "https://vocab.nerc.ac.uk/collection/W08/current/",
            "rtqc_method": "none: simulated data, no quality control (flags 0)",
            "start_date": _og_date(t0), "date_created": now,
            "time_coverage_start": _og_date(t0),
            "time_coverage_end": _og_date(float(data.time[-1])),
            "featureType": "trajectory", "Conventions": "CF-1.10, OG-1.0",
            "naming_authority": "org.example.glider_ros", "processing_level":
                "simulated data, not quality controlled",
            "geospatial_lat_min": float(data.lat.min()),
            "geospatial_lat_max": float(data.lat.max()),
            "geospatial_lon_min": float(data.lon.min()),
            "geospatial_lon_max": float(data.lon.max()),
        })
        nc.createDimension("N_MEASUREMENTS", n)
        gps_t, gps_lat, gps_lon = _gps(data)
        nc.createDimension("N_GPS", len(gps_t))
        dims = ("N_MEASUREMENTS",)
        t = _var(nc, "TIME", "f8", dims, FILL, standard_name="time", long_name="time of "
                 "measurement", units="seconds since 1970-01-01T00:00:00Z",
                 calendar="gregorian", axis="T", vocabulary=_OG1 + "TIME/",
                 comment="sim time of the sample plus the bag's epoch (simulated)")
        t[:] = data.time
        for vname, values, std, units, axis in (
                ("LATITUDE", data.lat, "latitude", "degrees_north", "Y"),
                ("LONGITUDE", data.lon, "longitude", "degrees_east", "X"),
                ("DEPTH", np.maximum(data.depth, 0.0), "depth", "m", "Z")):
            v = _var(nc, vname, "f8", dims, FILL, standard_name=std, long_name=std,
                     units=units, axis=axis, vocabulary=_OG1 + vname + "/",
                     comment="simulated: the model's true position")
            if vname == "DEPTH":
                v.positive = "down"
            v[:] = values
        for vname, values, std, units in (
                ("TIME_GPS", gps_t, "time", "seconds since 1970-01-01T00:00:00Z"),
                ("LATITUDE_GPS", gps_lat, "latitude", "degrees_north"),
                ("LONGITUDE_GPS", gps_lon, "longitude", "degrees_east")):
            v = _var(nc, vname, "f8", ("N_GPS",), FILL, standard_name=std,
                     long_name=f"{std} of the GPS fixes at the surface", units=units,
                     comment="simulated fix: the true position at the surface")
            v[:] = values
        for vname, col, std, units, long_name, p01 in _CTD:
            values = data.ctd[:, col] * (10.0 if vname == "CNDC" else 1.0)  # S/m -> mS/cm
            v = _var(nc, vname, "f8", dims, FILL, standard_name=std, long_name=long_name,
                     units=units, sensor="SENSOR_CTD_0000", vocabulary=_P01 + p01 + "/",
                     ancillary_variables=f"{vname}_QC", coordinates="TIME LATITUDE "
                     "LONGITUDE DEPTH", comment="simulated: synthetic CTD, TEOS-10")
            v[:] = values
            q = _var(nc, f"{vname}_QC", "i1", dims, np.int8(-127), **_QC_ATTRS)
            q[:] = np.zeros(n, dtype=np.int8)
        pn = _var(nc, "PROFILE_NUMBER", "i4", dims, np.int32(-999), long_name="profile "
                  "number (-1 between profiles)", units="1", vocabulary=_OG1 +
                  "PROFILE_NUMBER/")
        pn[:] = profile
        ph = _var(nc, "PHASE", "i1", dims, np.int8(-127), long_name="behavior of the glider "
                  "at sea", flag_values=np.array([0, 1, 2], dtype=np.int8),
                  flag_meanings="surface descent ascent", vocabulary=_OG1 + "PHASE/")
        ph[:] = phase
        traj = nc.createVariable("TRAJECTORY", str, ())
        traj.setncatts({"cf_role": "trajectory_id", "long_name": "trajectory name"})
        traj[...] = f"{name}_{_og_date(t0)}"
        for vname, value, long_name in (
                ("PLATFORM_MODEL", "Slocum G2 glider (simulated)", "model of the glider"),
                ("PLATFORM_SERIAL_NUMBER", name, "glider serial number"),
                ("WMO_IDENTIFIER", "0000000", "wmo id")):
            v = nc.createVariable(vname, str, ())
            v.long_name = long_name
            v[...] = value
        for vname, value, std, units in (
                ("DEPLOYMENT_TIME", t0, "time", "seconds since 1970-01-01T00:00:00Z"),
                ("DEPLOYMENT_LATITUDE", float(data.lat[0]), "latitude", "degrees_north"),
                ("DEPLOYMENT_LONGITUDE", float(data.lon[0]), "longitude", "degrees_east")):
            v = _var(nc, vname, "f8", (), FILL, standard_name=std, units=units,
                     long_name=f"deployment {std}")
            v[...] = value
        s = nc.createVariable("SENSOR_CTD_0000", "i4", ())
        s.setncatts({"sensor_maker": "glider_ros", "sensor_model": "synthetic CTD "
                     "(simulated)", "sensor_serial_number": "0000",
                     "long_name": "synthetic CTD (simulated)", "sensor_type": "CTD"})
        s[...] = 0
    return [path]
