"""Command-line output: a reader that goes away early (``| head``) ends a tool quietly; the
live lines of the tools."""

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


def _feedback(t: int, leg: int) -> object:
    from glider_msgs.action import FollowWaypoints

    fb = FollowWaypoints.Feedback(leg=leg, waypoint_name='A', distance=100.0, eta=50.0)
    fb.header.stamp.sec = t
    return fb


def test_waypoint_feedback_is_a_line_every_n_seconds_or_a_live_line(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """glider-target --wait: not on a terminal, a line every --every s of mission time and at
    each new leg (it printed one per guidance period: 600 here); on one, a live line."""
    from glider_ros.cli.target import FeedbackLines

    lines = FeedbackLines(60.0)
    for t in range(600):
        lines.show(_feedback(t, 0 if t < 250 else 1))
    lines.done()
    out = capsys.readouterr()
    starts = [int(line.split()[1]) for line in out.out.splitlines()]
    assert starts == [0, 60, 120, 180, 240, 250, 310, 370, 430, 490, 550] and not out.err
    monkeypatch.setattr(sys.stderr, 'isatty', lambda: True)
    live = FeedbackLines(60.0)
    for t in range(3):
        live.show(_feedback(t, 0))
    live.done()
    out = capsys.readouterr()
    assert not out.out and out.err.startswith('\rt       0 s  leg 0') and out.err.count('\n') == 1


def test_stdout_to_stderr_keeps_stdout_for_the_tool(tmp_path: Path) -> None:
    """What a library writes on file descriptor 1 inside the block (Fast DDS prints its
    transport errors there: it broke glider-mission --json) goes to stderr; stdout keeps
    only what the tool prints after it."""
    script = ('import os\n'
              'from glider_ros.cli.output import stdout_to_stderr\n'
              'with stdout_to_stderr():\n'
              '    os.write(1, b"RTPS_TRANSPORT_SHM Error\\n")\n'
              '    print("inside", flush=True)\n'
              'print("{}")\n')
    out = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout == '{}\n'
    assert 'RTPS_TRANSPORT_SHM Error' in out.stderr and 'inside' in out.stderr


def test_live_line_not_on_a_terminal_is_a_line_every_s(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """glider-mission's progress with stderr not a terminal: a line of its own every
    ``every`` s of wall time and the forced last one, no carriage return (it was silent);
    0: nothing."""
    from glider_ros.cli import output

    clock = iter(float(t) for t in range(1000))
    monkeypatch.setattr(output.time, 'monotonic', lambda: next(clock))
    line = output.LiveLine(True, every=30.0)
    for k in range(100):  # one call a wall second
        line.show(f'step {k}')
    line.show('last', force=True)
    line.done()
    err = capsys.readouterr().err
    assert err.splitlines() == ['step 0', 'step 30', 'step 60', 'step 90', 'last']
    assert '\r' not in err
    off = output.LiveLine(True, every=0.0)
    off.show('x', force=True)
    off.done()
    assert not off.enabled and capsys.readouterr().err == ''


def test_mission_progress_lines_in_a_log(ros_env: dict[str, str], tmp_path: Path) -> None:
    """glider-mission with stderr to a file (CI, | tee): a progress line every --every s."""
    with open(tmp_path / 'err.txt', 'w') as err:
        done = subprocess.run([sys.executable, '-m', 'glider_ros.cli.mission', 'switch_2d',
                               '--no-record', '--every', '0.5', '--logs', str(tmp_path)],
                              env=ros_env, stdout=subprocess.PIPE, stderr=err, text=True,
                              timeout=300)
    text = (tmp_path / 'err.txt').read_text()
    assert done.returncode == 0, text
    progress = [line for line in text.splitlines() if line.startswith('t ')]
    assert len(progress) >= 2 and '\r' not in text, text
    assert all(' s  depth ' in line and line.endswith('x') for line in progress), progress
