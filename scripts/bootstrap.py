#!/usr/bin/env python3
"""Bring the project venv to its pinned state (`make setup`).

Steps, each skipped when its stamp (a hash of its inputs) is unchanged:

1. system tools (cmake, ninja, a C/C++ compiler): apt-get install them as root on Debian,
   otherwise stop with one line naming what is missing;
2. ``.venv`` (created if missing) with the pinned wheels of requirements*.txt + constraints.txt,
   and colcon (requirements-colcon.txt) in ``.venv/opt/colcon`` for the colcon test only;
3. the CMake exports of the ROS wheels rewritten to this interpreter's include paths;
4. the interface packages built with cmake + ninja and installed into the venv: ``tf2_msgs``
   from ``interfaces/tf2_msgs`` (no wheel ships it) and ``glider_msgs`` from ``msg_defs/``;
5. ``glider_ros`` installed editable (the working tree is live), the synthetic ocean-current
   file of the ``gridded_3d`` scenario written once if missing, and the ament layout that
   ``ros2 run`` / ``ros2 launch`` need: the index marker, ``share/glider_ros/{package.xml,
   config,launch}`` as per-file symlinks into the tree and ``lib/glider_ros/<exe>`` wrappers
   that exec the console scripts.

Usage: ``python3 scripts/bootstrap.py [--venv DIR] [--check] [--lock]``; ``--check`` only names
the steps that would be redone (exit 1 if any).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import ClassVar

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = 'glider_ros'
REQUIREMENTS = ('requirements.txt', 'requirements-build.txt', 'requirements-dev.txt')
COLCON_REQUIREMENTS = 'requirements-colcon.txt'
COLCON_DIR = Path('opt') / 'colcon'  # under the venv; PYTHONPATH for the colcon test
CONSTRAINTS = 'constraints.txt'
CURRENT_FILE = 'config/currents/synthetic_eddy.nc'  # made by glider-current-file, git-ignored
# interface packages built from their definitions into the venv (name -> source dir), in order:
# tf2_msgs has no wheel (interfaces/README.md)
INTERFACES = {'tf2_msgs': 'interfaces/tf2_msgs', 'glider_msgs': 'msg_defs'}
SUPPORTED_PYTHON = ((3, 10), (3, 13))  # the ros-jazzy-* wheels exist for cp310..cp313
TOOLS = {'cmake': 'cmake', 'ninja': 'ninja-build', 'cc': 'gcc', 'c++': 'g++'}
OPT_PYTHON = re.compile(r'/opt/python/cp3\d+-cp3\d+/(include/python3\.\d+'
                        r'|lib/python3\.\d+/site-packages/numpy/_core/include)')


PIP_NOISE = re.compile(r"^WARNING: Location '.*' is ignored: it is neither a file nor a dir")


class DryRun:
    """--check: collect the names of stale steps instead of redoing them."""

    active: ClassVar[bool] = False
    stale: ClassVar[list[str]] = []


def redo(step: str) -> bool:
    """Return True when the stale `step` is to be redone now; under --check, note it."""
    if DryRun.active:
        DryRun.stale.append(step)
        return False
    return True


class SetupError(RuntimeError):
    """A setup step failed; the message is the one line shown to the user."""


def log(msg: str) -> None:
    print(f'setup: {msg}', flush=True)


def digest(paths: list[Path], extra: str = '') -> str:
    """Return a sha256 over the names and contents of `paths` (files, recursively)."""
    h = hashlib.sha256(extra.encode())
    for p in paths:
        files = sorted(f for f in p.rglob('*') if f.is_file()) if p.is_dir() else [p]
        for f in files:
            h.update(str(f.relative_to(ROOT)).encode())
            h.update(f.read_bytes() if f.exists() else b'<missing>')
    return h.hexdigest()


class Stamp:
    """A file under the venv holding the input hash of a finished step."""

    def __init__(self, venv: Path, name: str, value: str) -> None:
        self.path = venv / '.glider_stamps' / name
        self.value = value

    def fresh(self) -> bool:
        return self.path.is_file() and self.path.read_text() == self.value

    def write(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.path.write_text(self.value)


def run(cmd: list[str], what: str, env: dict[str, str] | None = None, quiet: bool = False,
        cwd: Path | None = None) -> None:
    """Run `cmd`; on failure show its output (when captured) and raise SetupError."""
    out = subprocess.run(cmd, env=env, cwd=cwd, text=True,
                         stdout=subprocess.PIPE if quiet else None,
                         stderr=subprocess.STDOUT if quiet else None)
    if out.returncode != 0:
        if quiet:
            sys.stdout.write(out.stdout)
        raise SetupError(f'{what} failed (exit {out.returncode}): {" ".join(cmd)}')


def pip(venv: Path, args: list[str], what: str) -> None:
    """Run ``pip install -q ARGS`` in the venv, without the noise of absent local indexes."""
    cmd = [str(venv_python(venv)), '-m', 'pip', 'install', '--disable-pip-version-check', '-q',
           *args]
    # setuptools' banner about editable installs is not news to this setup
    env = dict(venv_env(venv), PYTHONWARNINGS='ignore:Editable installation')
    out = subprocess.run(cmd, env=env, text=True, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT)
    lines = [line for line in out.stdout.splitlines() if not PIP_NOISE.search(line)]
    if lines:
        print('\n'.join(lines), flush=True)
    if out.returncode != 0:
        raise SetupError(f'{what} failed (exit {out.returncode}): {" ".join(cmd)}')


def ensure_tools() -> None:
    """Install missing cmake/ninja/compilers with apt-get as root on Debian, else stop."""
    missing = [tool for tool in TOOLS if shutil.which(tool) is None]
    if not missing or not redo(f'tools ({", ".join(missing)})'):
        return
    pkgs = sorted({TOOLS[t] for t in missing})
    if os.geteuid() == 0 and shutil.which('apt-get'):
        log(f'installing {" ".join(pkgs)} with apt-get')
        env = dict(os.environ, DEBIAN_FRONTEND='noninteractive')
        run(['apt-get', 'update', '-qq'], 'apt-get update', env=env, quiet=True)
        run(['apt-get', 'install', '-y', '-qq', *pkgs], 'apt-get install', env=env, quiet=True)
        missing = [tool for tool in TOOLS if shutil.which(tool) is None]
        if not missing:
            return
    raise SetupError(f'missing system tools: {", ".join(missing)} '
                     f'(Debian/Ubuntu: sudo apt-get install {" ".join(pkgs)})')


def venv_python(venv: Path) -> Path:
    return venv / 'bin' / 'python'


def ensure_venv(venv: Path) -> None:
    """Create the venv with this interpreter if it does not exist."""
    if venv_python(venv).exists():
        return
    if not SUPPORTED_PYTHON[0] <= sys.version_info[:2] <= SUPPORTED_PYTHON[1]:
        raise SetupError(f'Python {sys.version_info[0]}.{sys.version_info[1]} has no ROS 2 '
                         'Jazzy wheels; run make setup with Python 3.10-3.13 (PYTHON=...)')
    log(f'creating {venv}')
    run([sys.executable, '-m', 'venv', str(venv)], 'python -m venv '
        '(Debian: apt-get install python3-venv)')


def venv_env(venv: Path) -> dict[str, str]:
    """Environment of a process run inside the venv (as after `activate`)."""
    env = dict(os.environ)
    env.pop('PYTHONHOME', None)
    env['VIRTUAL_ENV'] = str(venv)
    env['PATH'] = f'{venv / "bin"}{os.pathsep}{env.get("PATH", "")}'
    env['AMENT_PREFIX_PATH'] = str(venv)
    env['CMAKE_PREFIX_PATH'] = str(venv)
    return env


def ensure_requirements(venv: Path) -> None:
    """pip install the pinned requirements when they changed since the last run."""
    files = [ROOT / f for f in (*REQUIREMENTS, CONSTRAINTS)]
    version = subprocess.run([str(venv_python(venv)), '-c', 'import sys; print(sys.version)'],
                             text=True, capture_output=True, check=True).stdout
    stamp = Stamp(venv, 'requirements', digest(files, version))
    if stamp.fresh() or not redo('requirements'):
        return
    log('installing the pinned requirements')
    args = ['-c', str(ROOT / CONSTRAINTS)]
    for f in REQUIREMENTS:
        args += ['-r', str(ROOT / f)]
    pip(venv, args, 'pip install of the requirements')
    stamp.write()


def ensure_colcon(venv: Path) -> None:
    """Install colcon into its own target dir (see requirements-colcon.txt)."""
    stamp = Stamp(venv, 'colcon', digest([ROOT / COLCON_REQUIREMENTS]))
    target = venv / COLCON_DIR
    if (stamp.fresh() and target.is_dir()) or not redo('colcon'):
        return
    log(f'installing colcon into {target}')
    if target.exists():
        shutil.rmtree(target)
    pip(venv, ['--no-deps', '--target', str(target), '-r', str(ROOT / COLCON_REQUIREMENTS)],
        'pip install of colcon')
    stamp.write()


def fix_cmake_exports(venv: Path) -> None:
    """Point the wheels' exported include paths at this interpreter (docs/PYPI_ROS.md).

    The ros-jazzy-* wheels were built on a manylinux machine; their ``*Export.cmake`` files
    name ``/opt/python/...`` include dirs that do not exist here, and CMake refuses them.
    """
    out = subprocess.run(
        [str(venv_python(venv)), '-c',
         'import sysconfig, numpy; print(sysconfig.get_paths()["include"]); '
         'print(numpy.get_include())'],
        text=True, capture_output=True, env=venv_env(venv))
    if out.returncode != 0:
        raise SetupError(f'cannot read the include paths of the venv: {out.stderr.strip()}')
    py_inc, np_inc = out.stdout.split()
    fixed = 0
    for f in (venv / 'share').glob('*/cmake/*.cmake'):
        text = f.read_text()
        if '/opt/python/' not in text:
            continue
        if not redo('cmake-exports'):
            return
        new = OPT_PYTHON.sub(lambda m: np_inc if 'numpy' in m.group(1) else py_inc, text)
        if new != text:
            f.write_text(new)
            fixed += 1
    if fixed:
        log(f'rewrote /opt/python include paths in {fixed} CMake export files')


def imports(venv: Path, module: str) -> bool:
    code = f'import {module}'
    return subprocess.run([str(venv_python(venv)), '-c', code], env=venv_env(venv),
                          capture_output=True).returncode == 0


def ensure_interfaces(venv: Path) -> None:
    """Build and install each INTERFACES package when its definitions or the wheels changed."""
    req = Stamp(venv, 'requirements', '').path  # new wheels: rebuild
    wheels = req.read_text() if req.is_file() else ''
    for name, src in INTERFACES.items():
        stamp = Stamp(venv, name, digest([ROOT / src], wheels))
        if (stamp.fresh() and imports(venv, f'{name}.msg')) or not redo(name):
            continue
        log(f'building {name} from {src}/')
        build = venv / '.glider_build' / name
        if build.exists():
            shutil.rmtree(build)
        env = venv_env(venv)
        run(['cmake', '-S', str(ROOT / src), '-B', str(build), '-G', 'Ninja',
             f'-DCMAKE_INSTALL_PREFIX={venv}', f'-DPython3_EXECUTABLE={venv_python(venv)}',
             '-DBUILD_TESTING=OFF', '-DCMAKE_BUILD_TYPE=Release'],
            f'cmake configure of {name}', env=env, quiet=True)
        run(['cmake', '--build', str(build)], f'build of {name}', env=env, quiet=True)
        run(['cmake', '--install', str(build)], f'install of {name}', env=env, quiet=True)
        if not imports(venv, f'{name}.msg'):
            raise SetupError(f'{name} was built but does not import in the venv')
        stamp.write()


def ensure_package(venv: Path) -> None:
    """Install glider_ros editable (code live from the tree) when its metadata changed."""
    files = [ROOT / f for f in ('setup.py', 'setup.cfg', 'package.xml')]
    stamp = Stamp(venv, PACKAGE, digest(files))
    if (stamp.fresh() and imports(venv, PACKAGE)) or not redo(PACKAGE):
        return
    log(f'installing {PACKAGE} editable from {ROOT}')
    pip(venv, ['--no-deps', '--no-build-isolation', '-e', str(ROOT)],
        f'editable install of {PACKAGE}')
    stamp.write()


def ensure_current_file(venv: Path) -> None:
    """Write the synthetic ocean-current file of the gridded_3d scenario once (no download),
    before the config/ links are made, so that the links include it."""
    out = ROOT / CURRENT_FILE
    if out.is_file() or not redo('current file'):
        return
    log(f'writing {CURRENT_FILE}')
    out.parent.mkdir(parents=True, exist_ok=True)  # git keeps no empty directory
    run([str(venv / 'bin' / 'glider-current-file'), str(out), '--if-missing'],
        f'writing {CURRENT_FILE}', env=venv_env(venv), quiet=True)


def executables(venv: Path) -> list[str]:
    """ROS executable names: the console scripts ``glider-<name>`` of glider_ros, unprefixed."""
    code = ('import importlib.metadata as md; '
            f'print("\\n".join(e.name for e in md.distribution("{PACKAGE}").entry_points '
            'if e.group == "console_scripts"))')
    out = subprocess.run([str(venv_python(venv)), '-c', code], text=True, capture_output=True,
                         env=venv_env(venv))
    if out.returncode != 0:
        raise SetupError(f'cannot list the entry points of {PACKAGE}: {out.stderr.strip()}')
    return sorted(n.removeprefix('glider-') for n in out.stdout.split()
                  if n.startswith('glider-'))


def link(path: Path, target: Path) -> None:
    """Make `path` a symlink to `target` (relative), replacing what is there."""
    rel = os.path.relpath(target, path.parent)
    if (path.is_symlink() and os.readlink(path) == rel) or not redo(f'link {path.name}'):
        return
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.symlink_to(rel)


def mirror(dst: Path, src: Path) -> None:
    """Make `dst` a real directory tree of per-file symlinks into `src`.

    ros2launch finds launch files with ``os.walk`` (no ``followlinks``), so a symlinked
    directory would hide them; per-file links keep the files live from the tree.
    """
    wanted = {f.relative_to(src): os.path.relpath(f, (dst / f.relative_to(src)).parent)
              for f in src.rglob('*') if f.is_file() and '__pycache__' not in f.parts}
    have = {} if dst.is_symlink() or not dst.is_dir() else {
        p.relative_to(dst): os.readlink(p) if p.is_symlink() else None
        for p in dst.rglob('*') if not p.is_dir() or p.is_symlink()}
    if (have == wanted and not dst.is_symlink()) or not redo(f'link {dst.name}'):
        return
    if dst.is_symlink() or dst.is_file():
        dst.unlink()
    elif dst.is_dir():
        shutil.rmtree(dst)
    for rel, target in sorted(wanted.items()):
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        (dst / rel).symlink_to(target)
    dst.mkdir(parents=True, exist_ok=True)


WRAPPER = """#!/bin/sh
# ROS executable of glider_ros (made by scripts/bootstrap.py). ros_wheels_bootstrapper adds
# this venv's lib/ to LD_LIBRARY_PATH only when _ROS_WHEELS_BOOTSTRAP_COMPLETE is unset; a
# parent from another ROS-wheels venv (ros2 run, ros2 launch) has set it for its own venv.
case ":$LD_LIBRARY_PATH:" in *":{lib}:"*) ;; *) unset _ROS_WHEELS_BOOTSTRAP_COMPLETE ;; esac
exec "{exe}" "$@"
"""


def write_wrapper(path: Path, exe: Path, lib: Path) -> None:
    """Write the `ros2 run` wrapper `path` that execs the console script `exe`."""
    text = WRAPPER.format(lib=lib, exe=exe)
    if (path.is_file() and not path.is_symlink() and path.read_text() == text
            and os.access(path, os.X_OK)) or not redo(f'wrapper {path.name}'):
        return
    if path.is_symlink() or path.exists():
        path.unlink()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    path.chmod(0o755)


def ensure_ament_layout(venv: Path) -> None:
    """Marker, share/glider_ros and lib/glider_ros as `ros2 run/launch` expect them."""
    marker = venv / 'share' / 'ament_index' / 'resource_index' / 'packages' / PACKAGE
    if not marker.is_file() and redo('ament marker'):
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
    share = venv / 'share' / PACKAGE
    link(share / 'package.xml', ROOT / 'package.xml')
    for name in ('config', 'launch'):
        mirror(share / name, ROOT / name)
    lib = venv / 'lib' / PACKAGE
    names = executables(venv)
    for stale in lib.iterdir() if lib.is_dir() else ():
        if stale.name not in names and redo(f'remove {stale.name}'):
            stale.unlink()
    for name in names:
        write_wrapper(lib / name, venv / 'bin' / f'glider-{name}', venv / 'lib')


def write_lock(venv: Path) -> None:
    """Regenerate constraints.txt from the packages pip installed in the venv."""
    code = '''
import importlib.metadata as md
rows = set()
for d in md.distributions():
    if (d.read_text("INSTALLER") or "").strip() != "pip":
        continue  # metadata shipped inside a ROS wheel, not a package of the index
    if d.metadata["Name"].lower().replace("_", "-") in {"glider-ros", "glider-msgs", "tf2-msgs",
                                                        "pip"}:
        continue
    rows.add(f'{d.metadata["Name"]}=={d.version}')
print("\\n".join(sorted(rows, key=str.lower)))
'''
    out = subprocess.run([str(venv_python(venv)), '-c', code], text=True, capture_output=True,
                         check=True, env=venv_env(venv))
    head = ('# Lock of every package `make setup` installs (transitive), from the checked venv.\n'
            '# Regenerate: scripts/bootstrap.py --lock\n')
    (ROOT / CONSTRAINTS).write_text(head + out.stdout)
    log(f'wrote {CONSTRAINTS}')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--venv', type=Path, default=ROOT / '.venv', help='venv directory')
    parser.add_argument('--lock', action='store_true',
                        help=f'rewrite {CONSTRAINTS} from the venv and exit')
    parser.add_argument('--check', action='store_true',
                        help='change nothing; name the stale steps and exit 1 if there are any')
    args = parser.parse_args(argv)
    venv = args.venv.resolve()
    DryRun.active = args.check
    try:
        if args.lock:
            write_lock(venv)
            return 0
        ensure_tools()
        if args.check and not venv_python(venv).exists():
            redo('venv')
            print(f'setup: stale: {", ".join(DryRun.stale)}')
            return 1
        ensure_venv(venv)
        ensure_requirements(venv)
        ensure_colcon(venv)
        fix_cmake_exports(venv)
        ensure_interfaces(venv)
        ensure_package(venv)
        ensure_current_file(venv)
        ensure_ament_layout(venv)
    except SetupError as exc:
        print(f'make setup: {exc}', file=sys.stderr)
        return 1
    if args.check:
        log(f'stale: {", ".join(DryRun.stale)}' if DryRun.stale else 'up to date')
        return 1 if DryRun.stale else 0
    log(f'ready: {venv}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
