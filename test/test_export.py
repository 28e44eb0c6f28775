"""glider-export (issue 15 items 3-5): the synthetic CTD recorded through the graph, DAC and
OG1 files from the bag alone that pass the IOOS compliance checker's glider DAC and OG1
checks (no high-priority failure; reports in runs/test-artifacts/compliance/), re-open with
xarray with the profiles in order and say they are simulated; bad input refused in one line
(exit status 2), an output directory never overwritten by surprise."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr
import yaml

from glider_ros.bag.analysis import load_series
from glider_ros.bag.headless_bag import write_headless_bag
from glider_ros.export.compliance import check as run_check
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission

EXPORT = [sys.executable, '-m', 'glider_ros.cli.export']
MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']
NCEI_CHECK = ('File has NCEI approved project, institution, platform_type, and instrument')


def export(bag: Path, fmt: str, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*EXPORT, str(bag), '--format', fmt, '--out', str(out), *extra],
                          capture_output=True, text=True, timeout=300)


#: the checkers' JSON reports of the tests
REPORTS = Path(__file__).resolve().parent.parent / 'runs' / 'test-artifacts' / 'compliance'


def check(path: Path, test: str, name: str) -> dict:
    """The offline checker on ``path`` (glider_ros.export.compliance), its report kept."""
    return run_check(path, test, name, REPORTS)

@pytest.fixture(scope='module')
def survey(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A bag of 2000 s of survey_3d flown headless (CTD at 1 Hz, a surfacing at 1200 s)."""
    sc = load_scenario('survey_3d')
    sc = dataclasses.replace(sc, info=dataclasses.replace(sc.info, time_limit=2000.0))
    mission = build_mission(sc)
    res = mission.run()
    return write_headless_bag(tmp_path_factory.mktemp('bag') / 'survey', sc, res,
                              mission.loop.ctd_samples)


def _check_dac(files: list[Path], tag: str) -> None:
    ids, starts = [], []
    for k, path in enumerate(files):
        r = check(path, 'gliderdac', f'{tag}_dac_{k + 1}')
        assert r['passed'] and not r['failures'] and not r['errors'], (path.name, r)
        # the NCEI tables (the shipped copies) hold no simulated project, glider, CTD or
        # institution: the low-priority check says so, naming each
        low = dict((n, msgs) for n, _, msgs in r['low_failures'])
        ncei = low.pop(NCEI_CHECK)
        assert [m.split(' value ')[0].split(" '")[0] for m in ncei] == [
            'Global attribute project', 'Attribute id', 'Attribute make_model',
            'Global attribute institution']
        assert set(low) == {'IOOS Regional Association Attribute'}
        ds = xr.open_dataset(path)
        ids.append(int(ds['profile_id']))
        starts.append(ds['time'].values[0])
        assert np.all(np.diff(ds['time'].values) > np.timedelta64(0))
        assert 'SIMULATED' in ds.attrs['comment'] and 'Simulated' in ds.attrs['source']
        assert ds.attrs['platform_type'] == 'Slocum Glider'
        assert float(ds['salinity'].min()) > 33.0 and float(ds['pressure'].max()) > 10.0
        ds.close()
    assert ids == list(range(1, len(files) + 1))  # the profiles in order, by name too
    assert starts == sorted(starts)


def test_sea_name_is_checked_against_the_ncei_table(survey: Path, tmp_path: Path) -> None:
    """The sea names are NCEI's (the plugin's shipped table): --sea-name gives the operating
    area's (none given: 'World-Wide Distribution'); a name not in it fails the required
    global attributes check."""
    assert export(survey, 'dac', tmp_path / 'dac').returncode == 0
    path = sorted((tmp_path / 'dac').glob('*.nc'))[0]
    with netCDF4.Dataset(path) as nc:
        assert nc.sea_name == 'World-Wide Distribution'  # none given: NCEI's "no sea"
    out = export(survey, 'dac', tmp_path / 'monterey', '--sea-name',
                 'Coastal Waters of California')  # where survey_3d's datum lies
    assert out.returncode == 0, out.stderr
    given = sorted((tmp_path / 'monterey').glob('*.nc'))[0]
    with netCDF4.Dataset(given) as nc:
        assert nc.sea_name == 'Coastal Waters of California'
    assert check(given, 'gliderdac', 'sea_name_given_dac')['passed']
    with netCDF4.Dataset(path, 'a') as nc:
        nc.sea_name = 'Sea of Simulation'
    r = check(path, 'gliderdac', 'bad_sea_name_dac')
    assert not r['passed'] and [n for n, _, _ in r['failures']] == ['Required Global '
                                                                    'Attributes']
    assert any('Sea of Simulation' in m for m in r['failures'][0][2])


def _check_og1(path: Path, tag: str, n_profiles: int) -> None:
    r = check(path, 'og', f'{tag}_og1')
    assert r['passed'] and not r['failures'] and not r['errors'], r['failures']
    ds = xr.open_dataset(path)
    # what the skipped NERC check asks of each measurement's vocabulary before it looks the
    # URI up online: present, http (not https), ending with '/'
    for name, var in ds.variables.items():  # coordinates too (TIME, LATITUDE, ...)
        if var.dims == ('N_MEASUREMENTS',) and not str(name).endswith('_QC'):
            uri = var.attrs.get('vocabulary', 'none')
            assert uri.startswith('http://vocab.nerc.ac.uk/') and uri.endswith('/'), name
    assert 'SIMULATED' in ds.attrs['comment']
    # the GPS fixes are at the surfacings only (not at the bottom turns between profiles)
    t = ds['TIME'].values
    for fix in ds['TIME_GPS'].values:
        assert ds['PRES'].values[int(np.argmin(np.abs(t - fix)))] < 0.5, fix
    number = ds['PROFILE_NUMBER'].values
    inside = number[number > 0]
    assert np.all(np.diff(inside) >= 0) and inside.max() == n_profiles
    assert np.all(np.diff(ds['TIME'].values) > np.timedelta64(0))
    ds.close()


def test_exports_of_a_headless_bag_pass_the_checkers(survey: Path, tmp_path: Path) -> None:
    out = export(survey, 'dac', tmp_path / 'dac')
    assert out.returncode == 0, out.stderr
    files = sorted((tmp_path / 'dac').glob('*.nc'))
    assert [str(p) for p in files] == out.stdout.split()
    assert len(files) >= 3  # down, up (to the surfacing), down ...
    _check_dac(files, 'headless')
    out = export(survey, 'og1', tmp_path / 'og1')
    assert out.returncode == 0, out.stderr
    (og1,) = (tmp_path / 'og1').glob('*.nc')
    _check_og1(og1, 'headless', len(files))


def test_check_runs_the_checkers_offline_and_fails_a_bad_file(survey: Path,
                                                               tmp_path: Path) -> None:
    """glider-export --check: a line per file with the checker's points and verdict (the
    README's offline recipe); a file that fails a required check makes it exit 1."""
    from glider_ros.cli.export import check_files

    out = export(survey, 'dac', tmp_path / 'dac', '--check')
    assert out.returncode == 0, out.stderr
    lines = [line for line in out.stderr.splitlines() if ' points, ' in line]
    assert len(lines) == len(out.stdout.split()) >= 3
    assert all(line.startswith('glider-export: gliderdac ') and ', passed' in line
               for line in lines), lines
    out = export(survey, 'og1', tmp_path / 'og1', '--check')
    assert out.returncode == 0 and 'points, passed (NERC OG1 vocabulary check skipped' \
        in out.stderr, out.stderr
    bad = sorted((tmp_path / 'dac').glob('*.nc'))[0]
    with netCDF4.Dataset(bad, 'a') as nc:
        nc.sea_name = 'Sea of Simulation'
    assert check_files([bad], 'gliderdac') == 1


def test_bad_input_is_refused_in_one_line(survey: Path, tmp_path: Path) -> None:
    sc = load_scenario('survey_3d')
    short = dataclasses.replace(sc, info=dataclasses.replace(sc.info, time_limit=5.0))
    m = build_mission(short)
    res = m.run()
    bags = {'no datum': write_headless_bag(tmp_path / 'nodatum', sc, build_mission(
                dataclasses.replace(sc, info=dataclasses.replace(sc.info, time_limit=200.0))
            ).run(), [], datum=False),
            'no CTD': write_headless_bag(tmp_path / 'noctd', short, res, None),
            'no profile': write_headless_bag(tmp_path / 'never', short, res,
                                             m.loop.ctd_samples)}
    for why, bag in bags.items():
        out = export(bag, 'dac', tmp_path / f'out_{bag.name}')
        assert out.returncode == 2, (why, out.stderr)
        assert out.stderr.count('\n') == 1 and 'Traceback' not in out.stderr, out.stderr
        assert why in out.stderr, (why, out.stderr)
        assert not list((tmp_path / f'out_{bag.name}').glob('*.nc'))
    assert export(tmp_path / 'nothing', 'dac', tmp_path / 'o').returncode == 2
    assert export(survey, 'netcdf', tmp_path / 'o').returncode == 2
    (tmp_path / 'file').write_text('x')
    out = export(survey, 'dac', tmp_path / 'file')
    assert out.returncode == 2 and 'not a directory' in out.stderr
    out = export(survey, 'dac', tmp_path / 'o', '--sea-name', ' ')
    assert out.returncode == 2 and out.stderr.count('\n') == 1 and 'sea name' in out.stderr


def test_output_directory_with_files_needs_force(survey: Path, tmp_path: Path) -> None:
    out_dir = tmp_path / 'dac'
    out_dir.mkdir()
    stale = out_dir / 'sim_old_p0099.nc'
    note = out_dir / 'notes.txt'
    stale.write_bytes(b'old'), note.write_text('mine')
    out = export(survey, 'dac', out_dir)
    assert out.returncode == 2 and '--force' in out.stderr and '\n' == out.stderr[-1]
    assert sorted(p.name for p in out_dir.iterdir()) == ['notes.txt', 'sim_old_p0099.nc']
    out = export(survey, 'dac', out_dir, '--force')
    assert out.returncode == 0, out.stderr
    names = sorted(p.name for p in out_dir.iterdir())
    assert 'sim_old_p0099.nc' not in names and 'notes.txt' in names  # only old .nc replaced
    assert not any(n.startswith('.') for n in names)  # no staging left behind
    first = {p.name: p.stat().st_mtime_ns for p in out_dir.glob('*.nc')}
    assert export(survey, 'dac', out_dir, '--force').returncode == 0
    assert set(first) == {p.name for p in out_dir.glob('*.nc')}


def test_recorded_mission_exports_pass_the_checkers(ros_env: dict[str, str],
                                                    tmp_path: Path) -> None:
    """A multi-dive CTD survey flown through the graph (real processes, DDS, the recorder):
    the bag alone exports to DAC and OG1 files that pass the checkers."""
    base = load_scenario('survey_3d').files[1]
    doc = yaml.safe_load(base.read_text())
    params = doc['/**']['ros__parameters']
    params['scenario'].update(name='survey_short_3d', vehicle_file=str(
        load_scenario('survey_3d').files[0]), time_limit=3000.0)
    params['target']['position_ned'] = [500.0, 0.0, 0.0]
    params['navigation']['surface_every'] = 600.0
    scenario = tmp_path / 'survey_short_3d.yaml'
    scenario.write_text(yaml.safe_dump(doc))
    run = subprocess.run([*MISSION, str(scenario), '--json', '--runs', str(tmp_path / 'runs'),
                          '--wall-limit', '900', '--no-analyze'], env=ros_env,
                         capture_output=True, text=True, timeout=1000)
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary['stopped_by'] == 'complete'
    bag = Path(summary['run_dir']) / 'bag'
    s = load_series(bag)
    assert np.all(np.diff(s.t_ctd) > 0.0)  # one sample a stamp (an idle republish is none)
    assert len(s.t_ctd) >= summary['metrics']['sim_time_s'] - 2  # 1 Hz, recorded
    headless = build_mission(load_scenario(str(scenario)))
    headless.run()
    ref = np.array([[c.pressure, c.temperature, c.conductivity, c.salinity, c.density]
                    for c in headless.loop.ctd_samples[:len(s.t_ctd)]])
    np.testing.assert_allclose(s.ctd[:200], ref[:200], rtol=0, atol=0.02)  # same CTD
    out = export(bag, 'dac', tmp_path / 'dac')
    assert out.returncode == 0, out.stderr
    files = sorted((tmp_path / 'dac').glob('*.nc'))
    assert len(files) >= 4  # two dives at least: down and up each
    _check_dac(files, 'graph')
    out = export(bag, 'og1', tmp_path / 'og1')
    assert out.returncode == 0, out.stderr
    _check_og1(next((tmp_path / 'og1').glob('*.nc')), 'graph', len(files))
