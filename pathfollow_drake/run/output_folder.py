"""An output folder that holds one run: staged beside it, checked before the work, and
replaced whole by renames or left untouched.

The outputs are written into a hidden staging folder (``.pathfollow-drake-staging-*``)
made before the run beside the output folder (in its parent, or the nearest existing
ancestor): making it, and a probe file in the output folder when that exists, is the
real test that both can be written.  ``commit`` gives the staging folder the files of
the output folder that the package did not write (hard links: nothing is copied), then
swaps the two by renames with the interrupting signals held, so the folder is the old
one or the new one, never a mix; the old one is removed after the swap.  A hidden
manifest (``.pathfollow-drake.json``) lists what the package wrote; a folder that
exists, is not empty and has no manifest is not the package's and is refused unless the
caller says to overwrite it.  ``discard`` removes the staging folder: a failed or
interrupted run leaves nothing behind, not even the parent folders it would have made.
Staging folders that a killed process left behind (their process gone) are removed by
the next run beside them.
"""

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from ..common.errors import one_line
from ..common.signals import signals_held

__all__ = ["MANIFEST", "OutputFolder", "PACKAGE_OUTPUTS", "STAGING_PREFIX"]

MANIFEST = ".pathfollow-drake.json"
STAGING_PREFIX = ".pathfollow-drake-staging-"
#: A staging folder with no process id in its name is abandoned after this long, s.
_STALE_AGE = 24 * 3600.0
# what a run can write; counted as the package's in a folder that has no manifest
PACKAGE_OUTPUTS = ("summary.json", "log.npz", "replay.html", "path.png", "path_errors.png",
                   "velocity_errors.png", "controls.png", "limits.png", "slip.png")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _staging(folder: Path) -> Path:
    """A new staging folder in ``folder``, named with this process's id."""
    return Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", dir=folder))


def remove_abandoned_staging(folder: Path) -> list[Path]:
    """Remove the staging folders in ``folder`` whose process is gone (a SIGKILL leaves
    them; the process id is in the name), and those without one older than a day; the
    removed ones.  A folder being written by a live process is left alone."""
    import time

    removed = []
    with contextlib.suppress(OSError):
        for path in folder.glob(STAGING_PREFIX + "*"):
            head = path.name[len(STAGING_PREFIX):].split("-", 1)[0]
            try:
                abandoned = not _alive(int(head))
            except ValueError:
                abandoned = time.time() - path.stat().st_mtime > _STALE_AGE
            if abandoned and path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
                removed.append(path)
    return removed


class OutputFolder:
    """The folder ``out`` for one run's files.

    Raises ``ValueError`` with one line if ``out`` is a file, a component of it is a
    file, it (or its nearest existing parent) cannot be written, or it holds files and
    no manifest (not written by the package) while ``overwrite`` is false.  ``staging``
    is the folder to write into; ``commit(names)`` makes those files, with the files of
    ``out`` that are not the package's, the folder ``out``; ``committed`` says whether
    it did; ``discard()`` removes what is left of the staging folder.
    """

    def __init__(self, out, overwrite: bool = False):
        self.out = Path(out)
        self.committed = False
        if self.out.exists() and not self.out.is_dir():
            raise ValueError(f"--out {self.out} exists and is not a folder")
        here = Path.cwd().resolve()
        if self.out.resolve() in (here, *here.parents):
            raise ValueError(f"--out {self.out} is the current folder or one above it: "
                             "name a folder of its own")
        anchor = self.out.parent
        while not anchor.exists() and anchor != anchor.parent:
            anchor = anchor.parent
        if not anchor.is_dir():
            raise ValueError(f"cannot write to {self.out}: {anchor} is not a folder")
        if self.out.is_dir() and not overwrite and not (self.out / MANIFEST).is_file() \
                and any(self.out.iterdir()):
            raise ValueError(f"--out {self.out} holds files the package did not write (it "
                             f"has no {MANIFEST}): choose another folder or pass --overwrite")
        self._anchor = anchor
        remove_abandoned_staging(anchor)
        try:
            if self.out.is_dir():  # the real test that the folder itself can be written
                probe = tempfile.NamedTemporaryFile(prefix=STAGING_PREFIX, dir=self.out)
                probe.close()
            self.staging = _staging(anchor)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.staging, 0o777 & ~umask)  # it becomes the folder itself
        except OSError as err:
            raise ValueError(f"cannot write to {self.out}: {err.strerror or one_line(err)}"
                             ) from None

    def _previous(self) -> set:
        """The files of the package in ``out`` now: its manifest's, or the known names."""
        try:
            listed = json.loads((self.out / MANIFEST).read_text())["files"]
            return {name for name in listed if isinstance(name, str) and _plain(name)}
        except (OSError, ValueError, KeyError, TypeError):
            return {name for name in PACKAGE_OUTPUTS if (self.out / name).is_file()}

    def _keep_others(self, names) -> None:
        """Hard-link (copy where a link cannot be made) into the staging folder every
        entry of ``out`` that is neither the package's nor about to be written."""
        skip = self._previous() | set(names) | {MANIFEST}
        for entry in self.out.iterdir():
            if entry.name in skip or entry.name.startswith(STAGING_PREFIX):
                continue
            target = self.staging / entry.name
            if entry.is_dir() and not entry.is_symlink():
                shutil.copytree(entry, target, symlinks=True, copy_function=_link_or_copy)
            else:
                _link_or_copy(entry, target)

    def commit(self, names) -> None:
        """Make the staged files ``names`` (and the files of ``out`` that are not the
        package's) the folder ``out``, made with its parents if needed: one rename when
        ``out`` is new, two (``out`` aside, the staging folder in) when it exists, with
        the interrupting signals held between them.  Raises ``OSError`` with ``out``
        untouched when the swap cannot be made."""
        names = list(names)
        (self.staging / MANIFEST).write_text(json.dumps({"files": names}, indent=2) + "\n")
        if self.out.is_dir():
            self._keep_others(names)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        aside = None
        try:
            with signals_held():
                if self.out.is_dir():
                    aside = _staging(self.out.parent)
                    os.rename(self.out, aside / "previous")
                try:
                    os.rename(self.staging, self.out)
                except OSError:
                    if aside is not None:
                        os.rename(aside / "previous", self.out)
                    raise
                self.committed = True
        finally:  # the previous run's folder, set aside (also after a held signal)
            if aside is not None:
                shutil.rmtree(aside, ignore_errors=True)

    def discard(self) -> None:
        if not self.committed:
            shutil.rmtree(self.staging, ignore_errors=True)


def _link_or_copy(source, target) -> None:
    try:
        os.link(source, target, follow_symlinks=False)
    except OSError:
        shutil.copy2(source, target, follow_symlinks=False)


def _plain(name: str) -> bool:
    return bool(name) and name not in (".", "..") and "/" not in name and "\\" not in name
