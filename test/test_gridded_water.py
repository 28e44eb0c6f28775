"""T and S of the synthetic CTD from the gridded ocean file (docs/MODEL.md "Synthetic CTD",
issue 15 build 3): real CF NetCDF files written here; θ → in-situ t by TEOS-10 (inverted by
gsw.pt0_from_t), 4D interpolation with time, the variables on their own grid, masked cells,
the refusals; a headless mission samples the file along its track."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import gsw
import numpy as np
import pytest
import xarray as xr
import yaml

from glider_ros.bag.analysis import load_series
from glider_ros.cli.current_file import main as current_file_main
from glider_ros.cli.current_file import synthetic_field, write_netcdf
from glider_ros.model.ctd import CTD, CTDConfig
from glider_ros.model.current import CurrentConfig, build_current
from glider_ros.model.geo import DatumConfig, geodetic_to_ned, ned_to_geodetic
from glider_ros.model.gridded_current import GriddedCurrent
from glider_ros.model.gridded_water import GriddedWater
from glider_ros.model.params import GliderConfigError
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission

DATUM = DatumConfig(43.0, 7.5)
QUIET = CTDConfig(temperature_noise=0.0, conductivity_noise=0.0)  # no profile: the file's
T0 = np.datetime64("2026-01-01T00:00:00")


def _theta(t: float, z: float, lat: float, lon: float) -> float:
    """A field linear in each coordinate (multilinear interpolation is exact on it)."""
    return 14.0 - 0.05 * z + 20.0 * (lat - 43.0) - 10.0 * (lon - 7.5) + 1e-4 * t


def _salinity(t: float, z: float, lat: float, lon: float) -> float:
    return 33.5 + 0.004 * z - 5.0 * (lat - 43.0) + 2e-6 * t


def _linear_file(path: Path, theta_units: str = "degrees_C", own_grid: bool = False,
                 climatology: bool = False, only: str | None = None) -> Path:
    """The synthetic current file (3 h) plus θ and S_P of :func:`_theta` / :func:`_salinity`,
    on the current's grid or on a coarser one of their own (named t2, z2, y2, x2)."""
    ds = synthetic_field(43.0, 7.5, hours=3)
    times = ds.time.values[::2] if own_grid else ds.time.values
    secs = (times - T0) / np.timedelta64(1, "s")
    depth = np.array([0.0, 40.0, 120.0, 250.0]) if own_grid else ds.depth.values
    lats = ds.latitude.values[::3] if own_grid else ds.latitude.values
    lons = ds.longitude.values[::4] if own_grid else ds.longitude.values
    t, z, y, x = np.meshgrid(secs, depth, lats, lons, indexing="ij")
    th, sp = _theta(t, z, y, x), _salinity(t, z, y, x)
    if climatology:
        th, sp = th[0], sp[0]
    if theta_units == "K":
        th = th + 273.15
    names = ("t2", "z2", "y2", "x2") if own_grid else ("time", "depth", "latitude",
                                                       "longitude")
    dims = names[1:] if climatology else names
    if own_grid:
        ds = ds.assign_coords(
            t2=("t2", times, {"axis": "T"}), z2=("z2", depth, {"axis": "Z", "units": "m"}),
            y2=("y2", lats, {"axis": "Y"}), x2=("x2", lons, {"axis": "X"}))
    if only != "so":
        ds["thetao"] = (dims, th, {"standard_name": "sea_water_potential_temperature",
                                   "units": theta_units})
    if only != "thetao":
        ds["so"] = (dims, sp, {"standard_name": "sea_water_salinity", "units": "1e-3"})
    write_netcdf(ds, path)
    return path


def _water(path: Path, time_offset: float = 0.0) -> GriddedWater:
    cur = build_current(CurrentConfig(kind="gridded", file=str(path),
                                      time_offset=time_offset), DATUM, None)
    assert isinstance(cur, GriddedCurrent)
    water = GriddedWater.open(cur)
    assert water is not None
    return water


def _theta_back(ctd: CTD, t: float, n: float, e: float, d: float) -> tuple[float, float]:
    """θ and S_P recovered from the noise-free sample's in-situ t, C and p (TEOS-10)."""
    s = ctd.sample(t, d, n, e)
    lat, lon, _ = ned_to_geodetic(DATUM, n, e, 0.0)
    sa = gsw.SA_from_SP(s.salinity, s.pressure, lon, lat)
    return float(gsw.pt0_from_t(sa, s.temperature, s.pressure)), s.salinity


@pytest.mark.parametrize("layout", ["same grid", "own grid", "kelvin", "climatology"])
def test_the_ctd_samples_the_file_in_four_dimensions(tmp_path: Path, layout: str) -> None:
    """θ back from the in-situ temperature (gsw.pt0_from_t) and S_P equal the file's field
    at the glider's time and place to 1e-4 (float32 storage), on either grid and in K; the
    time counts from the current's first record plus time_offset."""
    path = _linear_file(tmp_path / "ts.nc", theta_units="K" if layout == "kelvin" else
                        "degrees_C", own_grid=layout == "own grid",
                        climatology=layout == "climatology")
    offset = 1800.0
    ctd = CTD(QUIET, 43.0, 7.5, _water(path, offset))
    rng = np.random.default_rng(3)
    for _ in range(40):
        t = rng.uniform(0.0, 3000.0)
        n, e = rng.uniform(-800.0, 800.0, 2)
        d = rng.uniform(1.0, 190.0)
        lat, lon, _ = ned_to_geodetic(DATUM, n, e, 0.0)
        ft = 0.0 if layout == "climatology" else t + offset
        theta, sp = _theta_back(ctd, t, n, e, d)
        assert theta == pytest.approx(_theta(ft, d, lat, lon), abs=1e-4)
        assert sp == pytest.approx(_salinity(ft, d, lat, lon), abs=1e-4)
        s = ctd.sample(t, d, n, e)
        assert s.temperature > theta if d > 20.0 else True  # adiabatic warming at depth
        assert s.pressure == pytest.approx(float(gsw.p_from_z(-d, lat)), abs=1e-9)


def test_masked_cells_take_the_finite_corners_then_hold(tmp_path: Path) -> None:
    """Next to the synthetic island the finite corners (renormalised) give the value; inside
    it the glider's last sample is held; the synthetic file's T/S are read with --ts."""
    path = tmp_path / "eddy.nc"
    assert current_file_main([str(path), "--ts", "--hours", "3"]) == 0
    ds = xr.open_dataset(path)
    assert ds.thetao.attrs["standard_name"] == "sea_water_potential_temperature"
    assert ds.so.attrs["units"] == "1e-3"
    water = _water(path)
    lat_i, lon_i = float(ds.latitude[-2]), float(ds.longitude[-2])  # in the island
    lat_w, lon_w = float(ds.latitude[-5]), float(ds.longitude[-5])  # water
    n_i, e_i, _ = geodetic_to_ned(DATUM, lat_i, lon_i, 0.0)
    n_w, e_w, _ = geodetic_to_ned(DATUM, lat_w, lon_w, 0.0)
    wet = water.at(0.0, n_w, e_w, 50.0)
    assert wet is not None
    assert water.at(0.0, n_i, e_i, 50.0) == wet  # held
    lat_c = float(ds.latitude[-4]) + 0.25 * float(ds.latitude[-3] - ds.latitude[-4])
    n_c, e_c, _ = geodetic_to_ned(DATUM, lat_c, float(ds.longitude[-5]), 0.0)
    ref = ds.thetao.sel(time=T0, depth=50.0).isel(latitude=-4, longitude=-5)
    coast = water.at(0.0, n_c, e_c, 50.0)
    assert coast is not None and coast[0] == pytest.approx(float(ref), abs=0.05)
    with pytest.raises(GliderConfigError, match="no water"):
        _water(path).check_start(0.0, n_i, e_i, 0.0)


def _edit(tmp_path: Path, edit: Any) -> Path:
    path = _linear_file(tmp_path / "ts.nc")
    ds = xr.load_dataset(path)
    edit(ds)
    out = tmp_path / "bad.nc"
    write_netcdf(ds, out)
    return out


def _degf(ds: Any) -> None:
    ds.thetao.attrs["units"] = "degF"


def _hot(ds: Any) -> None:
    ds["thetao"][0, 0, 2, 2] = 45.0


def _mixed(ds: Any) -> None:
    ds["so"].attrs["standard_name"] = "sea_water_absolute_salinity"


@pytest.mark.parametrize(("edit", "words"), [
    (_degf, "expected degC or K"),
    (_hot, "outside the plausible"),
    (_mixed, "no variable with standard_name sea_water_salinity"),
])
def test_bad_water_in_the_file_is_refused_in_one_line(tmp_path: Path, edit: Any,
                                                     words: str) -> None:
    with pytest.raises(GliderConfigError, match=words) as exc:
        _water(_edit(tmp_path, edit))
    assert "\n" not in str(exc.value)


def _gridded_ctd(path: Path, ctd: CTDConfig, time_limit: float = 240.0) -> Any:
    sc = load_scenario("gridded_3d")
    return dataclasses.replace(
        sc, current=dataclasses.replace(sc.current, file=str(path)), ctd=ctd,
        info=dataclasses.replace(sc.info, time_limit=time_limit))


def test_a_mission_samples_the_file_along_its_track(tmp_path: Path) -> None:
    """gridded_3d with a ctd: section and no profile: every sample is the file's water at
    the glider's time and place; without T/S in the file and no profile: refused."""
    path = _linear_file(tmp_path / "ts.nc")
    mission = build_mission(_gridded_ctd(path, QUIET))
    res = mission.run()
    smp = mission.loop.ctd_samples
    every = mission.loop.ctd_every  # ctd.period 1 s: every 10 control periods
    assert len(smp) == len(res.t) // every == 240
    for i in range(0, len(smp), 7):
        k = i * every
        n, e, d = res.x[k, 0:3]
        lat, lon, _ = ned_to_geodetic(DATUM, n, e, 0.0)
        sa = gsw.SA_from_SP(smp[i].salinity, smp[i].pressure, lon, lat)
        theta = float(gsw.pt0_from_t(sa, smp[i].temperature, smp[i].pressure))
        assert smp[i].t == pytest.approx(res.t[k])  # above the top level (0.494 m): held
        assert theta == pytest.approx(_theta(res.t[k], max(d, 0.494), lat, lon), abs=1e-4)
    assert smp[-1].pressure > 20.0
    bare = tmp_path / "uv.nc"
    write_netcdf(synthetic_field(43.0, 7.5, hours=3), bare)
    with pytest.raises(GliderConfigError, match="no profile"):
        build_mission(_gridded_ctd(bare, QUIET))


def test_the_graph_publishes_the_headless_ctd(ros_env: dict[str, str],
                                              tmp_path: Path) -> None:
    """Through the graph (real processes, DDS, the recorder) the simulator's ``ctd`` topic
    is the headless loop's sampling of the file: the glider's place and time reach the CTD."""
    path = _linear_file(tmp_path / "ts.nc")
    base = load_scenario("gridded_3d")
    doc = yaml.safe_load(base.files[1].read_text())
    params = doc["/**"]["ros__parameters"]
    params["scenario"].update(name="gridded_ctd_3d", vehicle_file=str(base.files[0]),
                              time_limit=150.0)
    params["current"]["file"] = str(path)
    params["ctd"] = {"period": 1.0, "temperature_noise": 0.0, "conductivity_noise": 0.0}
    scenario = tmp_path / "gridded_ctd_3d.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    run = subprocess.run([sys.executable, "-m", "glider_ros.cli.mission", str(scenario),
                          "--json", "--runs", str(tmp_path / "runs"), "--wall-limit", "300"],
                         env=ros_env, capture_output=True, text=True, timeout=400)
    summary = json.loads(run.stdout)
    assert summary["metrics"]["outcome"] == "timeout", run.stderr
    s = load_series(Path(summary["run_dir"]) / "bag")
    headless = build_mission(load_scenario(str(scenario)))
    headless.run()
    ref = np.array([[c.t, c.pressure, c.temperature, c.conductivity, c.salinity, c.density]
                    for c in headless.loop.ctd_samples])
    n = min(len(s.t_ctd), len(ref))  # the graph also samples its last state, at 150 s
    assert n >= 140
    np.testing.assert_allclose(s.t_ctd[:n], ref[:n, 0], atol=1e-9)
    np.testing.assert_allclose(s.ctd[:n], ref[:n, 1:], rtol=0, atol=1e-6)
    assert np.ptp(s.ctd[:, 1]) > 0.5  # it dived through the file's gradient
