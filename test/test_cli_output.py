"""Command-line output: a reader that goes away early (``| head``) ends a tool quietly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize('argv', [
    ['glider_ros.cli.headless', '--list'],
    ['glider_ros.cli.trim', str(REPO / 'config' / 'rogue_2d.yaml'), '--xi', '-30',
     '--speed', '0.3'],
])
def test_closed_pipe_is_quiet(argv: list[str]) -> None:
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before the tool writes a line
    code = f'import sys; from {argv[0]} import main; sys.exit(main(sys.argv[1:]))'
    try:
        done = subprocess.run([sys.executable, '-c', code, *argv[1:]], stdout=write_end,
                              stderr=subprocess.PIPE, text=True, timeout=60, check=False)
    finally:
        os.close(write_end)
    assert done.stderr == ''
    assert done.returncode == 128 + signal.SIGPIPE
