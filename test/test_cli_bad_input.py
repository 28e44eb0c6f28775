"""Every console script answers bad input with one line on stderr and exit status 2.

The scripts are read from setup.py's ``EXECUTABLES`` (a new one is covered the day it is
added); each gets the same corpus of bad command lines (unknown option, bad
``--params-file``, non-UTF-8, random, empty, missing and directory paths), and some get
their own. A script for which a corpus entry is valid input says so in :data:`VALID`.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from test_bag_writer import _write_synthetic

REPO = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.graph  # starts every script, nodes included, on a leased domain


def _executables() -> dict[str, str]:
    tree = ast.parse((REPO / 'setup.py').read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == 'EXECUTABLES' for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError('setup.py has no EXECUTABLES')


EXECUTABLES = _executables()

#: corpus entry -> argv built in a scratch directory (see _corpus)
CORPUS = ('unknown_option', 'params_yaml_error', 'params_missing', 'params_directory',
          'non_utf8_file', 'random_mcap', 'zero_byte_file', 'missing_path', 'empty_dir',
          'directory_of_files', 'yaml_syntax_file')

#: (script, corpus entry) that is valid input for that script, and why
VALID = {
    ('recorder', 'missing_path'): 'a new bag directory to record into',
    ('recorder', 'empty_dir'): 'an empty directory is a bag directory to record into',
}


def _corpus(tmp: Path) -> dict[str, list[str]]:
    bad_yaml = tmp / 'syntax.yaml'
    bad_yaml.write_text('/**:\n  ros__parameters:\n    a: [1, 2\n')
    broken = tmp / 'broken.yaml'  # PyYAML's message for this one spans 6 lines
    broken.write_text('a: [1, 2\nb: {\n')
    binary = tmp / 'binary.yaml'
    binary.write_bytes(b'\xff\xfe\x00\x9f not text \xc3\x28')
    rnd = tmp / 'random_0.mcap'
    rnd.write_bytes(os.urandom(4096))
    zero = tmp / 'zero.yaml'
    zero.write_bytes(b'')
    empty = tmp / 'empty'
    empty.mkdir()
    full = tmp / 'full'
    full.mkdir()
    (full / 'notes.txt').write_text('not a bag, not a scenario\n')
    return {
        'unknown_option': ['--definitely-not-an-option'],
        'params_yaml_error': ['--ros-args', '--params-file', str(bad_yaml)],
        'params_missing': ['--ros-args', '--params-file', str(tmp / 'missing.yaml')],
        'params_directory': ['--ros-args', '--params-file', str(empty)],
        'non_utf8_file': [str(binary)],
        'random_mcap': [str(rnd)],
        'zero_byte_file': [str(zero)],
        'missing_path': [str(tmp / 'no_such_thing')],
        'empty_dir': [str(empty)],
        'directory_of_files': [str(full)],
        'yaml_syntax_file': [str(broken)],
    }


def _own_cases(tmp: Path) -> dict[str, dict[str, list[str]]]:
    """Bad inputs particular to one script (the issue's list)."""
    bag = tmp / 'bag'
    _write_synthetic(bag, 5)
    binary = tmp / 'binary.yaml'
    rogue = str(REPO / 'config' / 'rogue_2d.yaml')
    files = ['--ros-args', '--params-file', str(REPO / 'config' / 'slocum_3d.yaml'),
             '--params-file', str(REPO / 'config' / 'scenarios' / 'aligned_3d.yaml')]
    # a node without its scenario files (the refusal read 'parameter give exactly one of
    # ...'), and a string for a number a file sets (rcl dropped it: the node ran on the
    # file's value)
    nodes = {name: {'no_scenario': ['--ros-args', '-p', 'control_period:=0'],
                    'string_for_double': [*files, '-p', 'timing.control_period:=abc']}
             for name in ('simulator', 'controller', 'guidance', 'navigator')}
    return {
        **nodes,
        'replay': {'rate_0': [str(bag), '--rate', '0'], 'rate_nan': [str(bag), '--rate', 'nan'],
                   'unknown_topic': [str(bag), '--topics', '/nope'],
                   'queue_depth_negative': [str(bag), '--queue-depth', '-1']},
        'recover': {'a_file': [str(binary)]},
        'doctor': {'timeout_nan': ['--timeout', 'nan'], 'timeout_0': ['--timeout', '0']},
        'sweep': {'connect_timeout_inf': ['x.yaml', '--connect-timeout', 'inf']},
        'trim': {'non_utf8': [str(binary), '--xi', '-30', '--speed', '0.3'],
                 'r_p3_nan': [rogue, '--xi', '-30', '--speed', '0.3', '--r-p3', 'nan'],
                 'speed_1e9': [rogue, '--xi', '-30', '--speed', '1e9']},
        'recorder': {'integer_for_double': [str(tmp / 'new_bag'), '--ros-args', '-p',
                                            'flush_period:=1'],
                     'period_inf': [str(tmp / 'new_bag'), '--ros-args', '-p',
                                    'discovery_period:=inf'],
                     'existing_file': [str(binary)]},
    }


def _run(name: str, target: str, argv: list[str], env: dict[str, str], cwd: Path
         ) -> subprocess.CompletedProcess[str]:
    module, func = target.split(':')
    code = (f'import sys; sys.argv[0] = "glider-{name}"; from {module} import {func}; '
            f'sys.exit({func}())')
    return subprocess.run([sys.executable, '-c', code, *argv], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=90, check=False)


@pytest.mark.parametrize('name', sorted(EXECUTABLES))
def test_every_bad_input_is_one_line_exit_2(name: str, tmp_path: Path,
                                           ros_env: dict[str, str]) -> None:
    cases = {case: argv for case, argv in _corpus(tmp_path).items()
             if (name, case) not in VALID}
    cases.update(_own_cases(tmp_path).get(name, {}))
    cwd = tmp_path / 'cwd'
    cwd.mkdir()

    def run(argv: list[str]) -> subprocess.CompletedProcess[str]:
        return _run(name, EXECUTABLES[name], argv, ros_env, cwd)

    with ThreadPoolExecutor(max_workers=3) as pool:
        done = dict(zip(cases, pool.map(run, cases.values()), strict=True))
    wrong = {case: (p.returncode, p.stderr) for case, p in done.items()
             if p.returncode != 2 or len(p.stderr.splitlines()) != 1
             or 'Traceback' in p.stderr}
    assert not wrong, '\n'.join(f'{name} {case}: exit {code}, stderr:\n{err}'
                                for case, (code, err) in wrong.items())


def test_node_without_its_scenario_says_so(ros_env: dict[str, str], tmp_path: Path) -> None:
    """``glider-controller --ros-args -p control_period:=0``: one clear line (it read
    'parameter give exactly one of the sections ...')."""
    out = _run('controller', EXECUTABLES['controller'], ['--ros-args', '-p',
               'control_period:=0'], ros_env, tmp_path)
    assert out.returncode == 2 and out.stderr == (
        'glider-controller: refusing to start: no scenario parameters: give the vehicle and '
        'scenario files (--ros-args --params-file config/<vehicle>.yaml --params-file '
        'config/scenarios/<name>.yaml)\n'), out.stderr
