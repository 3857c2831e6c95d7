"""Output folders that never silently overwrite what a user saved."""

from __future__ import annotations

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
