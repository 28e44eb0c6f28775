"""The executables' entry points (glider_ros/entry.py): every one of setup.py's runs its
command's ``main()``, and a Ctrl-C while a command still imports its modules ends it with one
line and exit 130 (it gave a KeyboardInterrupt traceback, exit -2, or rclpy's "The C extension
... failed to be imported" traceback, exit 1)."""

from __future__ import annotations

import importlib
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_cli_bad_input import EXECUTABLES

from glider_ros import entry
from glider_ros.model.scenario import config_dir

BIN = Path(sys.executable).parent


def test_every_executable_runs_its_commands_main() -> None:
    targets = EXECUTABLES  # setup.py's
    assert {t.removeprefix('glider_ros.entry:') for t in targets.values()} == set(entry.COMMANDS)
    for name, target in targets.items():
        func = target.removeprefix('glider_ros.entry:')
        assert func == name.replace('-', '_'), (name, target)
        assert callable(importlib.import_module(entry.COMMANDS[func]).main), name
        assert getattr(entry, func).__name__ == func
    with pytest.raises(AttributeError):
        entry.__getattr__('no_such_command')


def _importing(pid: int) -> bool:
    """Whether process ``pid`` has begun loading numpy or rclpy (the command's imports: the
    console script and glider_ros.entry load neither)."""
    try:
        maps = Path(f'/proc/{pid}/maps').read_text()
    except OSError:
        return False
    return 'numpy' in maps or 'rclpy' in maps


def _interrupted(name: str, argv: list[str], env: dict[str, str], cwd: Path, after: float
                 ) -> tuple[int, str]:
    """Run ``glider-<name> argv``, SIGINT it ``after`` s once its imports began (at once for
    0); its (exit status, stderr)."""
    proc = subprocess.Popen([str(BIN / f'glider-{name}'), *argv], env=env, cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 30.0
        while not _importing(proc.pid):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.002)
        time.sleep(after)
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, err


@pytest.mark.parametrize('name', ['simulator', 'mission', 'analyze'])
def test_ctrl_c_while_the_command_imports(name: str, ros_env: dict[str, str],
                                          tmp_path: Path) -> None:
    scenario = config_dir() / 'scenarios' / 'switch_2d.yaml'
    argv = {'simulator': ['--ros-args', '--params-file', str(config_dir() / 'rogue_2d.yaml'),
                          '--params-file', str(scenario)],
            'mission': ['switch_2d', '--runs', str(tmp_path / 'runs')],
            'analyze': [str(tmp_path / 'no_bag')]}[name]
    code, err = _interrupted(name, argv, ros_env, tmp_path, 0.0)
    assert code == entry.INTERRUPTED, err
    assert err.splitlines() == [f'glider-{name}: interrupted'], err
    assert not (tmp_path / 'runs').exists()


def test_ctrl_c_while_glider_target_waits_for_guidance(ros_env: dict[str, str],
                                                       tmp_path: Path) -> None:
    """No guidance on the domain: a Ctrl-C while glider-target waits for the set_target
    service is one line and exit 130 (it exited 130 with nothing said)."""
    # 3 s after its imports began: they are done, the node made, waiting for the service
    code, err = _interrupted('target', ['100', '0', '20', '--timeout', '60'], ros_env,
                             tmp_path, 3.0)
    assert code == entry.INTERRUPTED, err
    assert len(err.splitlines()) == 1 and err.startswith('glider-target: interrupted'), err
