"""Installed layout in the venv prefix, the doctor, and the purity of glider_ros.model."""

from __future__ import annotations

import importlib.metadata as md
import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import glider_ros
from glider_ros import entry
from glider_ros.isolation import LOOPBACK_RANGE

REPO = Path(__file__).resolve().parent.parent
PREFIX = Path(sys.prefix)

# Modules the pure core must never load: rclpy and the ROS interface packages.
FORBIDDEN = re.compile(r'^(rclpy|rcl_interfaces|rosidl_runtime_py|\w+_(msgs|srvs|interfaces))$')

IMPORT_ALL = r'''
import importlib, json, pkgutil, re, sys
package = importlib.import_module(sys.argv[1])
names = [package.__name__] + [m.name for m in pkgutil.walk_packages(
    package.__path__, package.__name__ + '.')]
for name in names:
    importlib.import_module(name)
files = sorted(getattr(sys.modules[n], '__file__', '') or '' for n in names)
forbidden = sorted(n for n in sys.modules if re.match(sys.argv[2], n.split('.')[0]))
print(json.dumps({'files': files, 'forbidden': forbidden}))
'''


def contract_executables() -> dict[str, str]:
    """The executable table of docs/CONTRACT.md: name -> entry point."""
    rows = re.findall(r'^\| ([\w-]+) \| (glider_ros\.[\w.]+:main) \|$',
                      (REPO / 'docs' / 'CONTRACT.md').read_text(), flags=re.MULTILINE)
    return dict(rows)


def import_everything(package: str, pythonpath: Path | None = None) -> dict:
    """Import every module of `package` in a fresh interpreter; report files and forbidden."""
    env = dict(os.environ)
    if pythonpath is not None:
        env['PYTHONPATH'] = f'{pythonpath}{os.pathsep}{env.get("PYTHONPATH", "")}'
    out = subprocess.run([sys.executable, '-c', IMPORT_ALL, package, FORBIDDEN.pattern],
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.splitlines()[-1])


def test_model_imports_no_ros() -> None:
    report = import_everything('glider_ros.model')
    model_dir = REPO / 'glider_ros' / 'model'
    assert report['files'] == sorted(str(p) for p in model_dir.rglob('*.py')
                                     if '__pycache__' not in p.parts)
    assert report['forbidden'] == []


def test_timing_core_imports_no_ros() -> None:
    """glider_ros/ros/timing.py is pure logic (fake-clock tests, no graph needed)."""
    code = ('import re, sys, glider_ros.ros.timing; print(sorted(n for n in sys.modules '
            'if re.match(sys.argv[1], n.split(".")[0])))')
    out = subprocess.run([sys.executable, '-c', code, FORBIDDEN.pattern], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == '[]'


def test_purity_check_catches_a_message_import(tmp_path: Path) -> None:
    pkg = tmp_path / 'dirty_core'
    pkg.mkdir()
    (pkg / '__init__.py').write_text('')
    (pkg / 'uses_msgs.py').write_text('from geometry_msgs.msg import Vector3  # noqa\n')
    report = import_everything('dirty_core', pythonpath=tmp_path)
    assert 'geometry_msgs' in report['forbidden']


def test_package_is_live_from_the_tree() -> None:
    assert Path(glider_ros.__file__).resolve() == REPO / 'glider_ros' / '__init__.py'


def test_ament_index_marker_and_share() -> None:
    marker = PREFIX / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'glider_ros'
    assert marker.is_file()
    share = PREFIX / 'share' / 'glider_ros'
    assert ET.parse(share / 'package.xml').getroot().findtext('name') == 'glider_ros'
    # real directories of per-file links: ros2launch walks share/ without following links
    for name in ('config', 'launch'):
        assert (share / name).is_dir() and not (share / name).is_symlink(), name
        files = sorted(p.relative_to(REPO / name) for p in (REPO / name).rglob('*')
                       if p.is_file() and '__pycache__' not in p.parts)
        assert files, name
        for rel in files:
            assert (share / name / rel).resolve() == REPO / name / rel, rel


def test_executables_match_the_contract() -> None:
    contract = contract_executables()
    assert 'doctor' in contract and len(contract) >= 11
    scripts = {e.name: e.value for e in md.distribution('glider_ros').entry_points
               if e.group == 'console_scripts'}
    # only glider-<name> on the PATH: a bare `controller` or `target` would shadow other tools
    assert scripts == {f'glider-{name}': f'glider_ros.entry:{name.replace("-", "_")}'
                       for name in contract}
    # each entry point runs the module:main the contract names
    assert {name: f'{entry.COMMANDS[name.replace("-", "_")]}:main' for name in contract} \
        == contract
    for name in contract:
        ros_exe = PREFIX / 'lib' / 'glider_ros' / name
        assert ros_exe.is_file() and os.access(ros_exe, os.X_OK), ros_exe
        assert os.access(PREFIX / 'bin' / f'glider-{name}', os.X_OK), name
        assert not (PREFIX / 'bin' / name).exists(), name
    assert sorted(p.name for p in (PREFIX / 'lib' / 'glider_ros').iterdir()) == sorted(contract)


def test_doctor_reports_a_working_environment(ros_env: dict[str, str]) -> None:
    for exe in (PREFIX / 'bin' / 'glider-doctor', PREFIX / 'lib' / 'glider_ros' / 'doctor'):
        out = subprocess.run([str(exe)], env=ros_env, capture_output=True, text=True,
                             timeout=60)
        assert out.returncode == 0, out.stdout + out.stderr
        assert f'ROS_DOMAIN_ID {ros_env["ROS_DOMAIN_ID"]}' in out.stdout
        assert f'discovery     {LOOPBACK_RANGE}' in out.stdout
        assert 'transport     loopback only' in out.stdout
        assert 'dds loop-back ok' in out.stdout
        assert out.stdout.rstrip().endswith('doctor: OK')


def test_doctor_fails_with_one_line(ros_env: dict[str, str]) -> None:
    env = dict(ros_env, ROS_DOMAIN_ID='not-a-number')
    out = subprocess.run([str(PREFIX / 'bin' / 'glider-doctor'), '--no-dds'], env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert out.stderr.splitlines() == [
        "doctor: FAILED: ROS_DOMAIN_ID='not-a-number' is not an integer in 0..232"]


def test_ros_executables_run_under_a_foreign_bootstrap(ros_env: dict[str, str]) -> None:
    # `ros2 run` from another ROS-wheels venv has already bootstrapped itself: it sets
    # _ROS_WHEELS_BOOTSTRAP_COMPLETE and its own LD_LIBRARY_PATH, which lacks this venv's lib/.
    foreign = {**ros_env, '_ROS_WHEELS_BOOTSTRAP_COMPLETE': '1', 'LD_LIBRARY_PATH': ''}
    bare = subprocess.run([str(PREFIX / 'bin' / 'glider-doctor')], env=foreign,
                          capture_output=True, text=True, timeout=60)
    assert bare.returncode != 0 and 'cannot open shared object' in bare.stdout + bare.stderr
    wrapped = subprocess.run([str(PREFIX / 'lib' / 'glider_ros' / 'doctor')], env=foreign,
                             capture_output=True, text=True, timeout=60)
    assert wrapped.returncode == 0, wrapped.stdout + wrapped.stderr
    assert 'doctor: OK' in wrapped.stdout
