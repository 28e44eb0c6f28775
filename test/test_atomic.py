"""glider_ros.atomic: a file replaced only once complete, with the mode open() gives."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from glider_ros.atomic import FILE_MODE, atomic_open, atomic_path


def test_replaced_when_complete_with_the_usual_mode(tmp_path: Path) -> None:
    target = tmp_path / 'metadata.yaml'
    target.write_text('old')
    with atomic_open(target, 'w') as stream:
        stream.write('new')
        assert target.read_text() == 'old'  # not yet
    assert target.read_text() == 'new'
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == FILE_MODE == 0o666 & ~mask  # not 0600
    assert sorted(p.name for p in tmp_path.iterdir()) == ['metadata.yaml']


def test_a_failed_write_leaves_the_old_file_and_no_temp(tmp_path: Path) -> None:
    target = tmp_path / 'p0001.nc'
    target.write_bytes(b'old')
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_bytes(b'half')
        raise RuntimeError('the writer failed')
    assert target.read_bytes() == b'old'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['p0001.nc']
