"""One writer per model folder: an advisory lock beside it (``.<name>.lock``), held while the folder
is trained and released by the kernel when its holder ends, however it ends (``flock``). A holder
that ends normally removes the file; one that was killed leaves it, and the next run takes it over."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


class FolderBusy(FileExistsError):
    """Another live process holds the folder's lock.

    :param folder: the model folder.
    :param holder: the holder's process id, as it wrote it in the lock file.
    """

    def __init__(self, folder: Path, holder: str) -> None:
        super().__init__(f"{folder} is being written by another process (pid {holder or 'unknown'}); wait for it or choose another --out")
        self.folder = folder


@contextmanager
def folder_lock(folder: str | Path, wait: bool = False) -> Iterator[None]:
    """Hold ``folder``'s lock for the block; the lock file is removed when the block ends.

    :param folder: the model folder (its parent is created).
    :param wait: block until the holder releases it, instead of raising.
    :raises FolderBusy: if another process holds it and ``wait`` is false.
    """
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    path = folder.parent / f".{folder.name}.lock"
    while True:
        with open(path, "a+") as handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
            except BlockingIOError:
                handle.seek(0)
                raise FolderBusy(folder, handle.read().strip()) from None
            if not _still_there(path, handle.fileno()):
                continue  # its last holder removed this file while we waited for it: lock the new one
            handle.seek(0)
            handle.truncate()
            handle.write(str(os.getpid()))
            handle.flush()
            try:
                yield
            finally:
                path.unlink(missing_ok=True)  # still held: nobody can be inside with this file
            return


def _still_there(path: Path, descriptor: int) -> bool:
    # Whether ``path`` is still the file open as ``descriptor`` (not removed, nor replaced).
    try:
        return os.stat(path).st_ino == os.fstat(descriptor).st_ino
    except FileNotFoundError:
        return False
