"""Gridded currents from real CF NetCDF files (written by glider-current-file): 4D
interpolation against xarray's own, its derivatives, lazy bricks, the refusals of the issue
and a whole mission through the file."""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr
from model_fixtures import CONFIG

from glider_ros.cli.current_file import main as current_file_main
from glider_ros.cli.current_file import synthetic_field, write_netcdf
from glider_ros.model.current import CurrentConfig, build_current
from glider_ros.model.geo import DatumConfig, geodetic_to_ned, ned_to_geodetic
from glider_ros.model.gridded_current import GriddedCurrent
from glider_ros.model.params import GliderConfigError, merge_parameter_files
from glider_ros.model.scenario import load_scenario, scenario_from_parameters
from glider_ros.model.simulate import build_mission

DATUM = DatumConfig(43.0, 7.5)
T0 = np.datetime64("2026-01-01T00:00:00")


@pytest.fixture(scope="module")
def eddy_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("currents") / "eddy.nc"
    assert current_file_main([str(path)]) == 0
    return path


def _open(path: Path, **kw: Any) -> GriddedCurrent:
    cur = build_current(CurrentConfig(kind="gridded", file=str(path), **kw), DATUM, None)
    assert isinstance(cur, GriddedCurrent)
    return cur


def test_interpolation_matches_xarray_4d_linear(eddy_file: Path) -> None:
    """At random points (time, depth, lat, lon) the sample equals xarray's linear interp of
    the same file, to 1e-6 m/s: within 100 m of its pymap3d anchor the glider's geodetic
    position comes from the local Jacobian (< 2 mm off, times gradients below 5e-4 /s)."""
    cur = _open(eddy_file)
    ds = xr.open_dataset(eddy_file).astype(np.float64)  # interpolate in double, as we do
    rng = np.random.default_rng(5)
    for _ in range(150):
        t = rng.uniform(0.0, 47 * 3600.0)
        n, e = rng.uniform(-1800.0, 1800.0, 2)
        d = rng.uniform(0.6, 199.0)
        s = cur.sample(t, n, e, d)
        lat, lon, _ = ned_to_geodetic(DATUM, n, e, 0.0)
        ref = ds.interp(time=T0 + np.timedelta64(round(t * 1e6), "us"), depth=d,
                        latitude=lat, longitude=lon)
        if not np.isfinite(float(ref.uo)):  # next to the island: xarray gives NaN, we 0-mask
            continue
        assert s.v == pytest.approx((float(ref.vo), float(ref.uo)), abs=1e-6)


def test_derivatives_are_those_of_the_interpolant(eddy_file: Path) -> None:
    """∂v/∂t and ∇v equal central differences of the samples inside one cell."""
    cur = _open(eddy_file)
    rng = np.random.default_rng(6)
    checked = 0
    for _ in range(60):
        t, n, e, d = (rng.uniform(3600.0, 40 * 3600.0), *rng.uniform(-1500, 1500, 2),
                      rng.uniform(22.0, 180.0))
        s = cur.sample(t, n, e, d)
        h = 1e-3
        for j, (dx, dt) in enumerate((((h, 0, 0), 0), ((0, h, 0), 0), ((0, 0, h), 0),
                                      ((0, 0, 0), 1.0))):
            lo = cur.sample(t - dt, n - dx[0], e - dx[1], d - dx[2]).v
            hi = cur.sample(t + dt, n + dx[0], e + dx[1], d + dx[2]).v
            step = 2 * (dt if dt else h)
            fd = [(b - a) / step for a, b in zip(lo, hi, strict=True)]
            got = s.dv_dt if j == 3 else (s.grad[j], s.grad[3 + j])
            assert got == pytest.approx(fd, rel=1e-4, abs=1e-10)
        checked += 1
    assert checked == 60
    assert max(abs(g) for g in s.grad) > 1e-5  # the field does vary


def test_only_a_brick_is_in_memory(eddy_file: Path) -> None:
    """The file is read lazily: a brick of cells around the glider, re-read when it moves
    out of it."""
    cur = _open(eddy_file)
    cur.sample(0.0, 0.0, 0.0, 10.0)
    full = len(cur.times) * len(cur.depths) * len(cur.lats) * len(cur.lons)
    assert cur._bu is not None and cur._bu.size < full / 5
    first = cur._brick
    cur.sample(0.0, 2000.0, 2000.0, 10.0)
    assert cur._brick != first


def test_land_is_water_at_rest(eddy_file: Path) -> None:
    """Non-finite cells (the island in the north-east corner) count as 0 m/s."""
    cur = _open(eddy_file)
    lat, lon = cur.lats[-1], cur.lons[-1]
    n, e, _ = geodetic_to_ned(DATUM, lat - 1e-6, lon - 1e-6)
    assert cur.sample(3600.0, n, e, 10.0).v == (0.0, 0.0)


def test_leaving_the_grid_is_said_once_and_edge_values_held(
        eddy_file: Path, caplog: pytest.LogCaptureFixture) -> None:
    cur = _open(eddy_file)
    n_edge, _, _ = geodetic_to_ned(DATUM, cur.lats[-1], 7.5)
    inside = cur.sample(100.0, n_edge - 1.0, 0.0, 30.0).v
    with caplog.at_level(logging.WARNING, logger="glider_ros.model.gridded_current"):
        out1 = cur.sample(100.0, n_edge + 50.0, 0.0, 30.0).v
        out2 = cur.sample(100.0, n_edge + 90.0, 0.0, 30.0).v
    assert [r.message for r in caplog.records if "left the grid" in r.message] and len(
        caplog.records) == 1
    assert cur.left is not None and cur.left[1] == pytest.approx(n_edge + 50.0)
    assert out1 == out2 == pytest.approx(inside, abs=1e-4)


def _variant(tmp_path: Path, edit: Any, name: str = "bad.nc") -> Path:
    ds = synthetic_field(43.0, 7.5, hours=3)
    ds = edit(ds)
    path = tmp_path / name
    write_netcdf(ds, path)
    return path


def _no_velocity(ds: Any) -> Any:
    ds["uo"].attrs["standard_name"] = "sea_water_temperature"
    return ds


def _no_depth(ds: Any) -> Any:
    return ds.isel(depth=0, drop=True)


def _cm_per_s(ds: Any) -> Any:
    ds["vo"] = ds["vo"] * 100.0
    ds["vo"].attrs.update(standard_name="northward_sea_water_velocity", units="cm s-1")
    return ds


def _fast(ds: Any) -> Any:
    ds["uo"][0, 0, 5, 5] = 3.4
    return ds


@pytest.mark.parametrize(("edit", "words"), [
    (_no_velocity, "no variable with standard_name eastward_sea_water_velocity"),
    (_no_depth, "has no depth coordinate"),
    (_cm_per_s, "expected m/s"),
    (_fast, "implausible"),
])
def test_bad_files_are_refused_in_one_line(tmp_path: Path, edit: Any, words: str) -> None:
    path = _variant(tmp_path, edit)
    with pytest.raises(GliderConfigError, match=words) as exc:
        _open(path)
    assert "\n" not in str(exc.value)


def test_fast_file_accepted_when_allowed(tmp_path: Path) -> None:
    assert _open(_variant(tmp_path, _fast), allow_fast=True).peak_speed() > 3.0


def test_scale_multiplies_the_field_and_its_derivatives(eddy_file: Path) -> None:
    one, half = _open(eddy_file), build_current(
        CurrentConfig(kind="gridded", file=str(eddy_file), scale=0.5), DATUM, None)
    assert half is not None
    for t, n, e, d in ((0.0, 100.0, 50.0, 10.0), (3600.0, -300.0, 200.0, 80.0)):
        a, b = one.sample(t, n, e, d), half.sample(t, n, e, d)
        assert np.allclose(b.v, 0.5 * np.array(a.v), rtol=1e-15, atol=0.0)
        assert np.allclose(b.grad, 0.5 * np.array(a.grad), rtol=1e-15, atol=0.0)
        assert np.allclose(b.dv_dt, 0.5 * np.array(a.dv_dt), rtol=1e-15, atol=0.0)
    assert abs(one.sample(0.0, 100.0, 50.0, 10.0).v[0]) > 1e-3  # the point is in moving water
    peak = one.peak_speed()
    with pytest.raises(GliderConfigError, match="implausible"):  # the plausible speed, scaled
        build_current(CurrentConfig(kind="gridded", file=str(eddy_file),
                                    scale=1.01 * 3.0 / peak), DATUM, None)
    with pytest.raises(GliderConfigError, match=r"current\.scale must be >= 0"):
        CurrentConfig(kind="gridded", file=str(eddy_file), scale=-0.5)


def test_missing_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(GliderConfigError, match="no such file"):
        _open(tmp_path / "nothing.nc")


def _scenario(path: Path, **changes: Any) -> Any:
    sc = load_scenario("gridded_3d")
    cur = dataclasses.replace(sc.current, file=str(path))
    return dataclasses.replace(sc, current=cur, **changes)


def test_start_or_target_outside_the_grid_is_refused(eddy_file: Path) -> None:
    sc = _scenario(eddy_file)
    far = dataclasses.replace(sc.target, position_ned=(5000.0, 60.0, 0.0))
    with pytest.raises(GliderConfigError, match=r"target .* outside the grid"):
        build_mission(dataclasses.replace(sc, target=far))
    start = dataclasses.replace(sc.initial, position_ned=(20.0, -4000.0, 0.0))
    with pytest.raises(GliderConfigError, match=r"start .* outside the grid"):
        build_mission(dataclasses.replace(sc, initial=start))


def test_gridded_needs_a_datum(eddy_file: Path) -> None:
    merged = merge_parameter_files(CONFIG / "slocum_3d.yaml",
                                   CONFIG / "scenarios" / "gridded_3d.yaml")
    del merged["datum"]
    with pytest.raises(GliderConfigError, match="needs the 'datum' section"):
        scenario_from_parameters(merged, "test")


def test_a_mission_through_the_file_completes_and_drifts(eddy_file: Path) -> None:
    """The gridded_3d mission on the shipped synthetic file: completes, and the current it
    met moved it (the water-relative track differs from the ground track)."""
    res = build_mission(_scenario(eddy_file)).run()
    assert res.complete
    still = build_mission(load_scenario("aligned_3d")).run()
    assert abs(res.metrics["mission_time_s"] - still.metrics["mission_time_s"]) > 10.0
    assert math.isfinite(res.metrics["closest_approach_m"])


def test_current_file_neither_creates_a_directory_nor_hides_the_file(
        eddy_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """glider-current-file into a missing directory: refused in one line (exit 2), nothing
    created (it made the directory); the file it writes has the mode a new file gets
    (0666 & ~umask: it was 0600, unreadable for the other users of a shared deployment)."""
    missing = tmp_path / "no_such_dir" / "x.nc"
    with pytest.raises(SystemExit) as exit_:
        current_file_main([str(missing)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no directory" in err[0], err
    assert not missing.parent.exists()
    umask = os.umask(0)
    os.umask(umask)
    assert eddy_file.stat().st_mode & 0o777 == 0o666 & ~umask
