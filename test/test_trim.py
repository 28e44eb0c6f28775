"""glider-trim: text and JSON output, one-line errors with exit status 2."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from glider_ros.cli.trim import main
from glider_ros.model.equilibria import spiral_glide
from glider_ros.model.params import load_vehicle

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
     'glider-trim: error: movable-mass position r_P3 must be a finite length (got nan m)'),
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


def test_help() -> None:
    proc = _run('--help')
    assert proc.returncode == 0
    assert 'glide path angle xi_d in degrees' in proc.stdout and 'examples:' in proc.stdout
