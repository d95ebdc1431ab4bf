"""An output folder that holds one run: staged, checked before the work, replaced whole.

The outputs are written into a hidden staging folder (``.pathfollow-drake-staging-*``)
made before the run, in the output folder if it exists or else in its nearest existing
parent: making it is the real test that the folder can be written.  ``commit`` then moves
them in; a hidden manifest (``.pathfollow-drake.json``) lists what the package wrote, so
the next run into the folder removes the files of this one that it does not write itself,
and leaves every other file alone.  ``discard`` removes the staging folder: a failed or
interrupted run leaves nothing behind, not even the parent folders it would have made.
"""

import json
import os
import shutil
import tempfile
from pathlib import Path

from ..common.errors import one_line

__all__ = ["MANIFEST", "OutputFolder", "PACKAGE_OUTPUTS"]

MANIFEST = ".pathfollow-drake.json"
STAGING_PREFIX = ".pathfollow-drake-staging-"
# what a run can write; counted as the package's in a folder that has no manifest
PACKAGE_OUTPUTS = ("summary.json", "log.npz", "replay.html", "path.png", "path_errors.png",
                   "velocity_errors.png", "controls.png", "limits.png", "slip.png")


class OutputFolder:
    """The folder ``out`` for one run's files.

    Raises ``ValueError`` with one line if ``out`` is a file, a component of it is a
    file, or it (or its nearest existing parent) cannot be written.  ``staging`` is the
    folder to write into; ``commit(names)`` makes those files the folder's content (of
    the package's files); ``discard()`` removes what is left of the staging folder.
    """

    def __init__(self, out):
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise ValueError(f"--out {self.out} exists and is not a folder")
        anchor = self.out
        while not anchor.exists() and anchor != anchor.parent:
            anchor = anchor.parent
        if not anchor.is_dir():
            raise ValueError(f"cannot write to {self.out}: {anchor} is not a folder")
        try:
            self.staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=anchor))
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.staging, 0o777 & ~umask)  # it may become the folder itself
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

    def commit(self, names) -> None:
        """Move the staged files ``names`` into ``out`` (made with its parents if needed)
        and remove the package's files of an earlier run that are not among them."""
        names = list(names)
        (self.staging / MANIFEST).write_text(json.dumps({"files": names}, indent=2) + "\n")
        if not self.out.exists():
            self.out.parent.mkdir(parents=True, exist_ok=True)
            try:
                os.rename(self.staging, self.out)  # all at once
                return
            except OSError:
                self.out.mkdir()
        for stale in sorted(self._previous() - set(names)):
            path = self.out / stale
            if path.is_file() or path.is_symlink():
                path.unlink()
        for name in [*names, MANIFEST]:
            os.replace(self.staging / name, self.out / name)
        self.discard()

    def discard(self) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)


def _plain(name: str) -> bool:
    return bool(name) and name not in (".", "..") and "/" not in name and "\\" not in name
