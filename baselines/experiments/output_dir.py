"""Output folders that never silently overwrite what a user saved."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def prepare_output_dir(path: str | Path, force: bool = False) -> Path:
    """Create ``path`` for a command's results.

    :param path: the folder.
    :param force: allow writing into a folder that already holds files.
    :raises FileExistsError: if the folder holds files and ``force`` is false.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise FileExistsError(f"output path {folder} exists and is not a folder")
    if folder.is_dir() and any(folder.iterdir()) and not force:
        raise FileExistsError(f"output folder {folder} is not empty; choose another --out or pass --force to write into it")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@contextmanager
def staged_output(path: str | Path, force: bool = False) -> Iterator[Path]:
    """A command's results, written where an interrupted command leaves nothing that looks finished.

    Yields a hidden staging folder beside ``path`` (``.<name>.partial``); when the block ends
    normally, its files move into ``path`` (created, or written into with ``force``). On an error,
    an interrupt (``KeyboardInterrupt``) or ``SystemExit``, the staging folder is removed and
    ``path`` is left as it was.

    :param path: the folder.
    :param force: allow writing into a folder that already holds files.
    :raises FileExistsError: before anything is made, if the folder holds files and ``force`` is false.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise FileExistsError(f"output path {folder} exists and is not a folder")
    if folder.is_dir() and any(folder.iterdir()) and not force:
        raise FileExistsError(f"output folder {folder} is not empty; choose another --out or pass --force to write into it")
    staging = folder.parent / f".{folder.name}.partial"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    folder.mkdir(parents=True, exist_ok=True)
    for item in sorted(staging.iterdir()):
        os.replace(item, folder / item.name)
    staging.rmdir()
