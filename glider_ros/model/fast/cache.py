"""Where numba keeps the compiled closed loop on disk, and whether it is there already: a
process that finds it loads it in about 2 s, one that does not compiles it (about a minute
of CPU; minutes on a loaded machine), so that a tool can say so before it starts."""

from __future__ import annotations

from glider_ros.model.fast import kernels as kn

__all__ = ["cache_directory", "is_compiled"]


def cache_directory() -> str | None:
    """The directory numba caches the compiled loop in (``NUMBA_CACHE_DIR``, else
    ``__pycache__`` beside the kernels, else the user's cache directory); None when it
    finds none it can write: every process compiles the loop again."""
    return kn.run_loop._cache.cache_path if kn.CACHED else None


def is_compiled() -> bool:
    """Whether the cache holds a compiled ``run_loop`` of these very kernels (numba drops
    the entries of another source: its index is stamped with the file's hash)."""
    if not kn.CACHED:
        return False
    return bool(kn.run_loop._cache._cache_file._load_index())
