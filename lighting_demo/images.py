"""Writing renders: PNG (clamped to [0, 1], 8 bits, no gamma) and .npy (the float32 array).

Every file is written beside its destination under a temporary name and renamed into place,
so an interrupted run leaves the previous file whole.
"""
from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np
import PIL.Image

from .errors import UserError


class Image:
    """A float32 (H, W, 3) render that shows itself in a notebook (as its 8-bit PNG)."""

    def __init__(self, array: np.ndarray):
        self.array = np.asarray(array, dtype=np.float32)

    def _repr_png_(self) -> bytes:
        return png_bytes(self.array)

    def __array__(self, dtype=None, copy=None):
        return self.array if dtype is None else self.array.astype(dtype)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.array.shape


def to_8bit(image: np.ndarray) -> np.ndarray:
    """Linear intensities → 8-bit values: clamp to [0, 1], scale by 255, round to nearest."""
    return np.rint(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)


def png_bytes(image: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    PIL.Image.fromarray(to_8bit(image), mode="RGB").save(buffer, format="PNG")
    return buffer.getvalue()


def npy_bytes(image: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.asarray(image, dtype=np.float32))
    return buffer.getvalue()


def output_file(path, option: str = "-o") -> Path:
    """An output file's path, checked before any work: its folder exists and it is not a
    folder itself (a UserError otherwise, so a long render is not lost at the end)."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{option} {path}: is a folder; give a file name")
    if not path.parent.is_dir():
        raise UserError(f"{option} {path}: the folder {path.parent} does not exist")
    return path


def write_atomically(path: str | os.PathLike, data: bytes) -> Path:
    """Write `data` to `path` through a temporary file in the same folder and a rename.
    A write the system refuses (no such folder, no permission, disk full) is a UserError."""
    path = Path(path)
    try:
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                                             suffix=".tmp")
    except OSError as exc:
        raise UserError(f"cannot write {path}: {exc.strerror}") from None
    try:
        with os.fdopen(handle, "wb") as file:
            file.write(data)
        os.chmod(temporary, _mode_for(path))  # mkstemp makes 0600; a new file obeys the umask
        os.replace(temporary, path)
    except BaseException as exc:
        os.unlink(temporary)
        if isinstance(exc, OSError):
            raise UserError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise
    return path


def _mode_for(path: Path) -> int:
    if path.exists():
        return path.stat().st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def output_folder(folder, option: str = "-o") -> Path:
    """`-o DIR`: a folder that exists or can be made (checked before any work, so a mistake
    writes nothing; it is made only when the outputs are ready)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise UserError(f"{option} {folder}: exists and is not a folder")
    existing = next(p for p in (folder.absolute(), *folder.absolute().parents) if p.exists())
    if not existing.is_dir():
        raise UserError(f"{option} {folder}: {existing} is a file, not a folder")
    return folder


def write_files(folder: Path, outputs: dict[str, bytes]) -> None:
    """Every output, encoded before this is called, written atomically into `folder`."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot make the folder {folder}: {exc.strerror}") from None
    for name, data in outputs.items():
        write_atomically(folder / name, data)
