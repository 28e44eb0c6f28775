"""Writing an export: NetCDF files complete before they appear, and an output directory that
is never overwritten by surprise (docs/EXPORT.md).

The files of one export are written into a staging directory inside the output directory
(each fsynced), then renamed into place one by one once all are complete; an output
directory that already holds files is refused unless ``force``, and then the NetCDF files
of the previous export that the new one did not replace are removed last.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import netCDF4

from glider_ros.atomic import atomic_path, fsync_dir

__all__ = ["OutputDirError", "atomic_netcdf", "export_into"]

STAGING_PREFIX = ".glider-export-"


class OutputDirError(ValueError):
    """An output directory the export will not write into; the message says why."""


@contextlib.contextmanager
def atomic_netcdf(path: Path, fmt: str = "NETCDF4_CLASSIC") -> Iterator[netCDF4.Dataset]:
    """A NetCDF dataset (``fmt``, default NetCDF-4 classic) written beside ``path`` and
    renamed to it when closed cleanly (removed on an exception)."""
    with atomic_path(path) as tmp:
        nc = netCDF4.Dataset(tmp, "w", format=fmt, clobber=True)
        try:
            yield nc
        finally:
            nc.close()


def _existing(out: Path) -> list[Path]:
    return [p for p in out.iterdir() if not p.name.startswith(STAGING_PREFIX)]


def export_into(out: Path, force: bool, write: Callable[[Path], list[Path]]
                ) -> tuple[list[Path], list[Path]]:
    """Run ``write(staging_dir)`` and move its files into ``out``; returns (files written,
    files of a previous export removed). Refuses (:class:`OutputDirError`) an ``out`` that
    is a file or a link, or that holds files, unless ``force``."""
    if out.is_symlink():
        raise OutputDirError(f"{out} is a symbolic link: refusing to write through it")
    if out.exists() and not out.is_dir():
        raise OutputDirError(f"{out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    old = _existing(out)
    if old and not force:
        raise OutputDirError(f"{out} already holds {len(old)} file(s) (e.g. {old[0].name}): "
                             "give an empty or new directory, or --force to replace them")
    staging = Path(tempfile.mkdtemp(dir=out, prefix=STAGING_PREFIX))
    try:
        staged = write(staging)
        placed = []
        for path in staged:  # all complete: now into place, each by one rename
            target = out / path.name
            if target.is_dir() and not target.is_symlink():
                raise OutputDirError(f"{target} is a directory: cannot replace it with a file")
            os.replace(path, target)
            placed.append(target)
        fsync_dir(out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    new = {p.name for p in placed}
    removed = [p for p in old if p.suffix == ".nc" and p.name not in new and p.is_file()]
    for p in removed:
        p.unlink()
    return placed, removed
