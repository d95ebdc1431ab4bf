"""numba's on-disk cache of the package's compiled kernels.

Every kernel is an ``@njit(cache=True)`` function at module level in a file named
``*kernels.py`` (or :mod:`.numerics`, the shared dense numerics). numba keys a cache
entry by its own file's time stamp only, yet a kernel keeps the compiled code of the
kernels of other files it calls: after an edit of :mod:`.numerics`, say, the cached
planner would still run the old code. :func:`drop_stale_entries`, run once when
:mod:`.numerics` is first imported (every kernel file imports it first), keeps a stamp
of all kernel files beside the cache and drops the package's entries when it changes.
:func:`kernel_cache_is_cold` says whether the next run compiles.
"""

import hashlib
import importlib
import os
from pathlib import Path

__all__ = ["KERNEL_FILES", "drop_stale_entries", "kernel_cache_is_cold", "kernel_dispatchers",
           "kernel_files"]

_PACKAGE = Path(__file__).resolve().parent.parent
#: The patterns of the kernel files, relative to the package (a test checks that every
#: file with an ``@njit`` kernel matches one).
KERNEL_FILES = ("**/*kernels.py", "common/numerics.py")
_STAMP = "pathfollow_drake-kernels.stamp"


def kernel_files() -> list[Path]:
    """The package's kernel files, sorted."""
    return sorted({p for pattern in KERNEL_FILES for p in _PACKAGE.glob(pattern)})


def _index_files(files, root: str | None) -> list[Path]:
    """numba's index files of ``files``' kernels: in ``__pycache__`` beside each file, or
    below ``root`` (``NUMBA_CACHE_DIR``, the package's part of it) when set."""
    stems = {f.stem for f in files}
    if root:
        indexes = (i for i in Path(root).glob("**/*.nbi") if "pathfollow_drake" in i.as_posix())
    else:
        folders = sorted({f.parent / "__pycache__" for f in files})
        indexes = (i for folder in folders for i in folder.glob("*.nbi"))
    return [i for i in indexes if i.name.split(".", 1)[0] in stems]


def _stamp(files) -> str:
    digest = hashlib.sha256()
    for f in files:
        st = f.stat()
        digest.update(f"{f.relative_to(_PACKAGE)}:{st.st_mtime_ns}:{st.st_size};".encode())
    return digest.hexdigest()


def drop_stale_entries() -> bool:
    """Remove the cached entries of every kernel file when any kernel file changed since
    the stamp was written (then write it); True when entries were dropped.  A read-only
    cache is left as it is."""
    files = kernel_files()
    stamp = _stamp(files)
    root = os.environ.get("NUMBA_CACHE_DIR")
    stamp_file = Path(root) / _STAMP if root else _PACKAGE / "common" / "__pycache__" / _STAMP
    try:
        if stamp_file.read_text() == stamp:
            return False
    except OSError:
        pass
    try:
        for index in _index_files(files, root):
            index.unlink(missing_ok=True)
        stamp_file.parent.mkdir(parents=True, exist_ok=True)
        stamp_file.write_text(stamp)
    except OSError:
        return False
    return True


def kernel_dispatchers() -> dict[str, dict]:
    """Kernel module -> {name: numba dispatcher} of the kernels it defines (the modules
    imported, nothing compiled)."""
    from numba.core.registry import CPUDispatcher

    out = {}
    for f in kernel_files():
        parts = f.relative_to(_PACKAGE).with_suffix("").parts
        module = importlib.import_module(".".join((_PACKAGE.name, *parts)))
        out[module.__name__] = {name: v for name, v in vars(module).items()
                                if isinstance(v, CPUDispatcher)
                                and v.py_func.__module__ == module.__name__}
    return out


def kernel_cache_is_cold() -> bool:
    """True when no kernel of the package has a valid entry in numba's on-disk cache (its
    index missing, stale or written by another numba), so the first run compiles them
    (about 20 s).  Read from numba's own cache index, the one its dispatchers load:
    nothing is compiled here."""
    drop_stale_entries()
    for dispatchers in kernel_dispatchers().values():
        for dispatcher in dispatchers.values():
            cache = getattr(dispatcher, "_cache", None)
            try:
                if cache is not None and cache._cache_file._load_index():
                    return False
            except Exception:  # noqa: BLE001 - an unreadable index is a cold one
                continue
    return True
