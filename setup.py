"""ament_python package `glider_ros` (see docs/CONTRACT.md for the executables)."""

from glob import glob
from pathlib import Path

from setuptools import find_packages, setup
from setuptools.command.develop import develop
from setuptools.command.install_scripts import install_scripts

PACKAGE = 'glider_ros'

# name -> entry point (glider_ros/entry.py: imports the command's module, then runs its
# main()); docs/CONTRACT.md "Executables"
EXECUTABLES = {
    'simulator': 'glider_ros.entry:simulator',
    'controller': 'glider_ros.entry:controller',
    'guidance': 'glider_ros.entry:guidance',
    'navigator': 'glider_ros.entry:navigator',
    'recorder': 'glider_ros.entry:recorder',
    'composed': 'glider_ros.entry:composed',
    'doctor': 'glider_ros.entry:doctor',
    'trim': 'glider_ros.entry:trim',
    'headless': 'glider_ros.entry:headless',
    'mission': 'glider_ros.entry:mission',
    'replay': 'glider_ros.entry:replay',
    'analyze': 'glider_ros.entry:analyze',
    'recover': 'glider_ros.entry:recover',
    'target': 'glider_ros.entry:target',
    'current-file': 'glider_ros.entry:current_file',
    'sweep': 'glider_ros.entry:sweep',
    'export': 'glider_ros.entry:export',
}

# `glider-<name>` is the command on a venv's PATH (the only console scripts, so no bare
# `controller`, `target` ... shadows another tool); `<name>` is what `ros2 run glider_ros
# <name>` starts from lib/glider_ros: scripts/bootstrap.py writes those for the venv, and
# under colcon (setup.cfg sends scripts to lib/glider_ros) RosExecutables renames them.
CONSOLE_SCRIPTS = [f'glider-{name} = {target}' for name, target in EXECUTABLES.items()]


def _ros_name(path: Path) -> Path:
    """``lib/glider_ros/glider-<name>`` -> ``lib/glider_ros/<name>`` (moved); others as
    they are."""
    if path.name.startswith('glider-') and path.parent.name == PACKAGE:
        target = path.with_name(path.name.removeprefix('glider-'))
        path.replace(target)
        return target
    return path


class RosExecutables(install_scripts):
    """``setup.py install`` (colcon): ``lib/glider_ros/<name>``, not ``glider-<name>``."""

    def run(self) -> None:
        super().run()
        self.outfiles = [str(_ros_name(Path(out))) for out in self.outfiles]


class RosDevelop(develop):
    """``setup.py develop`` (``colcon build --symlink-install``): the same names."""

    def run(self) -> None:
        super().run()
        if not self.uninstall:
            for script in sorted(Path(self.script_dir).glob('glider-*')):
                _ros_name(script)


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=[PACKAGE, f'{PACKAGE}.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', sorted(glob('config/*.yaml') + glob('config/*.xml'))),
        (f'share/{PACKAGE}/config/scenarios', sorted(glob('config/scenarios/*.yaml'))),
        (f'share/{PACKAGE}/config/sweeps', sorted(glob('config/sweeps/*.yaml'))),
        (f'share/{PACKAGE}/config/missions', sorted(glob('config/missions/*.yaml'))),
        # generated data (make setup writes them; none in a bare checkout)
        (f'share/{PACKAGE}/config/currents', sorted(glob('config/currents/*.nc'))),
        (f'share/{PACKAGE}/launch', sorted(glob('launch/*.py'))),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='glider_ros maintainers',
    maintainer_email='maintainer@glider-ros.dev',
    description='ROS 2 Jazzy node graph for a simulated buoyancy-driven underwater glider.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={'console_scripts': CONSOLE_SCRIPTS},
    cmdclass={'install_scripts': RosExecutables, 'develop': RosDevelop},
)
