"""Files replaced only once their new content is complete: temp file, fsync, rename.

The temporary file is created next to the target (``O_EXCL``: never an existing file or a
planted link) and renamed over it, so a symbolic link at the target's name is replaced, never
written through, and a crash leaves the old file or the new one, never half of either.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


def fsync_dir(directory: str | os.PathLike[str]) -> None:
    """fsync a directory, so that a rename in it is on disk."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: mode of a finished file: what open() would have given it (mkstemp's is 0600)
FILE_MODE = 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path beside ``path`` for a writer that opens files by name (NetCDF); on
    a clean exit fsync it and rename it to ``path``; on an exception remove it."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f'.{path.name}.', suffix='.tmp')
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, 'rb') as stream:
            os.fsync(stream.fileno())
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    fsync_dir(path.parent)


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = 'wb', **kwargs: Any
                ) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing (``'wb'`` or ``'w'``); on a clean
    exit fsync it and rename it to ``path``; on an exception remove it."""
    with atomic_path(path) as tmp, open(tmp, mode, **kwargs) as stream:
        yield stream
