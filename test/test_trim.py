"""glider-trim: text and JSON output, one-line errors with exit status 2."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from glider_ros.cli.trim import main
from glider_ros.model.equilibria import spiral_glide, straight_glide
from glider_ros.model.params import GliderConfigError, load_vehicle

REPO = Path(__file__).resolve().parent.parent
ROGUE = str(REPO / 'config' / 'rogue_2d.yaml')
SLOCUM = str(REPO / 'config' / 'slocum_3d.yaml')


def test_text_output_straight(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([ROGUE, '--xi', '-30', '--speed', '0.3']) == 0
    out = capsys.readouterr().out
    assert out.startswith(f'Straight glide of {ROGUE}\n')
    assert 'ballast          m_b        1.3541 kg' in out
    assert '(feasible: xi <= -16.146 or xi >= 16.146 deg)' in out
    assert 'helix radius' not in out


def test_json_straight_from_ballast(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([ROGUE, '--xi', '-45', '--ballast', '1.354', '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['kind'] == 'straight' and doc['xi_deg'] == -45.0
    assert doc['theta_deg'] == pytest.approx(-41.56, abs=0.005)
    assert doc['v1'] == pytest.approx(0.365, abs=0.0005)
    assert doc['r_P1'] == pytest.approx(0.022, abs=0.0005)
    assert doc['m_b'] == 1.354 and doc['radius'] is None and doc['period'] is None
    assert doc['steady_residual'] < 1e-9
    assert {'alpha_deg', 'beta_deg', 'phi_deg', 'omega3', 'm_0', 'P_P1', 'Omega2'} <= set(doc)
    assert doc['vehicle_file'] == ROGUE and doc['override_files'] == []


def test_json_spiral(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([SLOCUM, '--xi', '30', '--speed', '0.3', '--roll', '20', '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    eq = spiral_glide(load_vehicle(SLOCUM), math.radians(30), phi=math.radians(20), V=0.3)
    assert doc['kind'] == 'spiral' and doc['phi_deg'] == pytest.approx(20.0, rel=1e-14)
    assert doc['radius'] == pytest.approx(eq.radius, rel=1e-12)
    assert doc['period'] == pytest.approx(eq.period, rel=1e-12)
    assert doc['r_P2'] == pytest.approx(eq.r_p[1], rel=1e-12)


def test_json_vehicle_file_is_a_path(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([SLOCUM, ROGUE, '--xi', '-30', '--speed', '0.3', '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['vehicle_file'] == SLOCUM and doc['override_files'] == [ROGUE]


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'glider_ros.cli.trim', *args], cwd=REPO,
                          capture_output=True, text=True, timeout=60, check=False)


@pytest.mark.parametrize(('args', 'message'), [
    ((ROGUE, '--xi', '-10', '--speed', '0.3'),
     'glider-trim: error: glide angle -10.000 deg is infeasible: feasible glide angles are '
     'xi <= -16.146 deg (down) or xi >= 16.146 deg (up), |xi| < 90 deg'),
    (('nope.yaml', '--xi', '-30', '--speed', '0.3'),
     'glider-trim: error: nope.yaml: cannot read: No such file or directory'),
    ((ROGUE, '--xi', '-30'),
     'glider-trim: error: one of the arguments --speed --ballast is required (see --help)'),
    ((SLOCUM, '--xi', '30', '--speed', '0.3', '--roll', '85'),
     'glider-trim: error: no steady spiral found at xi = 30.00 deg with roll 85.00 deg'),
    ((ROGUE, '--xi', '-30', '--speed', '0.3', '--r-p3', 'nan'),
     "glider-trim: error: argument --r-p3: expected a finite number (m), got 'nan'"),
    ((ROGUE, '--xi', '-30', '--speed', '1e9'),
     'glider-trim: error: speed V = 1e+09 m/s needs a ballast m_b = 3.935e+18 kg, outside '
     '0 .. 11.22 kg'),
    ((ROGUE, '--xi', '-30', '--ballast', '1e9'),
     'glider-trim: error: ballast m_b = 1000000000.0 kg is outside 0 .. 11.22 kg'),
])
def test_bad_input_one_line_exit_2(args: tuple[str, ...], message: str) -> None:
    proc = _run(*args)
    assert proc.returncode == 2
    assert proc.stdout == ''
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(message)


@pytest.mark.parametrize(('option', 'value', 'want'), [
    ('--speed', 'inf', 'a finite number > 0 (m/s)'),  # said "must be > 0 (got inf)"
    ('--speed', 'nan', 'a finite number > 0 (m/s)'),
    ('--speed', '-0.3', 'a finite number > 0 (m/s)'),
    ('--speed', '0', 'a finite number > 0 (m/s)'),
    ('--ballast', 'nan', 'a finite number (kg)'),  # said "nan kg is outside 0 .. 11.22 kg"
    ('--xi', 'inf', 'a finite number (deg)'),  # said "glide angle inf deg: feasible ..."
    ('--roll', 'nan', 'a finite number (deg)'),  # said "roll / offset must be finite"
    ('--r-p2', 'inf', 'a finite number (m)'),
])
def test_bad_number_names_the_option(option: str, value: str, want: str,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    """Every bad number: one line naming the option, what it takes and what was given."""
    args = {'--xi': '-30', '--speed': '0.3', option: value}
    argv = [ROGUE, *[a for kv in args.items() for a in kv]]
    if option == '--ballast':
        argv.remove('--speed')
        argv.remove('0.3')
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"glider-trim: error: argument {option}: expected {want}, got {value!r} "
                   '(see --help)'], err


@pytest.mark.parametrize(('kwargs', 'message'), [
    ({'V': math.inf}, 'speed V must be a finite number > 0 m/s (got inf)'),
    ({'V': -0.3}, 'speed V must be > 0 m/s (got -0.3)'),
    ({'m_b': math.nan}, 'ballast m_b must be a finite number in 0 .. 11.22 kg (got nan)'),
    ({'V': 0.3, 'xi': math.nan}, 'glide angle xi must be a finite number (got nan)'),
])
def test_model_refusal_wording(kwargs: dict[str, float], message: str) -> None:
    """The library's words for the same values (a caller without the command line)."""
    xi = kwargs.pop('xi', math.radians(-30.0))
    with pytest.raises(GliderConfigError) as err:
        straight_glide(load_vehicle(ROGUE), xi, **kwargs)
    assert str(err.value) == message


def test_help() -> None:
    proc = _run('--help')
    assert proc.returncode == 0
    assert 'glide path angle xi_d in degrees' in proc.stdout and 'examples:' in proc.stdout
