"""IOOS Glider DAC NetCDF (format version 2, ``IOOS_Glider_NetCDF_v2.0.nc``): one file per
profile, the template's variables and attributes (docs/EXPORT.md). Every file says that its
data are simulated (``source``, ``comment``, ``summary``, ``processing_level``)."""

from __future__ import annotations

import datetime
from pathlib import Path
from typing import Any

import netCDF4
import numpy as np

from glider_ros.export.profiles import MissionData, Profile
from glider_ros.export.write import atomic_netcdf

__all__ = ["PLATFORM_TYPE", "SIMULATED", "global_attributes", "write_dac"]

FORMAT_VERSION = "IOOS_Glider_NetCDF_v2.0.nc"
PLATFORM_TYPE = "Slocum Glider"  # the vehicle set (config/slocum_3d.yaml) is Slocum-class
SIMULATED = ("SIMULATED DATA: produced by the glider_ros simulator (a model of a "
             "Slocum-class glider and a synthetic CTD), not measured at sea.")
FILL = -999.0
QC_FILL = np.int8(-127)
QC_FLAGS = dict(flag_values=np.array([0, 1, 2, 3, 4, 5, 6, 7, 8, 9], dtype=np.int8),
                flag_meanings="no_qc_performed good_data probably_good_data "
                "bad_data_that_are_potentially_correctable bad_data value_changed "
                "not_used not_used interpolated_value missing_value",
                valid_min=np.int8(0), valid_max=np.int8(9))

#: name -> (standard_name, units, long_name, valid_min, valid_max, extra attributes)
_CTD_VARS: dict[str, tuple[str, str, str, float, float, dict[str, Any]]] = {
    "pressure": ("sea_water_pressure", "dbar", "Pressure", 0.0, 2000.0,
                 {"positive": "down", "reference_datum": "sea-surface",
                  "accuracy": 0.1, "precision": 0.01, "resolution": 0.01}),
    "temperature": ("sea_water_temperature", "Celsius", "Temperature", -5.0, 40.0,
                    {"accuracy": 0.002, "precision": 0.0001, "resolution": 0.0001}),
    "conductivity": ("sea_water_electrical_conductivity", "S m-1", "Conductivity", 0.0, 10.0,
                     {"accuracy": 0.0003, "precision": 0.00001, "resolution": 0.00001}),
    "salinity": ("sea_water_practical_salinity", "1", "Salinity", 0.0, 40.0,
                 {"accuracy": 0.01, "precision": 0.001, "resolution": 0.001}),
    "density": ("sea_water_density", "kg m-3", "Density", 1000.0, 1040.0,
                {"accuracy": 0.01, "precision": 0.001, "resolution": 0.001}),
}


def _iso(t: float) -> str:
    return datetime.datetime.fromtimestamp(t, datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def glider_name(data: MissionData) -> str:
    """The glider's (and deployment's) name: ``sim_<scenario>``."""
    return "sim_" + "".join(c if c.isalnum() else "_" for c in data.scenario)


def global_attributes(data: MissionData, title: str) -> dict[str, Any]:
    """The attributes every DAC file carries."""
    now = _iso(datetime.datetime.now(datetime.UTC).timestamp())
    lat, lon = data.lat, data.lon
    return {
        "Conventions": "CF-1.6", "Metadata_Conventions": "Unidata Dataset Discovery v1.0",
        "cdm_data_type": "Trajectory", "featureType": "trajectory",
        "format_version": FORMAT_VERSION,
        "comment": SIMULATED, "source": "Simulated glider (glider_ros): " + SIMULATED,
        "summary": f"{SIMULATED} Scenario {data.scenario}: CTD profiles of a simulated "
                   "mission for testing data pipelines.",
        "title": title, "processing_level": "Simulated data, not quality controlled "
                                            "(flags 0: no QC performed).",
        "contributor_name": "glider_ros", "contributor_role": "simulator",
        "creator_email": "none@example.org", "creator_name": "glider_ros",
        "creator_url": "https://example.org/glider_ros",
        "publisher_email": "none@example.org", "publisher_name": "glider_ros",
        "publisher_url": "https://example.org/glider_ros",
        "institution": "glider_ros (simulation)", "project": "glider_ros simulation",
        "naming_authority": "org.example.glider_ros", "id": glider_name(data),
        "date_created": now, "date_issued": now, "date_modified": now,
        "history": f"{now} glider-export from a recorded glider_ros bag",
        "keywords": "Oceans > Ocean Temperature > Water Temperature, Oceans > Salinity/Density "
                    "> Salinity, simulated data",
        "keywords_vocabulary": "GCMD Science Keywords",
        "license": "Simulated data; no restriction.",
        "metadata_link": "https://example.org/glider_ros/docs/EXPORT.md",
        "references": "docs/EXPORT.md of glider_ros", "sea_name": data.sea_name,
        "standard_name_vocabulary": "CF Standard Name Table v27",
        "platform_type": PLATFORM_TYPE, "wmo_id": "0000000",
        "geospatial_lat_min": float(lat.min()), "geospatial_lat_max": float(lat.max()),
        "geospatial_lon_min": float(lon.min()), "geospatial_lon_max": float(lon.max()),
        "geospatial_vertical_min": float(data.depth.min()),
        "geospatial_vertical_max": float(data.depth.max()),
        "geospatial_vertical_units": "m", "geospatial_vertical_positive": "down",
        "time_coverage_start": _iso(float(data.time[0])),
        "time_coverage_end": _iso(float(data.time[-1])),
    }


def _var(nc: netCDF4.Dataset, name: str, dtype: str, dims: tuple[str, ...],
         fill: Any = FILL, **attrs: Any) -> netCDF4.Variable:
    v = nc.createVariable(name, dtype, dims, fill_value=fill)
    v.setncatts({k: v_ for k, v_ in attrs.items() if v_ is not None})
    return v


def _qc(nc: netCDF4.Dataset, name: str, dims: tuple[str, ...], long_name: str,
        standard_name: str | None) -> netCDF4.Variable:
    v = _var(nc, f"{name}_qc", "i1", dims, QC_FILL, long_name=f"{long_name} Quality Flag",
             standard_name=None if standard_name is None else f"{standard_name} status_flag",
             **QC_FLAGS)
    v[:] = np.zeros(v.shape, dtype=np.int8)
    return v


def _profile_file(nc: netCDF4.Dataset, data: MissionData, prof: Profile) -> None:
    i0, i1 = prof.start, prof.stop
    name = glider_name(data)
    nc.createDimension("time", i1 - i0)
    nc.createDimension("traj_strlen", len(name))
    traj = _var(nc, "trajectory", "S1", ("traj_strlen",), None, cf_role="trajectory_id",
                long_name="Trajectory/Deployment Name",
                comment="A trajectory is a single deployment of a glider")
    traj[:] = netCDF4.stringtochar(np.array([name], dtype=f"S{len(name)}"))
    t = _var(nc, "time", "f8", ("time",), long_name="Time", standard_name="time",
             units="seconds since 1970-01-01T00:00:00Z", calendar="gregorian", axis="T",
             observation_type="measured", ancillary_variables="time_qc",
             comment="Sim time of the sample plus the bag's epoch (simulated data)")
    t[:] = data.time[i0:i1]
    _qc(nc, "time", ("time",), "Time", "time")
    for coord, (std, units, lo, hi, axis) in {
            "lat": ("latitude", "degrees_north", -90.0, 90.0, "Y"),
            "lon": ("longitude", "degrees_east", -180.0, 180.0, "X")}.items():
        v = _var(nc, coord, "f8", ("time",), long_name=std.capitalize(), standard_name=std,
                 units=units, axis=axis, valid_min=lo, valid_max=hi,
                 observation_type="calculated", platform="platform", reference="WGS84",
                 coordinate_reference_frame="urn:ogc:crs:EPSG::4326",
                 ancillary_variables=f"{coord}_qc",
                 comment="Simulated position (the model's true position)")
        v[:] = getattr(data, coord)[i0:i1]
        _qc(nc, coord, ("time",), std.capitalize(), std)
    depth = _var(nc, "depth", "f8", ("time",), long_name="Depth", standard_name="depth",
                 units="m", axis="Z", positive="down", reference_datum="sea-surface",
                 valid_min=0.0, valid_max=2000.0, observation_type="calculated",
                 platform="platform", instrument="instrument_ctd",
                 ancillary_variables="depth_qc", accuracy=0.01, precision=0.01,
                 resolution=0.01, comment="Simulated depth of the glider")
    depth[:] = np.maximum(data.depth[i0:i1], 0.0)
    _qc(nc, "depth", ("time",), "Depth", "depth")
    for k, (name_, (std, units, long_name, lo, hi, extra)) in enumerate(_CTD_VARS.items()):
        v = _var(nc, name_, "f8", ("time",), long_name=long_name, standard_name=std,
                 units=units, valid_min=lo, valid_max=hi, observation_type="measured",
                 platform="platform", instrument="instrument_ctd",
                 ancillary_variables=f"{name_}_qc", coordinates="time lat lon depth",
                 comment="Simulated (synthetic CTD, TEOS-10)", **extra)
        v[:] = data.ctd[i0:i1, k]
        _qc(nc, name_, ("time",), long_name, std)
    mid = (i0 + i1 - 1) // 2
    pid = _var(nc, "profile_id", "i4", (), -999, long_name="Profile ID", valid_min=1,
               valid_max=2147483647, comment="Sequential profile number within the "
               "trajectory, in time order")
    pid[...] = prof.index
    for name_, value, std, units in (
            ("profile_time", data.time[mid], "time", "seconds since 1970-01-01T00:00:00Z"),
            ("profile_lat", data.lat[mid], "latitude", "degrees_north"),
            ("profile_lon", data.lon[mid], "longitude", "degrees_east")):
        v = _var(nc, name_, "f8", (), long_name=f"Profile Center {std.capitalize()}",
                 standard_name=std, units=units, observation_type="calculated",
                 platform="platform", comment="Value at the middle sample of the profile")
        _bounds(v, std)
        v[...] = value
    t_uv, lat_uv, lon_uv, u, v_ = data.current_uv(prof)
    for name_, value, std, units, long_name in (
            ("time_uv", t_uv, "time", "seconds since 1970-01-01T00:00:00Z",
             "Depth-Averaged Time"),
            ("lat_uv", lat_uv, "latitude", "degrees_north", "Depth-Averaged Latitude"),
            ("lon_uv", lon_uv, "longitude", "degrees_east", "Depth-Averaged Longitude"),
            ("u", u, "eastward_sea_water_velocity", "m s-1", "Depth-Averaged Eastward Sea "
             "Water Velocity"),
            ("v", v_, "northward_sea_water_velocity", "m s-1", "Depth-Averaged Northward Sea "
             "Water Velocity")):
        var = _var(nc, name_, "f8", (), long_name=long_name, standard_name=std, units=units,
                   observation_type="calculated", platform="platform",
                   comment="The simulation's true water velocity averaged over the profile"
                   if name_ in ("u", "v") else "At the middle sample of the profile")
        _bounds(var, std)
        var[...] = FILL if not np.isfinite(value) else value
    for name_, long_name in (("u", "Eastward"), ("v", "Northward")):
        q = _var(nc, f"{name_}_qc", "i1", (), QC_FILL,
                 long_name=f"{long_name} Sea Water Velocity Quality Flag",
                 standard_name=f"{long_name.lower()}_sea_water_velocity status_flag",
                 **QC_FLAGS)
        q[...] = np.int8(0)
    plat = _var(nc, "platform", "i4", (), -999, type="platform", id=name,
                long_name=f"{PLATFORM_TYPE} {name} (simulated)", instrument="instrument_ctd",
                wmo_id="0000000", comment=SIMULATED)
    plat[...] = 0
    inst = _var(nc, "instrument_ctd", "i4", (), -999, type="instrument",
                long_name="Synthetic CTD (glider_ros, TEOS-10)", make_model="simulated",
                serial_number="0", calibration_date="none (simulated)",
                calibration_report="none (simulated)", factory_calibrated="no (simulated)",
                user_calibrated="no (simulated)", platform="platform",
                comment=SIMULATED)
    inst[...] = 0
    crs = _var(nc, "crs", "i4", (), -999, long_name="http://www.opengis.net/def/crs/EPSG/0/"
               "4326", grid_mapping_name="latitude_longitude", epsg_code="EPSG:4326",
               semi_major_axis=6378137.0, inverse_flattening=298.257223563)
    crs[...] = 0


_BOUNDS = {"latitude": (-90.0, 90.0), "longitude": (-180.0, 180.0),
           "eastward_sea_water_velocity": (-10.0, 10.0),
           "northward_sea_water_velocity": (-10.0, 10.0)}


def _bounds(v: netCDF4.Variable, std: str) -> None:
    """valid_min / valid_max of a scalar profile variable (a calendar for a time)."""
    if std == "time":
        v.calendar = "gregorian"
    elif std in _BOUNDS:
        v.setncatts({"valid_min": _BOUNDS[std][0], "valid_max": _BOUNDS[std][1]})


def file_name(data: MissionData, prof: Profile) -> str:
    """``<glider>_<YYYYmmddTHHMMSS>Z_p<NNNN>.nc`` (the DAC's glider-time naming)."""
    stamp = datetime.datetime.fromtimestamp(float(data.time[prof.start]), datetime.UTC)
    return f"{glider_name(data)}_{stamp:%Y%m%dT%H%M%S}Z_p{prof.index:04d}.nc"


def write_dac(data: MissionData, out_dir: Path) -> list[Path]:
    """One DAC file per profile into ``out_dir`` (each complete before it is renamed into
    place); returns their paths in profile order."""
    paths = []
    for prof in data.profiles:
        path = out_dir / file_name(data, prof)
        with atomic_netcdf(path) as nc:
            nc.setncatts(global_attributes(
                data, f"{glider_name(data)} profile {prof.index} ({prof.direction}), "
                "simulated"))
            _profile_file(nc, data, prof)
        paths.append(path)
    return paths
